// The Annotate view's lower pane: renderOverlay's picture of what extraction derived (or a
// message instead), zoomable like the marks view. Fitted by default and while the pane is
// resized; the wheel zooms about the cursor, a left drag pans, a double click toggles 1:1
// (renderOverlay draws its labels for 1:1) and fit. Its context menu has Fit and 1:1.
#pragma once

#include <QImage>
#include <QPointF>
#include <QString>
#include <QWidget>

class QAction;

namespace realbrush::studio {

class OverlayView : public QWidget {
  Q_OBJECT
  Q_PROPERTY(double zoom READ zoom)

 public:
  explicit OverlayView(QWidget* parent = nullptr);
  void setImage(const QImage& img);  ///< fitted
  void setText(const QString& t);    ///< drops the image
  const QImage& image() const { return image_; }
  const QString& text() const { return text_; }
  /// Widget px per overlay px.
  double zoom() const { return scale_; }
  bool fitted() const { return fitted_; }

 public slots:
  void fit();
  void oneToOne();
  void zoomBy(double factor, QPointF about);

 protected:
  void paintEvent(QPaintEvent*) override;
  void resizeEvent(QResizeEvent*) override;
  void wheelEvent(QWheelEvent* e) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void mouseDoubleClickEvent(QMouseEvent* e) override;

 private:
  QImage image_;
  QString text_;
  double scale_ = 1;
  QPointF offset_;  // widget px of the image's top-left
  bool fitted_ = true;
  bool dragging_ = false;
  QPointF last_;
};

}  // namespace realbrush::studio
