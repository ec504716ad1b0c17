// Interaction region extraction and vectorization (§4.2, §6.3).
#include "realbrush/runtime/interaction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include <opencv2/imgproc.hpp>

namespace realbrush::runtime {

namespace {

cv::Mat binary(const cv::Mat& m, const char* what) {
  if (m.empty() || m.type() != CV_8UC1) throw GeometryError(std::string(what) + " is empty or not 8-bit single channel");
  return m != 0;
}

bool validUV(const cv::Vec2f& q) { return std::isfinite(q[0]) && std::isfinite(q[1]); }

/// u,v at a pixel, or at the nearest valid pixel within a few px (contours run on the edge).
std::optional<cv::Vec2f> uvAt(const cv::Mat& uv, cv::Point p) {
  for (int r = 0; r <= 3; ++r)
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != r) continue;
        const int x = p.x + dx, y = p.y + dy;
        if (x < 0 || y < 0 || x >= uv.cols || y >= uv.rows) continue;
        const cv::Vec2f q = uv.at<cv::Vec2f>(y, x);
        if (validUV(q)) return q;
      }
  return std::nullopt;
}

std::vector<cv::Point> largestContour(const cv::Mat& mask) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  size_t best = 0;
  double area = -1;
  for (size_t i = 0; i < contours.size(); ++i) {
    const double a = cv::contourArea(contours[i]) + contours[i].size();
    if (a > area) { area = a; best = i; }
  }
  return contours.empty() ? std::vector<cv::Point>{} : contours[best];
}

/// Contour path from index a to b (inclusive) walking in direction dir (+1/-1).
Polyline path(const std::vector<cv::Point>& c, size_t a, size_t b, int dir) {
  Polyline out;
  const long n = static_cast<long>(c.size());
  long i = static_cast<long>(a);
  for (long steps = 0; steps <= n; ++steps) {
    out.emplace_back(static_cast<float>(c[i].x), static_cast<float>(c[i].y));
    if (i == static_cast<long>(b)) break;
    i = ((i + dir) % n + n) % n;
  }
  return out;
}

/// Forward distance from a to b along a cyclic contour of n points.
size_t fwd(size_t a, size_t b, size_t n) { return (b + n - a) % n; }

/// Which way round the contour visits the indices in the given cyclic order; 0 if neither.
int orderDirection(const std::vector<size_t>& idx, size_t n) {
  for (int dir : {+1, -1}) {
    bool ok = true;
    size_t acc = 0;
    for (size_t k = 0; k + 1 < idx.size() && ok; ++k) {
      const size_t a = idx[k], b = idx[k + 1];
      const size_t d = dir > 0 ? fwd(a, b, n) : fwd(b, a, n);
      if (d == 0 && a != b) ok = false;
      acc += d;
    }
    const size_t closing = dir > 0 ? fwd(idx.back(), idx.front(), n) : fwd(idx.front(), idx.back(), n);
    if (ok && acc + closing == n) return dir;
  }
  return 0;
}

cv::Point2f f(cv::Point p) { return {static_cast<float>(p.x), static_cast<float>(p.y)}; }

}  // namespace

