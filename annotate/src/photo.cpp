// Paper white, flat field, lightness, masks (§4.1 "isolate and white-balance the stroke").
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace realbrush::annotate {

namespace detail {

cv::Mat toBgr8(const cv::Mat& photo) {
  if (photo.empty()) throw ExtractError("photo is empty");
  cv::Mat m = photo;
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  else if (m.depth() != CV_8U) throw ExtractError("photo has an unsupported pixel depth");
  cv::Mat out;
  if (m.channels() == 1) cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  else if (m.channels() == 4) cv::cvtColor(m, out, cv::COLOR_BGRA2BGR);
  else if (m.channels() == 3) out = m;
  else throw ExtractError("photo has " + std::to_string(m.channels()) + " channels");
  return out;
}

cv::Rect regionIn(const cv::Mat& photo, const cv::Rect& region) {
  const cv::Rect r = region & cv::Rect(0, 0, photo.cols, photo.rows);
  if (r.width < 8 || r.height < 8)
    throw ExtractError("region " + std::to_string(region.x) + "," + std::to_string(region.y) + " " +
                       std::to_string(region.width) + "x" + std::to_string(region.height) +
                       " is empty or outside the photo");
  return r;
}

Levels lightnessLevels(const cv::Mat& L, const ExtractParams& p) {
  cv::Mat L8;
  L.convertTo(L8, CV_8U, 2.55);
  cv::Mat bin;
  const double t8 = cv::threshold(L8, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  // Medians of the two Otsu classes, from a histogram.
  int hist[256] = {0};
  for (int y = 0; y < L8.rows; ++y) {
    const uchar* r = L8.ptr<uchar>(y);
    for (int x = 0; x < L8.cols; ++x) ++hist[r[x]];
  }
  auto median = [&](int lo, int hi) {
    long total = 0;
    for (int i = lo; i <= hi; ++i) total += hist[i];
    long acc = 0;
    for (int i = lo; i <= hi; ++i) {
      acc += hist[i];
      if (2 * acc >= total) return i / 2.55;
    }
    return (lo + hi) / 2 / 2.55;
  };
  Levels lv;
  const int t = static_cast<int>(t8);
  lv.stroke = median(0, t);
  lv.paper = median(std::min(255, t + 1), 255);
  lv.threshold = lv.paper - p.mask_contrast_fraction * (lv.paper - lv.stroke);
  return lv;
}

cv::Mat selectStroke(const cv::Mat& raw, const runtime::Polyline& spine, const ExtractParams& p, const char* what) {
  cv::Mat m = toMask8(raw);
  cv::morphologyEx(m, m, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(m, labels, stats, cents, 8, CV_32S);
  if (n <= 1) throw ExtractError(std::string(what) + ": mask is empty");
  // Votes of the spine's points for the components they fall in.
  std::vector<int> votes(n, 0);
  const auto dense = spine.size() >= 2 ? runtime::resampleBySpacing(spine, 2.0) : spine;
  for (const auto& q : dense) {
    const int x = cvRound(q.x), y = cvRound(q.y);
    if (x >= 0 && y >= 0 && x < m.cols && y < m.rows && labels.at<int>(y, x) > 0) ++votes[labels.at<int>(y, x)];
  }
  int main = 0;
  for (int i = 1; i < n; ++i)
    if (votes[i] > votes[main] || (votes[i] == votes[main] && (main == 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(main, cv::CC_STAT_AREA))))
      main = i;
  cv::Mat sel = labels == main;
  // Dry-brush lanes and specks close to the body belong to it.
  if (p.join_distance > 0) {
    const int k = 2 * p.join_distance + 1;
    const cv::Mat ker = cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k});
    for (int it = 0; it < 3; ++it) {
      cv::Mat grown;
      cv::dilate(sel, grown, ker);
      cv::Mat add = m & grown;
      // Whole components that touch the grown body.
      std::vector<char> take(n, 0);
      for (int y = 0; y < m.rows; ++y) {
        const uchar* a = add.ptr<uchar>(y);
        const int* l = labels.ptr<int>(y);
        for (int x = 0; x < m.cols; ++x)
          if (a[x] && l[x] > 0) take[l[x]] = 1;
      }
      cv::Mat next = cv::Mat::zeros(m.size(), CV_8UC1);
      for (int y = 0; y < m.rows; ++y) {
        const int* l = labels.ptr<int>(y);
        uchar* o = next.ptr<uchar>(y);
        for (int x = 0; x < m.cols; ++x)
          if (l[x] > 0 && take[l[x]]) o[x] = 255;
      }
      if (cv::countNonZero(next != sel) == 0) break;
      sel = next;
    }
  }
  // A spine running through a second big component that did not join: the mask is split.
  if (!dense.empty()) {
    std::vector<char> in_sel(n, 0);
    for (int y = 0; y < m.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      const uchar* s = sel.ptr<uchar>(y);
      for (int x = 0; x < m.cols; ++x)
        if (s[x] && l[x] > 0) in_sel[l[x]] = 1;
    }
    const int need = std::max<int>(3, static_cast<int>(dense.size() / 5));
    for (int i = 1; i < n; ++i)
      if (!in_sel[i] && votes[i] >= need)
        throw ExtractError(std::string(what) + ": mask is split into separate parts along the spine");
  }
  if (cv::countNonZero(sel) < p.min_stroke_pixels)
    throw ExtractError(std::string(what) + ": stroke is too small to vectorize (" + std::to_string(cv::countNonZero(sel)) + " px)");
  return sel;
}

void checkNotCut(const cv::Mat& mask, const cv::Rect& area, cv::Size photo, const char* what) {
  const cv::Rect bb = cv::boundingRect(mask) + area.tl();
  if (bb.x <= 0 || bb.y <= 0 || bb.x + bb.width >= photo.width || bb.y + bb.height >= photo.height)
    throw ExtractError(std::string(what) + ": stroke is cut by the photo's edge");
}

StrokeGeometry vectorizeStroke(const cv::Mat& mask, const runtime::Polyline& spine, const ExtractParams& p, const char* what) {
  StrokeGeometry g;
  g.mask = mask;
  // The outline envelops dry-brush lanes and pores: ribs cast in the raw mask would stop at
  // every gap between lanes.
  cv::Mat closed;
  cv::morphologyEx(mask, closed, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  closed |= mask;
  try {
    g.vectorization = runtime::vectorize(spine, closed, p.vectorize);
  } catch (const runtime::GeometryError& e) {
    throw ExtractError(std::string(what) + ": " + e.what());
  }
  const int r = static_cast<int>(std::ceil(p.vectorize.outline_margin));
  if (r > 0) cv::dilate(closed, g.domain, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  else g.domain = closed;
  // One fit without the fold repair: where it does not fold it is what the repair would
  // return unchanged (the repair stops at once), and its folds are a quality figure. Only a
  // stroke that folds is fitted again with the repair (runtime::computeUV exposes no
  // repair of a given fit).
  runtime::UVParams unrepaired = p.uv;
  unrepaired.fold_repair_passes = 0;
  unrepaired.fold_release_passes = 0;
  cv::Mat raw = runtime::computeUV(g.vectorization, g.domain, unrepaired);
  const runtime::FoldReport folds = runtime::checkFolds(raw);
  const bool repairs = p.uv.fold_repair_passes > 0 || p.uv.fold_release_passes > 0;
  if (folds.folded_pixels > 0 && repairs) g.uv = runtime::computeUV(g.vectorization, g.domain, p.uv);
  else g.uv = raw, raw = cv::Mat();
  g.quality = assessStroke(mask, g.vectorization, g.uv, folds, raw, spine, p);
  return g;
}

runtime::Polyline shifted(const runtime::Polyline& p, cv::Point2f by) {
  runtime::Polyline out(p);
  for (auto& q : out) q += by;
  return out;
}

runtime::Polyline clipToSize(const runtime::Polyline& p, cv::Size size) {
  const cv::Rect2f box(0, 0, size.width - 1.0f, size.height - 1.0f);
  auto in = [&](cv::Point2f q) { return q.x >= box.x && q.y >= box.y && q.x <= box.x + box.width && q.y <= box.y + box.height; };
  const runtime::Polyline dense = p.size() >= 2 ? runtime::resampleBySpacing(p, 1.0) : p;
  runtime::Polyline best, cur;
  for (const auto& q : dense) {
    if (in(q)) {
      cur.push_back(q);
    } else {
      if (runtime::polylineLength(cur) > runtime::polylineLength(best)) best = cur;
      cur.clear();
    }
  }
  if (runtime::polylineLength(cur) > runtime::polylineLength(best)) best = cur;
  return best.size() >= 2 ? runtime::resampleBySpacing(best, 4.0) : best;
}

std::string rectJson(const cv::Rect& r) {
  return nlohmann::json{{"x", r.x}, {"y", r.y}, {"w", r.width}, {"h", r.height}}.dump();
}

cv::Mat toMask8(const cv::Mat& m) {
  cv::Mat out = m != 0;
  return out;
}

}  // namespace detail

double autoMaskThreshold(const cv::Mat& lightness, const ExtractParams& p) {
  return detail::lightnessLevels(lightness, p).threshold;
}

cv::Mat strokeMask(const cv::Mat& raw, const runtime::Polyline& spine, const ExtractParams& p) {
  return detail::bristleHull(raw, detail::selectStroke(raw, spine, p, "stroke"), p);
}

cv::Mat flatField(const cv::Mat& photo, const cv::Rect& area_in, const ExtractParams& p) {
  const cv::Mat bgr = detail::toBgr8(photo);
  const cv::Rect area = area_in & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (area.empty()) throw ExtractError("flat field: area outside the photo");
  cv::Mat img;
  bgr(area).convertTo(img, CV_32FC3, 1.0 / 255.0);
  // Large-scale background: brightest paper per grid cell (a max filter removes strokes
  // narrower than a few cells), smoothed, upsampled. Floored at a fraction of the global
  // white so a thick stroke filling several cells does not become "paper".
  const int cells = std::clamp(p.background_grid, 8, 256);
  const double scale = std::max(area.width, area.height) / double(cells);
  cv::Size small(std::max(1, cvRound(area.width / scale)), std::max(1, cvRound(area.height / scale)));
  cv::Mat s;
  cv::resize(img, s, small, 0, 0, cv::INTER_AREA);
  std::vector<cv::Mat> ch;
  cv::split(s, ch);
  cv::Vec3f white;
  for (int c = 0; c < 3; ++c) {
    cv::Mat flat = ch[c].reshape(1, 1).clone();
    cv::sort(flat, flat, cv::SORT_ASCENDING);
    const int idx = std::clamp(static_cast<int>(p.white_percentile * flat.cols), 0, flat.cols - 1);
    white[c] = std::max(flat.at<float>(0, idx), 1e-3f);
  }
  const int k = std::max(3, (cells / 6) | 1);
  cv::Mat bg;
  cv::dilate(s, bg, cv::getStructuringElement(cv::MORPH_RECT, {k, k}));
  cv::GaussianBlur(bg, bg, cv::Size(0, 0), k / 2.0);
  cv::resize(bg, bg, area.size(), 0, 0, cv::INTER_LINEAR);
  cv::Mat out(area.size(), CV_32FC3);
  for (int y = 0; y < out.rows; ++y) {
    const cv::Vec3f* a = img.ptr<cv::Vec3f>(y);
    const cv::Vec3f* b = bg.ptr<cv::Vec3f>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < out.cols; ++x)
      for (int c = 0; c < 3; ++c) {
        const float w = std::clamp(b[x][c], 0.8f * white[c], 1.2f * white[c]);
        o[x][c] = std::min(a[x][c] / w, 1.0f);
      }
  }
  return out;
}

cv::Mat lightnessOf(const cv::Mat& bgr01) {
  if (bgr01.type() != CV_32FC3) throw ExtractError("lightnessOf: want CV_32FC3");
  cv::Mat lab;
  cv::cvtColor(bgr01, lab, cv::COLOR_BGR2Lab);
  cv::Mat L;
  cv::extractChannel(lab, L, 0);
  return L;
}

}  // namespace realbrush::annotate
