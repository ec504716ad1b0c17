// Paper white, flat field, lightness, masks (§4.1 "isolate and white-balance the stroke").
#include <algorithm>
#include <cmath>
#include <deque>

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

cv::Mat withTrails(cv::Mat& raw, const cv::Mat& sel, const cv::Mat& faint, const cv::Mat& others, cv::Point2f dir) {
  if (faint.empty() || cv::countNonZero(sel) == 0) return sel;
  if (faint.size() != raw.size()) throw ExtractError("faint paint mask is not the photo area's size");
  // Other marks: pieces of the raw paint apart from the stroke (not touching it: a lane's
  // thin core that the selection opened away is the stroke's), bigger than a speck.
  cv::Mat ol, os, oc;
  const int on = cv::connectedComponentsWithStats(others.empty() ? cv::Mat(raw & ~sel) : cv::Mat((others != 0) & ~sel), ol,
                                                  os, oc, 8, CV_32S);
  cv::Mat touch;
  cv::dilate(sel, touch, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  std::vector<char> apart(static_cast<size_t>(on), 1);
  for (int y = 0; y < ol.rows; ++y) {
    const int* l = ol.ptr<int>(y);
    const uchar* t = touch.ptr<uchar>(y);
    for (int x = 0; x < ol.cols; ++x)
      if (l[x] > 0 && t[x]) apart[static_cast<size_t>(l[x])] = 0;
  }
  cv::Mat other = cv::Mat::zeros(raw.size(), CV_8UC1);
  for (int y = 0; y < ol.rows; ++y) {
    const int* l = ol.ptr<int>(y);
    uchar* o = other.ptr<uchar>(y);
    for (int x = 0; x < ol.cols; ++x)
      if (l[x] > 0 && apart[static_cast<size_t>(l[x])] && os.at<int>(l[x], cv::CC_STAT_AREA) >= 30) o[x] = 255;
  }
  // Pieces of faint or raw paint beyond the stroke's own outline (its 2 px rim: a clean edge's
  // soft rim stays where the threshold put it).
  cv::Mat rim;
  cv::dilate(sel, rim, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  const cv::Mat pieces_m = ((faint != 0) | raw) & ~rim & ~sel;
  cv::Mat labels;
  const int n = cv::connectedComponents(pieces_m, labels, 8, CV_32S);
  if (n <= 1) return sel;
  const cv::Mat ring = cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9});
  cv::Mat near_sel, near_other;
  cv::dilate(sel, near_sel, ring);
  cv::dilate(other, near_other, ring);
  // A faint piece at the stroke joins it (a dry end's trail); one that also reaches another
  // mark (a grid line, a neighbour's tip) would bridge the two and stays out.
  std::vector<char> at_sel(static_cast<size_t>(n), 0), at_other(static_cast<size_t>(n), 0);
  // Trails run along the bristles inside the stroke's band across them (as bristleHull's far
  // pieces): a piece reaching past it (a grid line, a neighbour) is not the stroke's.
  const double dn = cv::norm(dir);
  if (dn > 1e-6) {
    dir *= static_cast<float>(1.0 / dn);
    double wlo = 1e18, whi = -1e18;
    std::vector<cv::Point> px;
    cv::findNonZero(sel, px);
    for (const auto& q : px) {
      const double w = -q.x * dir.y + q.y * dir.x;
      wlo = std::min(wlo, w);
      whi = std::max(whi, w);
    }
    const double margin = 0.15 * (whi - wlo);
    for (int y = 0; y < labels.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      for (int x = 0; x < labels.cols; ++x) {
        if (l[x] <= 0) continue;
        const double w = -x * dir.y + y * dir.x;
        if (w < wlo - margin || w > whi + margin) at_other[static_cast<size_t>(l[x])] = 1;
      }
    }
  }
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const uchar* a = near_sel.ptr<uchar>(y);
    const uchar* b = near_other.ptr<uchar>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (l[x] <= 0) continue;
      if (a[x]) at_sel[static_cast<size_t>(l[x])] = 1;
      if (b[x]) at_other[static_cast<size_t>(l[x])] = 1;
    }
  }
  cv::Mat out = sel.clone();
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    uchar* o = out.ptr<uchar>(y);
    uchar* r = raw.ptr<uchar>(y);
    for (int x = 0; x < labels.cols; ++x)
      if (l[x] > 0 && at_sel[static_cast<size_t>(l[x])] && !at_other[static_cast<size_t>(l[x])]) o[x] = r[x] = 255;
  }
  // The rim between the stroke and its trails: the faint paint there joins too.
  cv::Mat bridge;
  cv::dilate(out & ~sel, bridge, ring);
  bridge &= ((faint != 0) | raw) & rim;
  cv::Mat nb;
  cv::dilate(sel, nb, ring);
  bridge &= nb;
  out |= bridge;
  raw |= bridge;
  return out;
}