InteractionRegions interactionRegions(const cv::Mat& F, const cv::Mat& B, const cv::Mat& fg_uv,
                                      const InteractionParams& params) {
  const cv::Mat f = binary(F, "foreground mask F"), b = binary(B, "background mask B");
  if (f.size() != b.size() || fg_uv.size() != f.size() || fg_uv.type() != CV_32FC2)
    throw GeometryError("F, B and the foreground u,v must have the same size (u,v CV_32FC2)");
  cv::Mat omega = f & b;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(omega, labels, stats, centroids, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) > best_area) { best_area = stats.at<int>(i, cv::CC_STAT_AREA); best = i; }
  if (best_area < params.min_overlap_pixels)
    throw GeometryError("no overlap between the foreground and background strokes (" + std::to_string(best_area) +
                        " px, need " + std::to_string(params.min_overlap_pixels) + ")");
  InteractionRegions r;
  r.overlap = labels == best;

  auto meanU = [&](const cv::Mat& lab, int id) {
    double s = 0;
    int c = 0;
    for (int y = 0; y < lab.rows; ++y) {
      const int* l = lab.ptr<int>(y);
      const cv::Vec2f* q = fg_uv.ptr<cv::Vec2f>(y);
      for (int x = 0; x < lab.cols; ++x)
        if (l[x] == id && validUV(q[x])) { s += q[x][0]; ++c; }
    }
    return c ? s / c : std::numeric_limits<double>::quiet_NaN();
  };
  const double u_omega = meanU(labels, best);
  cv::Mat rest = f & ~r.overlap;
  cv::Mat rl;
  const int m = cv::connectedComponents(rest, rl, 8, CV_32S);
  r.trailing = cv::Mat::zeros(f.size(), CV_8UC1);
  for (int i = 1; i < m; ++i) {
    const double u = meanU(rl, i);
    if (std::isfinite(u) && u > u_omega) r.trailing.setTo(255, rl == i);
  }
  return r;
}

