// Helpers shared by the extraction sources; not installed.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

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

/// The selected stroke `sel` with the faint paint (faintPaint) that runs on from it beyond the
/// raw paint's outline: each faint piece that touches the stroke and no other mark (a grid
/// line, a neighbour) joins it, and is added to `raw` too (for bristleHull). Empty `faint`:
/// `sel` as it is.
/// `others`: the other marks' paint where `raw` does not hold it (a mask override made by
/// split holds this stroke alone); empty: raw's pieces outside `sel`.
/// `dir`: the bristle direction (bristleHull's); a piece reaching across it past the stroke's
/// band (a 0.15 margin) is not a trail. Zero: no band.
cv::Mat withTrails(cv::Mat& raw, const cv::Mat& sel, const cv::Mat& faint, const cv::Mat& others = {},
                   cv::Point2f dir = {0, 0});

/// A shape stroke's masks from the raw paint: `body`, the selected stroke with its dry lanes
/// spanned (bristleHull; spines are suggested from it: a spine ends where the solid paint
/// does), and `mask`, the body with the faint trails that run on from it (withTrails, then
/// bristleHull again; only for a dry stroke, whose lanes bristleHull spanned): what u,v must
/// cover. Throws as selectStroke.
struct StrokeMasks {
  cv::Mat body, mask;
};
StrokeMasks strokeAndBody(const cv::Mat& raw, const runtime::Polyline& spine, const ExtractParams& p, const cv::Mat& faint,
                          const cv::Mat& others = {});

/// Throws ExtractError when the mask (in `area` of a photo of size `photo`) touches the
/// photo's edge.
void checkNotCut(const cv::Mat& mask, const cv::Rect& area, cv::Size photo, const char* what);

/// Vectorization + u,v of one stroke in the crop frame.
/// The capture decoded, inverted where its metadata records polarity "light-on-dark"
/// (rb-capture import --polarity, or detected there): extraction always sees dark paint on
/// light paper (library.cpp).
cv::Mat asDarkOnLight(const db::Library& lib, std::int64_t capture_id);

/// The mask with every hole (paper enclosed by paint) filled (shape.cpp).
cv::Mat filledHoles(const cv::Mat& mask);

/// A dry-brush stroke's mask as one piece (shape.cpp): the pieces of `raw` that line up with
/// the selected stroke `sel` along its bristle direction join it, and the gaps between its
/// lanes are closed in the bristles' frame (holes filled). A stroke with no paper between
/// lanes and nothing to join is returned as it is. `direction`: the bristle direction found.
cv::Mat bristleHull(const cv::Mat& raw, const cv::Mat& sel, const ExtractParams& p, cv::Point2f* direction = nullptr);

/// With `body` (a shape stroke's mask without its faint trails, StrokeMasks): the ribs are cast
/// in the body, and carried on over the mask's ends where it runs on past them (extendCaps).
StrokeGeometry vectorizeStroke(const cv::Mat& mask, const runtime::Polyline& spine, const ExtractParams& p,
                               const char* what, const cv::Mat& body = {});

/// Where the mask runs on beyond an end rib by more than `reach` of that rib's half width (a
/// dry end's trails, a ragged blunt end: vectorize stops its spine short of the tip), samples
/// are added past that end: the end rib translated along the end tangent, a sample spacing
/// apart, until the mask's pixels there (99%) lie within, so u,v reaches them; none that would
/// cross a rib. u is recomputed by arc length. Returns the samples added.
int extendCaps(runtime::Vectorization& v, const cv::Mat& mask, double reach);

/// The quality figures as the kQualityRecord json holds them (quality.cpp).
nlohmann::json qualityJson(const StrokeQuality& q);

runtime::Polyline shifted(const runtime::Polyline& p, cv::Point2f by);
/// The longest run of the polyline inside [0,w) x [0,h), cut where it crosses the edge: the
/// annotation's region bounds the exemplar even where the user's line ran on.
runtime::Polyline clipToSize(const runtime::Polyline& p, cv::Size size);
std::string rectJson(const cv::Rect& r);
cv::Mat toMask8(const cv::Mat& m);  ///< 0/255

/// Optical density -ln(c) of a flat-fielded colour, per channel (c clamped to 0.02..1.5).
cv::Vec3f opticalDensity(const cv::Vec3f& c);
/// Per channel, the q-quantile of f(colour) over the pixels of `mask` (CV_32FC3 colour;
/// 0 for an empty mask).
cv::Vec3f quantileOver(const cv::Mat& colour, const cv::Mat& mask, double q, cv::Vec3f (*f)(const cv::Vec3f&));

/// How a medium's pigment mixes with the paper, judged on light tints (footprint.cpp).
struct PigmentLaw {
  bool subtractive = false;  ///< transparent (densities add) rather than opaque (covers paper)
  cv::Vec3f full{0, 0, 0};   ///< B's full density (85th percentile): optical density (subtractive) or drop 1 - colour
  int tint_pixels = 0;       ///< pixels the law was judged on
  double cover_residual = 0, filter_residual = 0;  ///< mean 1 - cos of each law's direction
};
PigmentLaw pigmentLaw(const cv::Mat& before, const cv::Mat& after, const cv::Mat& B, const cv::Mat& tints);

/// The smudge footprint from the aligned before/after colour (flat-fielded CV_32FC3), B and
/// the finger's rough spine (crop frame). Throws ExtractError when the spine misses B.
struct Footprint {
  cv::Mat mask;              ///< CV_8UC1 0/255, before component selection
  PigmentLaw law;
  float left = 0, right = 0; ///< band edges on the trail, px along the spine's normal (left < 0 < right)
  float shift = 0;           ///< sideways shift of the band inside B onto the lifted pigment (px)
};
Footprint smudgeFootprint(const cv::Mat& after, const cv::Mat& before, const cv::Mat& B,
                          const runtime::Polyline& spine, const ExtractParams& p);

}  // namespace realbrush::annotate::detail
