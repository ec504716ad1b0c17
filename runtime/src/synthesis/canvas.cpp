#include "realbrush/runtime/canvas.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace realbrush::runtime {

struct TiledCanvas::Tile {
  cv::Mat lab;       // CV_32FC3, kTileSize^2 (smaller at the right and bottom edges)
  cv::Mat coverage;  // CV_8UC1
  cv::Mat opacity;   // CV_32FC1, accumulated paint opacity
  cv::Mat wet;       // CV_8UC1, 255 where paint was laid since the last dry()
};

namespace {
void checkSize(cv::Size size) {
  if (size.width < 1 || size.height < 1 || size.width > TiledCanvas::kMaxSide ||
      size.height > TiledCanvas::kMaxSide) {
    throw std::invalid_argument("canvas " + std::to_string(size.width) + "x" +
                                std::to_string(size.height) + " is outside 1.." +
                                std::to_string(TiledCanvas::kMaxSide) + " px per side");
  }
}
}  // namespace

TiledCanvas::TiledCanvas(cv::Size size, Rgb8 paper)
    : size_(size), paper_lab_(srgbToLab(paper)), paper_rgb_(paper) {
  checkSize(size);
  tiles_x_ = (size.width + kTileSize - 1) / kTileSize;
  tiles_y_ = (size.height + kTileSize - 1) / kTileSize;
  tiles_.resize(static_cast<std::size_t>(tiles_x_) * tiles_y_);
}

TiledCanvas::TiledCanvas(const TiledCanvas& o)
    : size_(o.size_), tiles_x_(o.tiles_x_), tiles_y_(o.tiles_y_), paper_lab_(o.paper_lab_),
      paper_rgb_(o.paper_rgb_), background_bgr_(o.background_bgr_), background_wet_(o.background_wet_),
      last_touched_(o.last_touched_) {
  tiles_.resize(o.tiles_.size());
  for (std::size_t i = 0; i < o.tiles_.size(); ++i)
    if (o.tiles_[i]) tiles_[i] = std::make_unique<Tile>(Tile{o.tiles_[i]->lab.clone(), o.tiles_[i]->coverage.clone(),
                                                               o.tiles_[i]->opacity.clone(), o.tiles_[i]->wet.clone()});
}

TiledCanvas::TiledCanvas(cv::Size size, const cv::Mat& background_bgr)
    : TiledCanvas(size, Rgb8(255, 255, 255)) {
  if (background_bgr.type() != CV_8UC3 || background_bgr.size() != size) {
    throw std::invalid_argument("canvas background must be 8-bit BGR of the canvas size");
  }
  background_bgr_ = background_bgr.clone();
}

TiledCanvas::~TiledCanvas() = default;

cv::Rect TiledCanvas::tileRect(int tx, int ty) const {
  return cv::Rect(tx * kTileSize, ty * kTileSize, kTileSize, kTileSize) &
         cv::Rect(0, 0, size_.width, size_.height);
}

const TiledCanvas::Tile* TiledCanvas::findTile(int tx, int ty) const {
  return tiles_[static_cast<std::size_t>(ty) * tiles_x_ + tx].get();
}

void TiledCanvas::initTile(Tile& t, int tx, int ty) const {
  const cv::Rect r = tileRect(tx, ty);
  if (background_bgr_.empty()) {
    t.lab.create(r.size(), CV_32FC3);
    t.lab.setTo(cv::Scalar(paper_lab_[0], paper_lab_[1], paper_lab_[2]));
  } else {
    cv::Mat f;
    background_bgr_(r).convertTo(f, CV_32FC3, 1.0 / 255.0);
    cv::cvtColor(f, t.lab, cv::COLOR_BGR2Lab);
  }
  t.coverage = cv::Mat::zeros(r.size(), CV_8UC1);
  t.opacity = cv::Mat::zeros(r.size(), CV_32FC1);
  t.wet = cv::Mat::zeros(r.size(), CV_8UC1);
}

