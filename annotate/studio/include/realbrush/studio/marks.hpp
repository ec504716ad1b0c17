// What a person marks on an exemplar in the studio, and the image work the marks view needs
// (lightness, threshold mask, the stroke under a spine). No Qt: tested on its own.
#pragma once

#include <array>
#include <optional>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "realbrush/db/records.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::studio {

/// Which spine a pair's marks edit: the foreground stroke's (Annotation::spine) or the
/// background stroke's (Annotation::background_spine). Shapes have only the foreground.
enum class SpineTarget { Foreground, Background };

/// Which hand-painted mask override the brush edits (db::Annotation's mask fields):
/// a shape's stroke mask, a pair's F or B, a smudge's blending attenuation mask.
enum class MaskLayer { Shape, Foreground, Background, Attenuation };

/// The editable part of an annotation: one undo step replaces it whole. The masks are
/// treated as immutable values: an edit makes a new cv::Mat, so undo steps may share them.
struct Marks {
  cv::Rect region;
  runtime::Polyline spine, background_spine;
  std::optional<double> mask_threshold;  ///< L* 0..100; empty = automatic
  /// Overrides, CV_8UC1 the size of `region` (nonzero = inside; attenuation 0..255 = 0..1);
  /// empty = extraction's automatic result.
  cv::Mat mask, foreground_mask, background_mask, attenuation_mask;
  /// The "before" photo's alignment, before -> capture px, row-major; empty = automatic.
  std::optional<std::array<double, 9>> before_alignment;
  /// Smudge pairs: where the automatic F's trail ends, as pigment density over B's full
  /// density (Annotation::footprint_density, 0.01..0.5); empty = extraction's default.
  std::optional<double> footprint_density;

  runtime::Polyline& of(SpineTarget t) { return t == SpineTarget::Foreground ? spine : background_spine; }
  const runtime::Polyline& of(SpineTarget t) const {
    return t == SpineTarget::Foreground ? spine : background_spine;
  }
  cv::Mat& maskOf(MaskLayer l);
  const cv::Mat& maskOf(MaskLayer l) const;
  bool operator==(const Marks& o) const;
};

/// Same size, type and pixels (or both empty).
bool sameMask(const cv::Mat& a, const cv::Mat& b);
/// `m` (covering capture rect `from`) moved onto capture rect `to`: the overlap kept, the
/// rest 0. Empty in, empty out. A region's overrides follow it when it is redrawn.
cv::Mat refitMask(const cv::Mat& m, const cv::Rect& from, const cv::Rect& to);
/// Sets every pixel of `m` whose centre (x + 0.5, y + 0.5) lies within `radius` of the
/// segment a-b (in m's px) to `value`: one brush dab or drag segment.
void paintSegment(cv::Mat& m, cv::Point2f a, cv::Point2f b, float radius, uchar value);
/// A translation by d as a homography (row-major), and back: the translation part of h.
std::array<double, 9> translationHomography(cv::Point2f d);
cv::Point2f translationOf(const std::array<double, 9>& h);

Marks marksOf(const db::Annotation& a);
/// The annotation with the marks written in; everything else (masks, before photo) kept.
db::Annotation withMarks(db::Annotation a, const Marks& m);

/// The lightness the mask is thresholded on, as extraction computes it: flat-fielded L*
/// of `area` of the photo, smoothed by the same 0.8 px blur (annotate/src/shape.cpp); and
/// into *auto_threshold the automatic threshold extraction uses when the annotation sets
/// none (annotate::autoMaskThreshold of the unsmoothed lightness, as extraction).
cv::Mat smoothedLightness(const cv::Mat& photo, const cv::Rect& area, double* auto_threshold = nullptr);
/// Pixels darker than the threshold (CV_8UC1 0/255): the raw mask before component selection.
cv::Mat thresholdMask(const cv::Mat& lightness, double threshold);
/// The connected component of the mask (after a 3x3 opening, as extraction does) that most of
/// the spine's points fall in, or the largest one when the spine misses every component.
/// spine in mask px. Empty mask in, empty mask out.
cv::Mat strokeUnder(const cv::Mat& mask, const runtime::Polyline& spine);

/// Index of the polyline point nearest to p within max_dist, or -1.
int nearestPoint(const runtime::Polyline& line, cv::Point2f p, double max_dist);

}  // namespace realbrush::studio
