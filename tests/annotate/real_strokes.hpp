// Real flat-brush strokes with spines marked by hand (tests/data/real-strokes/spines.json):
// loading, the mask extraction takes, and the spine error (Hausdorff / stroke length).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"

namespace realbrush::test {

struct RealStroke {
  std::string name, file, sheet;
  cv::Rect crop;          ///< in sheet px
  double scale = 1;       ///< fixture px per sheet px
  runtime::Polyline spine;  ///< marked by hand, fixture px, dense end first
  cv::Mat photo;          ///< BGR 8-bit
};

/// The strokes of spines.json. With `sheets` (a folder holding the whole sheets), each photo
/// is cut from its sheet at full resolution and the marks scaled to it; else the fixture.
inline std::vector<RealStroke> loadRealStrokes(const std::filesystem::path& dir, const std::filesystem::path& sheets = {}) {
  std::ifstream in(dir / "spines.json");
  if (!in) throw std::runtime_error((dir / "spines.json").string() + ": cannot read");
  const nlohmann::json j = nlohmann::json::parse(in);
  std::vector<RealStroke> out;
  for (const auto& s : j.at("strokes")) {
    RealStroke r;
    r.name = s.at("name");
    r.file = s.at("file");
    r.sheet = s.at("sheet");
    const auto c = s.at("crop");
    r.crop = cv::Rect(c[0], c[1], c[2], c[3]);
    r.scale = s.at("scale");
    for (const auto& p : s.at("spine")) r.spine.emplace_back(p[0].get<float>(), p[1].get<float>());
    if (sheets.empty()) {
      r.photo = cv::imread((dir / r.file).string(), cv::IMREAD_COLOR);
    } else {
      static std::map<std::string, cv::Mat> cache;
      cv::Mat& sheet = cache[r.sheet];
      if (sheet.empty()) sheet = cv::imread((sheets / r.sheet).string(), cv::IMREAD_COLOR);
      if (sheet.empty()) throw std::runtime_error((sheets / r.sheet).string() + ": cannot read");
      r.photo = sheet(r.crop & cv::Rect(0, 0, sheet.cols, sheet.rows)).clone();
      for (auto& p : r.spine) p *= static_cast<float>(1.0 / r.scale);
      r.scale = 1;
    }
    if (r.photo.empty()) throw std::runtime_error(r.file + ": cannot read");
    out.push_back(std::move(r));
  }
  return out;
}

/// The stroke's body extraction suggests the spine from, from the whole photo without marks
/// (auto threshold, largest stroke); with `trails`, the whole mask with the faint trails that
/// run on from it (what u,v must cover).
inline cv::Mat realStrokeMask(const cv::Mat& photo, int join = 3, bool trails = false) {
  annotate::ExtractParams p;
  p.join_distance = join;
  const cv::Mat L = annotate::lightnessOf(annotate::flatField(photo, cv::Rect(0, 0, photo.cols, photo.rows)));
  const double t = annotate::autoMaskThreshold(L, p);
  return annotate::strokeMask(annotate::paintMask(L, t, p), {}, p, trails ? annotate::faintPaint(L, t, p) : cv::Mat());
}

inline double hausdorff(const runtime::Polyline& a, const runtime::Polyline& b) {
  const auto da = runtime::resampleBySpacing(a, 1.0), dbb = runtime::resampleBySpacing(b, 1.0);
  auto directed = [](const runtime::Polyline& x, const runtime::Polyline& y) {
    double worst = 0;
    for (const auto& p : x) {
      double best = 1e18;
      for (const auto& q : y) best = std::min(best, (double)cv::norm(p - q));
      worst = std::max(worst, best);
    }
    return worst;
  };
  return std::max(directed(da, dbb), directed(dbb, da));
}

/// Where two spines part most (the Hausdorff distance's place): `at` is its arc-length share
/// along `marked` (0 its start); `mark_far` when a point of the mark is far from the suggestion.
struct Parting {
  double at = 0;
  bool mark_far = false;
};
inline Parting worstParting(const runtime::Polyline& suggested, const runtime::Polyline& marked) {
  const auto ds = runtime::resampleBySpacing(suggested, 1.0), dm = runtime::resampleBySpacing(marked, 1.0);
  auto nearest = [](cv::Point2f p, const runtime::Polyline& y, size_t* at) {
    double best = 1e18;
    for (size_t i = 0; i < y.size(); ++i) {
      const double d = cv::norm(p - y[i]);
      if (d < best) { best = d; *at = i; }
    }
    return best;
  };
  double worst = -1;
  Parting out;
  for (size_t i = 0; i < dm.size(); ++i) {
    size_t j = 0;
    const double d = nearest(dm[i], ds, &j);
    if (d > worst) { worst = d; out = {double(i) / std::max<size_t>(1, dm.size() - 1), true}; }
  }
  for (const auto& p : ds) {
    size_t j = 0;
    const double d = nearest(p, dm, &j);
    if (d > worst) { worst = d; out = {double(j) / std::max<size_t>(1, dm.size() - 1), false}; }
  }
  return out;
}

/// The photo's paint under the auto threshold alone (no faint trails, no selection).
inline cv::Mat realStrokeRaw(const cv::Mat& photo) {
  annotate::ExtractParams p;
  p.trail_contrast_fraction = 0;
  const cv::Mat L = annotate::lightnessOf(annotate::flatField(photo, cv::Rect(0, 0, photo.cols, photo.rows)));
  cv::Mat Ls;
  cv::GaussianBlur(L, Ls, cv::Size(0, 0), 0.8);
  return Ls < annotate::autoMaskThreshold(L, p);
}

/// Photo with the mask's outline (blue), the marked spine (green, a dot at its start) and a
/// suggested one (red, a dot at its start). With `raw`: its paint outside the mask orange.
inline cv::Mat drawSpines(const cv::Mat& photo, const cv::Mat& mask, const runtime::Polyline& marked,
                          const runtime::Polyline& suggested, const cv::Mat& raw = {}) {
  cv::Mat img = photo.clone();
  if (!raw.empty()) img.setTo(cv::Scalar(0, 140, 255), (raw != 0) & (mask == 0));
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(mask.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::drawContours(img, cs, -1, cv::Scalar(255, 120, 0), 1);
  auto line = [&](const runtime::Polyline& p, cv::Scalar c) {
    for (size_t i = 0; i + 1 < p.size(); ++i) cv::line(img, p[i], p[i + 1], c, 2, cv::LINE_AA);
    if (!p.empty()) cv::circle(img, p.front(), 5, c, cv::FILLED);
  };
  line(marked, cv::Scalar(0, 170, 0));
  line(suggested, cv::Scalar(0, 0, 230));
  return img;
}

}  // namespace realbrush::test

namespace realbrush::test {
/// Pairs of ribs (spine to outline) of a vectorization that cross.
inline int ribCrossings(const runtime::Vectorization& v) {
  auto side = [](cv::Point2f a, cv::Point2f b, cv::Point2f c) {
    return double(b.x - a.x) * (c.y - a.y) - double(b.y - a.y) * (c.x - a.x);
  };
  auto cross = [&](cv::Point2f a, cv::Point2f b, cv::Point2f c, cv::Point2f d) {
    const double d1 = side(c, d, a), d2 = side(c, d, b), d3 = side(a, b, c), d4 = side(a, b, d);
    return d1 * d2 < -1e-9 && d3 * d4 < -1e-9;
  };
  std::vector<std::pair<cv::Point2f, cv::Point2f>> ribs;
  for (const auto& s : v.samples) {
    ribs.emplace_back(s.x, s.l);
    ribs.emplace_back(s.x, s.r);
  }
  int n = 0;
  for (size_t i = 0; i < ribs.size(); ++i)
    for (size_t j = (i | 1) + 1; j < ribs.size(); ++j)
      n += cross(ribs[i].first, ribs[i].second, ribs[j].first, ribs[j].second);
  return n;
}
/// Vectorizes the stroke along `spine` as extraction does (the mask closed over its lanes).
inline runtime::Vectorization vectorizeAlong(const cv::Mat& mask, const runtime::Polyline& spine) {
  cv::Mat closed;
  cv::morphologyEx(mask, closed, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  return runtime::vectorize(spine, closed | mask, annotate::ExtractParams{}.vectorize);
}
}  // namespace realbrush::test