TiledCanvas::Tile& TiledCanvas::tile(int tx, int ty) {
  auto& slot = tiles_[static_cast<std::size_t>(ty) * tiles_x_ + tx];
  if (!slot) {
    slot = std::make_unique<Tile>();
    initTile(*slot, tx, ty);
  }
  return *slot;
}

void TiledCanvas::read(const cv::Rect& rect, cv::Mat& lab, cv::Mat& coverage) const {
  checkInside(rect);
  lab.create(rect.size(), CV_32FC3);
  coverage.create(rect.size(), CV_8UC1);
  const int tx0 = rect.x / kTileSize, tx1 = (rect.br().x - 1) / kTileSize;
  const int ty0 = rect.y / kTileSize, ty1 = (rect.br().y - 1) / kTileSize;
  Tile scratch;
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) {
      const cv::Rect tr = tileRect(tx, ty);
      const cv::Rect part = tr & rect;
      const Tile* t = findTile(tx, ty);
      if (!t) {
        initTile(scratch, tx, ty);
        t = &scratch;
      }
      const cv::Rect in_tile = part - tr.tl();
      const cv::Rect in_out = part - rect.tl();
      t->lab(in_tile).copyTo(lab(in_out));
      t->coverage(in_tile).copyTo(coverage(in_out));
    }
  }
}

void Canvas::readOpacity(const cv::Rect& rect, cv::Mat& opacity) const {
  cv::Mat lab, cov;
  read(rect, lab, cov);
  cov.convertTo(opacity, CV_32F, 1.0 / 255);
  if (backgroundIsPaint()) opacity.setTo(1.f);
}

void TiledCanvas::readOpacity(const cv::Rect& rect, cv::Mat& opacity) const {
  if (backgroundIsPaint()) {
    checkInside(rect);
    opacity.create(rect.size(), CV_32FC1);
    opacity.setTo(1.f);
    return;
  }
  readLayer(rect, Layer::Opacity, opacity);
}

void TiledCanvas::readLayer(const cv::Rect& rect, Layer layer, cv::Mat& out) const {
  checkInside(rect);
  out.create(rect.size(), layer == Layer::Opacity ? CV_32FC1 : CV_8UC1);
  out.setTo(0);
  const int tx0 = rect.x / kTileSize, tx1 = (rect.br().x - 1) / kTileSize;
  const int ty0 = rect.y / kTileSize, ty1 = (rect.br().y - 1) / kTileSize;
  for (int ty = ty0; ty <= ty1; ++ty)
    for (int tx = tx0; tx <= tx1; ++tx)
      if (const Tile* t = findTile(tx, ty)) {
        const cv::Rect tr = tileRect(tx, ty);
        const cv::Rect part = tr & rect;
        (layer == Layer::Opacity ? t->opacity : t->wet)(part - tr.tl()).copyTo(out(part - rect.tl()));
      }
}

void TiledCanvas::checkInside(const cv::Rect& rect) const {
  if ((rect & cv::Rect(0, 0, size_.width, size_.height)) != rect || rect.empty()) {
    throw std::out_of_range("canvas read outside the canvas");
  }
}

void Canvas::readWet(const cv::Rect& rect, cv::Mat& wet) const {
  cv::Mat lab;
  read(rect, lab, wet);
  if (backgroundIsPaint()) wet.setTo(255);
}

void TiledCanvas::readWet(const cv::Rect& rect, cv::Mat& wet) const {
  if (backgroundIsPaint() && background_wet_) {
    checkInside(rect);
    wet.create(rect.size(), CV_8UC1);
    wet.setTo(255);
    return;
  }
  readLayer(rect, Layer::Wet, wet);
}

void TiledCanvas::dry() {
  background_wet_ = false;
  for (auto& t : tiles_)
    if (t) t->wet.setTo(0);
}

void Canvas::composite(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha, Lab colour) {
  composite(origin, q, alpha, cv::Mat(q.size(), CV_32FC3, cv::Scalar(colour[0], colour[1], colour[2])));
}

