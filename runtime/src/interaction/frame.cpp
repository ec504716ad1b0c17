// The interaction frame (see interaction_data.hpp): Ω's boundary curves in the
// foreground's u,v, the key points and polylines placed from them, and operators resampled
// onto the canonical (s, t) grid.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/core.hpp>

#include "interaction_data.hpp"

namespace realbrush::runtime::detail {

namespace {

float interp(const std::vector<float>& bins, float t) {
  const int n = static_cast<int>(bins.size());
  const float x = std::clamp(t, 0.f, 1.f) * n - 0.5f;
  const int i0 = std::clamp(static_cast<int>(std::floor(x)), 0, n - 1);
  const int i1 = std::min(n - 1, i0 + 1);
  const float a = std::clamp(x - float(i0), 0.f, 1.f);
  return bins[i0] * (1 - a) + bins[i1] * a;
}

/// Empty bins (NaN) take the linear interpolation of their filled neighbours.
void fillGaps(std::vector<float>& b) {
  const int n = static_cast<int>(b.size());
  int prev = -1;
  for (int i = 0; i <= n; ++i) {
    if (i < n && std::isnan(b[i])) continue;
    if (prev < 0 && i < n) {
      for (int k = 0; k < i; ++k) b[k] = b[i];
    } else if (i == n && prev >= 0) {
      for (int k = prev + 1; k < n; ++k) b[k] = b[prev];
    } else if (prev >= 0 && i - prev > 1) {
      for (int k = prev + 1; k < i; ++k) b[k] = b[prev] + (b[i] - b[prev]) * float(k - prev) / float(i - prev);
    }
    if (i < n) prev = i;
  }
}

void smooth3(std::vector<float>& b) {
  std::vector<float> o(b.size());
  const int n = static_cast<int>(b.size());
  for (int i = 0; i < n; ++i) o[i] = (b[std::max(0, i - 1)] + 2 * b[i] + b[std::min(n - 1, i + 1)]) / 4.f;
  b.swap(o);
}

float bilinear(const cv::Mat& m, cv::Point2f p) {
  const float x = p.x, y = p.y;
  if (!(x >= 0 && y >= 0 && x <= m.cols - 1 && y <= m.rows - 1)) return 0.f;
  const int x0 = std::min(static_cast<int>(x), m.cols - 1), y0 = std::min(static_cast<int>(y), m.rows - 1);
  const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const float ax = x - x0, ay = y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y1);
  return (r0[x0] * (1 - ax) + r0[x1] * ax) * (1 - ay) + (r1[x0] * (1 - ax) + r1[x1] * ax) * ay;
}

}  // namespace

float RegionFrame::upAt(float t) const { return interp(up, t); }
float RegionFrame::downAt(float t) const { return interp(down, t); }

float RegionFrame::spineT() const {
  if (v_lo <= 0.f && v_hi >= 0.f && v_hi > v_lo) return (0.f - v_lo) / (v_hi - v_lo);
  return 0.5f;
}

float RegionFrame::overlapLength() const {
  const float ts = spineT();
  return ((downAt(0) - upAt(0)) + (downAt(ts) - upAt(ts)) + (downAt(1) - upAt(1))) / 3.f;
}

