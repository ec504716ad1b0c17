// Helpers shared by the extraction sources; not installed.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/annotate/extract.hpp"

namespace realbrush::annotate::detail {

/// 8-bit BGR view of a decoded photo (gray, BGRA and 16-bit are converted).
cv::Mat toBgr8(const cv::Mat& photo);

/// The annotation's region clamped to the photo; throws when it is empty or outside.
cv::Rect regionIn(const cv::Mat& photo, const cv::Rect& region);

/// Paper and stroke lightness levels (Otsu split) and the auto threshold between them.
struct Levels {
  double paper = 100, stroke = 0, threshold = 50;
};
Levels lightnessLevels(const cv::Mat& L, const ExtractParams& p);

/// The stroke's mask from a raw binary: small specks opened away, the component the spine
/// runs through (or the largest) plus components within join_distance. Throws ExtractError
/// on an empty or split mask.
cv::Mat selectStroke(const cv::Mat& raw, const runtime::Polyline& spine, const ExtractParams& p,
                     const char* what);

/// Throws ExtractError when the mask (in `area` of a photo of size `photo`) touches the
/// photo's edge.
void checkNotCut(const cv::Mat& mask, const cv::Rect& area, cv::Size photo, const char* what);

/// Vectorization + u,v of one stroke in the crop frame.
StrokeGeometry vectorizeStroke(const cv::Mat& mask, const runtime::Polyline& spine, const ExtractParams& p,
                               const char* what);

runtime::Polyline shifted(const runtime::Polyline& p, cv::Point2f by);
/// The longest run of the polyline inside [0,w) x [0,h), cut where it crosses the edge: the
/// annotation's region bounds the exemplar even where the user's line ran on.
runtime::Polyline clipToSize(const runtime::Polyline& p, cv::Size size);
std::string rectJson(const cv::Rect& r);
cv::Mat toMask8(const cv::Mat& m);  ///< 0/255

}  // namespace realbrush::annotate::detail
