// Splitting a sheet of many strokes into one masked region per stroke.
//
// Components mode, step by step (analyseSheet):
//  1. ink: darker than a fraction of the paper (light-on-dark photos inverted first; a cut-out's
//     alpha instead when it has one);
//  2. grid: long thin horizontal and vertical lines (morphological line extraction), the lattice
//     they form and its cells (the paper between the lines);
//  3. bodies: the ink that stays after an opening wider than lines, digits and handwriting;
//  4. pieces: connected ink (line pixels outside bodies removed, so no stroke is cut where it
//     crosses a line); a piece with a body is a stroke candidate, the others are loose marks;
//  5. grouping: candidates in one cell closer than a fraction of their stroke width are one
//     stroke (dry-brush fragments), loose marks join the nearest stroke of their cell within a
//     smaller reach (split bristle ends, specks);
//  6. what is not a stroke is left out with its reason: the photo's edge, outside the grid,
//     straight bars (scale bars, rules), filled squares (markers), marks small beside the strokes;
//  7. each stroke's mask: its pieces, closed across the gaps between bristle trails, holes filled,
//     detached pieces joined by the hull between them and the stroke, other strokes' ink taken out.
#include "realbrush/capture/split.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include <nlohmann/json.hpp>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/capture/calibration.hpp"
#include "realbrush/capture/import.hpp"

namespace realbrush::capture {

Polarity polarityFromString(const std::string& s) {
  if (s == "auto") return Polarity::Auto;
  if (s == "dark-on-light") return Polarity::DarkOnLight;
  if (s == "light-on-dark") return Polarity::LightOnDark;
  throw std::invalid_argument("polarity '" + s + "': expected auto, dark-on-light or light-on-dark");
}

std::string toString(Polarity p) {
  switch (p) {
    case Polarity::Auto: return "auto";
    case Polarity::DarkOnLight: return "dark-on-light";
    case Polarity::LightOnDark: return "light-on-dark";
  }
  return "auto";
}

namespace {

cv::Mat gray8(const cv::Mat& image) {
  cv::Mat g = image;
  if (g.channels() == 3) cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
  else if (g.channels() == 4) cv::cvtColor(g, g, cv::COLOR_BGRA2GRAY);
  if (g.depth() == CV_16U) g.convertTo(g, CV_8U, 1.0 / 257.0);
  else if (g.depth() == CV_32F) g.convertTo(g, CV_8U, 255.0);
  return g;
}

cv::Mat bgrOf(const cv::Mat& image) {
  cv::Mat b = image;
  if (b.depth() == CV_16U) b.convertTo(b, CV_8U, 1.0 / 257.0);
  else if (b.depth() == CV_32F) b.convertTo(b, CV_8U, 255.0);
  if (b.channels() == 1) cv::cvtColor(b, b, cv::COLOR_GRAY2BGR);
  else if (b.channels() == 4) cv::cvtColor(b, b, cv::COLOR_BGRA2BGR);
  return b;
}

int percentile(const cv::Mat& g8, double q) {
  int hist[256] = {};
  for (int y = 0; y < g8.rows; ++y) {
    const auto* row = g8.ptr<std::uint8_t>(y);
    for (int x = 0; x < g8.cols; ++x) ++hist[row[x]];
  }
  const auto target = static_cast<std::size_t>(q * static_cast<double>(g8.total()));
  std::size_t acc = 0;
  for (int v = 0; v < 256; ++v) {
    acc += static_cast<std::size_t>(hist[v]);
    if (acc >= target) return v;
  }
  return 255;
}

// Ink mask: darker than ink_fraction of the paper level (the 90th percentile of lightness),
// after evening out the light with a flat field fitted to the image's own paper, so that
// vignetted corners or a lamp's falloff are not taken for ink.
// Coloured paint as light as the paper's grey (yellow ochre) is ink too: any channel further
// from the paper's (the channels' 90th percentiles) than (1 - ink_fraction) of the paper level.
cv::Mat inkMask(const cv::Mat& image, double ink_fraction) {
  const cv::Mat flat = bgrOf(applyFlatField(image, flatFieldGain(image)));
  const cv::Mat g = gray8(flat);
  const int paper = percentile(g, 0.9);
  cv::Mat mask;
  cv::threshold(g, mask, ink_fraction * paper, 255, cv::THRESH_BINARY_INV);
  std::vector<cv::Mat> ch;
  cv::split(flat, ch);
  for (const cv::Mat& c : ch) {
    const int level = percentile(c, 0.9);
    cv::Mat off;
    cv::absdiff(c, cv::Scalar(level), off);
    mask |= off > (1 - ink_fraction) * paper;
  }
  return mask;
}

cv::Mat inverted(const cv::Mat& image) {
  cv::Mat b = bgrOf(image), out;
  cv::bitwise_not(b, out);
  return out;
}

void sortReadingOrder(std::vector<cv::Rect>& r, std::vector<std::size_t>* order = nullptr) {
  // Rows: rects whose vertical centres are within half the first one's height belong together.
  std::vector<std::size_t> idx(r.size());
  std::iota(idx.begin(), idx.end(), 0);
  auto cy = [&](std::size_t i) { return r[i].y + r[i].height / 2; };
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return cy(a) < cy(b); });
  std::size_t i = 0;
  while (i < idx.size()) {
    std::size_t j = i + 1;
    while (j < idx.size() && cy(idx[j]) - cy(idx[i]) < std::max(r[idx[i]].height, 1) / 2) ++j;
    std::sort(idx.begin() + static_cast<long>(i), idx.begin() + static_cast<long>(j),
              [&](std::size_t a, std::size_t b) { return r[a].x < r[b].x; });
    i = j;
  }
  std::vector<cv::Rect> out;
  for (auto k : idx) out.push_back(r[k]);
  r = out;
  if (order) *order = idx;
}

// Printed markers are ink-dark squares as big as strokes: find them and blank them out.
std::vector<cv::Rect> eraseMarkers(const cv::Mat& image, cv::Mat& ink) {
  const cv::Mat g = gray8(image);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(g, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
  std::vector<cv::Rect> boxes;
  for (const auto& q : corners) {
    const cv::Point2f c = (q[0] + q[1] + q[2] + q[3]) * 0.25f;
    std::vector<cv::Point> grown;
    for (const auto& pt : q) grown.emplace_back(c + (pt - c) * 1.25f);  // and its quiet zone
    cv::fillConvexPoly(ink, grown, cv::Scalar(0));
    boxes.push_back(cv::boundingRect(grown) & cv::Rect(0, 0, ink.cols, ink.rows));
  }
  return boxes;
}

cv::Mat ellipse(int d) {
  d = std::max(1, d) | 1;
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d));
}