RegionFrame frameOf(const cv::Mat& omega, const cv::Mat& uv, bool open_lo, bool open_hi) {
  CV_Assert(omega.type() == CV_8UC1 && uv.type() == CV_32FC2 && omega.size() == uv.size());
  std::vector<cv::Vec2f> px;
  for (int y = 0; y < omega.rows; ++y) {
    const uchar* m = omega.ptr<uchar>(y);
    const cv::Vec2f* q = uv.ptr<cv::Vec2f>(y);
    for (int x = 0; x < omega.cols; ++x)
      if (m[x] && std::isfinite(q[x][0]) && std::isfinite(q[x][1])) px.push_back(q[x]);
  }
  if (px.empty()) throw GeometryError("overlap region has no pixel with u,v");
  std::vector<float> vs(px.size());
  for (std::size_t i = 0; i < px.size(); ++i) vs[i] = px[i][1];
  // Robust side extents: a stray pixel must not widen the frame.
  const std::size_t k_lo = vs.size() / 200, k_hi = vs.size() - 1 - vs.size() / 200;
  std::nth_element(vs.begin(), vs.begin() + k_lo, vs.end());
  RegionFrame f;
  f.v_lo = vs[k_lo];
  std::nth_element(vs.begin(), vs.begin() + k_hi, vs.end());
  f.v_hi = vs[k_hi];
  if (open_lo) f.v_lo = -1.f;
  if (open_hi) f.v_hi = 1.f;
  if (f.v_hi - f.v_lo < 0.05f) {
    const float mid = 0.5f * (f.v_lo + f.v_hi);
    f.v_lo = std::max(-1.f, mid - 0.025f);
    f.v_hi = std::min(1.f, mid + 0.025f);
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  f.up.assign(kFrameBins, nan);
  f.down.assign(kFrameBins, nan);
  for (const cv::Vec2f& q : px) {
    const float t = std::clamp((q[1] - f.v_lo) / (f.v_hi - f.v_lo), 0.f, 1.f);
    const int b = std::min(kFrameBins - 1, static_cast<int>(t * kFrameBins));
    if (std::isnan(f.up[b]) || q[0] < f.up[b]) f.up[b] = q[0];
    if (std::isnan(f.down[b]) || q[0] > f.down[b]) f.down[b] = q[0];
  }
  fillGaps(f.up);
  fillGaps(f.down);
  smooth3(f.up);
  smooth3(f.down);
  for (int i = 0; i < kFrameBins; ++i) f.down[i] = std::max(f.down[i], f.up[i] + 1e-3f);
  return f;
}

double meanWidth(const Vectorization& vec) {
  const std::vector<float> w = vec.widths();
  double sum = 0;
  for (float x : w) sum += x;
  return w.empty() ? 0.0 : sum / double(w.size());
}

float trailingEnd(const RegionFrame& f, float t) {
  const float ts = f.spineT();
  const float span = t <= ts ? std::max(ts, 1e-3f) : std::max(1.f - ts, 1e-3f);
  const float d = std::clamp((t - ts) / span, -1.f, 1.f);
  const float taper = 0.4f + 0.6f * std::sqrt(std::max(0.f, 1.f - d * d));
  return std::min(1.f, f.downAt(t) + f.trail * taper);
}

cv::Point2f pointAt(const Vectorization& vec, float u, float v) {
  const auto& s = vec.samples;
  const auto& us = vec.u;
  if (s.empty()) return {0, 0};
  if (s.size() == 1 || u <= us.front()) {
    const Sample& a = s.front();
    return a.x + std::abs(v) * ((v < 0 ? a.l : a.r) - a.x);
  }
  if (u >= us.back()) {
    const Sample& a = s.back();
    return a.x + std::abs(v) * ((v < 0 ? a.l : a.r) - a.x);
  }
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(us.begin(), us.end(), u) - us.begin()) - 1;
  const Sample& a = s[i];
  const Sample& b = s[std::min(i + 1, s.size() - 1)];
  const float du = us[std::min(i + 1, us.size() - 1)] - us[i];
  const float k = du > 0 ? (u - us[i]) / du : 0.f;
  const cv::Point2f x = a.x + k * (b.x - a.x);
  const cv::Point2f side = v < 0 ? a.l + k * (b.l - a.l) : a.r + k * (b.r - a.r);
  return x + std::abs(v) * (side - x);
}

