// Single stroke processing (§4.1).
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace realbrush::annotate {

namespace rd = runtime::derived;

namespace detail {

cv::Mat filledHoles(const cv::Mat& m) {
  cv::Mat pad;
  cv::copyMakeBorder(m, pad, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat flood = pad.clone();
  cv::floodFill(flood, cv::Point(0, 0), cv::Scalar(255));
  const cv::Mat filled = pad | ~flood;
  return filled(cv::Rect(1, 1, m.cols, m.rows)).clone();
}

cv::Mat bristleHull(const cv::Mat& raw_in, const cv::Mat& sel, const ExtractParams& p, cv::Point2f* direction) {
  if (!p.dry_brush_hull || sel.empty() || cv::countNonZero(sel) == 0) return sel;
  cv::Mat raw = toMask8(raw_in);
  cv::morphologyEx(raw, raw, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  // The bristle direction: across the strongest edges of the stroke's lanes (structure
  // tensor of the blurred mask around the stroke).
  cv::Mat f, gx, gy;
  sel.convertTo(f, CV_32F, 1.0 / 255);
  cv::Mat near;
  cv::dilate(sel, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, {15, 15}));
  cv::Mat rf;
  const cv::Mat raw_near = raw & near;
  raw_near.convertTo(rf, CV_32F, 1.0 / 255);
  cv::GaussianBlur(rf, rf, cv::Size(0, 0), 1.5);
  cv::Sobel(rf, gx, CV_32F, 1, 0);
  cv::Sobel(rf, gy, CV_32F, 0, 1);
  const double jxx = cv::sum(gx.mul(gx))[0], jyy = cv::sum(gy.mul(gy))[0], jxy = cv::sum(gx.mul(gy))[0];
  // The gradients' main direction is across the lanes; the bristles run at right angles.
  const double across = 0.5 * std::atan2(2 * jxy, jxx - jyy);
  const double coherence = std::sqrt((jxx - jyy) * (jxx - jyy) + 4 * jxy * jxy) / std::max(1e-9, jxx + jyy);
  const double theta = across + CV_PI / 2;
  const cv::Point2f dir(static_cast<float>(std::cos(theta)), static_cast<float>(std::sin(theta)));
  if (direction) *direction = dir;
  // Edges in every direction (a round blot, a curve through a half turn): no bristle direction.
  if (coherence < 0.3) return sel;

  // The stroke's frame: u along the bristles, w across. Its extent across and its width.
  std::vector<cv::Point> px;
  cv::findNonZero(sel, px);
  double wlo = 1e18, whi = -1e18, ulo = 1e18, uhi = -1e18;
  for (const auto& q : px) {
    const double u = q.x * dir.x + q.y * dir.y, w = -q.x * dir.y + q.y * dir.x;
    wlo = std::min(wlo, w); whi = std::max(whi, w);
    ulo = std::min(ulo, u); uhi = std::max(uhi, u);
  }
  const double width = whi - wlo, length = uhi - ulo;
  if (width < 4 || length < 4) return sel;

  // Pieces beyond the join distance that line up with the stroke along the bristles (within
  // its band across, each piece itself running along them) join it: the dry trail's bits.
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(raw & ~sel, labels, stats, cents, 8, CV_32S);
  std::vector<char> in(n, 0);
  cv::Mat grown = sel.clone();
  const double reach = std::max(6.0, p.bristle_gap * width);
  // A kernel along the bristles: a line `reach` long each way.
  const int kr = static_cast<int>(std::ceil(reach));
  cv::Mat line_k = cv::Mat::zeros(2 * kr + 1, 2 * kr + 1, CV_8UC1);
  cv::line(line_k, cv::Point(kr, kr) - cv::Point(cvRound(reach * dir.x), cvRound(reach * dir.y)),
           cv::Point(kr, kr) + cv::Point(cvRound(reach * dir.x), cvRound(reach * dir.y)), cv::Scalar(1), 3);
  std::vector<double> pw_lo(n, 1e18), pw_hi(n, -1e18);
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x)
      if (l[x] > 0) {
        const double w = -x * dir.y + y * dir.x;
        pw_lo[l[x]] = std::min(pw_lo[l[x]], w);
        pw_hi[l[x]] = std::max(pw_hi[l[x]], w);
      }
  }
  int joined = 0;
  for (int it = 0; it < 6; ++it) {
    cv::Mat reach_m;
    cv::dilate(grown, reach_m, line_k);
    bool any = false;
    for (int y = 0; y < labels.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      const uchar* r = reach_m.ptr<uchar>(y);
      for (int x = 0; x < labels.cols; ++x) {
        const int k = l[x];
        if (k <= 0 || in[k] || !r[x]) continue;
        // Within the stroke's band across (a little margin) and not a piece across it.
        const double margin = 0.15 * width;
        if (pw_lo[k] < wlo - margin || pw_hi[k] > whi + margin) { in[k] = -1; continue; }
        in[k] = 1;
        any = true;
        ++joined;
      }
    }
    for (int k = 1; k < n; ++k)
      if (in[k] == -1) in[k] = 0;
    if (!any) break;
    for (int y = 0; y < labels.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      uchar* g = grown.ptr<uchar>(y);
      for (int x = 0; x < labels.cols; ++x)
        if (l[x] > 0 && in[l[x]] == 1) g[x] = 255;
    }
  }
  // Dry paint: pieces joined, or paper between lanes inside the stroke's body.
  cv::Mat body;
  cv::morphologyEx(grown, body, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {(cvRound(0.2 * width) | 1), (cvRound(0.2 * width) | 1)}));
  body = filledHoles(body | grown);
  const double paper = 1.0 - double(cv::countNonZero(grown & body)) / std::max(1, cv::countNonZero(body));
  // Dry: paper between the lanes, or a trail of pieces with some paper between them (a
  // charcoal stroke's grain or one speck beside it is neither).
  if (paper < p.dry_paper_share && (joined < 2 || paper < 0.25 * p.dry_paper_share)) return sel;

  // The hull along the bristles: gaps between lanes (across) and between a lane's pieces
  // (along) closed in the stroke's own frame, holes filled. The lightness keeps the gaps.
  const double deg = theta * 180 / CV_PI;
  const cv::Point2f c(grown.cols / 2.0f, grown.rows / 2.0f);
  const int side = static_cast<int>(std::ceil(std::hypot(grown.cols, grown.rows))) + 8;
  cv::Mat R = cv::getRotationMatrix2D(c, deg, 1.0);
  R.at<double>(0, 2) += side / 2.0 - c.x;
  R.at<double>(1, 2) += side / 2.0 - c.y;
  cv::Mat rot;
  cv::warpAffine(grown, rot, R, {side, side}, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  const int ga = std::max(3, cvRound(reach)) | 1, gw = std::max(3, cvRound(p.lane_gap * width)) | 1;
  cv::morphologyEx(rot, rot, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, {ga, 1}));
  cv::morphologyEx(rot, rot, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, {1, gw}));
  cv::Mat Ri;
  cv::invertAffineTransform(R, Ri);
  cv::Mat back;
  cv::warpAffine(rot, back, Ri, grown.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat hull = filledHoles((back > 0) | grown);
  // Keep the piece holding the stroke (a closing can leave a lone bit of a far piece apart).
  cv::Mat hl, hs, hc;
  const int hn = cv::connectedComponentsWithStats(hull, hl, hs, hc, 8, CV_32S);
  if (hn > 2) {
    std::vector<long> overlap(hn, 0);
    for (const auto& q : px) ++overlap[hl.at<int>(q)];
    const int keep = static_cast<int>(std::max_element(overlap.begin() + 1, overlap.end()) - overlap.begin());
    hull = hl == keep;
  }
  return hull;
}

}  // namespace detail

