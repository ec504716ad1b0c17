// Vectorization of a stroke into samples t = {x, l, r} with ribs (§4.1).
#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

#include "internal.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::runtime {

namespace {

bool inside(const cv::Mat& m, cv::Point2f p) {
  const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  return x >= 0 && y >= 0 && x < m.cols && y < m.rows && m.at<uchar>(y, x) != 0;
}

cv::Point2f normalized(cv::Point2f d) {
  const double n = cv::norm(d);
  return n > 1e-9 ? d * static_cast<float>(1.0 / n) : cv::Point2f(1, 0);
}

/// Travel direction at each point (central differences).
std::vector<cv::Point2f> tangents(const Polyline& p) {
  std::vector<cv::Point2f> t(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    const size_t a = i == 0 ? 0 : i - 1, b = std::min(i + 1, p.size() - 1);
    t[i] = normalized(p[b] - p[a]);
  }
  return t;
}

cv::Point2f leftNormal(cv::Point2f d) { return {d.y, -d.x}; }

constexpr float kMaxRibTurn = 0.6f;  // rad (~35 degrees) a blocked rib may turn from its normal

/// Distance from p along dir to the last domain pixel before it is left (0.25 px steps).
float march(const cv::Mat& domain, cv::Point2f p, cv::Point2f dir, float max_len) {
  float t = 0;
  const float step = 0.25f;
  while (t + step <= max_len && inside(domain, p + (t + step) * dir)) t += step;
  return t;
}

cv::Point2f rotate(cv::Point2f d, float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return {c * d.x - s * d.y, s * d.x + c * d.y};
}

float angleBetween(cv::Point2f a, cv::Point2f b) {
  return std::atan2(a.x * b.y - a.y * b.x, a.x * b.x + a.y * b.y);
}

bool crossesAny(cv::Point2f a, cv::Point2f b, const std::vector<std::pair<cv::Point2f, cv::Point2f>>& ribs) {
  for (const auto& [c, d] : ribs)
    if (segmentsCross(a, b, c, d)) return true;
  return false;
}

/// Places one side's ribs greedily: each rib is cast along its normal (length from
/// `length_of`); when it would cross an accepted rib (of this side) or the
/// spine, it is first rotated towards the previous rib's direction, then shortened.
template <typename LengthOf>
std::vector<cv::Point2f> placeRibs(const Polyline& spine, const std::vector<cv::Point2f>& normals,
                                   LengthOf length_of) {
  const size_t n = spine.size();
  std::vector<cv::Point2f> ends(n);
  std::vector<std::pair<cv::Point2f, cv::Point2f>> recent;  // accepted ribs (all: n <= 100s)
  std::vector<std::pair<cv::Point2f, cv::Point2f>> spine_segs;
  for (size_t i = 1; i < n; ++i) spine_segs.emplace_back(spine[i - 1], spine[i]);
  cv::Point2f prev_dir = normals.empty() ? cv::Point2f(0, 0) : normals[0];
  for (size_t i = 0; i < n; ++i) {
    const cv::Point2f x = spine[i];
    cv::Point2f dir = normals[i];
    float len = length_of(i, dir);
    // Spine segments other than the ones touching x are obstacles too (tight curves).
    auto blocked = [&](cv::Point2f end) {
      if (crossesAny(x, end, recent)) return true;
      for (size_t s = 0; s < spine_segs.size(); ++s)
        if (s + 1 != i && s != i && segmentsCross(x, end, spine_segs[s].first, spine_segs[s].second))
          return true;
      return false;
    };
    if (i > 0 && len > 0 && blocked(x + len * dir)) {
      // Turning is for fanning round a tight curve, a little: a rib turned far from its
      // normal runs along the stroke, reaches far, and every later rib would have to turn
      // after it (on ragged footprints the ribs ended up along the spine and the u,v folded).
      const float full = std::clamp(angleBetween(dir, prev_dir), -kMaxRibTurn, kMaxRibTurn);
      const float normal_len = len;
      bool ok = false;
      for (int k = 1; k <= 4 && !ok; ++k) {
        cv::Point2f d = rotate(dir, full * k / 4.0f);
        float l2 = std::min(length_of(i, d), normal_len);
        if (!blocked(x + l2 * d)) {
          dir = d;
          len = l2;
          ok = true;
        }
      }
      if (!ok) {
        // Shorten along the normal until it clears (bisection on the length).
        float lo = 0, hi = len;
        for (int it = 0; it < 20; ++it) {
          const float mid = 0.5f * (lo + hi);
          if (blocked(x + mid * dir)) hi = mid; else lo = mid;
        }
        len = lo * 0.98f;
      }
    }
    ends[i] = x + len * dir;
    prev_dir = dir;
    recent.emplace_back(x, ends[i]);
  }
  return ends;
}

/// Caps each rib by its neighbours': length_i <= length_j + slope * |arc_i - arc_j|. A
/// ragged outline (a smudge's footprint, a hook at a spine's end) casts single ribs far along
/// the stroke, and the u,v fit folds between them and their short neighbours. Shortening a rib
/// from its end never makes it cross another.
void limitRibSlope(const Polyline& spine, std::vector<cv::Point2f>& ends, double slope) {
  if (slope <= 0 || spine.size() < 2) return;
  const size_t n = spine.size();
  std::vector<double> arc(n, 0.0), len(n), cap(n);
  for (size_t i = 1; i < n; ++i) arc[i] = arc[i - 1] + cv::norm(spine[i] - spine[i - 1]);
  for (size_t i = 0; i < n; ++i) len[i] = cv::norm(ends[i] - spine[i]);
  for (size_t i = 0; i < n; ++i) {
    cap[i] = len[i];
    for (size_t j = 0; j < n; ++j) cap[i] = std::min(cap[i], len[j] + slope * std::abs(arc[i] - arc[j]));
  }
  for (size_t i = 0; i < n; ++i)
    if (cap[i] < len[i] && len[i] > 1e-6)
      ends[i] = spine[i] + static_cast<float>(cap[i] / len[i]) * (ends[i] - spine[i]);
}

Vectorization assemble(const Polyline& spine, const std::vector<cv::Point2f>& left,
                       const std::vector<cv::Point2f>& right) {
  Vectorization v;
  const size_t n = spine.size();
  v.samples.resize(n);
  v.u.resize(n);
  double total = polylineLength(spine), acc = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) acc += cv::norm(spine[i] - spine[i - 1]);
    v.samples[i] = {spine[i], left[i], right[i]};
    v.u[i] = total > 0 ? static_cast<float>(acc / total) : 0.0f;
  }
  v.u.back() = 1.0f;
  return v;
}

