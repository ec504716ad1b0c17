// The painting surface: shows the canvas at a zoom (10%..800%), collects a stroke from the
// mouse or a tablet and draws a light preview of its path while the pen is down. Synthesis
// happens on pen-up, in whoever listens to strokeDrawn (the runtime synthesizes only whole
// strokes, §8). It lives in a QScrollArea, which it scrolls to zoom about the cursor and to pan.
//
// One transform maps both ways, for drawing and for input: canvas pixel i (centre at canvas
// coordinate i, as the runtime's rasterization has it) covers view pixels [i*zoom, (i+1)*zoom),
// so a view position u maps to the canvas point (u + 0.5) / zoom - 0.5 (the identity at 100%).
#pragma once

#include <vector>

#include <QColor>
#include <QImage>
#include <QPointF>
#include <QVector>
#include <QWidget>

class QFocusEvent;
class QKeyEvent;
class QMouseEvent;
class QPaintEvent;
class QScrollArea;
class QTabletEvent;
class QWheelEvent;

namespace realbrush::app {

class CanvasView : public QWidget {
  Q_OBJECT

 public:
  static constexpr double kMinZoom = 0.1;
  static constexpr double kMaxZoom = 8.0;
  /// One Ctrl+wheel notch (120 eighths of a degree) zooms by this factor.
  static constexpr double kWheelStep = 1.25;

  explicit CanvasView(QWidget* parent = nullptr);

  /// The displayed picture, canvas px. Callers write into image() and call
  /// canvasChanged(rect) (canvas px) for a partial refresh.
  void setImage(const QImage& image);
  QImage& image() { return image_; }
  const QImage& image() const { return image_; }
  /// The canvas pixels in `rect` changed in image(): redraws them (now: synchronously).
  void canvasChanged(const QRect& rect, bool now = false);

  /// How the in-progress path is previewed (width in canvas px).
  void setPreview(const QColor& colour, double width);
  /// Refuses new strokes (e.g. no library yet); a stroke in progress is dropped.
  void setPaintingEnabled(bool on);
  bool drawing() const { return drawing_; }
  /// The stroke in progress, canvas px.
  const QVector<QPointF>& currentPath() const { return path_; }
  /// A left click picks instead of drawing (clicked() is emitted; no stroke).
  void setPickMode(bool on) {
    pick_mode_ = on;
    updateCursor();
    update();
  }
  /// Where the brush outline is drawn (view px), empty when the pointer is not over the
  /// canvas: a circle of the brush width at the current zoom about the pointer.
  QRectF brushOutline() const;

  // --- zoom and pan ---------------------------------------------------------------------
  double zoom() const { return zoom_; }
  /// View (widget) px -> canvas px, and back.
  QPointF toCanvas(const QPointF& view_px) const;
  QPointF toView(const QPointF& canvas_px) const;
  /// Sets the zoom (clamped to kMinZoom..kMaxZoom) keeping the canvas point under view
  /// position `anchor` where it is on screen, as far as the scroll range allows.
  void zoomAt(double zoom, const QPointF& anchor);
  /// The same about the centre of what is visible.
  void setZoom(double zoom);
  /// The next / previous step of the zoom ladder (10% .. 800%).
  void zoomIn();
  void zoomOut();
  void actualSize() { setZoom(1.0); }
  /// The whole canvas inside the scroll area's viewport (scroll bars hidden).
  void fitToWindow();
  /// Is a pan (Space+drag or middle-drag) in progress?
  bool panning() const { return panning_; }

  QSize sizeHint() const override { return displaySize(); }

 signals:
  /// Pen-up: the path in canvas px; pressure is empty (mouse) or one per point, 0..1.
  void strokeDrawn(const QVector<QPointF>& points, const QVector<float>& pressure, const QVector<QPointF>& tilt);
  /// A press that could not start a stroke (painting is disabled: no library yet).
  void strokeRefused();
  /// Alt+click: the colour under canvas point p is wanted (eyedropper).
  void colourPicked(const QPointF& canvas_point);
  /// A left click in pick mode, canvas px.
  void clicked(const QPointF& canvas_point);
  void zoomChanged(double zoom);

 protected:
  bool event(QEvent* e) override;
  void paintEvent(QPaintEvent* e) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void tabletEvent(QTabletEvent* e) override;
  void wheelEvent(QWheelEvent* e) override;
  void keyPressEvent(QKeyEvent* e) override;
  void keyReleaseEvent(QKeyEvent* e) override;
  void focusOutEvent(QFocusEvent* e) override;
  void leaveEvent(QEvent* e) override;

 private:
  void begin(const QPointF& p, float pressure, bool tablet, QPointF tilt = {});
  void extend(const QPointF& p, float pressure, bool last, QPointF tilt = {});
  void finish();
  QRect pathBounds(int from) const;
  /// View px covering a rectangle of canvas pixels.
  QRect viewRect(const QRect& canvas_rect) const;
  QSize displaySize() const;
  QScrollArea* scrollArea() const;
  void startPan(const QPointF& global);
  void updateCursor();
  // Below 50% the picture is drawn from a box-filtered half-size pyramid (level k is
  // 1/2^k), so a zoomed-out canvas is smooth instead of aliased.
  const QImage& level(int k);
  void updateLevels(const QRect& canvas_rect);
  void paintMagnified(QPainter& p, const QRect& exposed);

  QImage image_;
  std::vector<QImage> levels_;  // levels_[k - 1] is level k; empty until needed
  double zoom_ = 1.0;
  QColor preview_colour_{80, 80, 80};
  double preview_width_ = 10;
  bool enabled_ = true;
  bool drawing_ = false;
  bool tablet_ = false;
  QVector<QPointF> path_;
  QVector<float> pressure_;
  QVector<QPointF> tilt_;
  bool pick_mode_ = false;
  bool hovering_ = false;
  QPointF hover_;         // view px of the pointer
  void setHover(const QPointF& view_px);

  bool space_ = false;    // Space held: a left drag pans
  bool panning_ = false;
  QPointF pan_from_;      // global position where the pan started
  QPoint pan_scroll_;     // scroll bar values then
  // The last zoomAt's anchor (viewport px), its canvas point and where it left the view.
  QPointF anchor_viewport_{-1e9, -1e9};
  QPointF anchor_canvas_;
  QPoint anchor_pos_;
};

}  // namespace realbrush::app
