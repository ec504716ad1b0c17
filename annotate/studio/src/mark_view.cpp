#include "realbrush/studio/mark_view.hpp"

#include <algorithm>
#include <cmath>

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>

namespace realbrush::studio {

namespace {

QImage toImage(const cv::Mat& bgr) {
  return QImage(bgr.data, bgr.cols, bgr.rows, static_cast<qsizetype>(bgr.step), QImage::Format_BGR888).copy();
}

/// Drawn points closer than this (capture px) to the last kept one are dropped: a rough
/// spine needs no more, and every kept point is one the user can drag.
constexpr double kMinPointSpacing = 3.0;
/// How near (widget px) a press must be to a spine point to grab it.
constexpr double kGrabRadius = 9.0;

}  // namespace

MarkView::MarkView(QWidget* parent) : QWidget(parent) {
  setMouseTracking(false);
  setFocusPolicy(Qt::StrongFocus);
  setMinimumSize(200, 150);
  setAutoFillBackground(true);
  QPalette pal = palette();
  pal.setColor(QPalette::Window, QColor(60, 60, 64));
  setPalette(pal);
}

void MarkView::setPhoto(const cv::Mat& bgr, cv::Point origin) {
  photo_ = toImage(bgr);
  origin_ = origin;
  fitted_ = true;
  fit();
}

void MarkView::clearPhoto() {
  photo_ = QImage();
  mask_ = cv::Mat();
  mask_image_ = QImage();
  drag_ = Drag::None;
  update();
}

void MarkView::setMask(const cv::Mat& mask, cv::Point origin) {
  mask_ = mask;
  mask_origin_ = origin;
  rebuildMaskImage();
  update();
}

void MarkView::setMaskVisible(bool on) {
  mask_visible_ = on;
  update();
}

void MarkView::rebuildMaskImage() {
  if (mask_.empty()) {
    mask_image_ = QImage();
    return;
  }
  mask_image_ = QImage(mask_.cols, mask_.rows, QImage::Format_ARGB32_Premultiplied);
  const QRgb on = qPremultiply(qRgba(0, 200, 255, 90));
  for (int y = 0; y < mask_.rows; ++y) {
    const uchar* m = mask_.ptr<uchar>(y);
    auto* o = reinterpret_cast<QRgb*>(mask_image_.scanLine(y));
    for (int x = 0; x < mask_.cols; ++x) o[x] = m[x] ? on : 0;
  }
}

void MarkView::setMarks(const Marks& m) {
  marks_ = m;
  update();
}

void MarkView::setTarget(SpineTarget t) {
  target_ = (pair_ || t == SpineTarget::Foreground) ? t : SpineTarget::Foreground;
  update();
}

void MarkView::setPair(bool pair) {
  pair_ = pair;
  if (!pair_) target_ = SpineTarget::Foreground;
  update();
}

void MarkView::setEditable(bool on) {
  editable_ = on;
  if (!on) drag_ = Drag::None;
  update();
}

void MarkView::fit() {
  if (photo_.isNull() || width() < 2 || height() < 2) return;
  scale_ = std::min(double(width()) / photo_.width(), double(height()) / photo_.height());
  offset_ = QPointF((width() - scale_ * photo_.width()) / 2, (height() - scale_ * photo_.height()) / 2);
  fitted_ = true;
  update();
}

void MarkView::zoomBy(double factor, QPointF about) {
  if (photo_.isNull()) return;
  const double s = std::clamp(scale_ * factor, 0.05, 32.0);
  // The capture point under the cursor stays under it.
  const cv::Point2f c = toCapture(about);
  scale_ = s;
  offset_ = about - QPointF((c.x - origin_.x) * s, (c.y - origin_.y) * s);
  fitted_ = false;
  update();
}

QPointF MarkView::toWidget(cv::Point2f p) const {
  return offset_ + QPointF((p.x - origin_.x) * scale_, (p.y - origin_.y) * scale_);
}

cv::Point2f MarkView::toCapture(QPointF w) const {
  const QPointF d = (w - offset_) / scale_;
  return {static_cast<float>(d.x() + origin_.x), static_cast<float>(d.y() + origin_.y)};
}

cv::Point2f MarkView::clampToPhoto(cv::Point2f p) const {
  return {std::clamp(p.x, float(origin_.x), float(origin_.x + photo_.width() - 1)),
          std::clamp(p.y, float(origin_.y), float(origin_.y + photo_.height() - 1))};
}

void MarkView::resizeEvent(QResizeEvent*) {
  if (fitted_) fit();
}

void MarkView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  if (photo_.isNull()) {
    p.setPen(QColor(200, 200, 200));
    p.drawText(rect(), Qt::AlignCenter, tr("Choose an exemplar on the left."));
    return;
  }
  p.setRenderHint(QPainter::SmoothPixmapTransform, scale_ < 1);
  p.setRenderHint(QPainter::Antialiasing);
  const QRectF photo_rect(offset_, QSizeF(photo_.width() * scale_, photo_.height() * scale_));
  p.drawImage(photo_rect, photo_);
  if (mask_visible_ && !mask_image_.isNull()) {
    const QRectF r(toWidget(cv::Point2f(mask_origin_)), QSizeF(mask_image_.width() * scale_, mask_image_.height() * scale_));
    p.drawImage(r, mask_image_);
  }
  // Outside the region is not part of the exemplar: dimmed.
  const cv::Rect reg = (drag_ == Drag::Region)
                           ? cv::Rect(cv::Point(cvRound(std::min(region_from_.x, region_to_.x)), cvRound(std::min(region_from_.y, region_to_.y))),
                                      cv::Point(cvRound(std::max(region_from_.x, region_to_.x)), cvRound(std::max(region_from_.y, region_to_.y))))
                           : marks_.region;
  const QRectF rr(toWidget(cv::Point2f(reg.tl())), toWidget(cv::Point2f(reg.br())));
  {
    QPainterPath outside;
    outside.addRect(photo_rect);
    QPainterPath inside;
    inside.addRect(rr);
    p.fillPath(outside.subtracted(inside), QColor(0, 0, 0, 90));
    p.setPen(QPen(QColor(255, 220, 0), 1.5, Qt::DashLine));
    p.setBrush(Qt::NoBrush);
    p.drawRect(rr);
  }