std::string pt(cv::Point2f p) {
  return "(" + std::to_string(static_cast<int>(std::lround(p.x))) + ", " +
         std::to_string(static_cast<int>(std::lround(p.y))) + ")";
}

}  // namespace

Vectorization vectorize(const Polyline& rough_spine, const cv::Mat& mask, const VectorizeParams& params) {
  if (mask.empty() || mask.type() != CV_8UC1) throw GeometryError("stroke mask is empty or not 8-bit single channel");
  if (cv::countNonZero(mask) == 0) throw GeometryError("stroke mask is empty");
  if (rough_spine.size() < 2) throw GeometryError("spine has fewer than 2 points");
  for (const auto& p : rough_spine)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw GeometryError("spine has a non-finite point");
  if (polylineLength(rough_spine) < 1.0) throw GeometryError("spine is too short (zero length)");

  // A fresh buffer: dilating into a header of `mask` would grow the caller's mask.
  cv::Mat domain = mask.clone();
  if (params.outline_margin > 0) {
    const int r = static_cast<int>(std::ceil(params.outline_margin));
    cv::dilate(mask, domain, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  }

  // Smooth on a resampling at the sample spacing so the smoothing strength does not depend
  // on how sparsely the user clicked: n passes spread a wobble over ~spacing*sqrt(n/2) px.
  Polyline spine = resampleBySpacing(rough_spine, std::max(1.0, params.sample_spacing));
  spine = smoothPolyline(spine, params.smooth_iterations);
  if (selfIntersects(spine)) throw GeometryError("spine intersects itself");

  // A user's rough spine may overshoot the stroke's ends: trim what lies outside.
  size_t first = 0, last = spine.size();
  while (first < last && !inside(domain, spine[first])) ++first;
  while (last > first && !inside(domain, spine[last - 1])) --last;
  if (last - first < 2) throw GeometryError("spine lies outside the stroke mask");
  // An overshoot is a few pixels past a tip; much more of the spine outside is a spine drawn
  // beside the stroke.
  const size_t kept = last - first;
  if (double(spine.size() - kept) > std::max(2.0, params.max_overshoot * double(spine.size())))
    throw GeometryError("spine lies outside the stroke mask for " +
                        std::to_string(100 * (spine.size() - kept) / spine.size()) + "% of its length");
  spine = Polyline(spine.begin() + static_cast<long>(first), spine.begin() + static_cast<long>(last));
  // Inside, it must stay in the stroke (up to a small tolerance for a hand-drawn line).
  {
    cv::Mat outside_dist;
    cv::Mat inv = domain == 0;
    cv::distanceTransform(inv, outside_dist, cv::DIST_L2, 3);
    for (const auto& p : resampleBySpacing(spine, 1.0)) {
      const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, mask.cols - 1);
      const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, mask.rows - 1);
      if (outside_dist.at<float>(y, x) > params.spine_tolerance)
        throw GeometryError("spine leaves the stroke mask at " + pt(p));
    }
  }
  // ...and may stop short of them: extend along the end tangents to the outline.
  {
    const float max_len = static_cast<float>(mask.cols + mask.rows);
    auto tg = tangents(spine);
    const cv::Point2f d0 = -tg.front(), d1 = tg.back();
    // Stop half a half-width short of the tip so the end ribs still span the stroke: ribs
    // that shrink to a point make the tip a pole of v, where the parameterization folds.
    // The rounded cap beyond the end rib takes u = 0 or 1 (computeUV).
    auto backoff = [&](cv::Point2f p, cv::Point2f d) {
      const cv::Point2f n = leftNormal(d);
      return 0.5f * std::min(march(domain, p, n, max_len), march(domain, p, -n, max_len));
    };
    const float e0 = march(domain, spine.front(), d0, max_len) - backoff(spine.front(), d0);
    const float e1 = march(domain, spine.back(), d1, max_len) - backoff(spine.back(), d1);
    if (e0 > 0.5f) spine.insert(spine.begin(), spine.front() + e0 * d0);
    if (e1 > 0.5f) spine.push_back(spine.back() + e1 * d1);
    spine = smoothPolyline(resampleBySpacing(spine, 1.0), 2);
  }
  const double length = polylineLength(spine);
  if (length < params.min_length)
    throw GeometryError("stroke is too small to vectorize (spine " + std::to_string(static_cast<int>(length)) +
                        " px, need " + std::to_string(static_cast<int>(params.min_length)) + ")");

  int n = static_cast<int>(std::lround(length / params.sample_spacing)) + 1;
  n = std::clamp(n, std::max(2, params.min_samples), std::max(params.min_samples, params.max_samples));
  spine = resampleCount(spine, n);
  if (selfIntersects(spine)) throw GeometryError("spine intersects itself");

  const float max_len = static_cast<float>(mask.cols + mask.rows);
  std::vector<cv::Point2f> left, right;
  for (int pass = 0;; ++pass) {
    const auto tg = tangents(spine);
    std::vector<cv::Point2f> nl(tg.size()), nr(tg.size());
    for (size_t i = 0; i < tg.size(); ++i) {
      nl[i] = leftNormal(tg[i]);
      nr[i] = -nl[i];
    }
    auto len_of = [&](size_t i, cv::Point2f d) { return march(domain, spine[i], d, max_len); };
    left = placeRibs(spine, nl, len_of);
    right = placeRibs(spine, nr, len_of);
    limitRibSlope(spine, left, params.max_rib_slope);
    limitRibSlope(spine, right, params.max_rib_slope);
    if (pass >= params.recenter_iterations) break;
    // A hand-drawn spine runs off-centre: move it to the middle of its ribs, smooth, and
    // cast the ribs again. The ends move too, across their end ribs (they keep their place
    // along the stroke): ends left where they were bend the spine into hooks when it moves
    // far (a footprint much wider on one side), and hooks fold the u,v.
    Polyline centred = spine;
    for (size_t i = 0; i < spine.size(); ++i) {
      const cv::Point2f mid = 0.5f * (left[i] + right[i]);
      if (inside(domain, mid)) centred[i] = mid;
    }
    centred = smoothPolyline(centred, 2);
    if (selfIntersects(centred)) break;
    spine = resampleCount(centred, n);
  }
  return assemble(spine, left, right);
}

