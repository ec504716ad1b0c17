// Overlap regions of a query stroke (§6.1), their classification (Figure 11) and
// vectorization (§6.3).
#include <algorithm>
#include <climits>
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

/// Which sides of a region (its frame's v_lo, v_hi) border another pass of the same stroke:
/// Ω pixels next to a pixel of Q whose u is far from theirs (more than half a width along
/// the stroke, so not the same pass folding at a tight curve), on at least a quarter of the
/// region's length along u.
void otherPassSides(const SynthesizedStroke& stroke, const cv::Mat& omega, cv::Rect bb, const RegionFrame& f,
                    float u_extent, double length, double mean_width, bool& open_lo, bool& open_hi) {
  const float du_far = static_cast<float>(std::max(4.0, 0.5 * mean_width) / length);
  const float span = f.v_hi - f.v_lo;
  int lo = 0, hi = 0;
  const cv::Rect all({0, 0}, stroke.Q.size());
  for (int y = bb.y; y < bb.br().y; ++y) {
    const uchar* m = omega.ptr<uchar>(y);
    const cv::Vec2f* q = stroke.uv.ptr<cv::Vec2f>(y);
    for (int x = bb.x; x < bb.br().x; ++x) {
      if (!m[x]) continue;
      bool other = false;
      for (const cv::Point d : {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
        const cv::Point n(x + d.x, y + d.y);
        if (!all.contains(n) || !stroke.Q.at<uchar>(n)) continue;
        const float un = stroke.uv.at<cv::Vec2f>(n)[0];
        if (std::isfinite(un) && std::abs(un - q[x][0]) > du_far) other = true;
      }
      if (!other) continue;
      if (q[x][1] <= f.v_lo + 0.25f * span) ++lo;
      if (q[x][1] >= f.v_hi - 0.25f * span) ++hi;
    }
  }
  const double need = std::max(3.0, 0.25 * u_extent * length);
  open_lo = lo >= need && f.v_lo > -0.95f;
  open_hi = hi >= need && f.v_hi < 0.95f;
}

}  // namespace

URects::URects(const cv::Mat& uv, int bins) : n_(std::max(1, bins)), box_(static_cast<std::size_t>(n_), {INT_MAX, INT_MAX, -1, -1}) {
  for (int y = 0; y < uv.rows; ++y) {
    const cv::Vec2f* q = uv.ptr<cv::Vec2f>(y);
    for (int x = 0; x < uv.cols; ++x) {
      if (!std::isfinite(q[x][0])) continue;
      cv::Vec4i& b = box_[static_cast<std::size_t>(bin(q[x][0]))];
      b[0] = std::min(b[0], x);
      b[1] = std::min(b[1], y);
      b[2] = std::max(b[2], x);
      b[3] = std::max(b[3], y);
    }
  }
}

int URects::binsFor(const SynthesizedStroke& stroke) {
  return std::max(8, static_cast<int>(std::lround(std::max(1.0, stroke.shape.length()) / 2.0)));
}

