#include "realbrush/studio/overlay_view.hpp"

#include <algorithm>

#include <QAction>
#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>

namespace realbrush::studio {

OverlayView::OverlayView(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("overlayView"));
  setMinimumSize(200, 120);
  setToolTip(tr("What extraction derived. Wheel: zoom about the cursor; drag: pan; double click: 1:1 / fit"));
  setContextMenuPolicy(Qt::ActionsContextMenu);
  auto* f = new QAction(tr("Fit"), this);
  f->setObjectName(QStringLiteral("overlayFit"));
  connect(f, &QAction::triggered, this, &OverlayView::fit);
  auto* one = new QAction(tr("Actual size (1:1, labels readable)"), this);
  one->setObjectName(QStringLiteral("overlayOneToOne"));
  connect(one, &QAction::triggered, this, &OverlayView::oneToOne);
  addAction(f);
  addAction(one);
}

void OverlayView::setImage(const QImage& img) {
  image_ = img;
  text_.clear();
  fit();
}

void OverlayView::setText(const QString& t) {
  image_ = QImage();
  text_ = t;
  update();
}

void OverlayView::fit() {
  fitted_ = true;
  if (image_.isNull() || width() <= 0 || height() <= 0) {
    scale_ = 1;
    offset_ = {};
  } else {
    scale_ = std::min(double(width()) / image_.width(), double(height()) / image_.height());
    offset_ = QPointF((width() - image_.width() * scale_) / 2, (height() - image_.height() * scale_) / 2);
  }
  update();
}

void OverlayView::oneToOne() {
  if (image_.isNull()) return;
  // Keep the pane's centre where it is on the picture.
  zoomBy(1.0 / scale_, QPointF(width() / 2.0, height() / 2.0));
  scale_ = 1.0;  // exactly, whatever the rounding above
  update();
}

void OverlayView::zoomBy(double factor, QPointF about) {
  if (image_.isNull()) return;
  const double s = std::clamp(scale_ * factor, 0.02, 16.0);
  const QPointF img = (about - offset_) / scale_;  // overlay px under `about`
  scale_ = s;
  offset_ = about - img * s;
  fitted_ = false;
  update();
}

void OverlayView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(48, 48, 52));
  if (image_.isNull()) {
    p.setPen(QColor(220, 220, 220));
    p.drawText(rect().adjusted(12, 12, -12, -12), Qt::AlignCenter | Qt::TextWordWrap, text_);
    return;
  }
  // Enlarged: square pixels (the ribs and samples are single px); reduced: smoothed.
  p.setRenderHint(QPainter::SmoothPixmapTransform, scale_ < 1.0);
  p.drawImage(QRectF(offset_, QSizeF(image_.width() * scale_, image_.height() * scale_)), image_);
  p.setPen(QColor(230, 230, 230));
  p.drawText(rect().adjusted(6, 4, -6, -4), Qt::AlignRight | Qt::AlignTop,
             fitted_ ? tr("fit (%1%)").arg(scale_ * 100, 0, 'f', 0) : tr("%1%").arg(scale_ * 100, 0, 'f', 0));
}

void OverlayView::resizeEvent(QResizeEvent*) {
  if (fitted_) fit();
}

void OverlayView::wheelEvent(QWheelEvent* e) {
  const int d = e->angleDelta().y();
  if (d == 0) return;
  zoomBy(d > 0 ? 1.25 : 0.8, e->position());
  e->accept();
}

void OverlayView::mousePressEvent(QMouseEvent* e) {
  if (e->button() == Qt::LeftButton || e->button() == Qt::MiddleButton) {
    dragging_ = true;
    last_ = e->position();
    setCursor(Qt::ClosedHandCursor);
  }
}

void OverlayView::mouseMoveEvent(QMouseEvent* e) {
  if (!dragging_ || image_.isNull()) return;
  offset_ += e->position() - last_;
  last_ = e->position();
  fitted_ = false;
  update();
}

void OverlayView::mouseReleaseEvent(QMouseEvent*) {
  dragging_ = false;
  unsetCursor();
}

void OverlayView::mouseDoubleClickEvent(QMouseEvent* e) {
  if (image_.isNull()) return;
  if (std::abs(scale_ - 1.0) < 1e-9) fit();
  else {
    zoomBy(1.0 / scale_, e->position());
    scale_ = 1.0;
  }
}

}  // namespace realbrush::studio