Vectorization vectorizeFromWidths(const Polyline& spine, const std::vector<float>& half_widths) {
  if (spine.size() < 2) throw GeometryError("spine has fewer than 2 points");
  if (half_widths.size() != spine.size())
    throw GeometryError("half_widths has " + std::to_string(half_widths.size()) + " entries for " +
                        std::to_string(spine.size()) + " spine points");
  for (size_t i = 0; i < spine.size(); ++i)
    if (!std::isfinite(spine[i].x) || !std::isfinite(spine[i].y) || !std::isfinite(half_widths[i]) ||
        half_widths[i] < 0)
      throw GeometryError("spine point " + std::to_string(i) + " or its width is not finite or negative");
  if (polylineLength(spine) <= 0) throw GeometryError("spine has zero length");
  const auto tg = tangents(spine);
  std::vector<cv::Point2f> nl(tg.size()), nr(tg.size());
  for (size_t i = 0; i < tg.size(); ++i) {
    nl[i] = leftNormal(tg[i]);
    nr[i] = -nl[i];
  }
  auto len_of = [&](size_t i, cv::Point2f) { return half_widths[i]; };
  auto left = placeRibs(spine, nl, len_of);
  auto right = placeRibs(spine, nr, len_of);
  return assemble(spine, left, right);
}

}  // namespace realbrush::runtime
