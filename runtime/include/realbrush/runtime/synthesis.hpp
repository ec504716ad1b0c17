// Single-stroke synthesis (§5, §5.1): a query spine in, a stroke that looks like the
// photographed medium out. Piecewise matching (Lu et al. 2012): kNN candidates per query
// sample, dynamic programming over the query for the sequence of overlapping exemplar
// segments, warping by u,v, merging by alpha blending.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "realbrush/runtime/color.hpp"
#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/library_index.hpp"

namespace realbrush::runtime {

/// A stroke to synthesize, in canvas px. Width per point: `widths` when given, else
/// base * pressure response, base = `width` or the medium's typical width times brush_size.
struct StrokeQuery {
  Polyline points;
  std::vector<float> pressure;  ///< empty or one per point, 0..1
  std::vector<float> widths;    ///< empty or one per point, full width in px
  std::optional<float> width;
  float brush_size = 1.0f;
  std::uint64_t seed = 0;       ///< breaks near-ties between matches, deterministically
};

/// Alpha: cross-dissolve in the overlaps (default). Seam: a minimum-difference seam across
/// each overlap, feathered over ~1 px, then gradient-domain compositing in the overlap (the
/// graph-cut option of §5.1 with Kwatra et al. 2003's Poisson step; SynthesisParams::
/// gradient_domain turns the second half off).
enum class MergeMode { Alpha, Seam };

/// Parameters of synthesis. Version 2. Costs are in squared feature units per sample
/// (features are scale free: a quarter width of width error ~ 2 units); samples are a
/// tenth of a width apart.
struct SynthesisParams {
  int version = 3;
  int candidates = 24;            ///< kNN per query sample
  int successors = 24;            ///< best states at a sample whose continuations are kept
  float switch_cost = 30.f;       ///< per new segment
  float appearance_weight = 20.f; ///< join discontinuity (squared opacity bins) weight
  /// Least samples in a piece before the path may switch to another (fewer only where the
  /// whole query is too short for two such pieces): no slivers.
  int min_piece = 8;
  /// Per sample that repeats an exemplar range this stroke already used: no zippers.
  float reuse_cost = 20.f;
  /// Seeded per-exemplar cost per sample, 0..variety: a different seed takes a different
  /// near-best path, not only a different tie-break.
  float variety = 1.5f;
  /// Seeded cost of each exemplar start, 0..start_variety: the few best starts of a stroke
  /// differ by a few percent of its cost, so each seed (each stroke of a drawing) begins with
  /// one of them, not always the same photographed block.
  float start_variety = 60.f;
  /// Pieces may also be used mirrored across their spine (what was left of the spine on the
  /// right): twice the material, so a long stroke repeats less. Off: only as photographed.
  bool mirror_pieces = true;
  float mirror_cost = 0.5f;  ///< per sample of a mirrored piece, over the same piece as photographed
  /// Per sample taken where the exemplar's ribs fold (a spine along an edge, a hook): such a
  /// piece paints its photo twisted, so it is used only where nothing else fits.
  float fold_cost = 15.f;
  /// Per sample, times ln(query width / exemplar width)^2: pieces photographed near the
  /// width painted keep their grain (paper tooth, bristles) at its photographed size; a
  /// piece scaled 2x costs about 1 a sample at the default.
  float scale_cost = 2.f;
  int overlap_samples = 3;        ///< cross-dissolve half-width at a join, samples
  /// In a cross-dissolve, a pixel where the pieces disagree (one paints, the other shows
  /// paper: outlines or dry gaps that differ) goes to the piece that weighs more, in the
  /// share of the disagreement |a1 - a2|, instead of a half-opaque ghost of each.
  bool cut_disagreements = true;
  int smooth_iterations = 6;      ///< Laplacian passes on the query spine (2 px spacing)
  MergeMode merge = MergeMode::Alpha;
  bool gradient_domain = true;    ///< with MergeMode::Seam: re-solve each overlap's opacity (Poisson)
  bool naive = false;             ///< Table 1 baseline: one straight exemplar stretched
  /// Colour model. Paper (§5): L_f = L, a_f = αa_t, b_f = αb_t with the medium's ink
  /// lightness, so every colour paints as dark as the photographed ink (a yellow comes out
  /// brown). UserLightness keeps the user's colour (its L too) as the ink and takes only
  /// the texture (opacity) from the exemplars. Both are lightness-only ("L"). Full is
  /// UserLightness plus the exemplars' chroma relative to their dominant pigment (their
  /// "chroma" records), laid on the user's colour per pixel: sparkles, hue shifts and
  /// two-tone strokes keep their deviation from the body colour. Media extracted without
  /// chroma records paint as UserLightness. UserLightness stays the default: pictures
  /// painted before repaint the same, and a medium's photo chroma noise or colour cast is
  /// never laid on a colour unasked.
  enum class ColourModel { Paper, UserLightness, Full } colour_model = ColourModel::UserLightness;
};

/// Which exemplar piece covers which part of the query (for --trace).
struct SegmentTrace {
  std::string exemplar;
  std::int64_t exemplar_id = 0;
  int query_first = 0, query_last = 0;        ///< query samples, inclusive
  float exemplar_first = 0, exemplar_last = 0;  ///< exemplar samples they map to
  float scale = 1;  ///< query px per exemplar px (the piece is scaled by this, both ways)
  bool mirrored = false;  ///< used mirrored across its spine (its left side on the stroke's right)
};

/// The synthesized stroke over `rect` (canvas px; may reach outside the canvas).
struct SynthesizedStroke {
  cv::Rect rect;
  cv::Mat Q;        ///< CV_8UC1, 255 where the stroke is (query mask)
  cv::Mat uv;       ///< CV_32FC2, u 0..1 along, v -1..1 across; NaN outside the quads
  cv::Mat alpha;    ///< CV_32FC1, opacity 0..1 for compositing (0 outside Q)
  Lab target;       ///< the user's colour in CIELAB
  Lab ink;          ///< colour composited with `alpha`: over white it reproduces C_f
  /// CV_32FC3 over rect, or empty: the exemplars' chroma deviation from their pigment,
  /// premultiplied by opacity and cross-dissolved as alpha is (colour model Full with chroma
  /// records only): channel 0 the saturation change along the pigment's hue, relative to its
  /// chroma; channels 1, 2 the (a*, b*) deviation across it. inkImage() lays it on the ink.
  cv::Mat chroma;
  /// The query's matching samples with ribs, canvas px; sample i has u = i / (n - 1), the
  /// u of `uv` (interactions place their key points and polylines with it).
  Vectorization shape;
  std::vector<SegmentTrace> segments;
  int query_samples = 0;
  double cost = 0;
};

/// Synthesized lightness L over white paper, CV_32FC1 over stroke.rect: 100 - alpha (100 - L_ink).
cv::Mat lightnessOf(const SynthesizedStroke& stroke);
/// Foreground colour C_f (CIELAB, CV_32FC3) by the paper's formula from that lightness.
/// Computed on request: painting needs only alpha and the ink.
cv::Mat foregroundColourOf(const SynthesizedStroke& stroke);

/// The colour composited with alpha at each pixel (CIELAB CV_32FC3 over stroke.rect): the
/// ink, where the stroke carries chroma (colour model Full) with its a*, b* scaled by
/// 1 + saturation change and the across-hue deviation added, both / max(alpha, 0.25).
cv::Mat inkImage(const SynthesizedStroke& stroke);

/// A query shorter than about its width (a tap, a click, a 3 px drag) paints a dab:
/// one of the stubbiest exemplars whole, pressed along to the dab and scaled across to the brush.
/// Throws GeometryError for a query that cannot be painted (no points, non-finite
/// coordinates, widths or pressure out of range). `clip` limits the
/// raster work to a canvas rectangle (empty = no clip).
SynthesizedStroke synthesizeStroke(const MediumIndex& index, const StrokeQuery& query, Rgb8 colour,
                                   const SynthesisParams& params = {}, cv::Rect clip = {});

/// The footprint of a stroke without paint (a finger's smudge, §6.6): the query's shape and
/// u,v as synthesizeStroke places them, Q = every pixel the ribs reach, alpha 1 there, no
/// matching. Throws GeometryError as synthesizeStroke does.
SynthesizedStroke strokeFootprint(const MediumIndex& index, const StrokeQuery& query,
                                  const SynthesisParams& params = {}, cv::Rect clip = {});

}  // namespace realbrush::runtime
