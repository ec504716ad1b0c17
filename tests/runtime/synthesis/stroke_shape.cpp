#include "stroke_shape.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <nlohmann/json.hpp>

#include "realbrush/runtime/exemplar_data.hpp"

#include <opencv2/core.hpp>

namespace realbrush::test {

using namespace realbrush::runtime;
namespace {

struct Frame {
  std::vector<cv::Point2f> p, n;  // points 1 px apart and their left normals
};

cv::Point2f unit(cv::Point2f d) {
  const float l = std::hypot(d.x, d.y);
  return l > 1e-6f ? d * (1.f / l) : cv::Point2f(1, 0);
}

Frame frameOf(const runtime::Polyline& spine, double reach) {
  runtime::Polyline s = runtime::resampleBySpacing(spine, 1.0);
  Frame f;
  if (s.size() < 2) {
    const cv::Point2f c = s.empty() ? cv::Point2f() : s[0];
    s = {c - cv::Point2f(0.5f, 0), c + cv::Point2f(0.5f, 0)};
  }
  const cv::Point2f t0 = unit(s[std::min<std::size_t>(2, s.size() - 1)] - s[0]);
  const cv::Point2f t1 = unit(s.back() - s[s.size() - 1 - std::min<std::size_t>(2, s.size() - 1)]);
  for (int i = static_cast<int>(reach); i > 0; --i) f.p.push_back(s[0] - t0 * float(i));
  for (const auto& q : s) f.p.push_back(q);
  for (int i = 1; i <= static_cast<int>(reach); ++i) f.p.push_back(s.back() + t1 * float(i));
  const int n = static_cast<int>(f.p.size());
  for (int i = 0; i < n; ++i) {
    const cv::Point2f t = unit(f.p[std::min(n - 1, i + 2)] - f.p[std::max(0, i - 2)]);
    f.n.emplace_back(t.y, -t.x);
  }
  return f;
}

bool paint(const cv::Mat& m, cv::Point2f q) {
  const int x = static_cast<int>(std::lround(q.x)), y = static_cast<int>(std::lround(q.y));
  return x >= 0 && y >= 0 && x < m.cols && y < m.rows && m.at<uchar>(y, x) != 0;
}

double rmsLineResidual(const std::vector<cv::Point2d>& pts) {
  if (pts.size() < 3) return 0;
  double mx = 0, my = 0;
  for (const auto& p : pts) mx += p.x, my += p.y;
  mx /= pts.size();
  my /= pts.size();
  double sxx = 0, sxy = 0;
  for (const auto& p : pts) sxx += (p.x - mx) * (p.x - mx), sxy += (p.x - mx) * (p.y - my);
  const double b = sxx > 1e-9 ? sxy / sxx : 0;
  double r = 0;
  for (const auto& p : pts) r += std::pow(p.y - (my + b * (p.x - mx)), 2);
  return std::sqrt(r / pts.size());
}

}  // namespace

StrokeShape measureStroke(const cv::Mat& mask, const runtime::Polyline& spine, double reach) {
  StrokeShape out;
  const Frame f = frameOf(spine, reach);
  const int n = static_cast<int>(f.p.size());
  const int R = static_cast<int>(std::ceil(reach));
  // Outermost paint along each normal, left (+) and right (-); NaN-free: -1 where none.
  std::vector<double> left(n, -1), right(n, -1), width(n, 0);
  for (int i = 0; i < n; ++i) {
    for (int d = R; d >= 0; --d)
      if (paint(mask, f.p[i] + f.n[i] * float(d))) { left[i] = d; break; }
    for (int d = R; d >= 0; --d)
      if (paint(mask, f.p[i] - f.n[i] * float(d))) { right[i] = d; break; }
    if (left[i] >= 0 || right[i] >= 0) width[i] = std::max(0.0, left[i]) + std::max(0.0, right[i]) + 1;
  }
  int s0 = 0, s1 = n - 1;
  while (s0 < n && width[s0] < 2) ++s0;
  while (s1 >= 0 && width[s1] < 2) --s1;
  if (s0 >= s1) return out;
  out.ok = true;
  out.length = s1 - s0;
  std::vector<double> mid(width.begin() + s0 + int(0.4 * out.length), width.begin() + s0 + int(0.6 * out.length) + 1);
  std::nth_element(mid.begin(), mid.begin() + mid.size() / 2, mid.end());
  out.mid_width = std::max(1.0, mid[mid.size() / 2]);
  const int d3 = static_cast<int>(std::lround(0.03 * out.length));
  out.profile.assign(width.begin() + s0, width.begin() + s1 + 1);
  out.start_ratio = width[std::min(s1, s0 + d3)] / out.mid_width;
  out.end_ratio = width[std::max(s0, s1 - d3)] / out.mid_width;
  // An end's outline: per offset across, the paint nearest the end along the stroke.
  const auto endRoughness = [&](int from, int step) {
    const cv::Point2f o = f.p[from];
    // Pointing into the stroke from its end.
    const cv::Point2f t = unit(f.p[std::clamp(from + 3 * step, 0, n - 1)] - f.p[std::clamp(from - 3 * step, 0, n - 1)]);
    const cv::Point2f nn(t.y, -t.x);
    const int span = static_cast<int>(std::min(0.5 * out.length, 1.0 * out.mid_width)) + 1;
    std::vector<double> cap(static_cast<std::size_t>(2 * R + 1), 1e9);
    for (int a = -R; a <= span; ++a)
      for (int c = -R; c <= R; ++c) {
        if (!paint(mask, o + t * float(a) + nn * float(c))) continue;
        double& e = cap[static_cast<std::size_t>(c + R)];
        e = std::min(e, double(a));
      }
    int lo = 0, hi = 2 * R;
    while (lo <= hi && cap[lo] > 1e8) ++lo;
    while (hi >= lo && cap[hi] > 1e8) --hi;
    // An end under 3 px across is a point, not a cut: as far from straight as it gets.
    if (hi - lo < 3) return 1.0;
    const int a0 = lo + static_cast<int>(0.2 * (hi - lo)), a1 = hi - static_cast<int>(0.2 * (hi - lo));
    std::vector<cv::Point2d> pts;
    for (int c = a0; c <= a1; ++c)
      if (cap[c] < 1e8) pts.emplace_back(c, cap[c]);
    return rmsLineResidual(pts) / out.mid_width;
  };
  out.start_roughness = endRoughness(s0, 1);
  out.end_roughness = endRoughness(s1, -1);
  // Sides: distance of the outline from its course smoothed over a width.
  const int a = s0 + static_cast<int>(0.1 * out.length), b = s1 - static_cast<int>(0.1 * out.length);
  const int h = std::max(2, static_cast<int>(0.5 * out.mid_width));
  double acc = 0;
  int cnt = 0;
  for (const auto* side : {&left, &right})
    for (int i = a; i <= b; ++i) {
      if ((*side)[i] < 0) continue;
      double m = 0;
      int k = 0;
      for (int j = std::max(a, i - h); j <= std::min(b, i + h); ++j)
        if ((*side)[j] >= 0) m += (*side)[j], ++k;
      acc += std::pow((*side)[i] - m / k, 2);
      ++cnt;
    }
  out.side_roughness = cnt ? std::sqrt(acc / cnt) / out.mid_width : 0;
  return out;
}

namespace {
double percentile(const cv::Mat& L, const cv::Mat& mask, double q) {
  std::vector<float> v;
  for (int y = 0; y < L.rows; ++y)
    for (int x = 0; x < L.cols; ++x)
      if (mask.at<uchar>(y, x)) v.push_back(L.at<float>(y, x));
  if (v.empty()) return 0;
  const std::size_t k = static_cast<std::size_t>(q * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

Range ExemplarStats::ratioAt(double widths) const {
  Range r;
  for (const auto& sh : shapes) {
    const double a = 0.03 * sh.length, b = widths * sh.mid_width;
    for (double d = std::min(a, b); d <= std::max(a, b) + 1e-9; d += 1.0) {
      r.add(sh.ratioFromStart(d));
      r.add(sh.ratioFromEnd(d));
    }
  }
  return r;
}

ExemplarStats exemplarStats(const db::Library& lib, const db::Medium& m, bool verbose) {
  ExemplarStats s;
  for (const db::Exemplar& e : lib.exemplars(m.id, db::Role::Shape)) {
    if (e.state != db::ExemplarState::Extracted) continue;
    const Vectorization vec =
        derived::vectorizationFromJson(nlohmann::json::parse(lib.derived(e.id, derived::kVectorization)->json));
    const cv::Mat mask = lib.derivedImage(e.id, derived::kMask);
    // Its silhouette as a painted stroke's is measured: paint of a quarter opacity or more,
    // opacity from the lightness between paper (median outside) and ink (2nd percentile in).
    const cv::Mat L = derived::decodeLightness(lib.derivedImage(e.id, derived::kLightness));
    const double paper = percentile(L, mask == 0, 0.5), ink = percentile(L, mask, 0.02);
    const cv::Mat silhouette = (L < paper - 0.25 * (paper - ink)) & mask;
    const auto w = vec.widths();
    const double reach = 0.75 * *std::max_element(w.begin(), w.end()) + 4;
    const StrokeShape sh = measureStroke(silhouette, vec.spine(), reach);
    if (!sh.ok) continue;
    if (verbose)
      std::printf("  exemplar %s: length %.0f width %.0f ratio %.2f / %.2f, end roughness %.3f / %.3f\n",
                  e.name.c_str(), sh.length, sh.mid_width, sh.start_ratio, sh.end_ratio, sh.start_roughness,
                  sh.end_roughness);
    s.shapes.push_back(sh);
    s.ratio.add(sh.start_ratio);
    s.ratio.add(sh.end_ratio);
    s.min_roughness = std::min({s.min_roughness, sh.start_roughness, sh.end_roughness});
  }
  return s;
}


std::vector<Named> testStrokes(float w) {
  std::vector<Named> out;
  const float L = std::max(6.f * w, 240.f);
  Polyline straight, s_curve, flick;
  for (int i = 0; i < 30; ++i) straight.emplace_back(2 * w + L * i / 29.f, 3 * w);
  for (int i = 0; i < 40; ++i)
    s_curve.emplace_back(2 * w + L * i / 39.f, 3 * w + 0.8f * w * std::sin(float(i) / 39.f * 6.2832f));
  std::vector<float> fp;
  for (int i = 0; i < 6; ++i) {
    flick.emplace_back(2 * w + i * 0.5f * w, 3 * w - i * 0.15f * w);
    fp.push_back(std::max(0.1f, 1.f - i / 6.f));
  }
  out.push_back({"straight", straight, {}});
  out.push_back({"s-curve", s_curve, {}});
  out.push_back({"flick", flick, fp});
  out.push_back({"3px-drag", {{3 * w, 3 * w}, {3 * w + 3, 3 * w}}, {}});
  out.push_back({"tap", {{3 * w, 3 * w}}, {}});
  return out;
}

StrokeShape measure(const SynthesizedStroke& s, float w) {
  Polyline spine = s.shape.spine();
  for (auto& p : spine) p -= cv::Point2f(float(s.rect.x), float(s.rect.y));
  // The silhouette as extraction draws an exemplar's mask: paint of a quarter opacity or more.
  const cv::Mat silhouette = s.alpha > 0.25f;
  return measureStroke(silhouette, spine, 1.0 * w + 4);
}


double StrokeShape::ratioFromStart(double d) const {
  if (profile.empty()) return 0;
  const std::size_t i = std::min(profile.size() - 1, static_cast<std::size_t>(std::lround(std::max(0.0, d))));
  return profile[i] / mid_width;
}

double StrokeShape::ratioFromEnd(double d) const {
  if (profile.empty()) return 0;
  const std::size_t i = std::min(profile.size() - 1, static_cast<std::size_t>(std::lround(std::max(0.0, d))));
  return profile[profile.size() - 1 - i] / mid_width;
}

std::pair<int, int> halfOpaqueAtJoins(const runtime::SynthesizedStroke& s, float half_width) {
  const int N = s.query_samples;
  int at = 0, away = 0;
  for (int y = 0; y < s.alpha.rows; ++y)
    for (int x = 0; x < s.alpha.cols; ++x) {
      const cv::Vec2f uv = s.uv.at<cv::Vec2f>(y, x);
      const float a = s.alpha.at<float>(y, x);
      if (std::isnan(uv[0]) || a < 0.2f || a > 0.8f) continue;
      const float k = uv[0] * (N - 1);
      bool near = false;
      for (std::size_t j = 0; j + 1 < s.segments.size(); ++j)
        near |= std::abs(k - (s.segments[j].query_last + 0.5f)) < half_width;
      (near ? at : away) += 1;
    }
  return {at, away};
}


}  // namespace realbrush::test