  const auto drawSpine = [&](const runtime::Polyline& line, QColor colour, bool active) {
    if (line.empty()) return;
    QPolygonF poly;
    for (const auto& q : line) poly << toWidget(q);
    p.setPen(QPen(QColor(0, 0, 0, 160), active ? 5 : 3.5, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin));
    p.drawPolyline(poly);
    p.setPen(QPen(colour, active ? 3 : 1.8, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin));
    p.drawPolyline(poly);
    if (active) {
      p.setPen(QPen(Qt::black, 1));
      p.setBrush(Qt::white);
      for (const auto& q : poly) p.drawEllipse(q, 3, 3);
    }
    // Start: a ring; end: an arrowhead (the direction matters, u runs from start to end).
    p.setBrush(Qt::NoBrush);
    p.setPen(QPen(colour, 2.5));
    p.drawEllipse(poly.front(), 7, 7);
    if (poly.size() >= 2) {
      const QPointF a = poly[poly.size() - 2], b = poly.back();
      const double ang = std::atan2(b.y() - a.y(), b.x() - a.x());
      const double L = 12;
      QPolygonF head;
      head << b << b - QPointF(L * std::cos(ang - 0.45), L * std::sin(ang - 0.45))
           << b - QPointF(L * std::cos(ang + 0.45), L * std::sin(ang + 0.45));
      p.setBrush(colour);
      p.setPen(QPen(Qt::black, 1));
      p.drawPolygon(head);
    }
  };
  const QColor fg(235, 40, 40), bg(40, 120, 255);
  if (pair_) drawSpine(marks_.background_spine, bg, target_ == SpineTarget::Background);
  drawSpine(marks_.spine, fg, target_ == SpineTarget::Foreground);
  if (drag_ == Drag::Draw) drawSpine(path_, target_ == SpineTarget::Foreground ? fg.lighter(130) : bg.lighter(130), true);
}