StrokeMasks strokeAndBody(const cv::Mat& raw_in, const runtime::Polyline& spine, const ExtractParams& p, const cv::Mat& faint,
                          const cv::Mat& others) {
  cv::Mat raw = toMask8(raw_in);
  const cv::Mat sel = selectStroke(raw, spine, p, "stroke");
  StrokeMasks m;
  cv::Point2f dir(0, 0);
  m.body = bristleHull(raw, sel, p, &dir);
  m.mask = m.body;
  // Only a dry stroke (one whose lanes bristleHull spanned) gets its faint trails: around a
  // dense one, or a charcoal stroke's grain, faint paint is its soft rim and specks.
  const bool dry = cv::countNonZero(m.body != sel) > 0;
  if (!faint.empty() && dry) {
    cv::Mat with = raw.clone();
    const cv::Mat sel_t = withTrails(with, sel, faint, others, dir);
    // A new buffer: assigned to m.mask, which shares m.body's, the expression would overwrite it.
    if (cv::countNonZero(sel_t != sel) > 0) m.mask = cv::Mat(bristleHull(with, sel_t, p) | m.body);
  }
  return m;
}

void checkNotCut(const cv::Mat& mask, const cv::Rect& area, cv::Size photo, const char* what) {
  const cv::Rect bb = cv::boundingRect(mask) + area.tl();
  if (bb.x <= 0 || bb.y <= 0 || bb.x + bb.width >= photo.width || bb.y + bb.height >= photo.height)
    throw ExtractError(std::string(what) + ": stroke is cut by the photo's edge");
}

namespace {
bool segmentsCross(cv::Point2f a, cv::Point2f b, cv::Point2f c, cv::Point2f d) {
  auto side = [](cv::Point2f p, cv::Point2f q, cv::Point2f r) {
    return double(q.x - p.x) * (r.y - p.y) - double(q.y - p.y) * (r.x - p.x);
  };
  const double d1 = side(c, d, a), d2 = side(c, d, b), d3 = side(a, b, c), d4 = side(a, b, d);
  return d1 * d2 < -1e-9 && d3 * d4 < -1e-9;
}
}  // namespace

int extendCaps(runtime::Vectorization& v, const cv::Mat& mask, double reach) {
  const size_t n = v.samples.size();
  if (n < 4 || mask.empty() || cv::countNonZero(mask) == 0) return 0;
  cv::Mat covered = runtime::rasterizeStroke(v, mask.size());
  cv::dilate(covered, covered, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  std::vector<cv::Point> loose;
  cv::findNonZero(mask & ~covered, loose);
  if (loose.empty()) return 0;
  std::vector<double> gaps;
  for (size_t i = 1; i < n; ++i) gaps.push_back(cv::norm(v.samples[i].x - v.samples[i - 1].x));
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<long>(gaps.size() / 2), gaps.end());
  const double spacing = std::max(1.0, gaps[gaps.size() / 2]);
  const cv::Rect2f bounds(-15.0f, -15.0f, mask.cols + 30.0f, mask.rows + 30.0f);
  int added = 0;
  std::deque<runtime::Sample> samples(v.samples.begin(), v.samples.end());
  for (const bool front : {true, false}) {
    const runtime::Sample s = front ? samples.front() : samples.back();
    const runtime::Sample s2 = front ? samples[2] : samples[samples.size() - 3];
    cv::Point2f d = s.x - s2.x;
    if (cv::norm(d) < 1e-6) continue;
    d *= static_cast<float>(1.0 / cv::norm(d));
    cv::Point2f rib = s.r - s.l;
    const double rl = cv::norm(rib);
    if (rl < 1) continue;
    rib *= static_cast<float>(1.0 / rl);
    cv::Point2f out(-rib.y, rib.x);
    if (out.dot(d) < 0) out = -out;
    const float cosine = out.dot(d);
    if (cosine < 0.5f) continue;  // an end rib running along the spine: no cap to speak of
    // The mask's pixels beyond the end rib, across the end (the band of the rib and a quarter
    // of it each side), nearer this end than the other: how deep past the rib they run.
    const runtime::Sample o = front ? samples.back() : samples.front();
    std::vector<float> depth;
    for (const auto& q : loose) {
      const cv::Point2f pq(static_cast<float>(q.x), static_cast<float>(q.y));
      const float beyond = (pq - s.x).dot(out);
      if (beyond <= 0) continue;
      const float across = (pq - s.l).dot(rib);
      if (across < -0.25f * rl || across > 1.25f * rl) continue;
      if (cv::norm(pq - o.x) < cv::norm(pq - s.x)) continue;
      depth.push_back(beyond);
    }
    if (depth.size() < 10) continue;
    std::sort(depth.begin(), depth.end());
    const float deep = depth[static_cast<size_t>(0.99 * (depth.size() - 1))];
    const double half = std::max(cv::norm(s.l - s.x), cv::norm(s.r - s.x));
    if (deep < reach * half) continue;
    // Ribs translated along the end tangent until they lie past those pixels (no rib shrinks:
    // no pole of v), inside the crop's bounds.
    float t = deep / cosine;
    for (const cv::Point2f q : {s.x, s.l, s.r}) {
      while (t > 0 && !bounds.contains(q + t * d)) t -= 1.0f;
    }
    if (t < 1) continue;
    const int k = std::max(1, static_cast<int>(std::ceil(t / spacing)));
    // Ribs of the stroke near this end the new ones must not cross.
    std::vector<std::pair<cv::Point2f, cv::Point2f>> near;
    for (size_t i = 0; i < std::min<size_t>(samples.size(), 12); ++i) {
      const runtime::Sample& q = front ? samples[i] : samples[samples.size() - 1 - i];
      near.emplace_back(q.x, q.l);
      near.emplace_back(q.x, q.r);
    }
    std::vector<runtime::Sample> cap;
    for (int j = 1; j <= k; ++j) {
      const cv::Point2f off = (t * j / k) * d;
      const runtime::Sample c{s.x + off, s.l + off, s.r + off};
      bool crosses = false;
      for (const auto& [a, b] : near)
        if (segmentsCross(c.x, c.l, a, b) || segmentsCross(c.x, c.r, a, b)) crosses = true;
      if (crosses) break;
      cap.push_back(c);
    }
    for (const auto& c : cap) {
      if (front) samples.push_front(c);
      else samples.push_back(c);
    }
    added += static_cast<int>(cap.size());
  }
  if (added == 0) return 0;
  v.samples.assign(samples.begin(), samples.end());
  v.u.assign(v.samples.size(), 0.0f);
  double total = 0;
  for (size_t i = 1; i < v.samples.size(); ++i) total += cv::norm(v.samples[i].x - v.samples[i - 1].x);
  double acc = 0;
  for (size_t i = 1; i < v.samples.size(); ++i) {
    acc += cv::norm(v.samples[i].x - v.samples[i - 1].x);
    v.u[i] = total > 0 ? static_cast<float>(std::min(1.0, acc / total)) : 0.0f;
  }
  v.u.back() = 1.0f;
  return added;
}