derived::InteractionGeometry vectorizeInteraction(const cv::Mat& overlap, const cv::Mat& trailing,
                                                  const cv::Mat& fg_uv, const InteractionParams& params) {
  const cv::Mat om = binary(overlap, "overlap mask");
  if (fg_uv.type() != CV_32FC2 || fg_uv.size() != om.size())
    throw GeometryError("foreground u,v must be CV_32FC2 of the overlap mask's size");
  const std::vector<cv::Point> c = largestContour(om);
  if (c.size() < 4) throw GeometryError("overlap region is too small to vectorize");
  const size_t n = c.size();
  std::vector<cv::Vec2f> cuv(n);
  std::vector<bool> ok(n, false);
  for (size_t i = 0; i < n; ++i)
    if (auto q = uvAt(fg_uv, c[i])) { cuv[i] = *q; ok[i] = true; }
  if (std::count(ok.begin(), ok.end(), true) < 4) throw GeometryError("overlap region lies outside the foreground's u,v");

  float vmin = 2, vmax = -2;
  double usum = 0;
  int cnt = 0;
  for (size_t i = 0; i < n; ++i)
    if (ok[i]) { vmin = std::min(vmin, cuv[i][1]); vmax = std::max(vmax, cuv[i][1]); usum += cuv[i][0]; ++cnt; }
  const float umid = static_cast<float>(usum / cnt);
  const float tol = params.side_tolerance;
  // Key points on Ω's contour (indices).
  size_t i1 = n, i2 = n, i3 = n, i4 = n, i5 = n, i6 = n;
  float u1 = 2, u3 = -1, u2 = 2, u4 = -1, v5 = 3, v6 = 3;
  for (size_t i = 0; i < n; ++i) {
    if (!ok[i]) continue;
    const float u = cuv[i][0], v = cuv[i][1];
    if (v <= vmin + tol) {
      if (u < u1) { u1 = u; i1 = i; }
      if (u > u3) { u3 = u; i3 = i; }
    }
    if (v >= vmax - tol) {
      if (u < u2) { u2 = u; i2 = i; }
      if (u > u4) { u4 = u; i4 = i; }
    }
    if (u <= umid && std::abs(v) < v5) { v5 = std::abs(v); i5 = i; }
    if (u >= umid && std::abs(v) < v6) { v6 = std::abs(v); i6 = i; }
  }
  if (i5 == n || i6 == n || i1 == n || i2 == n) throw GeometryError("overlap region has no upstream/downstream edge");

  derived::InteractionGeometry g;
  g.p[1] = f(c[i1]); g.p[2] = f(c[i2]); g.p[3] = f(c[i3]); g.p[4] = f(c[i4]);
  g.p[5] = f(c[i5]); g.p[6] = f(c[i6]);
  // Contour order round Ω: p1 p5 p2 p4 p6 p3.
  const int dir = orderDirection({i1, i5, i2, i4, i6, i3}, n);
  auto seg = [&](size_t a, size_t b, int d) {
    if (d != 0) return path(c, a, b, d);
    return Polyline{f(c[a]), f(c[b])};
  };
  g.polylines.push_back(seg(i1, i5, dir));
  g.polylines.push_back(seg(i5, i2, dir));
  g.polylines.push_back(seg(i3, i6, -dir));
  g.polylines.push_back(seg(i6, i4, -dir));
  g.polylines.push_back(seg(i1, i3, -dir));
  g.polylines.push_back(seg(i2, i4, dir));
  for (auto& pl : g.polylines)
    if (pl.size() < 2) pl.push_back(pl.front());

  auto du = [&](size_t a, size_t b) { return std::abs(double(cuv[a][0]) - cuv[b][0]); };
  g.overlap_length = (du(i1, i3) + du(i5, i6) + du(i2, i4)) / 3.0;

  // Trailing region Ψ.
  g.p[7] = g.p[6];
  g.polylines.emplace_back();
  g.polylines.emplace_back();
  if (!trailing.empty() && cv::countNonZero(trailing) > 0) {
    const cv::Mat tm = binary(trailing, "trailing mask");
    const std::vector<cv::Point> t = largestContour(tm);
    if (t.size() >= 4) {
      const size_t m = t.size();
      std::vector<cv::Vec2f> tuv(m);
      std::vector<bool> tok(m, false);
      for (size_t i = 0; i < m; ++i)
        if (auto q = uvAt(fg_uv, t[i])) { tuv[i] = *q; tok[i] = true; }
      // p7: furthest along u near the spine (|v| small), else furthest overall.
      size_t i7 = m;
      float best = -1;
      for (float band : {0.25f, 2.0f}) {
        for (size_t i = 0; i < m; ++i)
          if (tok[i] && std::abs(tuv[i][1]) <= band && tuv[i][0] > best) { best = tuv[i][0]; i7 = i; }
        if (i7 != m) break;
      }
      auto nearest = [&](cv::Point2f p) {
        size_t bi = 0;
        double bd = 1e18;
        for (size_t i = 0; i < m; ++i) {
          const double d = cv::norm(f(t[i]) - p);
          if (d < bd) { bd = d; bi = i; }
        }
        return bi;
      };
      if (i7 != m) {
        const size_t j3 = nearest(g.p[3]), j4 = nearest(g.p[4]);
        g.p[7] = f(t[i7]);
        const int td = orderDirection({j3, i7, j4}, m);
        Polyline a = td != 0 ? path(t, j3, i7, td) : Polyline{f(t[j3]), f(t[i7])};
        Polyline b = td != 0 ? path(t, j4, i7, -td) : Polyline{f(t[j4]), f(t[i7])};
        a.insert(a.begin(), g.p[3]);
        b.insert(b.begin(), g.p[4]);
        g.polylines[6] = std::move(a);
        g.polylines[7] = std::move(b);
        const double u7 = tuv[i7][0];
        g.trailing_length = (std::abs(u7 - cuv[i3][0]) + std::abs(u7 - cuv[i6][0]) + std::abs(u7 - cuv[i4][0])) / 3.0;
      }
    }
  }
  return g;
}