cv::Rect grow(const cv::Rect& r, int by, const cv::Rect& bounds) {
  return cv::Rect(r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by) & bounds;
}

// Long thin lines of one direction: runs of ink at least `run` long (short enough for a line
// tilted by a degree or two to stay in one run) with what is thicker than `thick` across them
// (a stroke's interior) dropped; of those, the components at least `len` long and on average no
// thicker than `thick`.
cv::Mat thinLines(const cv::Mat& ink, bool horizontal, int run, int len, int thick) {
  cv::Mat runs, fat;
  const cv::Size along = horizontal ? cv::Size(run, 1) : cv::Size(1, run);
  const cv::Size across = horizontal ? cv::Size(1, thick) : cv::Size(thick, 1);
  cv::morphologyEx(ink, runs, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, along));
  cv::morphologyEx(runs, fat, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, across));
  cv::dilate(fat, fat, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  const cv::Mat thin = runs & ~fat;
  cv::Mat lab, st, ce;
  const int n = cv::connectedComponentsWithStats(thin, lab, st, ce, 8, CV_32S);
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(n), 0);
  for (int i = 1; i < n; ++i) {
    const int l = horizontal ? st.at<int>(i, cv::CC_STAT_WIDTH) : st.at<int>(i, cv::CC_STAT_HEIGHT);
    if (l >= len && st.at<int>(i, cv::CC_STAT_AREA) <= static_cast<double>(thick) * l) keep[static_cast<std::size_t>(i)] = 255;
  }
  cv::Mat out(ink.size(), CV_8UC1);
  for (int y = 0; y < ink.rows; ++y) {
    const int* l = lab.ptr<int>(y);
    auto* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < ink.cols; ++x) o[x] = keep[static_cast<std::size_t>(l[x])];
  }
  return out;
}

// Each line component drawn as its fitted straight segment, lengthened by `extend` at both
// ends: a line broken where a stroke crosses it closes again (the two halves overlap).
cv::Mat straightened(const cv::Mat& lines, bool horizontal, int extend) {
  cv::Mat lab, st, ce;
  const int n = cv::connectedComponentsWithStats(lines, lab, st, ce, 8, CV_32S);
  std::vector<std::vector<cv::Point>> pts(static_cast<std::size_t>(n));
  for (int y = 0; y < lab.rows; ++y) {
    const int* l = lab.ptr<int>(y);
    for (int x = 0; x < lab.cols; ++x)
      if (l[x]) pts[static_cast<std::size_t>(l[x])].emplace_back(x, y);
  }
  cv::Mat out(lines.size(), CV_8UC1, cv::Scalar(0));
  for (int i = 1; i < n; ++i) {
    const auto& p = pts[static_cast<std::size_t>(i)];
    cv::Vec4f f;
    cv::fitLine(p, f, cv::DIST_HUBER, 0, 0.01, 0.01);
    const cv::Point2f d(f[0], f[1]), o(f[2], f[3]);
    const int a0 = horizontal ? st.at<int>(i, cv::CC_STAT_LEFT) : st.at<int>(i, cv::CC_STAT_TOP);
    const int a1 = a0 + (horizontal ? st.at<int>(i, cv::CC_STAT_WIDTH) : st.at<int>(i, cv::CC_STAT_HEIGHT));
    auto at = [&](double t) {  // the point of the fitted line at x = t (horizontal) or y = t
      const double k = horizontal ? (t - o.x) / (std::abs(d.x) > 1e-6 ? d.x : 1e-6) : (t - o.y) / (std::abs(d.y) > 1e-6 ? d.y : 1e-6);
      return cv::Point(static_cast<int>(std::lround(o.x + k * d.x)), static_cast<int>(std::lround(o.y + k * d.y)));
    };
    const double thick = st.at<int>(i, cv::CC_STAT_AREA) / std::max(1.0, static_cast<double>(a1 - a0));
    cv::line(out, at(a0 - extend), at(a1 + extend), cv::Scalar(255), std::max(2, static_cast<int>(std::ceil(thick)) + 1));
  }
  return out;
}

// Line segments at least `min_len` long (horizontal: wide; vertical: tall).
int countSegments(const cv::Mat& lines, bool horizontal = true, int min_len = 0) {
  cv::Mat lab, st, ce;
  const int n = cv::connectedComponentsWithStats(lines, lab, st, ce, 8, CV_32S);
  int k = 0;
  for (int i = 1; i < n; ++i)
    if ((horizontal ? st.at<int>(i, cv::CC_STAT_WIDTH) : st.at<int>(i, cv::CC_STAT_HEIGHT)) >= min_len) ++k;
  return k;
}

// The grid: the largest lattice of long thin lines, and the paper between its lines.
// Thin dark lines, also the faint ones (a printed grid is lighter than ink, and thinner than a
// pixel at low resolutions): darker than the local paper (a closing wider than lines) by a
// fifth of the paper's level.
cv::Mat lineInk(const cv::Mat& gray, int thick) {
  cv::Mat bg, hat;
  cv::morphologyEx(gray, bg, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3 * thick, 3 * thick)));
  cv::subtract(bg, gray, hat);
  const int paper = percentile(gray, 0.9);
  return hat > 0.2 * paper;
}

