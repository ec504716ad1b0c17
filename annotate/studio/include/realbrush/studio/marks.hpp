// What a person marks on an exemplar in the studio, and the image work the marks view needs
// (lightness, threshold mask, the stroke under a spine). No Qt: tested on its own.
#pragma once

#include <optional>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "realbrush/db/records.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::studio {

/// Which spine a pair's marks edit: the foreground stroke's (Annotation::spine) or the
/// background stroke's (Annotation::background_spine). Shapes have only the foreground.
enum class SpineTarget { Foreground, Background };

/// The editable part of an annotation: one undo step replaces it whole.
struct Marks {
  cv::Rect region;
  runtime::Polyline spine, background_spine;
  std::optional<double> mask_threshold;  ///< L* 0..100; empty = automatic

  runtime::Polyline& of(SpineTarget t) { return t == SpineTarget::Foreground ? spine : background_spine; }
  const runtime::Polyline& of(SpineTarget t) const {
    return t == SpineTarget::Foreground ? spine : background_spine;
  }
  bool operator==(const Marks& o) const;
};

Marks marksOf(const db::Annotation& a);
/// The annotation with the marks written in; everything else (masks, before photo) kept.
db::Annotation withMarks(db::Annotation a, const Marks& m);

/// The lightness the mask is thresholded on, as extraction computes it: flat-fielded L*
/// of `area` of the photo, smoothed by the same 0.8 px blur (annotate/src/shape.cpp).
cv::Mat smoothedLightness(const cv::Mat& photo, const cv::Rect& area);
/// The automatic threshold extraction uses when the annotation sets none: paper L minus
/// mask_contrast_fraction of the paper-to-stroke contrast, both levels the medians of the
/// Otsu classes. Mirrors annotate's internal lightnessLevels(), which is not public; computed
/// on the unsmoothed lightness there, which this differs from by a blur (< 0.5 L* on the samples).
double autoThreshold(const cv::Mat& lightness);
/// Pixels darker than the threshold (CV_8UC1 0/255): the raw mask before component selection.
cv::Mat thresholdMask(const cv::Mat& lightness, double threshold);
/// The connected component of the mask (after a 3x3 opening, as extraction does) that most of
/// the spine's points fall in, or the largest one when the spine misses every component.
/// spine in mask px. Empty mask in, empty mask out.
cv::Mat strokeUnder(const cv::Mat& mask, const runtime::Polyline& spine);

/// Index of the polyline point nearest to p within max_dist, or -1.
int nearestPoint(const runtime::Polyline& line, cv::Point2f p, double max_dist);

}  // namespace realbrush::studio