void MarkView::mousePressEvent(QMouseEvent* e) {
  if (photo_.isNull()) return;
  const QPointF pos = e->position();
  if (e->button() == Qt::MiddleButton) {
    drag_ = Drag::Pan;
    pan_from_ = pos;
    return;
  }
  if (e->button() != Qt::LeftButton || !editable_) return;
  const cv::Point2f c = clampToPhoto(toCapture(pos));
  switch (tool_) {
    case MarkTool::DrawSpine:
      drag_ = Drag::Draw;
      path_ = {c};
      break;
    case MarkTool::MovePoints:
      moving_ = nearestPoint(marks_.of(target_), c, kGrabRadius / scale_);
      drag_ = moving_ >= 0 ? Drag::Move : Drag::None;
      break;
    case MarkTool::Region:
      drag_ = Drag::Region;
      region_from_ = region_to_ = c;
      break;
  }
  update();
}

void MarkView::mouseMoveEvent(QMouseEvent* e) {
  const QPointF pos = e->position();
  if (drag_ == Drag::Pan) {
    offset_ += pos - pan_from_;
    pan_from_ = pos;
    fitted_ = false;
    update();
    return;
  }
  const cv::Point2f c = clampToPhoto(toCapture(pos));
  if (drag_ == Drag::Draw) {
    const cv::Point2f d = c - path_.back();
    if (std::hypot(d.x, d.y) >= kMinPointSpacing) path_.push_back(c);
  } else if (drag_ == Drag::Move) {
    marks_.of(target_)[moving_] = c;
  } else if (drag_ == Drag::Region) {
    region_to_ = c;
  } else {
    return;
  }
  update();
}

void MarkView::mouseReleaseEvent(QMouseEvent* e) {
  const Drag was = drag_;
  drag_ = Drag::None;
  if (was == Drag::Pan || was == Drag::None || photo_.isNull()) return;
  const cv::Point2f c = clampToPhoto(toCapture(e->position()));
  if (was == Drag::Draw) {
    // The release point ends the spine even when it is close to the last kept one.
    const cv::Point2f d = c - path_.back();
    if (std::hypot(d.x, d.y) > 0.5) {
      if (path_.size() >= 2 && std::hypot(d.x, d.y) < kMinPointSpacing) path_.back() = c;
      else path_.push_back(c);
    }
    runtime::Polyline line = std::move(path_);
    path_.clear();
    update();
    if (line.size() >= 2 && runtime::polylineLength(line) >= 4) emit spineDrawn(target_, line);
  } else if (was == Drag::Move) {
    marks_.of(target_)[moving_] = c;
    update();
    emit spineEdited(target_, marks_.of(target_));
  } else if (was == Drag::Region) {
    region_to_ = c;
    const cv::Rect r(cv::Point(cvRound(std::min(region_from_.x, region_to_.x)), cvRound(std::min(region_from_.y, region_to_.y))),
                     cv::Point(cvRound(std::max(region_from_.x, region_to_.x)), cvRound(std::max(region_from_.y, region_to_.y))));
    update();
    // A click is not a region; extraction needs at least 8x8 (annotate's regionIn).
    if (r.width >= 8 && r.height >= 8) emit regionDrawn(r);
  }
}

void MarkView::wheelEvent(QWheelEvent* e) {
  const double steps = e->angleDelta().y() / 120.0;
  if (steps != 0) zoomBy(std::pow(1.25, steps), e->position());
  e->accept();
}

}  // namespace realbrush::studio