std::optional<SheetGrid> findGrid(const cv::Mat& gray, double s) {
  const int side = std::min(gray.cols, gray.rows);
  const int thick0 = std::max(5, static_cast<int>(std::lround(0.004 * side)));
  const cv::Mat ink = lineInk(gray, thick0);
  const int len_h = std::max(40, ink.cols / 8), len_v = std::max(40, ink.rows / 8);
  const int run = std::max(15, static_cast<int>(std::lround(25 * s)));
  const int thick = thick0;
  const cv::Mat H = thinLines(ink, true, run, len_h, thick), V = thinLines(ink, false, run, len_v, thick);
  const int extend = static_cast<int>(0.1 * side);
  const cv::Mat lattice = straightened(H, true, extend) | straightened(V, false, extend);
  cv::Mat lab, stats, cent;
  const int n = cv::connectedComponentsWithStats(lattice, lab, stats, cent, 8, CV_32S);
  int best = 0;
  long best_area = 0;
  for (int i = 1; i < n; ++i) {
    const long a = static_cast<long>(stats.at<int>(i, cv::CC_STAT_WIDTH)) * stats.at<int>(i, cv::CC_STAT_HEIGHT);
    if (a > best_area) best_area = a, best = i;
  }
  if (best == 0 || best_area < 0.15 * static_cast<double>(ink.total())) return std::nullopt;
  SheetGrid g;
  cv::Mat in_lattice = lab == best;
  // The line pixels: thin dark ink along the fitted lines (also where a line was too broken,
  // beside a stroke, to be found on its own).
  cv::Mat near;
  cv::dilate(in_lattice, near, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
  g.lines = ((H | V) & in_lattice) | (ink & near);
  // The grid's box: its lines' extent (the lengthened ends stick out).
  g.box = cv::boundingRect((H | V) & in_lattice);
  g.horizontal = countSegments(H & in_lattice);
  g.vertical = countSegments(V & in_lattice);
  if (g.horizontal < 2 || g.vertical < 2) return std::nullopt;
  // A printed grid: at least two lines across most of its box each way (not the streaks of a
  // dry-brush stroke), on a photo big enough to hold cells.
  if (side < 300 || countSegments(H & in_lattice, true, g.box.width / 2) < 2 ||
      countSegments(V & in_lattice, false, g.box.height / 2) < 2)
    return std::nullopt;
  // Cells: the paper inside the grid's box between its lines.
  cv::Mat grown;
  cv::dilate(in_lattice, grown, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  cv::Mat free_paper(ink.size(), CV_8UC1, cv::Scalar(0));
  free_paper(g.box).setTo(255);
  free_paper.setTo(0, grown);
  cv::Mat clab, cstats, ccent;
  const int nc = cv::connectedComponentsWithStats(free_paper, clab, cstats, ccent, 4, CV_32S);
  std::vector<cv::Rect> boxes;
  std::vector<int> ids;
  for (int i = 1; i < nc; ++i) {
    if (cstats.at<int>(i, cv::CC_STAT_AREA) < 0.01 * g.box.area()) continue;  // slivers
    boxes.emplace_back(cstats.at<int>(i, cv::CC_STAT_LEFT), cstats.at<int>(i, cv::CC_STAT_TOP),
                       cstats.at<int>(i, cv::CC_STAT_WIDTH), cstats.at<int>(i, cv::CC_STAT_HEIGHT));
    ids.push_back(i);
  }
  if (boxes.size() < 2) return std::nullopt;
  std::vector<std::size_t> order;
  sortReadingOrder(boxes, &order);
  std::vector<int> remap(static_cast<std::size_t>(nc), 0);
  for (std::size_t k = 0; k < order.size(); ++k) remap[static_cast<std::size_t>(ids[order[k]])] = static_cast<int>(k) + 1;
  g.cells = boxes;
  g.lattice = in_lattice;
  g.cell_labels = cv::Mat(ink.size(), CV_32S, cv::Scalar(0));
  for (int y = 0; y < ink.rows; ++y) {
    const int* src = clab.ptr<int>(y);
    int* dst = g.cell_labels.ptr<int>(y);
    for (int x = 0; x < ink.cols; ++x) dst[x] = remap[static_cast<std::size_t>(src[x])];
  }
  return g;
}

struct Piece {
  cv::Rect box;
  int area = 0;       // ink px
  int body = 0;       // px that stay after the opening
  double width = 0;   // twice the deepest body pixel's distance to paper
  int cell = -1;
  bool candidate = false;
};

// Nearest distance from the pixels of label `b` to those of `a` (labels image), up to `reach`.
double gapBetween(const cv::Mat& labels, int a, const cv::Rect& abox, int b, const cv::Rect& bbox, int reach,
                  const cv::Rect& bounds) {
  const cv::Rect roi = grow(abox, reach + 1, bounds);
  const cv::Rect ov = bbox & roi;
  if (ov.area() == 0) return 1e9;
  const cv::Mat of_b = labels(ov) == b;
  if (cv::countNonZero(of_b) == 0) return 1e9;
  cv::Mat outside = labels(roi) != a, dist;
  cv::distanceTransform(outside, dist, cv::DIST_L2, 5);
  double nearest = 0;
  cv::minMaxLoc(dist(ov - roi.tl()), &nearest, nullptr, nullptr, nullptr, of_b);
  return nearest;
}

struct Group {
  std::vector<int> pieces;  // piece labels
  cv::Rect box;
  double width = 0;
  int area = 0, body = 0, cell = -1;
};


// Shape of a group's body: elongation and fill of its minimum-area rectangle, corners of its outline.
struct BodyShape {
  double elongation = 1, fill = 0;
  int corners = 0;
};

BodyShape bodyShape(const cv::Mat& body_roi) {
  BodyShape s;
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(body_roi.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  if (cs.empty()) return s;
  std::vector<cv::Point> all;
  for (auto& c : cs) all.insert(all.end(), c.begin(), c.end());
  const cv::RotatedRect rr = cv::minAreaRect(all);
  const double a = std::max(rr.size.width, rr.size.height), b = std::max(1.0f, std::min(rr.size.width, rr.size.height));
  s.elongation = a / b;
  s.fill = cv::countNonZero(body_roi) / std::max(1.0, static_cast<double>(rr.size.area()));
  const auto big = std::max_element(cs.begin(), cs.end(), [](auto& x, auto& y) { return cv::contourArea(x) < cv::contourArea(y); });
  std::vector<cv::Point> poly;
  cv::approxPolyDP(*big, poly, 0.03 * cv::arcLength(*big, true), true);
  s.corners = static_cast<int>(poly.size());
  return s;
}

void fillHoles(cv::Mat& m) {
  cv::Mat ff;
  cv::copyMakeBorder(m, ff, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::floodFill(ff, cv::Point(0, 0), cv::Scalar(128));
  cv::Mat holes = ff(cv::Rect(1, 1, m.cols, m.rows)) == 0;
  m.setTo(255, holes);
}

}  // namespace

Polarity detectPolarity(const cv::Mat& image) {
  if (image.empty()) return Polarity::DarkOnLight;
  const cv::Mat g = gray8(image);
  const int b = std::max(1, std::min(g.cols, g.rows) / 20);
  if (g.cols <= 2 * b || g.rows <= 2 * b) return percentile(g, 0.5) < 0.4 * 255 ? Polarity::LightOnDark : Polarity::DarkOnLight;
  std::vector<std::uint8_t> ring;
  for (int y = 0; y < g.rows; ++y) {
    const auto* row = g.ptr<std::uint8_t>(y);
    for (int x = 0; x < g.cols; ++x)
      if (y < b || y >= g.rows - b || x < b || x >= g.cols - b) ring.push_back(row[x]);
  }
  std::nth_element(ring.begin(), ring.begin() + static_cast<long>(ring.size() / 2), ring.end());
  if (ring[ring.size() / 2] >= 0.4 * 255) return Polarity::DarkOnLight;
  // A dark border: light paint on a dark ground, or a sheet of paper on a dark table. The
  // sheet is a quadrilateral that its bright part (with the strokes on it) fills; paint is not.
  cv::Mat bright, lab, st, ce;
  cv::threshold(g, bright, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  const int n = cv::connectedComponentsWithStats(bright, lab, st, ce, 8, CV_32S);
  int big = 0;
  for (int i = 1; i < n; ++i)
    if (!big || st.at<int>(i, cv::CC_STAT_AREA) > st.at<int>(big, cv::CC_STAT_AREA)) big = i;
  if (!big) return Polarity::LightOnDark;
  {
    // Printed markers: a capture sheet.
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(g, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
    if (!ids.empty()) return Polarity::DarkOnLight;
  }
  cv::Mat region = lab == big;
  const int lit = cv::countNonZero(region);
  fillHoles(region);
  const int filled = cv::countNonZero(region);
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(region.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  if (cs.empty()) return Polarity::LightOnDark;
  const auto& c = *std::max_element(cs.begin(), cs.end(), [](auto& a, auto& b) { return a.size() < b.size(); });
  std::vector<cv::Point> poly;
  cv::approxPolyDP(c, poly, 0.02 * cv::arcLength(c, true), true);
  const double fill = filled / std::max(1.0, static_cast<double>(cv::minAreaRect(c).size.area()));
  // Paper: mostly lit (not a lattice of light lines), four straight sides, filling its box.
  const bool sheet = poly.size() == 4 && fill >= 0.93 && lit >= 0.6 * filled && filled >= 0.3 * static_cast<double>(g.total());
  return sheet ? Polarity::DarkOnLight : Polarity::LightOnDark;
}

cv::Mat decodeAlpha(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 8) return {};
  const bool png = bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' && bytes[3] == 'G';
  const bool tiff = (bytes[0] == 'I' && bytes[1] == 'I') || (bytes[0] == 'M' && bytes[1] == 'M');
  if (!png && !tiff) return {};
  cv::Mat img;
  try {
    img = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::uint8_t*>(bytes.data())),
                       cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    return {};
  }
  if (img.empty() || (img.channels() != 4 && img.channels() != 2)) return {};
  std::vector<cv::Mat> ch;
  cv::split(img, ch);
  cv::Mat a = ch.back();
  if (a.depth() == CV_16U) a.convertTo(a, CV_8U, 1.0 / 257.0);
  double lo = 255;
  cv::minMaxLoc(a, &lo, nullptr);
  if (lo >= 250) return {};  // all opaque: no cut-out
  return a;
}

SheetAnalysis analyseSheet(const cv::Mat& image_in, const SplitParams& p, const cv::Mat& ignore, const cv::Mat& alpha) {
  if (image_in.empty()) throw std::invalid_argument("split: empty image");
  SheetAnalysis out;
  out.scale = std::max(1.0, std::min(image_in.cols, image_in.rows) / static_cast<double>(std::max(1, p.reference_side_px)));
  const double s = out.scale;
  const int thin = std::max(3, static_cast<int>(std::lround(p.thin_px * s)));
  const int min_area = static_cast<int>(std::lround(p.min_area_px * s * s));
  const int merge = std::max(1, static_cast<int>(std::lround(p.merge_px * s)));
  const int pad = static_cast<int>(std::lround(p.padding_px * s));
  const cv::Rect bounds(0, 0, image_in.cols, image_in.rows);

  cv::Mat ink;
  out.polarity = p.polarity == Polarity::Auto ? detectPolarity(image_in) : p.polarity;
  const cv::Mat image = out.polarity == Polarity::LightOnDark ? inverted(image_in) : image_in;
  if (!alpha.empty()) {
    if (alpha.size() != image.size() || alpha.type() != CV_8UC1)
      throw std::invalid_argument("split: alpha must be CV_8UC1 of the image's size");
    ink = alpha > 127;
    out.alpha_mask = true;
  } else {
    ink = inkMask(image, p.ink_fraction);
  }
  if (!ignore.empty()) {
    if (ignore.size() != ink.size() || ignore.type() != CV_8UC1)
      throw std::invalid_argument("split: ignore mask must be CV_8UC1 of the image's size");
    ink.setTo(0, ignore);
  }
  for (const cv::Rect& m : eraseMarkers(image, ink)) out.left_out.push_back({m, "ArUco marker"});

  // Thin marks (lines, digits, handwriting) do not survive an opening wider than they are.
  cv::Mat body;
  cv::morphologyEx(ink, body, cv::MORPH_OPEN, ellipse(thin));
  if (p.find_grid && !out.alpha_mask) out.grid = findGrid(gray8(applyFlatField(image, flatFieldGain(image))), s);
  cv::Mat pieces_ink = ink.clone();
  if (out.grid) {
    // Line pixels go, except inside a stroke's body: a stroke crossing a line stays whole.
    cv::Mat keep, lines;
    cv::dilate(body, keep, ellipse(3));
    cv::dilate(out.grid->lines, lines, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    const cv::Mat removed = lines & ~keep;
    pieces_ink.setTo(0, removed);
    // A stroke's thin (dry) part crossing a line: ink on both sides of the line at the same
    // place. Those line pixels are the stroke's, and it stays one piece.
    const int d = std::max(4, static_cast<int>(std::lround(0.004 * std::min(image.cols, image.rows)))) + 2;
    cv::Mat up, down, left, right;
    cv::dilate(pieces_ink, down, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(1, d), cv::Point(0, d - 1)));
    cv::dilate(pieces_ink, up, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(1, d), cv::Point(0, 0)));
    cv::dilate(pieces_ink, right, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(d, 1), cv::Point(d - 1, 0)));
    cv::dilate(pieces_ink, left, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(d, 1), cv::Point(0, 0)));
    const cv::Mat crossing = removed & ((up & down) | (left & right));
    pieces_ink |= crossing;
    out.grid->lines &= ~keep;
    out.grid->lines &= ~crossing;
  }

  cv::Mat labels, stats, cent;
  const int n = cv::connectedComponentsWithStats(pieces_ink, labels, stats, cent, 8, CV_32S);
  std::vector<Piece> P(static_cast<std::size_t>(n));
  for (int i = 1; i < n; ++i) {
    P[i].box = cv::Rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                        stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    P[i].area = stats.at<int>(i, cv::CC_STAT_AREA);
  }
  // Body pixels and cells per piece, in one pass.
  {
    std::vector<std::unordered_map<int, int>> cells(static_cast<std::size_t>(n));
    for (int y = 0; y < labels.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      const auto* b = body.ptr<std::uint8_t>(y);
      const int* c = out.grid ? out.grid->cell_labels.ptr<int>(y) : nullptr;
      for (int x = 0; x < labels.cols; ++x) {
        if (!l[x]) continue;
        if (b[x]) ++P[static_cast<std::size_t>(l[x])].body;
        if (c && c[x]) ++cells[static_cast<std::size_t>(l[x])][c[x]];
      }
    }
    for (int i = 1; i < n; ++i) {
      int best = 0;
      for (auto [c, k] : cells[static_cast<std::size_t>(i)])
        if (k > best) best = k, P[i].cell = c - 1;
    }
  }
  for (int i = 1; i < n; ++i) {
    if (P[i].body < min_area) continue;
    P[i].candidate = true;
    cv::Mat b = (labels(P[i].box) == i) & body(P[i].box), padded, dist;
    cv::copyMakeBorder(b, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::distanceTransform(padded, dist, cv::DIST_L2, 5);
    double deepest = 0;
    cv::minMaxLoc(dist, nullptr, &deepest);
    P[i].width = 2 * deepest;
  }

  // Chains: pieces of one cell within merge_px of each other (a dry trail's fragments) are one
  // cluster; the grid's lines cut the chains between cells.
  std::vector<int> clus(static_cast<std::size_t>(n), 0);
  {
    cv::Mat joined, clab;
    cv::dilate(pieces_ink, joined, ellipse(merge));
    if (out.grid) {
      cv::Mat keep, cut;
      cv::dilate(body, keep, ellipse(3));
      cv::dilate(out.grid->lattice, cut, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
      joined.setTo(0, cut & ~keep);
      joined |= pieces_ink;
    }
    cv::connectedComponents(joined, clab, 8, CV_32S);
    for (int y = 0; y < labels.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      const int* c = clab.ptr<int>(y);
      for (int x = 0; x < labels.cols; ++x)
        if (l[x] && !clus[static_cast<std::size_t>(l[x])]) clus[static_cast<std::size_t>(l[x])] = c[x];
    }
  }
  // Candidates of one cluster, or of one cell closer than a fraction of the wider one's width,
  // are one stroke.
  std::vector<int> cand;
  for (int i = 1; i < n; ++i)
    if (P[i].candidate) cand.push_back(i);
  std::vector<int> root(static_cast<std::size_t>(n));
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int a) {
    while (root[a] != a) a = root[a] = root[root[a]];
    return a;
  };
  {
    // A chain joins candidates of one cell only (a stroke's tip near the next cell's stroke
    // across a line does not make them one).
    std::map<std::pair<int, int>, int> first_of;
    for (int a : cand) {
      auto [it, fresh] = first_of.try_emplace({clus[static_cast<std::size_t>(a)], P[a].cell}, a);
      if (!fresh) root[find(a)] = find(it->second);
    }
  }
  for (std::size_t ia = 0; ia < cand.size(); ++ia)
    for (std::size_t ib = ia + 1; ib < cand.size(); ++ib) {
      const int a = cand[ia], b = cand[ib];
      if (out.grid && P[a].cell != P[b].cell) continue;
      // The table around a sheet is as "wide" as a stroke's reach is long: it joins nothing.
      auto table = [&](int i) {
        const cv::Rect& r = P[i].box;
        return (r.x <= 0 || r.y <= 0 || r.br().x >= image.cols || r.br().y >= image.rows) &&
               (r.width > image.cols / 2 || r.height > image.rows / 2);
      };
      if (table(a) || table(b)) continue;
      const int reach = static_cast<int>(std::ceil(std::max<double>(merge, p.gap_width_fraction * std::max(P[a].width, P[b].width))));
      if ((grow(P[a].box, reach, bounds) & P[b].box).area() == 0) continue;
      if (gapBetween(labels, a, P[a].box, b, P[b].box, reach, bounds) <= reach) root[find(b)] = find(a);
    }
  std::map<int, Group> groups;
  for (int a : cand) {
    Group& g = groups[find(a)];
    if (g.pieces.empty()) g.box = P[a].box, g.cell = P[a].cell;
    g.pieces.push_back(a);
    g.box |= P[a].box;
    g.width = std::max(g.width, P[a].width);
    g.area += P[a].area;
    g.body += P[a].body;
  }

  // Which groups are strokes.
  std::vector<Group*> strokes;
  std::vector<char> small(static_cast<std::size_t>(n), 0);
  for (auto& [r, g] : groups) {
    std::string why;
    const bool touches = g.box.x <= 0 || g.box.y <= 0 || g.box.br().x >= image.cols || g.box.br().y >= image.rows;
    cv::Mat gb(g.box.size(), CV_8UC1, cv::Scalar(0));
    for (int a : g.pieces) gb |= (labels(g.box) == a) & body(g.box);
    const BodyShape sh = bodyShape(gb);
    const cv::Point c(g.box.x + g.box.width / 2, g.box.y + g.box.height / 2);
    // The sheet's edge or the table: big, or a band along the frame. A stroke whose tip
    // reaches the frame is still a stroke (said, extraction decides).
    const bool band = (g.box.x <= 0 || g.box.br().x >= image.cols) ? g.box.height > 4 * g.box.width
                                                                     : g.box.width > 4 * g.box.height;
    const bool frame = (g.box.width > image.cols / 2 || g.box.height > image.rows / 2) && g.area < 0.5 * g.box.area();
    if (touches && (frame || band))
      why = "touches the photo's edge (sheet edge or table)";
    else if (out.grid && (g.cell < 0 || !out.grid->box.contains(c)))
      why = "outside the grid (scale bar, label or notes)";
    else if (sh.elongation >= 20 && sh.fill >= 0.85)
      why = "a straight bar (scale bar or ruled line)";
    else if (sh.corners == 4 && sh.fill >= 0.9 && sh.elongation <= 1.5)
      why = "a filled square (marker)";
    if (!why.empty()) out.left_out.push_back({g.box, why});
    else strokes.push_back(&g);
  }
  if (!strokes.empty()) {
    std::vector<int> areas;
    for (auto* g : strokes) areas.push_back(g->area);
    std::nth_element(areas.begin(), areas.begin() + static_cast<long>(areas.size() / 2), areas.end());
    const double median = areas[areas.size() / 2];
    std::vector<Group*> kept;
    for (auto* g : strokes) {
      // Small beside the others: a speck or a number, or a detached part of a stroke nearby.
      if (g->area < p.min_relative_area * median)
        for (int a : g->pieces) small[static_cast<std::size_t>(a)] = 1;
      else
        kept.push_back(g);
    }
    strokes = kept;
  }

  // Loose marks join the nearest stroke of their cell within its speck reach.
  std::vector<int> owner(static_cast<std::size_t>(n), -1);
  for (std::size_t k = 0; k < strokes.size(); ++k)
    for (int a : strokes[k]->pieces) owner[static_cast<std::size_t>(a)] = static_cast<int>(k);
  std::vector<std::vector<int>> members(strokes.size());
  for (std::size_t k = 0; k < strokes.size(); ++k) members[k] = strokes[k]->pieces;
  {
    std::unordered_map<int, int> stroke_of_cluster;
    for (std::size_t k = 0; k < strokes.size(); ++k)
      for (int a : strokes[k]->pieces) {
        // A chain reaching two strokes gives its loose pieces to neither: distance decides.
        auto [it, fresh] = stroke_of_cluster.try_emplace(clus[static_cast<std::size_t>(a)], static_cast<int>(k));
        if (!fresh && it->second != static_cast<int>(k)) it->second = -1;
      }
    for (int i = 1; i < n; ++i) {
      if (owner[static_cast<std::size_t>(i)] >= 0 || (P[i].candidate && !small[static_cast<std::size_t>(i)])) continue;
      const auto it = stroke_of_cluster.find(clus[static_cast<std::size_t>(i)]);
      if (it == stroke_of_cluster.end() || it->second < 0) continue;
      members[static_cast<std::size_t>(it->second)].push_back(i);
      owner[static_cast<std::size_t>(i)] = it->second;
    }
  }
  std::vector<double> best_gap(static_cast<std::size_t>(n), 1e9);
  std::vector<int> best_owner(static_cast<std::size_t>(n), -1);
  cv::Mat stroke_labels(image.size(), CV_32S, cv::Scalar(0));
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    int* o = stroke_labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x)
      if (l[x] && owner[static_cast<std::size_t>(l[x])] >= 0) o[x] = owner[static_cast<std::size_t>(l[x])] + 1;
  }
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const Group& g = *strokes[k];
    const int reach = static_cast<int>(std::ceil(std::max<double>(merge, p.speck_width_fraction * g.width)));
    const cv::Rect roi = grow(g.box, reach + 1, bounds);
    cv::Mat outside = stroke_labels(roi) != static_cast<int>(k) + 1, dist;
    cv::distanceTransform(outside, dist, cv::DIST_L2, 5);
    for (int i = 1; i < n; ++i) {
      if (owner[static_cast<std::size_t>(i)] >= 0 || (P[i].candidate && !small[static_cast<std::size_t>(i)])) continue;
      // Across a grid line only what lies just beyond it (a tip over the line).
      const bool other_cell = out.grid && P[i].cell != g.cell;
      const cv::Rect ov = P[i].box & roi;
      if (ov.area() == 0) continue;
      const cv::Mat of_i = labels(ov) == i;
      if (cv::countNonZero(of_i) == 0) continue;
      double nearest = 0;
      cv::minMaxLoc(dist(ov - roi.tl()), &nearest, nullptr, nullptr, nullptr, of_i);
      if (nearest <= (other_cell ? std::min(reach, 2 * merge) : reach) && nearest < best_gap[static_cast<std::size_t>(i)])
        best_gap[static_cast<std::size_t>(i)] = nearest, best_owner[static_cast<std::size_t>(i)] = static_cast<int>(k);
    }
  }
  cv::Mat loose(image.size(), CV_8UC1, cv::Scalar(0));
  for (int i = 1; i < n; ++i) {
    if (owner[static_cast<std::size_t>(i)] >= 0) continue;
    if (best_owner[static_cast<std::size_t>(i)] >= 0) {
      members[static_cast<std::size_t>(best_owner[static_cast<std::size_t>(i)])].push_back(i);
      owner[static_cast<std::size_t>(i)] = best_owner[static_cast<std::size_t>(i)];
    } else if (!P[i].candidate || small[static_cast<std::size_t>(i)]) {
      loose(P[i].box).setTo(255, labels(P[i].box) == i);
    }
  }
  // Loose marks left out, gathered into marks (a number's digits, a word) for the report.
  {
    cv::Mat joined, lab, st, ce;
    cv::dilate(loose, joined, ellipse(2 * merge + 1));
    const int m = cv::connectedComponentsWithStats(joined, lab, st, ce, 8, CV_32S);
    for (int i = 1; i < m; ++i) {
      const cv::Rect b(st.at<int>(i, cv::CC_STAT_LEFT), st.at<int>(i, cv::CC_STAT_TOP), st.at<int>(i, cv::CC_STAT_WIDTH),
                       st.at<int>(i, cv::CC_STAT_HEIGHT));
      const cv::Rect tight = cv::boundingRect(loose(b) & (lab(b) == i)) + b.tl();
      const int px = cv::countNonZero(loose(b) & (lab(b) == i));
      if (px < min_area / 4 && std::max(tight.width, tight.height) < 3 * thin) {
        ++out.specks;
        continue;
      }
      const cv::Point c(tight.x + tight.width / 2, tight.y + tight.height / 2);
      std::string why = cv::countNonZero(body(b) & loose(b) & (lab(b) == i)) >= min_area
                            ? "small beside the other strokes (speck, number or mark)"
                            : "thin mark (printed number, handwriting or line)";
      if (out.grid && !out.grid->box.contains(c)) why = "outside the grid (label, notes)";
      out.left_out.push_back({tight, why});
    }
  }

  // Masks.
  cv::Mat taken(image.size(), CV_32S, cv::Scalar(0));  // 1 + stroke index on its own ink
  for (std::size_t k = 0; k < strokes.size(); ++k)
    for (int a : members[k]) taken(P[a].box).setTo(static_cast<int>(k) + 1, labels(P[a].box) == a);
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const Group& g = *strokes[k];
    cv::Rect box;
    int px = 0;
    for (int a : members[k]) box = box.area() ? (box | P[a].box) : P[a].box, px += P[a].area;
    const int close_d = std::max(3, static_cast<int>(std::lround(0.15 * g.width)));
    const cv::Rect roi = grow(box, close_d + pad + 2, bounds);
    const cv::Mat own = taken(roi) == static_cast<int>(k) + 1;
    cv::Mat m;
    {
      // Paper beyond the photo's edge: a closing must not fill the corners against the frame.
      cv::Mat padded;
      cv::copyMakeBorder(own, padded, close_d, close_d, close_d, close_d, cv::BORDER_CONSTANT, cv::Scalar(0));
      cv::morphologyEx(padded, padded, cv::MORPH_CLOSE, ellipse(close_d), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
                       cv::Scalar(0));
      m = padded(cv::Rect(close_d, close_d, own.cols, own.rows)).clone();
    }
    m |= own;
    // Pieces the closing did not reach: the hull between each and the stroke's main part.
    for (int pass = 0; pass < 2; ++pass) {
      cv::Mat lab, st, ce;
      const int nc = cv::connectedComponentsWithStats(m, lab, st, ce, 8, CV_32S);
      if (nc <= 2) break;
      int main = 1;
      for (int i = 2; i < nc; ++i)
        if (st.at<int>(i, cv::CC_STAT_AREA) > st.at<int>(main, cv::CC_STAT_AREA)) main = i;
      cv::Mat not_main = lab != main, dist, dlab;
      cv::distanceTransform(not_main, dist, dlab, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
      // Nearest point of the main part for each label: scan the main part's pixels once.
      std::unordered_map<int, cv::Point> nearest_of;
      for (int y = 0; y < lab.rows; ++y)
        for (int x = 0; x < lab.cols; ++x)
          if (lab.at<int>(y, x) == main) nearest_of[dlab.at<int>(y, x)] = cv::Point(x, y);
      for (int i = 1; i < nc; ++i) {
        if (i == main) continue;
        std::vector<cv::Point> pts;
        float dmin = 1e9f;
        cv::Point close_pt;
        const cv::Rect b(st.at<int>(i, cv::CC_STAT_LEFT), st.at<int>(i, cv::CC_STAT_TOP), st.at<int>(i, cv::CC_STAT_WIDTH),
                         st.at<int>(i, cv::CC_STAT_HEIGHT));
        for (int y = b.y; y < b.br().y; ++y)
          for (int x = b.x; x < b.br().x; ++x)
            if (lab.at<int>(y, x) == i) {
              pts.emplace_back(x, y);
              if (dist.at<float>(y, x) < dmin) dmin = dist.at<float>(y, x), close_pt = nearest_of[dlab.at<int>(y, x)];
            }
        if (pts.empty()) continue;
        // The main part's neighbourhood of the nearest point widens the bridge to the piece's size.
        const int r = std::clamp(std::min(b.width, b.height) / 2, 2, std::max(2, close_d));
        for (int t = 0; t < 8; ++t) {
          const double ang = t * CV_PI / 4;
          pts.emplace_back(close_pt.x + static_cast<int>(r * std::cos(ang)), close_pt.y + static_cast<int>(r * std::sin(ang)));
        }
        std::vector<cv::Point> hull;
        cv::convexHull(pts, hull);
        cv::fillConvexPoly(m, hull, cv::Scalar(255));
      }
    }
    fillHoles(m);
    // Another stroke's ink (and a margin round it) is never in this mask.
    cv::Mat others = (taken(roi) != static_cast<int>(k) + 1) & (taken(roi) != 0), margin;
    cv::dilate(others, margin, ellipse(2 * std::max(1, static_cast<int>(std::lround(2 * s))) + 1));
    m.setTo(0, margin & ~own);
    {
      // Keep the parts that hold this stroke's ink.
      cv::Mat lab;
      const int nc = cv::connectedComponents(m, lab, 8, CV_32S);
      std::vector<char> keep(static_cast<std::size_t>(nc), 0);
      for (int y = 0; y < m.rows; ++y)
        for (int x = 0; x < m.cols; ++x)
          if (own.at<std::uint8_t>(y, x)) keep[static_cast<std::size_t>(lab.at<int>(y, x))] = 1;
      for (int y = 0; y < m.rows; ++y)
        for (int x = 0; x < m.cols; ++x)
          if (!keep[static_cast<std::size_t>(lab.at<int>(y, x))]) m.at<std::uint8_t>(y, x) = 0;
    }
    if (cv::countNonZero(m) == 0) continue;
    const cv::Rect mb = cv::boundingRect(m) + roi.tl();
    FoundStroke f;
    f.region = grow(mb, pad, bounds) & roi;
    f.mask = m(cv::Rect(f.region.tl() - roi.tl(), f.region.size())).clone();
    f.cell = g.cell;
    f.pieces = static_cast<int>(members[k].size());
    f.ink_px = px;
    f.at_edge = mb.x <= 0 || mb.y <= 0 || mb.br().x >= image.cols || mb.br().y >= image.rows;
    out.strokes.push_back(std::move(f));
  }
  // Reading order: by cell with a grid (a cell's strokes left to right), else by rows.
  if (out.grid) {
    std::stable_sort(out.strokes.begin(), out.strokes.end(), [](const FoundStroke& a, const FoundStroke& b) {
      return a.cell != b.cell ? a.cell < b.cell : a.region.x < b.region.x;
    });
  } else {
    std::vector<cv::Rect> rs;
    for (auto& f : out.strokes) rs.push_back(f.region);
    std::vector<std::size_t> order;
    sortReadingOrder(rs, &order);
    std::vector<FoundStroke> sorted;
    for (auto k : order) sorted.push_back(std::move(out.strokes[k]));
    out.strokes = std::move(sorted);
  }
  return out;
}

