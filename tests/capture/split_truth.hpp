// Hand-marked strokes of a sheet (tests/data/real/split-truth*.json) and how well a split
// matches them: one exemplar per stroke, each stroke's whole ink inside its exemplar's mask,
// no other stroke's ink in it, nothing else taken. Used by the fixture test and by split_eval
// on the whole real sheets.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/capture/split.hpp"

namespace split_truth {

struct Stroke {
  std::string name;
  std::vector<cv::Point> polygon;
  std::vector<std::vector<cv::Point>> exclude;
};

struct NotStroke {
  std::string what;
  cv::Rect box;
};

struct Image {
  std::string file, what;
  std::vector<Stroke> strokes;
  std::vector<NotStroke> not_strokes;  ///< marks that must be in no exemplar (scale bars, labels, numbers)
  /// Printed lines, measured: (x at the top, x at the bottom) of each vertical one, (y at the
  /// left, y at the right) of each horizontal one. Ink within `line_half_width` of them is not
  /// scored (a line pixel is no stroke's, a stroke pixel on a line is too few to matter).
  std::vector<std::pair<double, double>> vertical_lines, horizontal_lines;
  int line_half_width = 0;
};

struct Truth {
  double ink_fraction = 0.7;
  std::vector<Image> images;
};

inline std::vector<cv::Point> points(const nlohmann::json& j) {
  std::vector<cv::Point> p;
  for (const auto& q : j) p.emplace_back(q.at(0).get<int>(), q.at(1).get<int>());
  return p;
}

inline Truth readTruth(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  const auto j = nlohmann::json::parse(in);
  Truth t;
  t.ink_fraction = j.value("ink_fraction", 0.7);
  for (const auto& im : j.at("images")) {
    Image i;
    i.file = im.at("file").get<std::string>();
    i.what = im.value("what", "");
    for (const auto& s : im.at("strokes")) {
      Stroke st;
      st.name = s.at("name").get<std::string>();
      st.polygon = points(s.at("polygon"));
      if (s.contains("exclude"))
        for (const auto& e : s["exclude"]) st.exclude.push_back(points(e));
      i.strokes.push_back(st);
    }
    if (im.contains("lines")) {
      const auto& l = im["lines"];
      i.line_half_width = l.value("half_width", 0);
      for (const auto& v : l.value("vertical", nlohmann::json::array())) i.vertical_lines.emplace_back(v.at(0).get<double>(), v.at(1).get<double>());
      for (const auto& h : l.value("horizontal", nlohmann::json::array())) i.horizontal_lines.emplace_back(h.at(0).get<double>(), h.at(1).get<double>());
    }
    if (im.contains("not_strokes"))
      for (const auto& n : im["not_strokes"]) {
        const auto& b = n.at("box");
        i.not_strokes.push_back({n.at("what").get<std::string>(), cv::Rect(b.at(0).get<int>(), b.at(1).get<int>(),
                                                                           b.at(2).get<int>(), b.at(3).get<int>())});
      }
    t.images.push_back(i);
  }
  return t;
}

/// The true ink: darker than `fraction` of the paper (the 90th percentile of grey), no flat field.
inline cv::Mat trueInk(const cv::Mat& bgr, double fraction) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  std::vector<std::uint8_t> v(g.begin<std::uint8_t>(), g.end<std::uint8_t>());
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() * 9 / 10), v.end());
  const double paper = v[v.size() * 9 / 10];
  return g < fraction * paper;
}

struct Score {
  int strokes = 0, exemplars = 0, matched = 0;
  double worst_coverage = 1;  ///< of a stroke's ink by its exemplar's mask
  double worst_foreign = 0;   ///< share of another stroke's ink in an exemplar's mask
  std::vector<std::string> problems;
  cv::Mat missed;  ///< CV_8UC1, image size: true stroke ink outside its exemplar's mask
  std::string summary() const {
    std::ostringstream s;
    s << strokes << " strokes, " << exemplars << " exemplars, " << matched << " matched; worst coverage "
      << worst_coverage << ", worst foreign ink " << worst_foreign;
    for (const auto& p : problems) s << "\n  " << p;
    return s.str();
  }
  bool ok() const { return problems.empty(); }
};