cv::Mat interactionFeature(const cv::Mat& channel1, const cv::Mat& channel2, const cv::Mat& overlap,
                           const Vectorization& fg, int size, double padding) {
  const cv::Mat om = binary(overlap, "overlap mask");
  if (channel1.type() != CV_32FC1 || channel2.type() != CV_32FC1 || channel1.size() != om.size() ||
      channel2.size() != om.size())
    throw GeometryError("feature channels must be CV_32FC1 of the overlap mask's size");
  if (size < 4 || size > 1024) throw GeometryError("feature size out of range 4..1024");
  if (fg.samples.size() < 2) throw GeometryError("feature needs the foreground vectorization");
  const cv::Moments mo = cv::moments(om, true);
  if (mo.m00 <= 0) throw GeometryError("no overlap to build a feature from");
  const cv::Point2f c(static_cast<float>(mo.m10 / mo.m00), static_cast<float>(mo.m01 / mo.m00));
  // Mean travel direction of the spine inside Ω (the nearest samples when none lie inside).
  cv::Point2f d(0, 0);
  const auto& s = fg.samples;
  for (size_t i = 0; i + 1 < s.size(); ++i) {
    const cv::Point p = s[i].x;
    if (p.x >= 0 && p.y >= 0 && p.x < om.cols && p.y < om.rows && om.at<uchar>(p)) d += s[i + 1].x - s[i].x;
  }
  if (cv::norm(d) < 1e-6) {
    size_t bi = 0;
    double bd = 1e18;
    for (size_t i = 0; i < s.size(); ++i)
      if (cv::norm(s[i].x - c) < bd) { bd = cv::norm(s[i].x - c); bi = i; }
    const size_t a = bi == 0 ? 0 : bi - 1, b = std::min(bi + 1, s.size() - 1);
    d = s[b].x - s[a].x;
  }
  d *= static_cast<float>(1.0 / std::max(1e-6, cv::norm(d)));
  const cv::Point2f n(-d.y, d.x);
  // Half extent of Ω in that frame.
  std::vector<cv::Point> pts;
  cv::findNonZero(om, pts);
  float h = 1;
  for (const auto& q : pts) {
    const cv::Point2f r = cv::Point2f(static_cast<float>(q.x), static_cast<float>(q.y)) - c;
    h = std::max({h, std::abs(r.dot(d)), std::abs(r.dot(n))});
  }
  h *= static_cast<float>(1.0 + padding);
  const float step = 2 * h / size;
  // Square pixel (i, j) -> image c + (i - size/2) step n + (j - size/2) step d: rows follow travel.
  cv::Mat M = (cv::Mat_<double>(2, 3) << step * n.x, step * d.x, c.x - size / 2.0 * step * (n.x + d.x),
               step * n.y, step * d.y, c.y - size / 2.0 * step * (n.y + d.y));
  cv::Mat out(2 * size, size, CV_32FC1);
  cv::Mat a = out(cv::Rect(0, 0, size, size)), b = out(cv::Rect(0, size, size, size));
  cv::warpAffine(channel1, a, M, a.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, 0);
  cv::warpAffine(channel2, b, M, b.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, 0);
  return out;
}

std::string validateInteraction(const derived::InteractionGeometry& g, double tol) {
  for (int i = 1; i <= 7; ++i)
    if (!std::isfinite(g.p[i].x) || !std::isfinite(g.p[i].y)) return "key point p" + std::to_string(i) + " is not finite";
  if (g.polylines.size() != 8) return "has " + std::to_string(g.polylines.size()) + " polylines, want 8";
  const int ends[6][2] = {{1, 5}, {5, 2}, {3, 6}, {6, 4}, {1, 3}, {2, 4}};
  for (int k = 0; k < 6; ++k) {
    const auto& pl = g.polylines[k];
    if (pl.size() < 2) return "overlap polyline " + std::to_string(k) + " has fewer than 2 points";
    if (cv::norm(pl.front() - g.p[ends[k][0]]) > tol || cv::norm(pl.back() - g.p[ends[k][1]]) > tol)
      return "overlap polyline " + std::to_string(k) + " does not run from p" + std::to_string(ends[k][0]) + " to p" +
             std::to_string(ends[k][1]);
  }
  for (int k = 6; k < 8; ++k) {
    const auto& pl = g.polylines[k];
    if (pl.empty()) continue;
    if (cv::norm(pl.front() - g.p[k == 6 ? 3 : 4]) > tol || cv::norm(pl.back() - g.p[7]) > tol)
      return "trailing polyline " + std::to_string(k) + " does not run from p" + std::to_string(k == 6 ? 3 : 4) + " to p7";
  }
  if (!(g.overlap_length > 0)) return "overlap length L(Omega) is not positive";
  if (g.trailing_length < 0) return "trailing length is negative";
  return {};
}

}  // namespace realbrush::runtime
