// Polylines: length, smoothing, resampling, self-intersection.
#include <algorithm>
#include <cmath>

#include "realbrush/runtime/geometry.hpp"
#include "internal.hpp"

namespace realbrush::runtime {

double polylineLength(const Polyline& p) {
  double len = 0;
  for (size_t i = 1; i < p.size(); ++i) len += cv::norm(p[i] - p[i - 1]);
  return len;
}

Polyline smoothPolyline(const Polyline& p, int iterations) {
  Polyline cur = p;
  if (p.size() < 3) return cur;
  Polyline next = cur;
  for (int it = 0; it < iterations; ++it) {
    for (size_t i = 1; i + 1 < cur.size(); ++i)
      next[i] = 0.5f * cur[i] + 0.25f * (cur[i - 1] + cur[i + 1]);
    std::swap(cur, next);
  }
  return cur;
}

namespace {
// Point at arc length s along p, given cumulative lengths.
cv::Point2f pointAt(const Polyline& p, const std::vector<double>& cum, double s) {
  auto it = std::upper_bound(cum.begin(), cum.end(), s);
  size_t i = it == cum.begin() ? 1 : static_cast<size_t>(it - cum.begin());
  i = std::clamp<size_t>(i, 1, p.size() - 1);
  double seg = cum[i] - cum[i - 1];
  double t = seg > 0 ? (s - cum[i - 1]) / seg : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return p[i - 1] + static_cast<float>(t) * (p[i] - p[i - 1]);
}

std::vector<double> cumulative(const Polyline& p) {
  std::vector<double> cum(p.size(), 0.0);
  for (size_t i = 1; i < p.size(); ++i) cum[i] = cum[i - 1] + cv::norm(p[i] - p[i - 1]);
  return cum;
}
}  // namespace

Polyline resampleCount(const Polyline& p, int n) {
  if (n < 2) throw GeometryError("resampleCount: need at least 2 points, asked for " + std::to_string(n));
  if (p.empty()) throw GeometryError("resampleCount: empty polyline");
  if (p.size() == 1) return Polyline(static_cast<size_t>(n), p[0]);
  auto cum = cumulative(p);
  const double total = cum.back();
  Polyline out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) out[i] = pointAt(p, cum, total * i / (n - 1));
  out.front() = p.front();
  out.back() = p.back();
  return out;
}

Polyline resampleBySpacing(const Polyline& p, double spacing) {
  if (!(spacing > 0)) throw GeometryError("resampleBySpacing: spacing must be positive");
  if (p.size() < 2) return p;
  const double total = polylineLength(p);
  int n = std::max(2, static_cast<int>(std::lround(total / spacing)) + 1);
  return resampleCount(p, n);
}

namespace {
double cross(cv::Point2f a, cv::Point2f b) { return double(a.x) * b.y - double(a.y) * b.x; }
}  // namespace

bool segmentsCross(cv::Point2f a, cv::Point2f b, cv::Point2f c, cv::Point2f d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

bool selfIntersects(const Polyline& p) {
  const size_t n = p.size();
  if (n < 4) return false;
  // Bounding-box pruning keeps this fast for the few hundred points a spine has.
  for (size_t i = 0; i + 1 < n; ++i) {
    const float minx = std::min(p[i].x, p[i + 1].x), maxx = std::max(p[i].x, p[i + 1].x);
    const float miny = std::min(p[i].y, p[i + 1].y), maxy = std::max(p[i].y, p[i + 1].y);
    for (size_t j = i + 2; j + 1 < n; ++j) {
      if (std::max(p[j].x, p[j + 1].x) < minx || std::min(p[j].x, p[j + 1].x) > maxx ||
          std::max(p[j].y, p[j + 1].y) < miny || std::min(p[j].y, p[j + 1].y) > maxy)
        continue;
      if (segmentsCross(p[i], p[i + 1], p[j], p[j + 1])) return true;
    }
  }
  return false;
}

std::vector<float> Vectorization::widths() const {
  std::vector<float> w;
  w.reserve(samples.size());
  for (const auto& s : samples)
    w.push_back(static_cast<float>(cv::norm(s.l - s.x) + cv::norm(s.r - s.x)));
  return w;
}

Polyline Vectorization::spine() const {
  Polyline p;
  p.reserve(samples.size());
  for (const auto& s : samples) p.push_back(s.x);
  return p;
}

double Vectorization::length() const { return polylineLength(spine()); }

}  // namespace realbrush::runtime
