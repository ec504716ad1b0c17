#include "realbrush/app/canvas_view.hpp"

#include <QLineF>
#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QPaintEvent>
#include <QPen>
#include <QTabletEvent>

namespace realbrush::app {

namespace {
// Input samples closer than this to the previous one add nothing: the runtime resamples the
// path to 2 px anyway, and a saved script stays small.
constexpr double kMinStep = 1.0;
}  // namespace

CanvasView::CanvasView(QWidget* parent) : QWidget(parent) {
  setAttribute(Qt::WA_OpaquePaintEvent);
  setAttribute(Qt::WA_TabletTracking, false);
  setFocusPolicy(Qt::StrongFocus);
  setCursor(Qt::CrossCursor);
}

void CanvasView::setImage(const QImage& image) {
  image_ = image;
  setFixedSize(image_.size());
  update();
}

void CanvasView::setPreview(const QColor& colour, double width) {
  preview_colour_ = colour;
  preview_width_ = width;
}

void CanvasView::setPaintingEnabled(bool on) {
  enabled_ = on;
  if (!on && drawing_) {
    drawing_ = false;
    path_.clear();
    pressure_.clear();
    update();
  }
}

QRect CanvasView::pathBounds(int from) const {
  QRectF r;
  for (int i = std::max(0, from); i < path_.size(); ++i) r = r.united(QRectF(path_[i], QSizeF(1, 1)));
  const int pad = static_cast<int>(preview_width_) / 2 + 3;
  return r.toAlignedRect().adjusted(-pad, -pad, pad, pad);
}

void CanvasView::begin(const QPointF& p, float pressure, bool tablet) {
  if (!enabled_) return;
  drawing_ = true;
  tablet_ = tablet;
  path_ = {p};
  pressure_ = {pressure};
  update(pathBounds(0));
}

void CanvasView::extend(const QPointF& p, float pressure, bool last) {
  if (!drawing_) return;
  if (QLineF(path_.back(), p).length() < kMinStep) {
    // Keep the latest pressure, and the pen-up position exactly when it is close.
    if (last && path_.size() > 1) {
      path_.back() = p;
      pressure_.back() = pressure;
    }
    return;
  }
  path_.push_back(p);
  pressure_.push_back(pressure);
  update(pathBounds(static_cast<int>(path_.size()) - 2));
}

void CanvasView::finish() {
  if (!drawing_) return;
  drawing_ = false;
  const QVector<QPointF> points = path_;
  const QVector<float> pressure = tablet_ ? pressure_ : QVector<float>{};
  const QRect dirty = pathBounds(0);
  path_.clear();
  pressure_.clear();
  update(dirty);
  emit strokeDrawn(points, pressure);
}

void CanvasView::paintEvent(QPaintEvent* e) {
  QPainter p(this);
  p.drawImage(e->rect(), image_, e->rect());
  if (drawing_ && !path_.isEmpty()) {
    p.setRenderHint(QPainter::Antialiasing);
    QColor c = preview_colour_;
    c.setAlpha(70);
    QPen pen(c, preview_width_, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin);
    p.setPen(pen);
    QPainterPath path(path_.front());
    for (int i = 1; i < path_.size(); ++i) path.lineTo(path_[i]);
    p.drawPath(path);
    // The spine itself, thin and darker, so the preview reads over any paint.
    c.setAlpha(160);
    p.setPen(QPen(c, 1.0));
    p.drawPath(path);
  }
}

void CanvasView::mousePressEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton) return QWidget::mousePressEvent(e);
  begin(e->position(), 1.f, false);
  e->accept();
}

void CanvasView::mouseMoveEvent(QMouseEvent* e) {
  if (!drawing_ || tablet_ || !(e->buttons() & Qt::LeftButton)) return QWidget::mouseMoveEvent(e);
  extend(e->position(), 1.f, false);
  e->accept();
}

void CanvasView::mouseReleaseEvent(QMouseEvent* e) {
  if (!drawing_ || tablet_ || e->button() != Qt::LeftButton) return QWidget::mouseReleaseEvent(e);
  extend(e->position(), 1.f, true);
  finish();
  e->accept();
}

void CanvasView::tabletEvent(QTabletEvent* e) {
  // Accepted, so Qt does not also synthesize mouse events for the same pen.
  const float pressure = static_cast<float>(std::clamp(e->pressure(), 0.0, 1.0));
  switch (e->type()) {
    case QEvent::TabletPress:
      if (e->button() == Qt::LeftButton) begin(e->position(), pressure, true);
      break;
    case QEvent::TabletMove:
      if (tablet_) extend(e->position(), pressure, false);
      break;
    case QEvent::TabletRelease:
      if (tablet_) {
        // A pen lifts with pressure 0: the stroke keeps the last pressure it was drawn with.
        extend(e->position(), pressure_.isEmpty() ? pressure : pressure_.back(), true);
        finish();
      }
      break;
    default:
      break;
  }
  e->accept();
}

}  // namespace realbrush::app
