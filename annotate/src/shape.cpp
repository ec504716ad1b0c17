// Single stroke processing (§4.1).
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace realbrush::annotate {

namespace rd = runtime::derived;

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
  cv::Mat raw;
  if (!a.mask.empty()) {
    // The override is the annotation's region's size (as the pair overrides), even where
    // that region runs past the photo's edge and `region` is clipped.
    if (a.mask.size() != a.region.size() || a.mask.type() != CV_8UC1)
      throw ExtractError("mask override is not an 8-bit mask the size of the region");
    raw = a.mask(cv::Rect(region.tl() - a.region.tl(), region.size())) != 0;
    r.threshold = -1;
  } else {
    const detail::Levels lv = detail::lightnessLevels(L, p);
    r.threshold = a.mask_threshold ? *a.mask_threshold : lv.threshold;
    cv::Mat Ls;
    cv::GaussianBlur(L, Ls, cv::Size(0, 0), 0.8);  // sensor noise would fray the outline
    raw = Ls < r.threshold;
  }
  cv::Mat mask = detail::selectStroke(raw, spine, p, "stroke");
  detail::checkNotCut(mask, region, photo.size(), "stroke");
  if (suggest) {
    spine = suggestSpine(mask);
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
                                     "stroke");
  return r;
}

std::vector<db::Derived> ShapeResult::toDerived() const {
  std::vector<db::Derived> d;
  d.push_back({rd::kCrop, {}, detail::rectJson(crop)});
  d.push_back({rd::kLightness, rd::encodeLightness(lightness), {}});
  d.push_back({rd::kMask, stroke.domain.clone(), {}});
  d.push_back({rd::kUV, rd::encodeUV(stroke.uv), {}});
  d.push_back({rd::kVectorization, {}, rd::toJson(stroke.vectorization).dump()});
  return d;
}

}  // namespace realbrush::annotate
