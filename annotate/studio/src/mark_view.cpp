#include "realbrush/studio/mark_view.hpp"

#include <algorithm>
#include <cmath>

#include <QKeyEvent>
#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>

namespace realbrush::studio {

namespace {

QImage toImage(const cv::Mat& bgr) {
  return QImage(bgr.data, bgr.cols, bgr.rows, static_cast<qsizetype>(bgr.step), QImage::Format_BGR888).copy();
}

/// A mask as a premultiplied tint: binary masks at alpha 90, grey ones scaled by value.
QImage tintImage(const cv::Mat& m, QColor c, bool grey) {
  if (m.empty()) return {};
  QImage img(m.cols, m.rows, QImage::Format_ARGB32_Premultiplied);
  const QRgb on = qPremultiply(qRgba(c.red(), c.green(), c.blue(), 90));
  for (int y = 0; y < m.rows; ++y) {
    const uchar* r = m.ptr<uchar>(y);
    auto* o = reinterpret_cast<QRgb*>(img.scanLine(y));
    if (grey) {
      for (int x = 0; x < m.cols; ++x) o[x] = qPremultiply(qRgba(c.red(), c.green(), c.blue(), r[x] * 150 / 255));
    } else {
      for (int x = 0; x < m.cols; ++x) o[x] = r[x] ? on : 0;
    }
  }
  return img;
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
  tints_.clear();
  tint_images_.clear();
  brush_mask_ = cv::Mat();
  brush_image_ = QImage();
  before_ = QImage();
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

void MarkView::rebuildMaskImage() { mask_image_ = tintImage(mask_, QColor(0, 200, 255), false); }

void MarkView::setTints(std::vector<Tint> tints) {
  tints_ = std::move(tints);
  tint_images_.clear();
  for (const auto& t : tints_) tint_images_.push_back(tintImage(t.mask, t.colour, t.grey));
  update();
}

void MarkView::setTool(MarkTool t) {
  tool_ = t;
  // The brush outline follows the cursor without a button held.
  setMouseTracking(t == MarkTool::Brush);
  if (t != MarkTool::Brush) hover_.reset();
  update();
}

void MarkView::setBrushMask(const cv::Mat& start, cv::Point origin, QColor colour, bool grey) {
  if (drag_ == Drag::Paint) drag_ = Drag::None;  // the layer changed under the stroke
  brush_mask_ = start;
  brush_origin_ = origin;
  brush_colour_ = colour;
  brush_grey_ = grey;
  brush_image_ = QImage();
  update();
}

void MarkView::setBrushRadius(double r) {
  brush_radius_ = std::clamp(r, 0.5, 500.0);
  update();
}

void MarkView::rebuildBrushImage() { brush_image_ = tintImage(brush_mask_, brush_colour_, brush_grey_); }

void MarkView::paintAt(cv::Point2f c) {
  const cv::Point2f o(brush_origin_);
  paintSegment(brush_mask_, brush_last_ - o, c - o, static_cast<float>(brush_radius_),
               stroke_erases_ ? 0 : (brush_grey_ ? brush_value_ : 255));
  brush_last_ = c;
  rebuildBrushImage();
}

void MarkView::setBefore(const cv::Mat& bgr, cv::Point origin) {
  before_ = toImage(bgr);
  before_origin_ = origin;
  update();
}

void MarkView::clearBefore() {
  before_ = QImage();
  if (drag_ == Drag::Align) drag_ = Drag::None;
  update();
}

void MarkView::setBeforeOffset(cv::Point2f offset) {
  if (drag_ == Drag::Align) return;  // the drag shows its own until released
  before_offset_ = offset;
  update();
}

void MarkView::setBeforeOpacity(double o) {
  before_opacity_ = std::clamp(o, 0.0, 1.0);
  update();
}

void MarkView::setBeforeDifference(bool on) {
  before_difference_ = on;
  update();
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
  const auto drawTint = [&](const QImage& img, cv::Point origin) {
    if (img.isNull()) return;
    p.drawImage(QRectF(toWidget(cv::Point2f(origin)), QSizeF(img.width() * scale_, img.height() * scale_)), img);
  };
  // The before photo over the region only: it is compared with this photo there.
  if (!before_.isNull() && before_opacity_ > 0) {
    p.save();
    p.setClipRect(QRectF(toWidget(cv::Point2f(marks_.region.tl())), toWidget(cv::Point2f(marks_.region.br()))));
    p.setOpacity(before_difference_ ? 1.0 : before_opacity_);
    if (before_difference_) p.setCompositionMode(QPainter::CompositionMode_Difference);
    const cv::Point2f at = cv::Point2f(before_origin_) + before_offset_;
    p.drawImage(QRectF(toWidget(at), QSizeF(before_.width() * scale_, before_.height() * scale_)), before_);
    p.restore();
  }
  if (mask_visible_) {
    drawTint(mask_image_, mask_origin_);
    for (std::size_t i = 0; i < tints_.size(); ++i) drawTint(tint_images_[i], tints_[i].origin);
    // The stroke being painted, over the layer it replaces.
    if (drag_ == Drag::Paint) drawTint(brush_image_, brush_origin_);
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
  if (tool_ == MarkTool::Brush && hover_ && editable_) {
    const double r = brush_radius_ * scale_;
    p.setBrush(Qt::NoBrush);
    p.setPen(QPen(QColor(0, 0, 0, 200), 3));
    p.drawEllipse(*hover_, r, r);
    p.setPen(QPen(brush_erase_ ? QColor(255, 255, 255) : brush_colour_.lighter(150), 1.5,
                  brush_erase_ ? Qt::DashLine : Qt::SolidLine));
    p.drawEllipse(*hover_, r, r);
  }
}

void MarkView::mousePressEvent(QMouseEvent* e) {
  if (photo_.isNull()) return;
  const QPointF pos = e->position();
  if (e->button() == Qt::MiddleButton) {
    drag_ = Drag::Pan;
    pan_from_ = pos;
    return;
  }
  if (!editable_) return;
  if (tool_ == MarkTool::Brush && (e->button() == Qt::LeftButton || e->button() == Qt::RightButton)) {
    if (brush_mask_.empty()) return;
    // Painting works on a copy: the marks' masks are values shared with undo steps.
    brush_mask_ = brush_mask_.clone();
    stroke_erases_ = brush_erase_ != (e->button() == Qt::RightButton);
    drag_ = Drag::Paint;
    brush_last_ = toCapture(pos);
    paintAt(brush_last_);
    update();
    return;
  }
  if (tool_ == MarkTool::AlignBefore && e->button() == Qt::LeftButton) {
    if (before_.isNull()) return;
    drag_ = Drag::Align;
    align_from_ = pos;
    align_start_ = before_offset_;
    return;
  }
  if (e->button() != Qt::LeftButton) return;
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
    case MarkTool::Brush:
    case MarkTool::AlignBefore:
      break;
  }
  update();
}

void MarkView::mouseMoveEvent(QMouseEvent* e) {
  const QPointF pos = e->position();
  if (tool_ == MarkTool::Brush) {
    hover_ = pos;
    if (drag_ != Drag::Paint) update();
  }
  if (drag_ == Drag::Paint) {
    paintAt(toCapture(pos));
    update();
    return;
  }
  if (drag_ == Drag::Align) {
    const QPointF d = (pos - align_from_) / scale_;
    before_offset_ = align_start_ + cv::Point2f(static_cast<float>(d.x()), static_cast<float>(d.y()));
    update();
    return;
  }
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
  if (was == Drag::Paint) {
    paintAt(toCapture(e->position()));
    brush_image_ = QImage();
    update();
    emit maskPainted(brush_mask_, stroke_erases_);
    return;
  }
  if (was == Drag::Align) {
    const QPointF d = (e->position() - align_from_) / scale_;
    before_offset_ = align_start_ + cv::Point2f(static_cast<float>(d.x()), static_cast<float>(d.y()));
    update();
    if (before_offset_ != align_start_) emit beforeMoved(before_offset_, false);
    return;
  }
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
  if (steps != 0 && tool_ == MarkTool::Brush && (e->modifiers() & Qt::ControlModifier)) {
    setBrushRadius(brush_radius_ * std::pow(1.2, steps));
    emit brushRadiusChanged(brush_radius_);
  } else if (steps != 0) {
    zoomBy(std::pow(1.25, steps), e->position());
  }
  e->accept();
}

void MarkView::keyPressEvent(QKeyEvent* e) {
  if (tool_ == MarkTool::AlignBefore && editable_ && !before_.isNull() && drag_ == Drag::None) {
    const float step = (e->modifiers() & Qt::ShiftModifier) ? 10.0f : 1.0f;
    cv::Point2f d(0, 0);
    switch (e->key()) {
      case Qt::Key_Left: d.x = -step; break;
      case Qt::Key_Right: d.x = step; break;
      case Qt::Key_Up: d.y = -step; break;
      case Qt::Key_Down: d.y = step; break;
      default: break;
    }
    if (d != cv::Point2f(0, 0)) {
      before_offset_ += d;
      update();
      emit beforeMoved(before_offset_, true);
      e->accept();
      return;
    }
  }
  QWidget::keyPressEvent(e);
}

void MarkView::leaveEvent(QEvent*) {
  hover_.reset();
  update();
}

}  // namespace realbrush::studio
