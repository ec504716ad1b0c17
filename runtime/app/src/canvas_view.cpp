#include "realbrush/app/canvas_view.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include <QCoreApplication>
#include <QKeyEvent>
#include <QLineF>
#include <QMouseEvent>
#include <QNativeGestureEvent>
#include <QPainter>
#include <QPainterPath>
#include <QPaintEvent>
#include <QPen>
#include <QScrollArea>
#include <QScrollBar>
#include <QTabletEvent>
#include <QWheelEvent>

namespace realbrush::app {

namespace {
// Input samples closer than this (canvas px) to the previous one add nothing: the runtime
// resamples the path to 2 px anyway, and a saved script stays small.
constexpr double kMinStep = 1.0;

// Zoom in / out go through these (a ladder reads better in the status bar than powers of 1.25).
constexpr std::array<double, 16> kLadder{0.1, 0.125, 1.0 / 6, 0.25, 1.0 / 3, 0.5, 2.0 / 3, 1.0,
                                         1.25, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0};

// Level k + 1 of the pyramid from level k over `dst_rect` (level k + 1 px): each pixel is the
// mean of its 2x2 block (the block clamped at an odd edge). Level 0 is BGR888, the rest RGB32.
template <bool kBgrSource>
void halve(const QImage& src, QImage& dst, const QRect& dst_rect) {
  const int sw = src.width(), sh = src.height();
  const auto at = [&](int x, int y, int c) -> int {
    x = std::min(x, sw - 1);
    y = std::min(y, sh - 1);
    if constexpr (kBgrSource) {
      return src.constScanLine(y)[3 * x + (2 - c)];  // c: 0 red, 1 green, 2 blue
    } else {
      const QRgb v = reinterpret_cast<const QRgb*>(src.constScanLine(y))[x];
      return c == 0 ? qRed(v) : c == 1 ? qGreen(v) : qBlue(v);
    }
  };
  for (int y = dst_rect.top(); y <= dst_rect.bottom(); ++y) {
    QRgb* out = reinterpret_cast<QRgb*>(dst.scanLine(y));
    for (int x = dst_rect.left(); x <= dst_rect.right(); ++x) {
      int v[3];
      for (int c = 0; c < 3; ++c)
        v[c] = (at(2 * x, 2 * y, c) + at(2 * x + 1, 2 * y, c) + at(2 * x, 2 * y + 1, c) + at(2 * x + 1, 2 * y + 1, c) + 2) / 4;
      out[x] = qRgb(v[0], v[1], v[2]);
    }
  }
}

}  // namespace

CanvasView::CanvasView(QWidget* parent) : QWidget(parent) {
  setAttribute(Qt::WA_OpaquePaintEvent);
  setAttribute(Qt::WA_TabletTracking, false);
  setFocusPolicy(Qt::StrongFocus);
  setMouseTracking(true);  // the brush outline follows the pointer
  updateCursor();
}

void CanvasView::setImage(const QImage& image) {
  // refreshRect and the pyramid read 3 bytes a pixel.
  image_ = image.format() == QImage::Format_BGR888 ? image : image.convertToFormat(QImage::Format_BGR888);
  levels_.clear();
  setFixedSize(displaySize());
  update();
}

void CanvasView::canvasChanged(const QRect& rect, bool now) {
  const QRect r = rect & image_.rect();
  if (r.isEmpty()) return;
  updateLevels(r);
  if (now)
    repaint(viewRect(r));
  else
    update(viewRect(r));
}

void CanvasView::setPreview(const QColor& colour, double width) {
  const QRect old = brushOutline().toAlignedRect().adjusted(-2, -2, 2, 2);
  preview_colour_ = colour;
  preview_width_ = width;
  update(old);
  update(brushOutline().toAlignedRect().adjusted(-2, -2, 2, 2));
}

QRectF CanvasView::brushOutline() const {
  if (!hovering_ || pick_mode_) return {};
  const double d = preview_width_ * zoom_;
  return {hover_.x() - d / 2, hover_.y() - d / 2, d, d};
}

void CanvasView::setHover(const QPointF& v) {
  const QRect old = brushOutline().toAlignedRect().adjusted(-2, -2, 2, 2);
  hovering_ = true;
  hover_ = v;
  update(old);
  update(brushOutline().toAlignedRect().adjusted(-2, -2, 2, 2));
}

void CanvasView::leaveEvent(QEvent* e) {
  const QRect old = brushOutline().toAlignedRect().adjusted(-2, -2, 2, 2);
  hovering_ = false;
  update(old);
  QWidget::leaveEvent(e);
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

// --- the transform ------------------------------------------------------------------------

QPointF CanvasView::toCanvas(const QPointF& v) const {
  return {(v.x() + 0.5) / zoom_ - 0.5, (v.y() + 0.5) / zoom_ - 0.5};
}

QPointF CanvasView::toView(const QPointF& c) const {
  return {(c.x() + 0.5) * zoom_ - 0.5, (c.y() + 0.5) * zoom_ - 0.5};
}

QRect CanvasView::viewRect(const QRect& r) const {
  const QRectF v(r.x() * zoom_, r.y() * zoom_, r.width() * zoom_, r.height() * zoom_);
  return v.toAlignedRect().adjusted(-1, -1, 1, 1) & rect();
}

QSize CanvasView::displaySize() const {
  // The epsilon keeps an exact fit (zoom = viewport / canvas) from rounding up a pixel.
  const auto side = [&](int n) { return std::max(1, static_cast<int>(std::ceil(n * zoom_ - 1e-7))); };
  return {side(image_.width()), side(image_.height())};
}

QScrollArea* CanvasView::scrollArea() const {
  for (QWidget* w = parentWidget(); w; w = w->parentWidget())
    if (auto* a = qobject_cast<QScrollArea*>(w)) return a;
  return nullptr;
}

// --- zoom ---------------------------------------------------------------------------------

void CanvasView::zoomAt(double z, const QPointF& anchor) {
  z = std::clamp(z, kMinZoom, kMaxZoom);
  if (std::abs(z - 1.0) < 1e-6) z = 1.0;  // wheel steps multiply back to exactly 1:1
  if (z == zoom_ || image_.isNull()) return;
  QScrollArea* area = scrollArea();
  const QPointF in_viewport = anchor + QPointF(pos());
  QPointF c = toCanvas(anchor);
  // Repeated steps about one cursor position keep the first canvas point, so the integer
  // scroll positions do not let it drift step by step.
  if (area && in_viewport == anchor_viewport_ && pos() == anchor_pos_) c = anchor_canvas_;
  zoom_ = z;
  setFixedSize(displaySize());  // the scroll area updates its ranges on the resize
  if (area) {
    // Scroll bars shown for a bigger zoom stay up (their own width keeps a range open) when
    // the view would fit the viewport without them: drop them.
    const QSize most = area->maximumViewportSize();
    if (width() <= most.width() && height() <= most.height() &&
        (area->horizontalScrollBar()->isVisible() || area->verticalScrollBar()->isVisible())) {
      const Qt::ScrollBarPolicy h = area->horizontalScrollBarPolicy(), v = area->verticalScrollBarPolicy();
      area->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
      area->setVerticalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
      area->setHorizontalScrollBarPolicy(h);
      area->setVerticalScrollBarPolicy(v);
    }
    const QPointF u = toView(c);
    area->horizontalScrollBar()->setValue(static_cast<int>(std::lround(u.x() - in_viewport.x())));
    area->verticalScrollBar()->setValue(static_cast<int>(std::lround(u.y() - in_viewport.y())));
    anchor_viewport_ = in_viewport;
    anchor_canvas_ = c;
    anchor_pos_ = pos();  // moves with scrolling, and with centring when the window resizes
  }
  update();
  emit zoomChanged(zoom_);
}

void CanvasView::setZoom(double z) {
  QPointF centre = QRectF(rect()).center();
  if (QScrollArea* area = scrollArea()) {
    const QRect vp = area->viewport()->rect();
    centre = QPointF(vp.width() / 2.0, vp.height() / 2.0) - QPointF(pos());
  }
  zoomAt(z, centre);
}

void CanvasView::zoomIn() {
  for (double z : kLadder)
    if (z > zoom_ * (1 + 1e-6)) return setZoom(z);
}

void CanvasView::zoomOut() {
  for (auto it = kLadder.rbegin(); it != kLadder.rend(); ++it)
    if (*it < zoom_ * (1 - 1e-6)) return setZoom(*it);
}

void CanvasView::fitToWindow() {
  QScrollArea* area = scrollArea();
  if (!area || image_.isNull()) return;
  // The viewport as it is without scroll bars: once fitted, there are none.
  const QSize vp = area->maximumViewportSize();
  setZoom(std::min(double(vp.width()) / image_.width(), double(vp.height()) / image_.height()));
}

// --- the pyramid for zoomed-out drawing ---------------------------------------------------

const QImage& CanvasView::level(int k) {
  if (k == 0) return image_;
  while (static_cast<int>(levels_.size()) < k) {
    const QImage& src = levels_.empty() ? image_ : levels_.back();
    QImage dst((src.width() + 1) / 2, (src.height() + 1) / 2, QImage::Format_RGB32);
    if (levels_.empty())
      halve<true>(src, dst, dst.rect());
    else
      halve<false>(src, dst, dst.rect());
    levels_.push_back(std::move(dst));
  }
  return levels_[static_cast<std::size_t>(k - 1)];
}

void CanvasView::updateLevels(const QRect& canvas_rect) {
  QRect r = canvas_rect;
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    r = QRect(QPoint(r.left() >> 1, r.top() >> 1), QPoint(r.right() >> 1, r.bottom() >> 1)) & levels_[k].rect();
    if (r.isEmpty()) return;
    if (k == 0)
      halve<true>(image_, levels_[0], r);
    else
      halve<false>(levels_[k - 1], levels_[k], r);
  }
}

// --- drawing ------------------------------------------------------------------------------

void CanvasView::paintMagnified(QPainter& p, const QRect& ex) {
  // Nearest neighbour, by hand, with the very mapping input uses: view pixel u shows the
  // canvas pixel nearest toCanvas(u), i.e. floor((u + 0.5) / zoom).
  const int w = image_.width(), h = image_.height();
  QImage out(ex.size(), QImage::Format_RGB32);
  std::vector<int> cols(static_cast<std::size_t>(ex.width()));
  for (int x = 0; x < ex.width(); ++x)
    cols[static_cast<std::size_t>(x)] = std::min(w - 1, static_cast<int>(std::floor((ex.x() + x + 0.5) / zoom_)));
  int last_row = -1;
  for (int y = 0; y < ex.height(); ++y) {
    const int row = std::min(h - 1, static_cast<int>(std::floor((ex.y() + y + 0.5) / zoom_)));
    QRgb* dst = reinterpret_cast<QRgb*>(out.scanLine(y));
    if (row == last_row) {
      std::memcpy(dst, out.constScanLine(y - 1), static_cast<std::size_t>(ex.width()) * sizeof(QRgb));
      continue;
    }
    last_row = row;
    const uchar* src = image_.constScanLine(row);
    for (int x = 0; x < ex.width(); ++x) {
      const uchar* s = src + 3 * cols[static_cast<std::size_t>(x)];
      dst[x] = qRgb(s[2], s[1], s[0]);
    }
  }
  p.drawImage(ex.topLeft(), out);
}

void CanvasView::paintEvent(QPaintEvent* e) {
  QPainter p(this);
  const QRect ex = e->rect();
  if (zoom_ == 1.0) {
    p.drawImage(ex, image_, ex);
  } else if (zoom_ > 1.0) {
    paintMagnified(p, ex);
  } else {
    // Smooth: the pyramid level at or above the zoom, scaled by 0.5..1 with bilinear filtering.
    int k = 0;
    while (zoom_ * (2 << k) <= 1.0 + 1e-9 && (image_.width() >> (k + 1)) > 0 && (image_.height() >> (k + 1)) > 0) ++k;
    const QImage& src = level(k);
    const double s = zoom_ * (1 << k);
    p.fillRect(ex, palette().color(QPalette::Dark));  // the sliver past the last scaled pixel
    p.save();
    p.setRenderHint(QPainter::SmoothPixmapTransform, s != 1.0);
    p.scale(s, s);
    const QRect sr = QRectF(ex.x() / s, ex.y() / s, ex.width() / s, ex.height() / s).toAlignedRect().adjusted(-1, -1, 1, 1) &
                     src.rect();
    p.drawImage(QPointF(sr.topLeft()), src, sr);
    p.restore();
  }
  if (drawing_ && !path_.isEmpty()) {
    // Canvas px, through the same transform: canvas point c is at view (c + 0.5) * zoom.
    p.save();
    p.setRenderHint(QPainter::Antialiasing);
    p.scale(zoom_, zoom_);
    p.translate(0.5, 0.5);
    QColor c = preview_colour_;
    c.setAlpha(70);
    QPen pen(c, preview_width_, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin);
    p.setPen(pen);
    QPainterPath path(path_.front());
    for (int i = 1; i < path_.size(); ++i) path.lineTo(path_[i]);
    p.drawPath(path);
    // The spine itself, thin (one screen px at any zoom) and darker, so the preview reads over any paint.
    c.setAlpha(160);
    QPen spine(c, 1.0);
    spine.setCosmetic(true);
    p.setPen(spine);
    p.drawPath(path);
    p.restore();
  }
  const QRectF outline = brushOutline();
  if (!outline.isEmpty()) {
    // The brush at the cursor, the width it paints at this zoom: a light and a dark ring so
    // it reads over any paint.
    p.save();
    p.setRenderHint(QPainter::Antialiasing);
    p.setBrush(Qt::NoBrush);
    p.setPen(QPen(QColor(255, 255, 255, 200), 1.0));
    p.drawEllipse(outline.adjusted(-1, -1, 1, 1));
    p.setPen(QPen(QColor(0, 0, 0, 200), 1.0));
    p.drawEllipse(outline);
    p.restore();
  }
}

// --- strokes ------------------------------------------------------------------------------

QRect CanvasView::pathBounds(int from) const {
  QRectF r;
  for (int i = std::max(0, from); i < path_.size(); ++i) r = r.united(QRectF(path_[i], QSizeF(1, 1)));
  const int pad = static_cast<int>(preview_width_) / 2 + 3;
  return viewRect(r.toAlignedRect().adjusted(-pad, -pad, pad, pad));
}

void CanvasView::begin(const QPointF& p, float pressure, bool tablet, QPointF tilt) {
  if (!enabled_) {
    emit strokeRefused();
    return;
  }
  drawing_ = true;
  tablet_ = tablet;
  path_ = {p};
  pressure_ = {pressure};
  tilt_ = {tilt};
  update(pathBounds(0));
}

void CanvasView::extend(const QPointF& p, float pressure, bool last, QPointF tilt) {
  if (!drawing_) return;
  if (QLineF(path_.back(), p).length() < kMinStep) {
    // Keep the latest pressure, and the pen-up position exactly when it is close.
    if (last && path_.size() > 1) {
      path_.back() = p;
      pressure_.back() = pressure;
      tilt_.back() = tilt;
    }
    return;
  }
  path_.push_back(p);
  pressure_.push_back(pressure);
  tilt_.push_back(tilt);
  update(pathBounds(static_cast<int>(path_.size()) - 2));
}

void CanvasView::finish() {
  if (!drawing_) return;
  drawing_ = false;
  const QVector<QPointF> points = path_;
  const QVector<float> pressure = tablet_ ? pressure_ : QVector<float>{};
  const QVector<QPointF> tilt = tablet_ ? tilt_ : QVector<QPointF>{};
  const QRect dirty = pathBounds(0);
  path_.clear();
  pressure_.clear();
  tilt_.clear();
  update(dirty);
  emit strokeDrawn(points, pressure, tilt);
}

// --- input --------------------------------------------------------------------------------

void CanvasView::updateCursor() {
  setCursor(panning_ ? Qt::ClosedHandCursor
            : space_  ? Qt::OpenHandCursor
            : pick_mode_ ? Qt::PointingHandCursor
                         : Qt::CrossCursor);
}

void CanvasView::startPan(const QPointF& global) {
  QScrollArea* area = scrollArea();
  if (!area) return;
  panning_ = true;
  pan_from_ = global;
  pan_scroll_ = QPoint(area->horizontalScrollBar()->value(), area->verticalScrollBar()->value());
  updateCursor();
}

bool CanvasView::event(QEvent* e) {
  if (e->type() == QEvent::NativeGesture) {
    auto* g = static_cast<QNativeGestureEvent*>(e);
    if (g->gestureType() == Qt::ZoomNativeGesture) {  // trackpad pinch: value is the relative change
      zoomAt(zoom_ * (1.0 + g->value()), g->position());
      return true;
    }
  }
  return QWidget::event(e);
}

void CanvasView::mousePressEvent(QMouseEvent* e) {
  if (e->button() == Qt::MiddleButton || (e->button() == Qt::LeftButton && space_)) {
    if (!drawing_) startPan(e->globalPosition());
    e->accept();
    return;
  }
  if (e->button() != Qt::LeftButton || panning_) return QWidget::mousePressEvent(e);
  if (e->modifiers() & Qt::AltModifier) {  // eyedropper
    emit colourPicked(toCanvas(e->position()));
    e->accept();
    return;
  }
  if (pick_mode_) {
    emit clicked(toCanvas(e->position()));
    e->accept();
    return;
  }
  begin(toCanvas(e->position()), 1.f, false);
  e->accept();
}

void CanvasView::mouseMoveEvent(QMouseEvent* e) {
  setHover(e->position());
  if (panning_) {
    // Global positions: the view itself moves under the cursor as it scrolls.
    const QPointF d = e->globalPosition() - pan_from_;
    QScrollArea* area = scrollArea();
    area->horizontalScrollBar()->setValue(pan_scroll_.x() - static_cast<int>(std::lround(d.x())));
    area->verticalScrollBar()->setValue(pan_scroll_.y() - static_cast<int>(std::lround(d.y())));
    e->accept();
    return;
  }
  if (!drawing_ || tablet_ || !(e->buttons() & Qt::LeftButton)) return QWidget::mouseMoveEvent(e);
  extend(toCanvas(e->position()), 1.f, false);
  e->accept();
}

void CanvasView::mouseReleaseEvent(QMouseEvent* e) {
  if (panning_) {
    if (!(e->buttons() & (Qt::LeftButton | Qt::MiddleButton))) {
      panning_ = false;
      updateCursor();
    }
    e->accept();
    return;
  }
  if (!drawing_ || tablet_ || e->button() != Qt::LeftButton) return QWidget::mouseReleaseEvent(e);
  extend(toCanvas(e->position()), 1.f, true);
  finish();
  e->accept();
}

void CanvasView::tabletEvent(QTabletEvent* e) {
  // A pen pans as a mouse does: ignored, Qt delivers it again as mouse events.
  if (panning_ || (e->type() == QEvent::TabletPress && (space_ || e->button() == Qt::MiddleButton))) {
    e->ignore();
    return;
  }
  // Accepted, so Qt does not also synthesize mouse events for the same pen.
  const float pressure = static_cast<float>(std::clamp(e->pressure(), 0.0, 1.0));
  const QPointF at = toCanvas(e->position());  // sub-pixel: a tablet reports fractions
  const QPointF tilt(e->xTilt(), e->yTilt());
  if (e->type() == QEvent::TabletMove) setHover(e->position());
  switch (e->type()) {
    case QEvent::TabletPress:
      if (e->button() == Qt::LeftButton && (pick_mode_ || (e->modifiers() & Qt::AltModifier))) {
        e->ignore();  // delivered again as a mouse press: picks as a click does
        return;
      }
      if (e->button() == Qt::LeftButton) begin(at, pressure, true, tilt);
      break;
    case QEvent::TabletMove:
      if (tablet_) extend(at, pressure, false, tilt);
      break;
    case QEvent::TabletRelease:
      if (tablet_) {
        // A pen lifts with pressure 0: the stroke keeps the last pressure it was drawn with.
        extend(at, pressure_.isEmpty() ? pressure : pressure_.back(), true, tilt_.isEmpty() ? tilt : tilt_.back());
        finish();
      }
      break;
    default:
      break;
  }
  e->accept();
}

void CanvasView::wheelEvent(QWheelEvent* e) {
  if (!(e->modifiers() & Qt::ControlModifier)) {
    // The scroll area scrolls. Handed over, not left to propagate: Qt propagates only
    // spontaneous wheel events, and this way a synthesized one (tests, embedders) scrolls too.
    if (QScrollArea* area = scrollArea())
      QCoreApplication::sendEvent(area->viewport(), e);
    else
      e->ignore();
    return;
  }
  const QPoint d = e->angleDelta();
  const int steps = d.y() != 0 ? d.y() : d.x();
  if (steps != 0) zoomAt(zoom_ * std::pow(kWheelStep, steps / 120.0), e->position());
  e->accept();
}

void CanvasView::keyPressEvent(QKeyEvent* e) {
  if (e->key() == Qt::Key_Space) {
    if (!e->isAutoRepeat()) {
      space_ = true;
      updateCursor();
    }
    e->accept();
    return;
  }
  QWidget::keyPressEvent(e);
}

void CanvasView::keyReleaseEvent(QKeyEvent* e) {
  if (e->key() == Qt::Key_Space) {
    if (!e->isAutoRepeat()) {
      space_ = false;
      updateCursor();
    }
    e->accept();
    return;
  }
  QWidget::keyReleaseEvent(e);
}

void CanvasView::focusOutEvent(QFocusEvent* e) {
  // A Space released in another window never reaches us.
  space_ = false;
  updateCursor();
  QWidget::focusOutEvent(e);
}

}  // namespace realbrush::app
