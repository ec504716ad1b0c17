// Quality figures of an extracted stroke (issue 12): is the spine down the middle, do the
// ribs cross or leave parts of the mask out, did u,v fold before its repair.
#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace realbrush::annotate {

namespace {

double cross(cv::Point2f a, cv::Point2f b, cv::Point2f c) {
  return static_cast<double>(b.x - a.x) * (c.y - a.y) - static_cast<double>(b.y - a.y) * (c.x - a.x);
}
/// Proper crossing of segments ab and cd (touching end points do not count).
bool properlyCross(cv::Point2f a, cv::Point2f b, cv::Point2f c, cv::Point2f d) {
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  return ((d1 > 1e-9 && d2 < -1e-9) || (d1 < -1e-9 && d2 > 1e-9)) && ((d3 > 1e-9 && d4 < -1e-9) || (d3 < -1e-9 && d4 > 1e-9));
}

std::string pct(double x) {
  std::ostringstream o;
  o.precision(x < 0.1 ? 1 : 0);
  o << std::fixed << 100 * x << "%";
  return o.str();
}

/// The mask with its lanes bridged and holes filled: what the spine's middle is judged on.
cv::Mat solid(const cv::Mat& mask) {
  cv::Mat m;
  cv::morphologyEx(mask, m, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  m |= mask;
  return detail::filledHoles(m);
}

float marchIn(const cv::Mat& m, cv::Point2f p, cv::Point2f d) {
  for (float t = 0;; t += 0.5f) {
    const cv::Point2f q = p + (t + 0.5f) * d;
    const int x = cvRound(q.x), y = cvRound(q.y);
    if (x < 0 || y < 0 || x >= m.cols || y >= m.rows || !m.at<uchar>(y, x)) return t;
  }
}

/// Distances (px) of a spine's points from the midpoints of the solid mask's chords along
/// its normals, over the inner 80% of its length (at the tips the normal runs along the cap).
std::vector<double> chordOffsets(const cv::Mat& body, const runtime::Polyline& spine) {
  std::vector<double> d;
  if (spine.size() < 2) return d;
  const runtime::Polyline s = runtime::resampleBySpacing(spine, 2.0);
  const double len = runtime::polylineLength(s);
  double at = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i > 0) at += cv::norm(s[i] - s[i - 1]);
    if (at < 0.1 * len || at > 0.9 * len) continue;
    const cv::Point2f t = s[std::min(i + 2, s.size() - 1)] - s[i >= 2 ? i - 2 : 0];
    const double tn = cv::norm(t);
    if (tn < 1e-6) continue;
    const cv::Point2f n(static_cast<float>(-t.y / tn), static_cast<float>(t.x / tn));
    const int x = cvRound(s[i].x), y = cvRound(s[i].y);
    if (x < 0 || y < 0 || x >= body.cols || y >= body.rows || !body.at<uchar>(y, x)) {
      d.push_back(1e9);  // off the mask altogether
      continue;
    }
    const float a = marchIn(body, s[i], n), b = marchIn(body, s[i], -n);
    d.push_back(0.5 * std::abs(a - b));
  }
  return d;
}

}  // namespace