StrokeGeometry vectorizeStroke(const cv::Mat& mask, const runtime::Polyline& spine, const ExtractParams& p, const char* what,
                               const cv::Mat& body) {
  StrokeGeometry g;
  g.mask = mask;
  // The outline envelops dry-brush lanes and pores: ribs cast in the raw mask would stop at
  // every gap between lanes.
  cv::Mat closed;
  cv::morphologyEx(mask, closed, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  closed |= mask;
  try {
    if (body.empty()) {
      g.vectorization = runtime::vectorize(spine, closed, p.vectorize);
    } else {
      // Ribs cast in the body (the faint trails beside it would pull them askew), then carried
      // on over the trails past its ends.
      cv::Mat closed_body;
      cv::morphologyEx(body, closed_body, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
      closed_body |= body;
      g.vectorization = runtime::vectorize(spine, closed_body, p.vectorize);
      if (p.cap_reach > 0) extendCaps(g.vectorization, closed, p.cap_reach);
    }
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

cv::Mat paintMask(const cv::Mat& L, double threshold, const ExtractParams&) {
  if (L.empty() || L.type() != CV_32FC1) throw ExtractError("paintMask: want a CV_32FC1 lightness image");
  cv::Mat Ls;
  cv::GaussianBlur(L, Ls, cv::Size(0, 0), 0.8);  // sensor noise would fray the outline
  return Ls < threshold;
}

cv::Mat faintPaint(const cv::Mat& L, double threshold, const ExtractParams& p) {
  if (L.empty() || L.type() != CV_32FC1) throw ExtractError("faintPaint: want a CV_32FC1 lightness image");
  if (p.trail_contrast_fraction <= 0) return {};
  cv::Mat Ls;
  cv::GaussianBlur(L, Ls, cv::Size(0, 0), 0.8);
  // A fraction of the contrast below paper, and clear of the paper's own noise (robust
  // sigma of the lightness on the paper side of the Otsu split).
  const detail::Levels lv = detail::lightnessLevels(L, p);
  std::vector<float> paper;
  paper.reserve(Ls.total() / 4 + 1);
  for (int y = 0; y < Ls.rows; y += 2) {
    const float* r = Ls.ptr<float>(y);
    for (int x = 0; x < Ls.cols; x += 2)
      if (r[x] >= lv.threshold) paper.push_back(r[x]);
  }
  if (paper.size() < 100) return {};
  auto median = [](std::vector<float>& v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  const float mid = median(paper);
  for (auto& v : paper) v = std::abs(v - mid);
  const double sigma = 1.4826 * median(paper);
  const double faint = std::min<double>(mid - 4 * sigma, lv.paper - p.trail_contrast_fraction * (lv.paper - lv.stroke));
  if (faint <= threshold) return {};
  return Ls < faint;
}

cv::Mat strokeMask(const cv::Mat& raw, const runtime::Polyline& spine, const ExtractParams& p, const cv::Mat& faint) {
  return detail::strokeAndBody(raw, spine, p, faint).mask;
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
