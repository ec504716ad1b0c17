// u,v parameterization by multilevel B-spline approximation (§4.1), stroke rasterization,
// fold check.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "internal.hpp"
#include "mba.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::runtime {

namespace {
constexpr float kMinRib = 1.5f;  // px

/// A point where u,v is known on the border of the sample quads: a rib end (v = side) or a
/// point of an end rib (cap = -1 at u = 0, +1 at u = 1; v across it).
struct OutlinePoint {
  cv::Point2f p;
  float u, v, rib;
  int cap;
};

/// Constraint points for the u,v fit: u and v are fitted at the same points (one MBA fit of
/// both channels), so they are kept as one list of points with two values each.
struct Constraints {
  std::vector<cv::Point2f> at;
  std::vector<std::vector<float>> value{{}, {}};  ///< [0] u, [1] v
  void add(cv::Point2f p, float u, float v) {
    at.push_back(p);
    value[0].push_back(u);
    value[1].push_back(v);
  }
};

/// Constraints for the domain pixels the sample quads do not cover (a ragged outline bulges
/// between rib ends, a footprint runs on past an end rib): without them the B-spline fit
/// drifts where it has no data and folds. Each such pixel takes the nearest quad-border
/// point's u,v, pushed beyond the border (|v| > 1 past the outline, u past 0 or 1 past an
/// end rib), so that the clamped output is flat there and the fit stays monotone across.
void addBeyondOutline(const Vectorization& vec, const cv::Mat& domain, const cv::Rect& bbox,
                      std::vector<OutlinePoint>& outline, Constraints& pts) {
  if (bbox.empty()) return;
  const size_t n = vec.samples.size();
  const double length = std::max(1.0, vec.length());
  // The end ribs, densely, as cap borders.
  for (int end = 0; end < 2; ++end) {
    const Sample& s = vec.samples[end == 0 ? 0 : n - 1];
    const float u = vec.u[end == 0 ? 0 : n - 1];
    for (int side = 0; side < 2; ++side) {
      const cv::Point2f e = side == 0 ? s.l : s.r;
      const float len = static_cast<float>(cv::norm(e - s.x));
      const int k = std::max(1, static_cast<int>(std::ceil(len)));
      for (int j = 0; j <= k; ++j) {
        const float t = float(j) / k;
        outline.push_back({s.x + t * (e - s.x), u, (side == 0 ? -t : t), len, end == 0 ? -1 : 1});
      }
    }
  }
  cv::Mat covered = rasterizeStroke(vec, domain.size())(bbox);
  cv::Mat seeds(bbox.size(), CV_8UC1, cv::Scalar(255));
  std::vector<int> owner(static_cast<size_t>(bbox.area()), -1);
  for (size_t k = 0; k < outline.size(); ++k) {
    const int x = static_cast<int>(std::lround(outline[k].p.x)) - bbox.x;
    const int y = static_cast<int>(std::lround(outline[k].p.y)) - bbox.y;
    if (x < 0 || y < 0 || x >= bbox.width || y >= bbox.height) continue;
    seeds.at<uchar>(y, x) = 0;
    owner[static_cast<size_t>(y) * bbox.width + x] = static_cast<int>(k);
  }
  // DIST_LABEL_PIXEL labels the seed pixels 1, 2, ... in raster order.
  std::vector<int> seed_of_label(1, -1);
  for (int y = 0; y < bbox.height; ++y)
    for (int x = 0; x < bbox.width; ++x)
      if (!seeds.at<uchar>(y, x)) seed_of_label.push_back(owner[static_cast<size_t>(y) * bbox.width + x]);
  if (seed_of_label.size() < 2) return;
  cv::Mat dist, labels;
  cv::distanceTransform(seeds, dist, labels, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
  const cv::Mat dom = domain(bbox);
  for (int y = 0; y < bbox.height; ++y) {
    const uchar* d = dom.ptr<uchar>(y);
    const uchar* c = covered.ptr<uchar>(y);
    const int* lab = labels.ptr<int>(y);
    const float* ds = dist.ptr<float>(y);
    for (int x = 0; x < bbox.width; ++x) {
      if (!d[x] || c[x] || ds[x] < 0.5f) continue;
      const int l = lab[x];
      if (l <= 0 || l >= static_cast<int>(seed_of_label.size())) continue;
      const OutlinePoint& o = outline[static_cast<size_t>(seed_of_label[static_cast<size_t>(l)])];
      float u = o.u, v = o.v;
      if (o.cap != 0) u += static_cast<float>(o.cap * ds[x] / length);
      else v = o.v * (1.0f + ds[x] / std::max(o.rib, 2.0f));
      pts.add({float(x + bbox.x), float(y + bbox.y)}, u, v);
    }
  }
}
}  // namespace

cv::Mat computeUV(const Vectorization& vec, const cv::Mat& domain, const UVParams& params) {
  if (domain.empty() || domain.type() != CV_8UC1) throw GeometryError("u,v domain is empty or not 8-bit single channel");
  if (vec.samples.size() < 2 || vec.u.size() != vec.samples.size())
    throw GeometryError("vectorization needs at least 2 samples with one u each");
  const float step = params.rib_step > 0.1f ? params.rib_step : 0.1f;

  // Constraint points: spine (v = 0), along each rib (v linear), outline (v = -1 / +1).
  Constraints pts;
  std::vector<OutlinePoint> outline;
  // Constraint ribs: the samples' own ribs plus ribs interpolated between neighbours (the
  // bilinear quad between two samples), one every `step` px, so that the fit is pinned down
  // everywhere the ribs reach, including the fans at the tips.
  auto addRib = [&](cv::Point2f x, cv::Point2f end, float u, float sign) {
    const float len = static_cast<float>(cv::norm(end - x));
    // Ribs that shrink to nothing at a tip would crowd v from -1 to 1 into a pixel and
    // fold the fit: there v is left to the neighbouring ribs.
    if (len < kMinRib) return;
    const int k = static_cast<int>(std::floor(len / step));
    for (int j = 1; j <= k; ++j) {
      const float t = j * step / len;
      if (t >= 1.0f) break;
      pts.add(x + t * (end - x), u, sign * t);
    }
    pts.add(end, u, sign);
    outline.push_back({end, u, sign, len, 0});
  };
  const size_t n = vec.samples.size();
  for (size_t i = 0; i + 1 < n; ++i) {
    const auto& a = vec.samples[i];
    const auto& b = vec.samples[i + 1];
    const double gap = std::max({cv::norm(b.x - a.x), cv::norm(b.l - a.l), cv::norm(b.r - a.r)});
    const int ns = std::max(1, static_cast<int>(std::ceil(gap / step)));
    const int last = i + 2 == n ? ns : ns - 1;
    for (int k = 0; k <= last; ++k) {
      const float s = float(k) / ns;
      const cv::Point2f x = (1 - s) * a.x + s * b.x;
      const float u = (1 - s) * vec.u[i] + s * vec.u[i + 1];
      pts.add(x, u, 0.0f);
      addRib(x, (1 - s) * a.l + s * b.l, u, -1.0f);
      addRib(x, (1 - s) * a.r + s * b.r, u, 1.0f);
    }
  }

  // The rounded caps beyond the end ribs: u keeps growing past 0 or 1 along the end
  // tangent (clamped on output), v is the position across the end rib. Without these points
  // the B-spline fit decays towards 0 where it has no data and folds in the caps.
  const double length = std::max(1.0, vec.length());
  for (int end = 0; end < 2; ++end) {
    const size_t i = end == 0 ? 0 : n - 1, j = end == 0 ? 1 : n - 2;
    const auto& s = vec.samples[i];
    cv::Point2f out = s.x - vec.samples[j].x;
    const double on = cv::norm(out);
    if (on < 1e-6) continue;
    out *= static_cast<float>(1.0 / on);
    const cv::Point2f across = end == 0 ? cv::Point2f(out.y, -out.x) : cv::Point2f(-out.y, out.x);  // towards r
    const float hl = static_cast<float>(cv::norm(s.l - s.x)), hr = static_cast<float>(cv::norm(s.r - s.x));
    const float reach = 1.5f * std::max({hl, hr, 2.0f});
    const int rays = std::max(8, static_cast<int>(std::ceil(CV_PI * reach / step)));
    for (int k = 1; k < rays; ++k) {
      const float a = static_cast<float>(-CV_PI / 2 + CV_PI * k / rays);
      const cv::Point2f d = std::cos(a) * out + std::sin(a) * across;
      for (float t = step; t <= reach; t += step) {
        const cv::Point2f p = s.x + t * d;
        const int px = static_cast<int>(std::lround(p.x)), py = static_cast<int>(std::lround(p.y));
        if (px < 0 || py < 0 || px >= domain.cols || py >= domain.rows || !domain.at<uchar>(py, px)) break;
        const float along = t * std::cos(a), side = t * std::sin(a);
        // Only what lies clearly beyond the end rib: closer in, the neighbouring ribs rule.
        if (along < step) continue;
        const float v = std::clamp(side / std::max(side > 0 ? hr : hl, 0.5f), -1.0f, 1.0f);
        const float u = vec.u[i] + static_cast<float>((end == 0 ? -along : along) / length);
        pts.add(p, u, v);
      }
    }
  }

  cv::Rect bbox = cv::boundingRect(domain);
  addBeyondOutline(vec, domain, bbox, outline, pts);
  cv::Rect2f dom(bbox.x, bbox.y, bbox.width, bbox.height);
  for (const auto& p : pts.at) {
    dom.x = std::min(dom.x, p.x); dom.y = std::min(dom.y, p.y);
  }
  float x1 = bbox.x + bbox.width, y1 = bbox.y + bbox.height;
  for (const auto& p : pts.at) { x1 = std::max(x1, p.x + 1); y1 = std::max(y1, p.y + 1); }
  dom.width = x1 - dom.x;
  dom.height = y1 - dom.y;

  mba::Params mp;
  mp.levels = params.levels;
  mp.max_fine_cell = params.max_fine_cell;
  const std::vector<mba::Surface> fit = mba::approximate(pts.at, pts.value, dom, mp);
  const mba::Surface& su = fit[0];
  const mba::Surface& sv = fit[1];

  const float nan = std::numeric_limits<float>::quiet_NaN();
  // The fit is also read on a ring just outside the domain: a repair patch reaching the
  // domain's edge is then bounded by known values all round.
  cv::Mat support;
  cv::dilate(domain, support, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  const cv::Rect sbox = cv::Rect(bbox.x - 2, bbox.y - 2, bbox.width + 4, bbox.height + 4) &
                        cv::Rect(0, 0, domain.cols, domain.rows);
  cv::Mat raw(domain.size(), CV_32FC2, cv::Scalar(nan, nan));
  for (int y = sbox.y; y < sbox.y + sbox.height; ++y) {
    const uchar* d = support.ptr<uchar>(y);
    cv::Vec2f* o = raw.ptr<cv::Vec2f>(y);
    for (int x = sbox.x; x < sbox.x + sbox.width; ++x)
      if (d[x]) o[x] = cv::Vec2f(su(float(x), float(y)), sv(float(x), float(y)));
  }
  auto clamped = [&] {
    cv::Mat uv(domain.size(), CV_32FC2, cv::Scalar(nan, nan));
    for (int y = bbox.y; y < bbox.y + bbox.height; ++y) {
      const uchar* d = domain.ptr<uchar>(y);
      const cv::Vec2f* r = raw.ptr<cv::Vec2f>(y);
      cv::Vec2f* o = uv.ptr<cv::Vec2f>(y);
      for (int x = bbox.x; x < bbox.x + bbox.width; ++x)
        if (d[x]) o[x] = cv::Vec2f(std::clamp(r[x][0], 0.0f, 1.0f), std::clamp(r[x][1], -1.0f, 1.0f));
    }
    return uv;
  };
  cv::Mat uv = clamped();
  // Where the smooth fit still folds (ribs of very different lengths side by side, a spine
  // along the outline), re-solve it there as a harmonic map of what surrounds the fold,
  // widening the patch until it is gone.
  // The spine keeps its u (and v = 0) through a repair, so that u,v stays exact at the
  // samples.
  std::vector<UVPin> pins;
  for (size_t i = 0; i < n; ++i) {
    const Sample& s = vec.samples[i];
    pins.push_back({s.x, vec.u[i], 0.0f});
    if (i + 1 == n) break;
    const cv::Point2f d = vec.samples[i + 1].x - s.x;
    const int k = static_cast<int>(std::floor(cv::norm(d)));
    for (int j = 1; j < k; ++j) {
      const float t = float(j) / k;
      pins.push_back({s.x + t * d, (1 - t) * vec.u[i] + t * vec.u[i + 1], 0.0f});
    }
  }
  // First with the spine pinned (exact at the samples); where the samples themselves ask
  // for a fold (a spine squeezed against the outline, a hook at its end), a last few small
  // patches let go of the spine pixels the fold sits on.
  const int passes = std::max(0, params.fold_repair_passes);
  for (int pass = 0; pass < passes + std::max(0, params.fold_release_passes); ++pass) {
    const cv::Mat folded = foldedPixels(uv);
    if (cv::countNonZero(folded) == 0) break;
    const bool pinned = pass < passes;
    if (!pinned && passes == 0) break;
    const int radius = std::max(1, params.fold_repair_radius) * (pinned ? pass + 1 : 1);
    cv::Mat patch;
    cv::dilate(folded, patch, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * radius + 1, 2 * radius + 1}));
    if (!pinned) {
      // Only the spine pixels the fold sits on let go.
      cv::Mat near_fold;
      cv::dilate(folded, near_fold, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
      pins.erase(std::remove_if(pins.begin(), pins.end(), [&](const UVPin& q) {
                   const int x = static_cast<int>(std::lround(q.p.x)), y = static_cast<int>(std::lround(q.p.y));
                   return x >= 0 && y >= 0 && x < near_fold.cols && y < near_fold.rows && near_fold.at<uchar>(y, x);
                 }), pins.end());
    }
    if (repairFolds(raw, domain, patch & domain, pins) == 0) break;
    uv = clamped();
  }
  return uv;
}

cv::Mat rasterizeStroke(const Vectorization& vec, cv::Size size) {
  cv::Mat out = cv::Mat::zeros(size, CV_8UC1);
  constexpr int kShift = 4;  // sub-pixel vertices
  auto fx = [](cv::Point2f p) {
    return cv::Point(static_cast<int>(std::lround(p.x * (1 << kShift))), static_cast<int>(std::lround(p.y * (1 << kShift))));
  };
  for (size_t i = 1; i < vec.samples.size(); ++i) {
    const auto& a = vec.samples[i - 1];
    const auto& b = vec.samples[i];
    // Two halves (left, right of the spine) keep each polygon simple on tight curves.
    std::vector<std::vector<cv::Point>> polys = {{fx(a.x), fx(a.l), fx(b.l), fx(b.x)},
                                                 {fx(a.x), fx(a.r), fx(b.r), fx(b.x)}};
    cv::fillPoly(out, polys, cv::Scalar(255), cv::LINE_8, kShift);
  }
  return out;
}

FoldReport checkFolds(const cv::Mat& uv) {
  FoldReport rep;
  if (uv.empty()) return rep;
  if (uv.type() != CV_32FC2) throw GeometryError("checkFolds: u,v must be CV_32FC2");
  foldedPixels(uv, &rep);
  return rep;
}

}  // namespace realbrush::runtime
