// Overlap regions of a query stroke (§6.1), their classification (Figure 11) and
// vectorization (§6.3).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "interaction_data.hpp"

namespace realbrush::runtime {

const char* toString(OverlapCase c) {
  switch (c) {
    case OverlapCase::Across: return "across";
    case OverlapCase::AtStart: return "start";
    case OverlapCase::AtEnd: return "end";
    case OverlapCase::Side: return "side";
    case OverlapCase::Inside: return "inside";
    case OverlapCase::Whole: return "whole";
  }
  return "?";
}

namespace detail {

OverlapCase classify(bool left, bool right, bool at_start, bool at_end, double area_fraction) {
  if (area_fraction >= 0.9 || (left && right && at_start && at_end)) return OverlapCase::Whole;
  if (left && right) return at_start ? OverlapCase::AtStart : at_end ? OverlapCase::AtEnd : OverlapCase::Across;
  if (left || right) return OverlapCase::Side;
  return OverlapCase::Inside;
}

namespace {

std::string uRange(float a, float b) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "u %.2f-%.2f", a, b);
  return buf;
}

/// Cuts [lo, hi) of an area profile at its deepest valley while that valley is below
/// `ratio` of the smaller peak on either side; `cuts` gets the first bin of each new part.
void cutAtCusps(const std::vector<float>& p, int lo, int hi, double ratio, std::vector<int>& cuts) {
  if (hi - lo < 4) return;
  const int n = hi - lo;
  std::vector<float> left(n), right(n);
  for (int i = 0; i < n; ++i) left[i] = std::max(i ? left[i - 1] : 0.f, p[lo + i]);
  for (int i = n - 1; i >= 0; --i) right[i] = std::max(i + 1 < n ? right[i + 1] : 0.f, p[lo + i]);
  int best = -1;
  float best_r = 1.f;
  for (int i = 1; i + 1 < n; ++i) {
    const float m = std::min(left[i], right[i]);
    if (m <= 0.f) continue;
    const float r = p[lo + i] / m;
    if (r < best_r) { best_r = r; best = i; }
  }
  if (best < 0 || best_r >= ratio) return;
  const int cut = lo + best;
  cutAtCusps(p, lo, cut, ratio, cuts);
  cuts.push_back(cut);
  cutAtCusps(p, cut + 1, hi, ratio, cuts);
}

}  // namespace

std::vector<RegionWork> findRegions(const SynthesizedStroke& stroke, const cv::Mat& coverage,
                                    const InteractionSynthesisParams& p, std::vector<std::string>& discarded) {
  std::vector<RegionWork> out;
  if (stroke.rect.empty() || stroke.Q.empty()) return out;
  CV_Assert(coverage.type() == CV_8UC1 && coverage.size() == stroke.Q.size());
  cv::Mat omega_all = stroke.Q & coverage;
  if (cv::countNonZero(omega_all) == 0) return out;
  // Hairline gaps between strokes (seams, a stroke's ragged edge) belong to the region they
  // cut through: otherwise they cross the smear as unsmeared lines.
  cv::morphologyEx(omega_all, omega_all, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  omega_all &= stroke.Q;

  const double length = std::max(1.0, stroke.shape.length());
  const double mean_width = stroke.shape.samples.empty() ? 1.0 : meanWidth(stroke.shape);
  const double min_area = std::max<double>(p.min_region_pixels, std::pow(p.min_region_width * mean_width, 2));
  const int q_area = cv::countNonZero(stroke.Q);
  const float end_tol = static_cast<float>(std::clamp(0.5 * mean_width / length, 0.01, 0.25));
  const int nbins = std::max(8, static_cast<int>(std::lround(length / 2.0)));
  auto ubin = [&](float u) { return std::clamp(static_cast<int>(u * nbins), 0, nbins - 1); };

  // Q's boundary, for which sides of the stroke a region touches.
  cv::Mat inner;
  cv::erode(stroke.Q, inner, cv::getStructuringElement(cv::MORPH_CROSS, {3, 3}));
  const cv::Mat boundary = stroke.Q & ~inner;

  cv::Mat labels;
  const int ncomp = cv::connectedComponents(omega_all, labels, 8, CV_32S);
  int tiny = 0;
  for (int c = 1; c < ncomp; ++c) {
    const cv::Mat comp = labels == c;
    // Area profile along the spine.
    std::vector<float> prof(static_cast<std::size_t>(nbins), 0.f);
    int lo = nbins, hi = -1;
    for (int y = 0; y < comp.rows; ++y) {
      const uchar* m = comp.ptr<uchar>(y);
      const cv::Vec2f* q = stroke.uv.ptr<cv::Vec2f>(y);
      for (int x = 0; x < comp.cols; ++x) {
        if (!m[x] || !std::isfinite(q[x][0])) continue;
        const int b = ubin(q[x][0]);
        prof[b] += 1.f;
        lo = std::min(lo, b);
        hi = std::max(hi, b);
      }
    }
    if (hi < 0) continue;
    std::vector<float> sm(prof);
    for (int i = lo; i <= hi; ++i)
      sm[i] = (prof[std::max(lo, i - 1)] + prof[i] + prof[std::min(hi, i + 1)]) / 3.f;
    std::vector<int> cuts;
    cutAtCusps(sm, lo, hi + 1, p.cusp_ratio, cuts);
    cuts.insert(cuts.begin(), lo);
    cuts.push_back(hi + 1);
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      cv::Mat part = cv::Mat::zeros(comp.size(), CV_8UC1);
      for (int y = 0; y < comp.rows; ++y) {
        const uchar* m = comp.ptr<uchar>(y);
        const cv::Vec2f* q = stroke.uv.ptr<cv::Vec2f>(y);
        uchar* o = part.ptr<uchar>(y);
        for (int x = 0; x < comp.cols; ++x) {
          if (!m[x] || !std::isfinite(q[x][0])) continue;
          const int b = ubin(q[x][0]);
          if (b >= cuts[k] && b < cuts[k + 1]) o[x] = 255;
        }
      }
      cv::Mat plab, stats, cent;
      const int np = cv::connectedComponentsWithStats(part, plab, stats, cent, 8, CV_32S);
      for (int j = 1; j < np; ++j) {
        const int area = stats.at<int>(j, cv::CC_STAT_AREA);
        if (area < 4) { ++tiny; continue; }
        RegionWork rw;
        InteractionRegion& r = rw.region;
        r.rect = stroke.rect;
        r.omega = plab == j;
        r.area = area;
        float u0 = 2, u1 = -1;
        int left = 0, right = 0;
        for (int y = 0; y < comp.rows; ++y) {
          const uchar* m = r.omega.ptr<uchar>(y);
          const uchar* bd = boundary.ptr<uchar>(y);
          const cv::Vec2f* q = stroke.uv.ptr<cv::Vec2f>(y);
          for (int x = 0; x < comp.cols; ++x) {
            if (!m[x]) continue;
            u0 = std::min(u0, q[x][0]);
            u1 = std::max(u1, q[x][0]);
            if (bd[x] && q[x][1] <= -0.4f) ++left;
            if (bd[x] && q[x][1] >= 0.4f) ++right;
          }
        }
        r.u_first = u0;
        r.u_last = u1;
        if (area < min_area) {
          discarded.push_back("region at " + uRange(u0, u1) + ": " + std::to_string(area) + " px, below the " +
                              std::to_string(static_cast<int>(std::ceil(min_area))) + " px threshold");
          continue;
        }
        try {
          rw.frame = frameOf(r.omega, stroke.uv);
        } catch (const GeometryError& e) {
          discarded.push_back("region at " + uRange(u0, u1) + ": " + e.what());
          continue;
        }
        r.kind = classify(left >= 2, right >= 2, u0 <= end_tol, u1 >= 1.f - end_tol, double(area) / std::max(1, q_area));
        out.push_back(std::move(rw));
      }
    }
  }
  if (tiny > 0) discarded.push_back(std::to_string(tiny) + " region(s) under 4 px");
  std::sort(out.begin(), out.end(), [](const RegionWork& a, const RegionWork& b) {
    return a.region.u_first < b.region.u_first;
  });
  return out;
}

