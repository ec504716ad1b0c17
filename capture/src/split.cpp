// Splitting a sheet of many strokes into one region per stroke.
#include "realbrush/capture/split.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/capture/calibration.hpp"

namespace realbrush::capture {
namespace {

// Ink mask: darker than ink_fraction of the paper level (the 90th percentile of lightness),
// after evening out the light with a flat field fitted to the image's own paper, so that
// vignetted corners or a lamp's falloff are not taken for ink.
cv::Mat inkMask(const cv::Mat& image, double ink_fraction) {
  cv::Mat g = applyFlatField(image, flatFieldGain(image));
  if (g.channels() == 3) cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
  else if (g.channels() == 4) cv::cvtColor(g, g, cv::COLOR_BGRA2GRAY);
  if (g.depth() == CV_16U) g.convertTo(g, CV_8U, 1.0 / 257.0);
  else if (g.depth() == CV_32F) g.convertTo(g, CV_8U, 255.0);
  int hist[256] = {};
  for (int y = 0; y < g.rows; ++y) {
    const auto* row = g.ptr<std::uint8_t>(y);
    for (int x = 0; x < g.cols; ++x) ++hist[row[x]];
  }
  const auto target = static_cast<std::size_t>(0.9 * static_cast<double>(g.total()));
  std::size_t acc = 0;
  int paper = 255;
  for (int v = 0; v < 256; ++v) {
    acc += static_cast<std::size_t>(hist[v]);
    if (acc >= target) { paper = v; break; }
  }
  cv::Mat mask;
  cv::threshold(g, mask, ink_fraction * paper, 255, cv::THRESH_BINARY_INV);
  return mask;
}

void sortReadingOrder(std::vector<cv::Rect>& r) {
  // Rows: rects whose vertical centres are within half the median height belong together.
  std::sort(r.begin(), r.end(), [](const cv::Rect& a, const cv::Rect& b) { return a.y + a.height / 2 < b.y + b.height / 2; });
  std::vector<cv::Rect> out;
  std::size_t i = 0;
  while (i < r.size()) {
    std::size_t j = i + 1;
    const int cy = r[i].y + r[i].height / 2;
    while (j < r.size() && r[j].y + r[j].height / 2 - cy < std::max(r[i].height, 1) / 2) ++j;
    std::sort(r.begin() + static_cast<long>(i), r.begin() + static_cast<long>(j),
              [](const cv::Rect& a, const cv::Rect& b) { return a.x < b.x; });
    i = j;
  }
}

// Printed markers are ink-dark squares as big as strokes: find them and blank them out.
void eraseMarkers(const cv::Mat& image, cv::Mat& ink) {
  cv::Mat g = image;
  if (g.channels() == 3) cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
  if (g.depth() == CV_16U) g.convertTo(g, CV_8U, 1.0 / 257.0);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(g, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
  for (const auto& q : corners) {
    const cv::Point2f c = (q[0] + q[1] + q[2] + q[3]) * 0.25f;
    std::vector<cv::Point> grown;
    for (const auto& pt : q) grown.emplace_back(c + (pt - c) * 1.25f);  // and its quiet zone
    cv::fillConvexPoly(ink, grown, cv::Scalar(0));
  }
}

}  // namespace

std::vector<cv::Rect> findStrokeRegions(const cv::Mat& image, const SplitParams& p, const cv::Mat& ignore) {
  if (image.empty()) throw std::invalid_argument("split: empty image");
  cv::Mat ink = inkMask(image, p.ink_fraction);
  if (!ignore.empty()) {
    if (ignore.size() != ink.size() || ignore.type() != CV_8UC1)
      throw std::invalid_argument("split: ignore mask must be CV_8UC1 of the image's size");
    ink.setTo(0, ignore);
  }
  eraseMarkers(image, ink);
  // Opening with a disc wider than grid lines and printed digits leaves only strokes.
  cv::Mat body;
  const int k = std::max(3, p.thin_px | 1);
  cv::morphologyEx(ink, body, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
  cv::Mat joined;
  if (p.merge_px > 0) {
    const int m = p.merge_px | 1;
    cv::dilate(body, joined, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(m, m)));
  } else {
    joined = body;
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(joined, labels, stats, centroids, 8, CV_32S);
  const cv::Rect bounds(0, 0, image.cols, image.rows);
  struct Piece {
    int label;
    cv::Rect box;
    double width;  // the stroke's width: twice the deepest ink pixel's distance to paper
  };
  std::vector<Piece> pieces;
  for (int i = 1; i < n; ++i) {
    // Area counted on the un-dilated body so merging does not promote specks.
    const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    const cv::Mat in_comp = (labels(box) == i) & body(box);
    if (cv::countNonZero(in_comp) < p.min_area_px) continue;
    // The table around the sheet: dark, touching the frame, bigger than any stroke.
    const bool touches = box.x == 0 || box.y == 0 || box.br().x == image.cols || box.br().y == image.rows;
    if (touches && (box.width > image.cols / 2 || box.height > image.rows / 2)) continue;
    cv::Mat padded, dist;
    cv::copyMakeBorder(in_comp, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::distanceTransform(padded, dist, cv::DIST_L2, 5);
    double deepest = 0;
    cv::minMaxLoc(dist, nullptr, &deepest);
    pieces.push_back({i, box, 2 * deepest});
  }
  // Grain and dry-brush gaps break a wide stroke (charcoal above all) into pieces farther apart
  // than merge_px; pieces closer than a fraction of the wider one's stroke width are one stroke,
  // while separate strokes on a sheet lie several widths apart.
  std::vector<std::size_t> root(pieces.size());
  for (std::size_t a = 0; a < root.size(); ++a) root[a] = a;
  auto find = [&](std::size_t a) {
    while (root[a] != a) a = root[a] = root[root[a]];
    return a;
  };
  for (std::size_t a = 0; a < pieces.size(); ++a) {
    const int reach = static_cast<int>(std::ceil(std::max<double>(p.merge_px, p.gap_width_fraction * pieces[a].width)));
    if (reach <= p.merge_px) continue;  // the dilation has already joined these
    const cv::Rect roi = (pieces[a].box - cv::Point(reach, reach) + cv::Size(2 * reach, 2 * reach)) & bounds;
    cv::Mat outside = labels(roi) != pieces[a].label, dist;
    cv::distanceTransform(outside, dist, cv::DIST_L2, 5);
    for (std::size_t b = 0; b < pieces.size(); ++b) {
      if (b == a || (pieces[b].box & roi).area() == 0) continue;
      const cv::Rect ov = pieces[b].box & roi;
      const cv::Mat of_b = labels(ov) == pieces[b].label;
      if (cv::countNonZero(of_b) == 0) continue;
      double nearest = 0;
      cv::minMaxLoc(dist(ov - roi.tl()), &nearest, nullptr, nullptr, nullptr, of_b);
      // Both pieces were dilated by merge_px / 2 each side, so gaps in `labels` look merge_px smaller.
      if (nearest <= reach - p.merge_px) root[find(b)] = find(a);
    }
  }
  std::map<std::size_t, cv::Rect> merged;
  for (std::size_t a = 0; a < pieces.size(); ++a) {
    auto [it, fresh] = merged.try_emplace(find(a), pieces[a].box);
    if (!fresh) it->second |= pieces[a].box;
  }
  std::vector<cv::Rect> rects;
  for (const auto& [r, box] : merged)
    rects.push_back((box - cv::Point(p.padding_px, p.padding_px) + cv::Size(2 * p.padding_px, 2 * p.padding_px)) & bounds);
  sortReadingOrder(rects);
  return rects;
}

std::vector<cv::Rect> findStrokeCells(const cv::Mat& rectified, const SheetLayout& L, double ppm, const SplitParams& p) {
  const cv::Mat ink = inkMask(rectified, p.ink_fraction);
  cv::Mat body;
  const int k = std::max(3, p.thin_px | 1);
  cv::morphologyEx(ink, body, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
  std::vector<cv::Rect> out;
  const cv::Rect bounds(0, 0, rectified.cols, rectified.rows);
  for (int i = 0; i < L.cells(); ++i) {
    const cv::Rect2d c = L.cell(i);
    // Inset by a millimetre so the cell's own grid lines never count as ink.
    const cv::Rect r = cv::Rect(cv::Point(static_cast<int>(std::lround((c.x + 1) * ppm)), static_cast<int>(std::lround((c.y + 1) * ppm))),
                                cv::Point(static_cast<int>(std::lround((c.x + c.width - 1) * ppm)),
                                          static_cast<int>(std::lround((c.y + c.height - 1) * ppm)))) &
                       bounds;
    if (r.area() == 0) continue;
    if (cv::countNonZero(body(r)) >= p.min_cell_coverage * r.area()) out.push_back(r);
  }
  return out;
}

SplitResult splitCapture(db::Library& lib, std::int64_t capture_id, db::Role role, const std::string& prefix,
                         const SplitParams& p, const SheetLayout& layout) {
  const db::Capture cap = lib.capture(capture_id, false);
  std::optional<db::Calibration> cal;
  if (cap.calibration_id) cal = lib.calibration(*cap.calibration_id);
  SplitResult res;
  if (p.mode == SplitParams::Mode::Grid) {
    if (!cal || !cal->homography || !cal->px_per_mm)
      throw std::runtime_error("capture " + std::to_string(capture_id) +
                               ": grid split needs a calibration with the sheet's markers (run `rb-capture calibrate --markers`)");
    const cv::Mat rect = calibratedCapture(lib, capture_id);
    cv::Matx33d H;
    for (int i = 0; i < 9; ++i) H.val[i] = (*cal->homography)[static_cast<std::size_t>(i)];
    const cv::Matx33d Hinv = H.inv();
    const cv::Rect bounds(0, 0, cap.width, cap.height);
    for (const cv::Rect& r : findStrokeCells(rect, layout, *cal->px_per_mm, p)) {
      // Back to capture pixels: regions are stored in the coordinates of the original photo.
      std::vector<cv::Point2f> c = {cv::Point2f(static_cast<float>(r.x), static_cast<float>(r.y)),
                                    cv::Point2f(static_cast<float>(r.br().x), static_cast<float>(r.y)),
                                    cv::Point2f(static_cast<float>(r.br().x), static_cast<float>(r.br().y)),
                                    cv::Point2f(static_cast<float>(r.x), static_cast<float>(r.br().y))};
      std::vector<cv::Point2f> back;
      cv::perspectiveTransform(c, back, cv::Matx33f(Hinv));
      res.regions.push_back(cv::boundingRect(back) & bounds);
    }
  } else {
    ApplyOptions o;
    o.rectify = false;  // regions stay in capture pixels
    const cv::Mat img = calibratedCapture(lib, capture_id, o);
    cv::Mat ignore;
    if (cal && cal->homography && cal->px_per_mm) {
      // Off the sheet is not ink: mask everything outside its outline (inset 2 mm).
      cv::Matx33d H;
      for (int i = 0; i < 9; ++i) H.val[i] = (*cal->homography)[static_cast<std::size_t>(i)];
      const float in = static_cast<float>(2 * *cal->px_per_mm);
      const float w = static_cast<float>(cal->rectified_size.width), h = static_cast<float>(cal->rectified_size.height);
      std::vector<cv::Point2f> sheet = {{in, in}, {w - in, in}, {w - in, h - in}, {in, h - in}}, back;
      cv::perspectiveTransform(sheet, back, cv::Matx33f(H.inv()));
      std::vector<cv::Point> poly(back.begin(), back.end());
      ignore = cv::Mat(img.size(), CV_8UC1, cv::Scalar(255));
      cv::fillConvexPoly(ignore, poly, cv::Scalar(0));
    }
    res.regions = findStrokeRegions(img, p, ignore);
  }
  // Names unique within the medium: skip numbers already taken by an earlier split.
  std::set<std::string> taken;
  for (const auto& e : lib.exemplars(cap.medium_id)) taken.insert(e.name);
  lib.transaction([&] {
    int n = 0;
    for (const cv::Rect& r : res.regions) {
      db::Exemplar e;
      e.medium_id = cap.medium_id;
      e.capture_id = capture_id;
      e.role = role;
      char num[16];
      do std::snprintf(num, sizeof num, "-%02d", ++n);
      while (taken.count(prefix + num));
      e.name = prefix + num;
      taken.insert(e.name);
      e.annotation.region = r;
      e.annotation.extra_json = nlohmann::json{{"split", {{"version", p.version},
                                                           {"mode", p.mode == SplitParams::Mode::Grid ? "grid" : "components"}}}}
                                    .dump();
      res.exemplar_ids.push_back(lib.addExemplar(e));
    }
  });
  return res;
}

}  // namespace realbrush::capture