cv::Rect URects::ofBins(int b0, int b1) const {
  b0 = std::clamp(b0, 0, n_ - 1);
  b1 = std::clamp(b1, 0, n_ - 1);
  int x0 = INT_MAX, y0 = INT_MAX, x1 = -1, y1 = -1;
  for (int b = b0; b <= b1; ++b) {
    const cv::Vec4i& r = box_[static_cast<std::size_t>(b)];
    if (r[2] < r[0]) continue;
    x0 = std::min(x0, r[0]);
    y0 = std::min(y0, r[1]);
    x1 = std::max(x1, r[2]);
    y1 = std::max(y1, r[3]);
  }
  return x1 < x0 ? cv::Rect() : cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

std::vector<RegionWork> findRegions(const SynthesizedStroke& stroke, const cv::Mat& coverage,
                                    const InteractionSynthesisParams& p, const URects& ur,
                                    std::vector<std::string>& discarded) {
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
  const int nbins = ur.bins();
  auto ubin = [&](float u) { return ur.bin(u); };

  // Q's boundary, for which sides of the stroke a region touches.
  cv::Mat inner;
  cv::erode(stroke.Q, inner, cv::getStructuringElement(cv::MORPH_CROSS, {3, 3}));
  const cv::Mat boundary = stroke.Q & ~inner;

  // Every loop below stays inside a component's box, and a part's loop inside the box of its
  // stretch of u: a scribble's components can span its whole raster.
  cv::Mat labels, cstats, ccent;
  const int ncomp = cv::connectedComponentsWithStats(omega_all, labels, cstats, ccent, 8, CV_32S);
  int tiny = 0;
  std::vector<float> prof(static_cast<std::size_t>(nbins));
  // Q's area per bin of u. Cusps are where Ω's share of the stroke's cross-section dips, not
  // its area: where a scribble turns or lies over its own other pass, each bin of u holds
  // fewer of the stroke's pixels, and cutting there restarted the smear at every corner.
  std::vector<float> q_prof(static_cast<std::size_t>(nbins), 0.f);
  for (int y = 0; y < stroke.Q.rows; ++y) {
    const uchar* m = stroke.Q.ptr<uchar>(y);
    const cv::Vec2f* q = stroke.uv.ptr<cv::Vec2f>(y);
    for (int x = 0; x < stroke.Q.cols; ++x)
      if (m[x] && std::isfinite(q[x][0])) q_prof[ubin(q[x][0])] += 1.f;
  }
  for (int c = 1; c < ncomp; ++c) {
    const cv::Rect box(cstats.at<int>(c, cv::CC_STAT_LEFT), cstats.at<int>(c, cv::CC_STAT_TOP),
                       cstats.at<int>(c, cv::CC_STAT_WIDTH), cstats.at<int>(c, cv::CC_STAT_HEIGHT));
    // Area profile along the spine.
    std::fill(prof.begin(), prof.end(), 0.f);
    int lo = nbins, hi = -1;
    for (int y = box.y; y < box.br().y; ++y) {
      const int* m = labels.ptr<int>(y);
      const cv::Vec2f* q = stroke.uv.ptr<cv::Vec2f>(y);
      for (int x = box.x; x < box.br().x; ++x) {
        if (m[x] != c || !std::isfinite(q[x][0])) continue;
        const int b = ubin(q[x][0]);
        prof[b] += 1.f;
        lo = std::min(lo, b);
        hi = std::max(hi, b);
      }
    }
    if (hi < 0) continue;
    for (int i = lo; i <= hi; ++i) prof[i] /= std::max(1.f, q_prof[i]);
    std::vector<float> sm(prof);
    for (int i = lo; i <= hi; ++i)
      sm[i] = (prof[std::max(lo, i - 1)] + prof[i] + prof[std::min(hi, i + 1)]) / 3.f;
    std::vector<int> cuts;
    cutAtCusps(sm, lo, hi + 1, p.cusp_ratio, cuts);
    cuts.insert(cuts.begin(), lo);
    cuts.push_back(hi + 1);
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      const cv::Rect pr = box & ur.ofBins(cuts[k], cuts[k + 1] - 1);
      if (pr.empty()) continue;
      cv::Mat part = cv::Mat::zeros(pr.size(), CV_8UC1);
      for (int y = 0; y < pr.height; ++y) {
        const int* m = labels.ptr<int>(pr.y + y) + pr.x;
        const cv::Vec2f* q = stroke.uv.ptr<cv::Vec2f>(pr.y + y) + pr.x;
        uchar* o = part.ptr<uchar>(y);
        for (int x = 0; x < pr.width; ++x) {
          if (m[x] != c || !std::isfinite(q[x][0])) continue;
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
        rw.bounds = cv::Rect(stats.at<int>(j, cv::CC_STAT_LEFT), stats.at<int>(j, cv::CC_STAT_TOP),
                             stats.at<int>(j, cv::CC_STAT_WIDTH), stats.at<int>(j, cv::CC_STAT_HEIGHT)) + pr.tl();
        r.omega = cv::Mat::zeros(stroke.Q.size(), CV_8UC1);
        cv::Mat(plab == j).copyTo(r.omega(pr));
        r.area = area;
        float u0 = 2, u1 = -1;
        int left = 0, right = 0;
        const cv::Rect& bb = rw.bounds;
        for (int y = bb.y; y < bb.br().y; ++y) {
          const uchar* m = r.omega.ptr<uchar>(y);
          const uchar* bd = boundary.ptr<uchar>(y);
          const cv::Vec2f* q = stroke.uv.ptr<cv::Vec2f>(y);
          for (int x = bb.x; x < bb.br().x; ++x) {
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
          rw.frame = frameOf(r.omega(bb), stroke.uv(bb));
          // A scribble lays a later pass over an earlier one (or the earlier one shows beside
          // the later): where Ω's side meets the other pass, the region goes on under it. A
          // frame closed there would read the exemplar's fading side into the middle of the
          // brush: a line of unsmeared paint along every crossing of the passes (the teeth).
          bool open_lo = false, open_hi = false;
          otherPassSides(stroke, r.omega, bb, rw.frame, u1 - u0, length, mean_width, open_lo, open_hi);
          if (open_lo || open_hi) rw.frame = frameOf(r.omega(bb), stroke.uv(bb), open_lo, open_hi);
          left += open_lo ? 2 : 0;
          right += open_hi ? 2 : 0;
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

void setTrailing(RegionWork& w, const SynthesizedStroke& stroke, float ratio, const URects& ur) {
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
  const cv::Rect win = ur.of(u_lo, u_hi) | w.bounds;
  int x0 = INT_MAX, y0 = INT_MAX, x1 = -1, y1 = -1;
  for (int y = win.y; y < win.br().y; ++y) {
    const uchar* q = stroke.Q.ptr<uchar>(y);
    uchar* om = r.omega.ptr<uchar>(y);
    const cv::Vec2f* uv = stroke.uv.ptr<cv::Vec2f>(y);
    uchar* o = r.trailing.ptr<uchar>(y);
    for (int x = win.x; x < win.br().x; ++x) {
      if (!om[x]) {
        if (!q[x] || !(uv[x][0] >= u_lo && uv[x][0] <= u_hi)) continue;
        const float t = (uv[x][1] - f.v_lo) / span;
        if (t < 0.f || t > 1.f) continue;
        const float u = uv[x][0];
        if (u >= f.upAt(t) && u <= f.downAt(t)) om[x] = 255;
        else if (f.trail > 0.f && u > f.downAt(t) && u <= trailingEnd(f, t)) o[x] = 255;
        else continue;
      }
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    }
  }
  w.bounds = x1 < x0 ? cv::Rect() : cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  r.geometry = geometryOf(f, stroke.shape);
}

}  // namespace detail

InteractionReport findOverlapRegions(const SynthesizedStroke& stroke, const cv::Mat& coverage,
                                     const InteractionSynthesisParams& params, double trailing_ratio) {
  InteractionReport rep;
  const detail::URects ur(stroke.uv, detail::URects::binsFor(stroke));
  for (detail::RegionWork& w : detail::findRegions(stroke, coverage, params, ur, rep.discarded)) {
    detail::setTrailing(w, stroke, static_cast<float>(trailing_ratio), ur);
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
