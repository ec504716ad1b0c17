// The painting surface: shows the canvas 1:1, collects a stroke from the mouse or a tablet
// and draws a light preview of its path while the pen is down. Synthesis happens on pen-up,
// in whoever listens to strokeDrawn (the runtime synthesizes only whole strokes, §8).
#pragma once

#include <QColor>
#include <QImage>
#include <QPointF>
#include <QVector>
#include <QWidget>

class QMouseEvent;
class QPaintEvent;
class QTabletEvent;

namespace realbrush::app {

class CanvasView : public QWidget {
  Q_OBJECT

 public:
  explicit CanvasView(QWidget* parent = nullptr);

  /// The displayed picture (canvas px = widget px). Callers write into image() and call
  /// update(rect) for a partial refresh.
  void setImage(const QImage& image);
  QImage& image() { return image_; }
  const QImage& image() const { return image_; }

  /// How the in-progress path is previewed.
  void setPreview(const QColor& colour, double width);
  /// Refuses new strokes (e.g. no library yet); a stroke in progress is dropped.
  void setPaintingEnabled(bool on);
  bool drawing() const { return drawing_; }
  const QVector<QPointF>& currentPath() const { return path_; }

  QSize sizeHint() const override { return image_.size(); }

 signals:
  /// Pen-up: the path in canvas px; pressure is empty (mouse) or one per point, 0..1.
  void strokeDrawn(const QVector<QPointF>& points, const QVector<float>& pressure);

 protected:
  void paintEvent(QPaintEvent* e) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void tabletEvent(QTabletEvent* e) override;

 private:
  void begin(const QPointF& p, float pressure, bool tablet);
  void extend(const QPointF& p, float pressure, bool last);
  void finish();
  QRect pathBounds(int from) const;

  QImage image_;
  QColor preview_colour_{80, 80, 80};
  double preview_width_ = 10;
  bool enabled_ = true;
  bool drawing_ = false;
  bool tablet_ = false;
  QVector<QPointF> path_;
  QVector<float> pressure_;
};

}  // namespace realbrush::app