namespace {
bool splitMade(const db::Annotation& a) {
  try {
    const nlohmann::json j = nlohmann::json::parse(a.extra_json);
    return j.is_object() && j.contains("split");
  } catch (const nlohmann::json::exception&) {
    return false;
  }
}
}  // namespace

ShapeResult extractShape(const cv::Mat& photo_in, const db::Annotation& a, const ExtractParams& p) {
  const cv::Mat photo = detail::toBgr8(photo_in);
  const cv::Rect region = detail::regionIn(photo, a.region);
  runtime::Polyline spine = detail::clipToSize(detail::shifted(a.spine, -cv::Point2f(region.tl())), region.size());
  // Batch work (e.g. exemplars split from a sheet): no spine marked, so the largest stroke is
  // taken and its spine suggested from the mask's skeleton.
  const bool suggest = spine.size() < 2;
  if (suggest) spine.clear();

  const cv::Mat colour = flatField(photo, region, p);
  const cv::Mat L = lightnessOf(colour);
  ShapeResult r;
  cv::Mat raw, faint, others;
  if (!a.mask.empty()) {
    // The override is the annotation's region's size (as the pair overrides), even where
    // that region runs past the photo's edge and `region` is clipped.
    if (a.mask.size() != a.region.size() || a.mask.type() != CV_8UC1)
      throw ExtractError("mask override is not an 8-bit mask the size of the region");
    raw = a.mask(cv::Rect(region.tl() - a.region.tl(), region.size())) != 0;
    r.threshold = -1;
    // A mask made by rb-capture split is that stroke's ink at split's threshold: the faint
    // trails running on from it beyond join it as they do on an unmasked region, but never
    // another mark's paint (what the threshold finds outside this mask). A mask painted by
    // hand is taken as it is.
    if (splitMade(a)) {
      const detail::Levels lv = detail::lightnessLevels(L, p);
      faint = faintPaint(L, lv.threshold, p);
      cv::Mat own;
      cv::dilate(raw, own, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
      others = paintMask(L, lv.threshold, p) & ~own;
    }
  } else {
    const detail::Levels lv = detail::lightnessLevels(L, p);
    r.threshold = a.mask_threshold ? *a.mask_threshold : lv.threshold;
    raw = paintMask(L, r.threshold, p);
    faint = faintPaint(L, r.threshold, p);
  }
  // The stroke's body (its spine is suggested from it) and the whole mask with the faint
  // trails that run on from it.
  const detail::StrokeMasks masks = detail::strokeAndBody(raw, spine, p, faint, others);
  const cv::Mat& body = masks.body;
  const cv::Mat& mask = masks.mask;
  detail::checkNotCut(mask, region, photo.size(), "stroke");
  if (suggest) {
    spine = suggestSpine(body);
    if (spine.size() < 2) throw ExtractError("no spine marked and none could be suggested from the mask");
  }

  // Crop to the stroke plus margin (kept inside the region).
  const cv::Rect bb = cv::boundingRect(mask);
  const int m = p.crop_margin;
  const cv::Rect crop_local = cv::Rect(bb.x - m, bb.y - m, bb.width + 2 * m, bb.height + 2 * m) &
                              cv::Rect(0, 0, region.width, region.height);
  r.crop = crop_local + region.tl();
  r.lightness = L(crop_local).clone();
  r.stroke = detail::vectorizeStroke(mask(crop_local).clone(), detail::shifted(spine, -cv::Point2f(crop_local.tl())), p,
                                     "stroke", body(crop_local).clone());
  return r;
}

std::vector<db::Derived> ShapeResult::toDerived() const {
  std::vector<db::Derived> d;
  d.push_back({rd::kCrop, {}, detail::rectJson(crop)});
  d.push_back({rd::kLightness, rd::encodeLightness(lightness), {}});
  d.push_back({rd::kMask, stroke.domain.clone(), {}});
  d.push_back({rd::kUV, rd::encodeUV(stroke.uv), {}});
  d.push_back({rd::kVectorization, {}, rd::toJson(stroke.vectorization).dump()});
  d.push_back({kQualityRecord, {}, nlohmann::json{{"stroke", detail::qualityJson(stroke.quality)}}.dump()});
  return d;
}

}  // namespace realbrush::annotate