derived::InteractionGeometry geometryOf(const RegionFrame& f, const Vectorization& vec) {
  constexpr int kSteps = 12;
  const float ts = f.spineT();
  auto P = [&](float u, float t) { return pointAt(vec, u, f.vAt(t)); };
  // Along a boundary curve u = g(t) from t0 to t1.
  auto alongT = [&](auto g, float t0, float t1) {
    Polyline pl;
    for (int i = 0; i <= kSteps; ++i) {
      const float t = t0 + (t1 - t0) * float(i) / kSteps;
      pl.push_back(P(g(t), t));
    }
    return pl;
  };
  auto alongU = [&](float u0, float u1, float t) {
    Polyline pl;
    for (int i = 0; i <= kSteps; ++i) pl.push_back(P(u0 + (u1 - u0) * float(i) / kSteps, t));
    return pl;
  };
  auto up = [&](float t) { return f.upAt(t); };
  auto down = [&](float t) { return f.downAt(t); };
  derived::InteractionGeometry g;
  g.p[0] = {0, 0};
  g.p[1] = P(f.upAt(0), 0);
  g.p[2] = P(f.upAt(1), 1);
  g.p[5] = P(f.upAt(ts), ts);
  g.p[3] = P(f.downAt(0), 0);
  g.p[4] = P(f.downAt(1), 1);
  g.p[6] = P(f.downAt(ts), ts);
  g.polylines.push_back(alongT(up, 0, ts));
  g.polylines.push_back(alongT(up, ts, 1));
  g.polylines.push_back(alongT(down, 0, ts));
  g.polylines.push_back(alongT(down, ts, 1));
  g.polylines.push_back(alongU(f.upAt(0), f.downAt(0), 0));
  g.polylines.push_back(alongU(f.upAt(1), f.downAt(1), 1));
  g.overlap_length = f.overlapLength();
  const float u7 = trailingEnd(f, ts);
  if (f.trail > 0 && u7 - f.downAt(ts) > 1e-4f) {
    auto te = [&](float t) { return trailingEnd(f, t); };
    g.p[7] = P(u7, ts);
    for (float side : {0.f, 1.f}) {
      Polyline pl = alongU(f.downAt(side), trailingEnd(f, side), side);
      const Polyline curve = alongT(te, side, ts);
      pl.insert(pl.end(), curve.begin() + 1, curve.end());
      g.polylines.push_back(std::move(pl));
    }
    g.trailing_length = ((u7 - f.downAt(0)) + (u7 - f.downAt(ts)) + (u7 - f.downAt(1))) / 3.0;
  } else {
    g.p[7] = g.p[6];
    g.polylines.emplace_back();
    g.polylines.emplace_back();
  }
  return g;
}

cv::Mat canonicalGrid(const cv::Mat& op, const RegionFrame& f, const Vectorization& vec) {
  CV_Assert(op.type() == CV_32FC1);
  cv::Mat grid(kGridT, kGridS, CV_32FC1);
  const float u_end = vec.u.empty() ? 1.f : vec.u.back();
  for (int ti = 0; ti < kGridT; ++ti) {
    const float t = (ti + 0.5f) / kGridT;
    float* row = grid.ptr<float>(ti);
    for (int si = 0; si < kGridS; ++si) {
      const float s = 2.f * (si + 0.5f) / kGridS;
      const float u = s <= 1.f ? f.upAt(t) + s * (f.downAt(t) - f.upAt(t)) : f.downAt(t) + (s - 1.f) * f.trail;
      row[si] = u > u_end ? 0.f : bilinear(op, pointAt(vec, u, f.vAt(t)));
    }
  }
  return grid;
}

float sampleGrid(const cv::Mat& grid, float s, float t) {
  if (grid.empty() || !(s >= 0.f && s <= 2.f && t >= 0.f && t <= 1.f)) return 0.f;
  const float x = std::clamp(s * 0.5f * grid.cols - 0.5f, 0.f, float(grid.cols - 1));
  const float y = std::clamp(t * grid.rows - 0.5f, 0.f, float(grid.rows - 1));
  return bilinear(grid, {x, y});
}

}  // namespace realbrush::runtime::detail