/// A stroke is matched by the exemplar whose mask holds most of its ink when that is at least
/// `min_coverage` of it; an exemplar must match exactly one stroke and hold at most
/// `max_foreign` of any other's ink.
inline Score score(const cv::Mat& bgr, const Image& truth, const realbrush::capture::SheetAnalysis& a, double fraction,
                   double min_coverage = 0.99, double max_foreign = 0.002) {
  Score sc;
  sc.strokes = static_cast<int>(truth.strokes.size());
  sc.exemplars = static_cast<int>(a.strokes.size());
  cv::Mat ink = trueInk(bgr, fraction);
  {
    const int hw = truth.line_half_width;
    const double W = bgr.cols, H = bgr.rows;
    for (const auto& [top, bottom] : truth.vertical_lines)
      cv::line(ink, cv::Point2d(top, 0), cv::Point2d(bottom, H), cv::Scalar(0), 2 * hw + 1);
    for (const auto& [l, r] : truth.horizontal_lines)
      cv::line(ink, cv::Point2d(0, l), cv::Point2d(W, r), cv::Scalar(0), 2 * hw + 1);
  }
  std::vector<cv::Mat> t_ink;
  for (const auto& s : truth.strokes) {
    cv::Mat m(bgr.size(), CV_8UC1, cv::Scalar(0));
    cv::fillPoly(m, std::vector<std::vector<cv::Point>>{s.polygon}, cv::Scalar(255));
    for (const auto& e : s.exclude) cv::fillPoly(m, std::vector<std::vector<cv::Point>>{e}, cv::Scalar(0));
    t_ink.push_back(m & ink);
  }
  std::vector<cv::Mat> e_mask;
  for (const auto& f : a.strokes) {
    cv::Mat m(bgr.size(), CV_8UC1, cv::Scalar(0));
    f.mask.copyTo(m(f.region));
    e_mask.push_back(m);
  }
  std::vector<int> matched_by(e_mask.size(), -1);
  for (std::size_t t = 0; t < t_ink.size(); ++t) {
    const double total = std::max(1, cv::countNonZero(t_ink[t]));
    double best = 0;
    int best_e = -1;
    for (std::size_t e = 0; e < e_mask.size(); ++e) {
      const double c = cv::countNonZero(t_ink[t] & e_mask[e]) / total;
      if (c > best) best = c, best_e = static_cast<int>(e);
    }
    sc.worst_coverage = std::min(sc.worst_coverage, best);
    if (sc.missed.empty()) sc.missed = cv::Mat(bgr.size(), CV_8UC1, cv::Scalar(0));
    if (best_e >= 0) sc.missed |= t_ink[t] & ~e_mask[static_cast<std::size_t>(best_e)];
    else sc.missed |= t_ink[t];
    if (best_e < 0 || best < min_coverage) {
      sc.problems.push_back("stroke " + truth.strokes[t].name + ": best exemplar holds " + std::to_string(best) +
                            " of its ink");
      continue;
    }
    if (matched_by[static_cast<std::size_t>(best_e)] >= 0) {
      sc.problems.push_back("strokes " + truth.strokes[static_cast<std::size_t>(matched_by[static_cast<std::size_t>(best_e)])].name +
                            " and " + truth.strokes[t].name + " are in one exemplar");
      continue;
    }
    matched_by[static_cast<std::size_t>(best_e)] = static_cast<int>(t);
    ++sc.matched;
  }
  for (std::size_t e = 0; e < e_mask.size(); ++e) {
    if (matched_by[e] < 0) {
      const cv::Rect r = a.strokes[e].region;
      sc.problems.push_back("exemplar " + std::to_string(e + 1) + " at " + std::to_string(r.x) + "," + std::to_string(r.y) +
                            " is no marked stroke");
      continue;
    }
    for (std::size_t t = 0; t < t_ink.size(); ++t) {
      if (static_cast<int>(t) == matched_by[e]) continue;
      const double f = cv::countNonZero(t_ink[t] & e_mask[e]) / std::max(1.0, static_cast<double>(cv::countNonZero(t_ink[t])));
      sc.worst_foreign = std::max(sc.worst_foreign, f);
      if (f > max_foreign)
        sc.problems.push_back("exemplar of stroke " + truth.strokes[static_cast<std::size_t>(matched_by[e])].name + " holds " +
                              std::to_string(f) + " of stroke " + truth.strokes[t].name + "'s ink");
    }
  }
  for (const auto& n : truth.not_strokes) {
    const cv::Rect b = n.box & cv::Rect(0, 0, bgr.cols, bgr.rows);
    const int total = cv::countNonZero(ink(b));
    for (std::size_t e = 0; e < e_mask.size(); ++e) {
      const int in = cv::countNonZero(ink(b) & e_mask[e](b));
      if (in > 0.01 * total)
        sc.problems.push_back("exemplar " + std::to_string(e + 1) + " holds " + std::to_string(in) + " of the " +
                              std::to_string(total) + " ink px of the " + n.what);
    }
  }
  return sc;
}

}  // namespace split_truth