std::vector<cv::Rect> findStrokeRegions(const cv::Mat& image, const SplitParams& p, const cv::Mat& ignore) {
  std::vector<cv::Rect> r;
  for (const auto& f : analyseSheet(image, p, ignore).strokes) r.push_back(f.region);
  return r;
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

cv::Mat drawSplitOverview(const cv::Mat& image, const SheetAnalysis& a, const std::vector<std::string>& names, int max_side) {
  const cv::Mat src = bgrOf(image);
  const double f = std::min(1.0, max_side / static_cast<double>(std::max(src.cols, src.rows)));
  cv::Mat view;
  cv::resize(src, view, cv::Size(), f, f, cv::INTER_AREA);
  // Washed out, so the marks stand out.
  view = view * 0.6 + cv::Scalar::all(100);
  auto P = [&](cv::Point q) { return cv::Point(static_cast<int>(q.x * f), static_cast<int>(q.y * f)); };
  auto text = [&](const std::string& t, cv::Point at, const cv::Scalar& colour, double size) {
    cv::putText(view, t, at, cv::FONT_HERSHEY_SIMPLEX, size, cv::Scalar::all(255), 4, cv::LINE_AA);
    cv::putText(view, t, at, cv::FONT_HERSHEY_SIMPLEX, size, colour, 1, cv::LINE_AA);
  };
  if (a.grid) {
    cv::Mat l;
    cv::resize(a.grid->lines, l, view.size(), 0, 0, cv::INTER_AREA);
    view.setTo(cv::Scalar(220, 120, 0), l > 0);
  }
  const cv::Scalar red(30, 30, 220), green(40, 150, 0);
  for (const auto& o : a.left_out) {
    cv::rectangle(view, cv::Rect(P(o.box.tl()), P(o.box.br())), red, 1);
    std::string t = o.reason.substr(0, o.reason.find(" ("));
    text(t, P(o.box.tl()) + cv::Point(0, -3), red, 0.4);
  }
  for (std::size_t k = 0; k < a.strokes.size(); ++k) {
    const auto& s = a.strokes[k];
    std::vector<std::vector<cv::Point>> cs;
    cv::findContours(s.mask.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, s.region.tl());
    for (auto& c : cs)
      for (auto& q : c) q = P(q);
    cv::drawContours(view, cs, -1, green, 2, cv::LINE_AA);
    const std::string name = k < names.size() ? names[k] : std::to_string(k + 1);
    text(name, P(s.region.tl()) + cv::Point(2, 14), green, 0.5);
  }
  std::ostringstream legend;
  legend << a.strokes.size() << " taken (green: mask outline, name), " << a.left_out.size() << " left out (red: reason)";
  if (a.grid) legend << ", grid of " << a.grid->cells.size() << " cells (blue)";
  if (a.specks) legend << ", " << a.specks << " specks";
  cv::Mat bar(28, view.cols, CV_8UC3, cv::Scalar::all(255));
  cv::putText(bar, legend.str(), cv::Point(6, 19), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar::all(0), 1, cv::LINE_AA);
  cv::vconcat(bar, view, view);
  return view;
}

SplitResult splitCapture(db::Library& lib, std::int64_t capture_id, db::Role role, const std::string& prefix,
                         const SplitParams& p_in, const SheetLayout& layout) {
  const db::Capture cap = lib.capture(capture_id, p_in.mode == SplitParams::Mode::Components);
  std::optional<db::Calibration> cal;
  if (cap.calibration_id) cal = lib.calibration(*cap.calibration_id);
  SplitResult res;
  SplitParams p = p_in;
  std::vector<cv::Mat> masks;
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
      masks.emplace_back();
    }
  } else {
    if (p.polarity == Polarity::Auto) {
      // Declared or detected at import.
      try {
        const auto meta = nlohmann::json::parse(cap.metadata_json);
        if (meta.contains("polarity") && meta["polarity"].is_string()) p.polarity = polarityFromString(meta["polarity"]);
      } catch (const std::exception&) {
      }
    }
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
    cv::Mat alpha = decodeAlpha(cap.bytes);
    if (!alpha.empty() && alpha.size() != img.size()) alpha.release();  // EXIF-rotated: not a cut-out PNG
    res.analysis = analyseSheet(img, p, ignore, alpha);
    for (const auto& f : res.analysis.strokes) {
      res.regions.push_back(f.region);
      masks.push_back(f.mask);
    }
  }
  // Names unique within the medium: skip numbers already taken by an earlier split.
  std::set<std::string> taken;
  for (const auto& e : lib.exemplars(cap.medium_id)) taken.insert(e.name);
  lib.transaction([&] {
    int n = 0;
    for (std::size_t i = 0; i < res.regions.size(); ++i) {
      db::Exemplar e;
      e.medium_id = cap.medium_id;
      e.capture_id = capture_id;
      e.role = role;
      char num[16];
      do std::snprintf(num, sizeof num, "-%02d", ++n);
      while (taken.count(prefix + num));
      e.name = prefix + num;
      taken.insert(e.name);
      e.annotation.region = res.regions[i];
      e.annotation.mask = masks[i];
      nlohmann::json split = {{"version", p.version}, {"mode", p.mode == SplitParams::Mode::Grid ? "grid" : "components"}};
      if (p.mode == SplitParams::Mode::Components) {
        const auto& f = res.analysis.strokes[i];
        split["pieces"] = f.pieces;
        if (f.cell >= 0) split["cell"] = f.cell + 1;
        split["polarity"] = toString(res.analysis.polarity);
        if (res.analysis.alpha_mask) split["mask_from"] = "alpha";
      }
      e.annotation.extra_json = nlohmann::json{{"split", split}}.dump();
      res.names.push_back(e.name);
      res.exemplar_ids.push_back(lib.addExemplar(e));
    }
  });
  return res;
}

}  // namespace realbrush::capture