void TiledCanvas::composite(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha,
                            const cv::Mat& colour) {
  if (colour.type() != CV_32FC3 || q.size() != colour.size())
    throw std::invalid_argument("composite: colour must be CV_32FC3 of q's size");
  compositeImpl(origin, q, alpha, &colour, Lab());
}

void TiledCanvas::composite(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha, Lab colour) {
  compositeImpl(origin, q, alpha, nullptr, colour);
}

void TiledCanvas::compositeImpl(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha,
                                const cv::Mat* colour, Lab uniform) {
  if (q.type() != CV_8UC1 || alpha.type() != CV_32FC1 || q.size() != alpha.size()) {
    throw std::invalid_argument("composite: q and alpha must be CV_8UC1 and CV_32FC1 of one size");
  }
  last_touched_ = 0;
  const cv::Rect placed(origin, q.size());
  const cv::Rect clip = placed & cv::Rect(0, 0, size_.width, size_.height);
  if (clip.empty()) return;
  const int tx0 = clip.x / kTileSize, tx1 = (clip.br().x - 1) / kTileSize;
  const int ty0 = clip.y / kTileSize, ty1 = (clip.br().y - 1) / kTileSize;
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) {
      const cv::Rect tr = tileRect(tx, ty);
      const cv::Rect part = tr & clip;
      const cv::Rect in_q = part - origin;
      // Only tiles the stroke's Q reaches are allocated or changed.
      if (cv::countNonZero(q(in_q)) == 0) continue;
      Tile& t = tile(tx, ty);
      ++last_touched_;
      const cv::Rect in_tile = part - tr.tl();
      for (int y = 0; y < part.height; ++y) {
        const uchar* qr = q.ptr<uchar>(in_q.y + y) + in_q.x;
        const float* ar = alpha.ptr<float>(in_q.y + y) + in_q.x;
        const cv::Vec3f* cr = colour ? colour->ptr<cv::Vec3f>(in_q.y + y) + in_q.x : nullptr;
        cv::Vec3f* lr = t.lab.ptr<cv::Vec3f>(in_tile.y + y) + in_tile.x;
        uchar* cov = t.coverage.ptr<uchar>(in_tile.y + y) + in_tile.x;
        float* opa = t.opacity.ptr<float>(in_tile.y + y) + in_tile.x;
        uchar* wet = t.wet.ptr<uchar>(in_tile.y + y) + in_tile.x;
        for (int x = 0; x < part.width; ++x) {
          if (!qr[x]) continue;
          const float a = ar[x];
          lr[x] = lr[x] * (1.f - a) + (cr ? cr[x] : uniform) * a;
          cov[x] = 255;
          wet[x] = 255;
          opa[x] += std::clamp(a, 0.f, 1.f) * (1.f - opa[x]);
        }
      }
    }
  }
}

std::size_t TiledCanvas::allocatedTiles() const {
  std::size_t n = 0;
  for (const auto& t : tiles_) n += t ? 1 : 0;
  return n;
}

cv::Mat TiledCanvas::toBgr() const {
  cv::Mat out;
  if (background_bgr_.empty()) {
    out.create(size_, CV_8UC3);
    out.setTo(cv::Scalar(paper_rgb_[2], paper_rgb_[1], paper_rgb_[0]));
  } else {
    out = background_bgr_.clone();
  }
  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) {
      const Tile* t = findTile(tx, ty);
      if (!t) continue;
      cv::Mat bgr, bgr8;
      cv::cvtColor(t->lab, bgr, cv::COLOR_Lab2BGR);
      bgr.convertTo(bgr8, CV_8UC3, 255.0);
      // Unpainted pixels keep the background's exact bytes (no Lab round trip).
      bgr8.copyTo(out(tileRect(tx, ty)), t->coverage);
    }
  }
  return out;
}

cv::Mat TiledCanvas::coverage() const {
  cv::Mat out = cv::Mat::zeros(size_, CV_8UC1);
  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) {
      if (const Tile* t = findTile(tx, ty)) t->coverage.copyTo(out(tileRect(tx, ty)));
    }
  }
  return out;
}

}  // namespace realbrush::runtime