void setTrailing(RegionWork& w, const SynthesizedStroke& stroke, float ratio) {
  RegionFrame& f = w.frame;
  InteractionRegion& r = w.region;
  const bool at_end = r.kind == OverlapCase::AtEnd || r.kind == OverlapCase::Whole;
  f.trail = at_end || !(ratio > 0.f) ? 0.f : std::min(1.f, ratio * std::max(0.f, f.overlapLength()));
  r.trailing = cv::Mat::zeros(stroke.Q.size(), CV_8UC1);
  // Ω's notches and holes inside its frame (paper gaps between strokes, a ragged edge) are
  // part of the region: the brush passing them carries the paint on, it does not drop it.
  const float span = f.v_hi - f.v_lo;
  // u bounds of Π first: most of the stroke lies outside them.
  float u_lo = 2.f, u_hi = -1.f;
  for (int i = 0; i <= 64; ++i) {
    const float t = float(i) / 64;
    u_lo = std::min(u_lo, f.upAt(t));
    u_hi = std::max(u_hi, f.trail > 0.f ? trailingEnd(f, t) : f.downAt(t));
  }
  for (int y = 0; y < stroke.Q.rows; ++y) {
    const uchar* q = stroke.Q.ptr<uchar>(y);
    uchar* om = r.omega.ptr<uchar>(y);
    const cv::Vec2f* uv = stroke.uv.ptr<cv::Vec2f>(y);
    uchar* o = r.trailing.ptr<uchar>(y);
    for (int x = 0; x < stroke.Q.cols; ++x) {
      if (!q[x] || om[x] || !(uv[x][0] >= u_lo && uv[x][0] <= u_hi)) continue;
      const float t = (uv[x][1] - f.v_lo) / span;
      if (t < 0.f || t > 1.f) continue;
      const float u = uv[x][0];
      if (u >= f.upAt(t) && u <= f.downAt(t)) om[x] = 255;
      else if (f.trail > 0.f && u > f.downAt(t) && u <= trailingEnd(f, t)) o[x] = 255;
    }
  }
  r.geometry = geometryOf(f, stroke.shape);
}

}  // namespace detail

InteractionReport findOverlapRegions(const SynthesizedStroke& stroke, const cv::Mat& coverage,
                                     const InteractionSynthesisParams& params, double trailing_ratio) {
  InteractionReport rep;
  for (detail::RegionWork& w : detail::findRegions(stroke, coverage, params, rep.discarded)) {
    detail::setTrailing(w, stroke, static_cast<float>(trailing_ratio));
    rep.regions.push_back(std::move(w.region));
  }
  return rep;
}

nlohmann::json InteractionReport::toJson() const {
  nlohmann::json regs = nlohmann::json::array();
  for (const InteractionRegion& r : regions) {
    regs.push_back({{"case", toString(r.kind)},
                    {"u", {r.u_first, r.u_last}},
                    {"area", r.area},
                    {"exemplar", r.exemplar},
                    {"distance", r.distance},
                    {"mirrored", r.mirrored},
                    {"overlap_length", r.geometry.overlap_length},
                    {"trailing_length", r.geometry.trailing_length}});
  }
  return {{"regions", regs}, {"discarded", discarded}};
}

}  // namespace realbrush::runtime