StrokeQuality assessStroke(const cv::Mat& mask, const runtime::Vectorization& vec, const cv::Mat& uv,
                           const runtime::FoldReport& folds, const cv::Mat& unrepaired,
                           const runtime::Polyline& marked, const ExtractParams& p) {
  StrokeQuality q;
  const auto& s = vec.samples;
  if (s.size() < 2) {
    q.suspect = "fewer than two samples";
    return q;
  }
  // Spine against the middle of the filled mask, in stroke widths.
  std::vector<float> w = vec.widths();
  std::nth_element(w.begin(), w.begin() + static_cast<long>(w.size() / 2), w.end());
  const double width = std::max(1.0f, w[w.size() / 2]);
  const cv::Mat body = solid(mask);
  auto offset = [&](const runtime::Polyline& line) {
    std::vector<double> d = chordOffsets(body, line);
    if (d.empty()) return 0.0;
    const size_t k = static_cast<size_t>(0.9 * (d.size() - 1));
    std::nth_element(d.begin(), d.begin() + static_cast<long>(k), d.end());
    return std::min(1.0, d[k] / width);
  };
  q.spine_offset = offset(vec.spine());
  if (marked.size() >= 2) q.spine_offset = std::max(q.spine_offset, offset(marked));
  // Ribs: every pair of ribs of different samples (left and right sides alike).
  std::vector<std::pair<cv::Point2f, cv::Point2f>> ribs;
  for (const auto& x : s) {
    ribs.emplace_back(x.x, x.l);
    ribs.emplace_back(x.x, x.r);
  }
  for (size_t i = 0; i < ribs.size(); ++i)
    for (size_t j = i + 2 - (i % 2); j < ribs.size(); ++j)
      if (properlyCross(ribs[i].first, ribs[i].second, ribs[j].first, ribs[j].second)) ++q.rib_crossings;
  // Share of the mask the sample quads reach.
  cv::Mat quads = runtime::rasterizeStroke(vec, mask.size());
  cv::dilate(quads, quads, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  const double area = cv::countNonZero(mask);
  q.rib_coverage = area > 0 ? cv::countNonZero(mask & quads) / area : 0;
  // u,v before the fold repair (the one fit extraction made), and how far the repair moved it.
  q.folded_before_repair = folds.checked_pixels > 0 ? double(folds.folded_pixels) / folds.checked_pixels : 0;
  if (!unrepaired.empty() && !uv.empty() && uv.size() == unrepaired.size()) {
    double moved = 0, all = 0;
    for (int y = 0; y < uv.rows; ++y)
      for (int x = 0; x < uv.cols; ++x) {
        const cv::Vec2f a = uv.at<cv::Vec2f>(y, x), b = unrepaired.at<cv::Vec2f>(y, x);
        if (!std::isfinite(a[0]) || !std::isfinite(b[0])) continue;
        const double d = std::max(std::abs(a[0] - b[0]), std::abs(a[1] - b[1]));
        q.repair_max = std::max(q.repair_max, d);
        all += 1;
        moved += d > 0.05;
      }
    q.repair_shift = all > 0 ? moved / all : 0;
  }
  // Over a limit: the first reason, most telling first.
  const QualityLimits& lim = p.quality;
  std::vector<std::string> why;
  if (q.spine_offset > lim.max_spine_offset && lim.max_spine_offset < 1e8)
    why.push_back("spine runs " + pct(q.spine_offset) + " of the stroke's width off the mask's middle (limit " +
                  pct(lim.max_spine_offset) + ")");
  if (q.rib_crossings > lim.max_rib_crossings) why.push_back(std::to_string(q.rib_crossings) + " pairs of ribs cross");
  if (q.rib_coverage < lim.min_rib_coverage)
    why.push_back("ribs reach only " + pct(q.rib_coverage) + " of the mask (limit " + pct(lim.min_rib_coverage) + ")");
  if (q.folded_before_repair > lim.max_folded_before_repair)
    why.push_back("u,v folded on " + pct(q.folded_before_repair) + " before repair (limit " +
                  pct(lim.max_folded_before_repair) + ")");
  if (q.repair_shift > lim.max_repair_shift)
    why.push_back("fold repair moved u,v (by over 0.05) on " + pct(q.repair_shift) + " of the stroke (limit " +
                  pct(lim.max_repair_shift) + ")");
  for (size_t i = 0; i < why.size(); ++i) q.suspect += (i ? "; " : "") + why[i];
  return q;
}

namespace detail {
nlohmann::json qualityJson(const StrokeQuality& q) {
  return {{"spine_offset", q.spine_offset},
          {"rib_crossings", q.rib_crossings},
          {"rib_coverage", q.rib_coverage},
          {"folded_before_repair", q.folded_before_repair},
          {"repair_shift", q.repair_shift},
          {"repair_max", q.repair_max},
          {"suspect", q.suspect}};
}
}  // namespace detail

std::string PairResult::suspectReason() const {
  std::string r;
  if (!foreground.quality.suspect.empty()) r = "foreground: " + foreground.quality.suspect;
  if (!background.quality.suspect.empty()) r += (r.empty() ? "" : "; ") + ("background: " + background.quality.suspect);
  return r;
}

}  // namespace realbrush::annotate
