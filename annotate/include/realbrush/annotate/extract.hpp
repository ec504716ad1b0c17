// Exemplar processing (§4): from a photograph plus a person's marks (db::Annotation) to what
// the runtime paints with (the derived records of runtime/exemplar_data.hpp). Headless; the
// studio and rb-annotate both call exactly this.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/db/records.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/interaction.hpp"

namespace realbrush::annotate {

/// Extraction refused an exemplar; the message says why (callers prefix the exemplar name).
class ExtractError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Limits on a stroke's quality figures (StrokeQuality): over any, the exemplar is suspect.
struct QualityLimits {
  double max_spine_offset = 0.35;       ///< spine from the mask's medial curve, / the stroke's width (0..1)
  int max_rib_crossings = 0;            ///< crossing pairs of ribs
  double min_rib_coverage = 0.8;        ///< share of the mask the ribs' quads reach (0..1)
  double max_folded_before_repair = 0.05;  ///< share of u,v pixels folded before the repair (0..1)
  double max_repair_shift = 0.05;       ///< share of the u,v pixels the repair moved by over 0.05 (0..1)
};

/// Parameters of extraction. Version 1. Ranges in the comments.
struct ExtractParams {
  int version = 1;
  int crop_margin = 16;              ///< px kept around a shape stroke's mask (0..200)
  double white_percentile = 0.95;    ///< paper white: this brightness percentile (0.5..0.999)
  int background_grid = 48;          ///< flat field estimated on a grid this many cells across (8..256)
  /// Auto mask threshold: paper L minus this fraction of the paper-to-stroke contrast, the
  /// two levels found by Otsu on flat-fielded lightness (0.02..0.9).
  double mask_contrast_fraction = 0.35;
  int join_distance = 3;             ///< px: mask components this close to the main one join it
  /// Dry trails (issue 12): paint lighter than the mask threshold but darker than paper by
  /// this fraction of the paper-to-stroke contrast (and by 4 sigma of the paper's noise), in
  /// pieces that touch the stroke, joins the mask where it runs on beyond the stroke's own
  /// outline: a dry end's faint bristle trails (0 = off; 0..0.9, under mask_contrast_fraction).
  double trail_contrast_fraction = 0.12;
  /// A shape stroke's mask running on past its end rib by more than this many of the rib's half
  /// widths (trails, a ragged end) gets samples past the end, so that u,v and the outline
  /// cover it (0 = off; 0..5). A clean tip's cap is about half a half width.
  double cap_reach = 1.0;
  /// Dry brush (issue 12): pieces in line with the stroke along its bristles join it and the
  /// gaps between lanes are spanned (the lightness keeps them as texture).
  bool dry_brush_hull = true;
  double bristle_gap = 0.5;          ///< pieces this far along the bristles join, x the stroke's width (0..3)
  double lane_gap = 0.25;            ///< gaps between lanes up to this, x the width, are spanned (0..1)
  /// Paper inside the stroke's closed body above this share makes it dry (or a third of it
  /// with three or more pieces joined): its lanes are spanned (0..1).
  double dry_paper_share = 0.12;
  double min_stroke_pixels = 150;    ///< a smaller mask is "too small" (px)
  double smear_density_threshold = 0.25;  ///< relative pigment density for F and B (smear)
  /// Smudge footprint: where the pigment left is at least this fraction of the background
  /// stroke's full density (the same definition as the sample media's masks; 0.01..0.5).
  double footprint_density = 0.08;
  /// A smudge's finger runs on past its last visible trace: this fraction of its spine may
  /// lie beyond the foreground mask's ends (0..0.9).
  double smudge_overshoot = 0.6;
  double attenuation_sigma = 4.0;    ///< px, blur of Ω's sides for the attenuation mask
  int feature_size = 50;             ///< side of the §6.2 feature square
  double feature_padding = 0.5;      ///< fraction of Ω's extent added on each side
  int min_feature_matches = 12;      ///< ORB/RANSAC inliers needed to accept a registration
  runtime::VectorizeParams vectorize;
  runtime::UVParams uv;
  runtime::InteractionParams interaction;
  QualityLimits quality;
};

/// How far one extracted stroke can be trusted (issue 12): figures and, over a limit, why not.
/// All come from what extraction computed anyway (mask, vectorization, the one u,v fit).
struct StrokeQuality {
  /// 90th percentile of the spine's distance from the mask's middle, divided by the stroke's
  /// median width: at each spine point (inner 80% of its length) the chord of the filled mask
  /// along the spine's normal, and the distance to that chord's midpoint. The larger of the
  /// spine as marked (or suggested) and as vectorized (vectorize moves a spine towards the
  /// middle of its ribs, which hides marks along an edge but not that they were wrong).
  double spine_offset = 0;
  int rib_crossings = 0;         ///< pairs of ribs (spine to outline) that cross
  double rib_coverage = 1;       ///< share of the mask's pixels within the sample quads (+2 px)
  double folded_before_repair = 0;  ///< share of the checked u,v pixels folded before the repair
  double repair_shift = 0;       ///< share of the u,v pixels the fold repair moved by more than 0.05
  double repair_max = 0;         ///< largest |change| of u or v the fold repair made
  std::string suspect;           ///< why the stroke is suspect; empty within the limits
};
/// The figures of a vectorized stroke against the limits. `uv`: the u,v kept; `folds`: the
/// fold check of the fit before its repair; `unrepaired`: that fit where the repair changed
/// it (else empty: nothing was moved). `marked`: the spine given to vectorize (the person's
/// marks or a suggestion), or empty.
StrokeQuality assessStroke(const cv::Mat& mask, const runtime::Vectorization& vec, const cv::Mat& uv,
                           const runtime::FoldReport& folds, const cv::Mat& unrepaired,
                           const runtime::Polyline& marked, const ExtractParams& p = {});
/// Name of the derived record holding the quality figures (json), written by extraction.
inline constexpr const char* kQualityRecord = "quality";

/// One vectorized stroke in the crop frame.
struct StrokeGeometry {
  cv::Mat mask;                      ///< CV_8UC1 0/255, the stroke (no margin)
  cv::Mat domain;                    ///< mask plus outline margin: where u,v is defined
  runtime::Vectorization vectorization;
  cv::Mat uv;                        ///< CV_32FC2, NaN outside the domain
  StrokeQuality quality;
};

struct ShapeResult {
  cv::Rect crop;                     ///< in capture px
  cv::Mat lightness;                 ///< CV_32FC1 L* 0..100, crop frame, flat-fielded
  double threshold = 0;              ///< lightness threshold used for the mask
  StrokeGeometry stroke;
  /// The derived records (names of runtime/exemplar_data.hpp, and kQualityRecord).
  std::vector<db::Derived> toDerived() const;
  std::string suspectReason() const { return stroke.quality.suspect; }
};

struct PairResult {
  db::Role role = db::Role::Smear;
  cv::Rect crop;                     ///< in capture px (the annotation's region)
  cv::Mat lightness;                 ///< CV_32FC1 L*, crop frame
  StrokeGeometry foreground, background;
  cv::Mat overlap, trailing;         ///< Ω, Ψ
  runtime::derived::InteractionGeometry interaction;
  cv::Mat smear_operator;            ///< CV_32FC1 0..1 (smear), empty otherwise
  cv::Mat smudge_operator;           ///< CV_32FC1 0..1 (smudge), empty otherwise
  cv::Mat attenuation;               ///< CV_32FC1 0..1 (smudge), empty otherwise
  cv::Mat feature;                   ///< CV_32FC1 size x 2*size: channel 1 over channel 2
  cv::Mat before_aligned;            ///< CV_32FC1 L* of the aligned "before" photo, or empty
  /// Smudge footprints found from the photos: the medium's mixing law ("filter": transparent,
  /// "cover": opaque) as the kPigmentLaw json; empty when F was given by hand.
  std::string pigment_law;
  std::vector<db::Derived> toDerived() const;
  /// "foreground: ..." / "background: ..." when either stroke is suspect, else empty.
  std::string suspectReason() const;
};

/// The automatic registration of a pair's "before" photo, as extraction does it without a
/// manual alignment (ORB features + RANSAC around `region`): the homography from before-photo
/// px to capture px, row-major (db::Annotation::before_alignment's form), or nullopt when too
/// few features match. Throws ExtractError when the before photo does not cover the region.
std::optional<std::array<double, 9>> registerBeforePhoto(const cv::Mat& photo, const cv::Mat& before_photo,
                                                        const cv::Rect& region, const ExtractParams& p = {});

/// Single stroke (§4.1). photo: the decoded capture (8-bit BGR or gray).
ShapeResult extractShape(const cv::Mat& photo, const db::Annotation& a, const ExtractParams& p = {});

/// Crossing pair (§4.2). before_photo: the "before" capture or empty.
PairResult extractPair(const cv::Mat& photo, const cv::Mat& before_photo, const db::Annotation& a,
                       db::Role role, const ExtractParams& p = {});

/// How a suggested spine's direction was chosen.
enum class SpineDirection {
  Hint,      ///< starts at the end nearer the caller's start hint
  DenseEnd,  ///< from the densely painted end (touch-down) to the dry, split end (lift-off)
  Guess,     ///< both ends about as dense: the end nearer the top-left (smaller x + y) first
};
const char* toString(SpineDirection d);
/// Ends whose coverage differs by less than this are "about as dense" (SpineDirection::Guess).
inline constexpr double kDenseEndMargin = 0.04;
/// A stroke at least this wide for its length gets the principal curve of its filled mask;
/// a narrower one the skeleton's path (which follows long, narrow strokes within 3%).
inline constexpr double kWideStroke = 0.2;
/// A wide stroke keeps the skeleton's path where it and the principal curve are this close
/// (Hausdorff, as a share of the width): a clean stroke whose skeleton follows its middle.
inline constexpr double kSkeletonAgrees = 0.15;

struct SpineSuggestion {
  runtime::Polyline spine;
  SpineDirection direction = SpineDirection::Guess;
  /// Share of the filled body near the first / last end that the mask covers (paint between
  /// a dry end's bristle lanes is missing), in the spine's final direction.
  double front_coverage = 0, back_coverage = 0;
  double width = 0;  ///< px, the filled body's widest
  bool principal_curve = true;  ///< the principal curve of the filled body; false: the skeleton's path
};

/// A spine suggested from a stroke mask alone. Wide strokes (width >= kWideStroke of the
/// length): the principal curve of the FILLED mask (the
/// gaps between dry-brush lanes bridged, holes filled, hairs off the split end trimmed),
/// fitted from the principal axis and from the skeleton's longest path (the nearer to the
/// body's pixels wins), its ends run on to the body's edge. Not the skeleton of the ragged
/// mask: on a wide, short flat-brush stroke that runs corner to corner, along an edge or
/// zig-zags through the dry end. Narrower strokes: the longest path of the skeleton of the
/// smoothed mask, forked ends trimmed and run on into the tips. Direction: from the end nearer start_hint; without one from
/// the dense end to the dry end; where the two are about as dense, from the end nearer the
/// top-left (said: SpineDirection::Guess). Throws ExtractError on an empty mask.
SpineSuggestion suggestSpineFor(const cv::Mat& mask, std::optional<cv::Point2f> start_hint = std::nullopt);
/// suggestSpineFor(...).spine.
runtime::Polyline suggestSpine(const cv::Mat& mask, std::optional<cv::Point2f> start_hint = std::nullopt);

/// The automatic mask threshold on a flat-fielded lightness image (L*): paper and stroke
/// levels from an Otsu split, then mask_contrast_fraction of the way from paper to stroke.
double autoMaskThreshold(const cv::Mat& lightness, const ExtractParams& p = {});

/// The raw paint of a flat-fielded lightness image (L*) as extraction takes it: lightness
/// (blurred by 0.8 px against sensor noise) under `threshold`. CV_8UC1 0/255.
cv::Mat paintMask(const cv::Mat& lightness, double threshold, const ExtractParams& p = {});
/// The faint paint around it (dry trails): lightness under paper by
/// ExtractParams::trail_contrast_fraction of the contrast and 4 sigma of the paper's noise.
/// Empty where that is off or not above `threshold`. For strokeMask's `faint`.
cv::Mat faintPaint(const cv::Mat& lightness, double threshold, const ExtractParams& p = {});

/// The stroke extraction keeps from a raw binary mask (nonzero = paint): specks opened away,
/// the component the spine runs through (without a spine, the largest), and components
/// within join_distance px of it. CV_8UC1 0/255, raw's size. Throws ExtractError when
/// nothing is left. (The studio previews a shape's mask with it.)
/// With `faint` (faintPaint), the faint pieces that run on from the stroke beyond its outline
/// and touch no other mark join it (a dry end's bristle trails).
cv::Mat strokeMask(const cv::Mat& raw, const runtime::Polyline& spine, const ExtractParams& p = {},
                   const cv::Mat& faint = {});

/// Flat-fielded colour of an area of a photo: paper white becomes 1 in every channel.
/// CV_32FC3 BGR, the area's size.
cv::Mat flatField(const cv::Mat& photo, const cv::Rect& area, const ExtractParams& p = {});
/// CIELAB L* (0..100) of a flat-fielded CV_32FC3 image.
cv::Mat lightnessOf(const cv::Mat& bgr01);

// --- whole libraries -------------------------------------------------------------------------

struct ExemplarOutcome {
  std::int64_t id = 0;
  std::string medium, name;
  db::Role role = db::Role::Shape;
  bool extracted = false;
  std::string reason;                ///< why it failed
  std::string suspect;               ///< extracted, but suspect: why
  double seconds = 0;
};
struct ExtractionReport {
  int extracted = 0, failed = 0, suspect = 0;  ///< extracted includes suspect
  std::vector<ExemplarOutcome> outcomes;
};
struct ExemplarFilter {
  std::optional<std::string> medium;    ///< only this medium (by name)
  std::optional<std::string> exemplar;  ///< only this exemplar (by name)
};
/// done, total, the exemplar just finished.
using Progress = std::function<void(int, int, const ExemplarOutcome&)>;

/// Extracts every matching exemplar: decodes its capture, extracts, and writes all derived
/// records with one Library::replaceDerived (state Extracted, or Suspect with the reason when
/// a stroke's quality figures are over ExtractParams::quality), or Library::markFailed with
/// the reason on a clear failure; the others go on. Re-runnable. Throws ExtractError when
/// the filter names a medium or exemplar that does not exist.
ExtractionReport extractLibrary(db::Library& lib, const ExemplarFilter& filter = {},
                                const Progress& progress = {}, const ExtractParams& p = {});
/// What extraction computed for one exemplar, handed over before its records are stored
/// (exactly one of shape / pair is set): a caller measuring extraction (the sample media's
/// ground-truth test) reads it instead of extracting each exemplar a second time.
using ResultSink = std::function<void(const db::Exemplar&, const ShapeResult*, const PairResult*)>;
/// extractLibrary, handing each extracted exemplar's results to `sink` as well.
ExtractionReport extractLibrary(db::Library& lib, const ExemplarFilter& filter, const Progress& progress,
                                const ExtractParams& p, const ResultSink& sink);

}  // namespace realbrush::annotate
