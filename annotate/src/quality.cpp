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

double distanceTo(const runtime::Polyline& c, cv::Point2f p) {
  double best = 1e300;
  for (size_t i = 0; i + 1 < c.size(); ++i) {
    const cv::Point2f a = c[i], ab = c[i + 1] - c[i];
    const double l2 = ab.dot(ab);
    const double s = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, cv::norm(p - (a + static_cast<float>(s) * ab)));
  }
  return c.size() == 1 ? cv::norm(p - c[0]) : best;
}

std::string pct(double x) {
  std::ostringstream o;
  o.precision(x < 0.1 ? 1 : 0);
  o << std::fixed << 100 * x << "%";
  return o.str();
}

}  // namespace

StrokeQuality assessStroke(const cv::Mat& mask, const runtime::Vectorization& vec, const cv::Mat& domain,
                           const cv::Mat& uv, const runtime::Polyline& marked, const ExtractParams& p) {
  StrokeQuality q;
  const auto& s = vec.samples;
  if (s.size() < 2) {
    q.suspect = "fewer than two samples";
    return q;
  }
  // Spine against the medial curve of the filled mask.
  std::vector<float> w = vec.widths();
  std::nth_element(w.begin(), w.begin() + static_cast<long>(w.size() / 2), w.end());
  const double width = std::max(1.0f, w[w.size() / 2]);
  try {
    const runtime::Polyline medial = suggestSpineFor(mask).spine;
    auto offset = [&](const runtime::Polyline& line) {
      std::vector<double> d;
      for (const auto& x : line) d.push_back(distanceTo(medial, x));
      if (d.empty()) return 0.0;
      std::nth_element(d.begin(), d.begin() + static_cast<long>(0.9 * (d.size() - 1)), d.end());
      return d[static_cast<size_t>(0.9 * (d.size() - 1))] / width;
    };
    q.spine_offset = offset(vec.spine());
    // The marks between the vectorized spine's ends (the part past them is trimmed anyway).
    if (marked.size() >= 2) {
      runtime::Polyline inner;
      const auto sp = vec.spine();
      for (const auto& x : runtime::resampleBySpacing(marked, 2.0))
        if ((x - sp.front()).dot(sp[1] - sp.front()) > 0 && (x - sp.back()).dot(sp[sp.size() - 2] - sp.back()) > 0)
          inner.push_back(x);
      q.spine_offset = std::max(q.spine_offset, offset(inner));
    }
  } catch (const ExtractError&) {
    q.spine_offset = 1;
  }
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
  // u,v without the fold repair, and how far the repair moved it.
  runtime::UVParams raw_params = p.uv;
  raw_params.fold_repair_passes = 0;
  raw_params.fold_release_passes = 0;
  const cv::Mat raw = runtime::computeUV(vec, domain, raw_params);
  const runtime::FoldReport f = runtime::checkFolds(raw);
  q.folded_before_repair = f.checked_pixels > 0 ? double(f.folded_pixels) / f.checked_pixels : 0;
  if (f.folded_pixels > 0 && !uv.empty() && uv.size() == raw.size()) {
    for (int y = 0; y < uv.rows; ++y)
      for (int x = 0; x < uv.cols; ++x) {
        const cv::Vec2f a = uv.at<cv::Vec2f>(y, x), b = raw.at<cv::Vec2f>(y, x);
        if (!std::isfinite(a[0]) || !std::isfinite(b[0])) continue;
        q.repair_shift = std::max<double>(q.repair_shift, std::max(std::abs(a[0] - b[0]), std::abs(a[1] - b[1])));
      }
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
  if (q.repair_shift > lim.max_repair_shift) {
    std::ostringstream o;
    o.precision(2);
    o << std::fixed << "fold repair moved u,v by up to " << q.repair_shift << " (limit " << lim.max_repair_shift << ")";
    why.push_back(o.str());
  }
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
