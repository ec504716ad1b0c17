// Stroke interactions (§6): a new stroke smears the wet paint it crosses, a finger smudges
// what is there. Both work on the flattened canvas at t-1 (the recursion assumption, §3):
// overlap regions Ω_t = Q_t ∩ C_t, each matched to a smear or smudge exemplar of the medium
// by the §6.2 feature, the exemplar's operator warped onto the query's interaction region
// Π = Ω ∪ Ψ, background colours integrated along the stroke (§6.4) and composited.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/synthesis.hpp"

namespace realbrush::db {
class Library;
}

namespace realbrush::runtime {

/// Figure 11: how an overlap region sits in the query stroke. Across (a) separates the
/// stroke into two; AtStart / AtEnd (b) cover its first or last part; Side (c) touches one
/// side only; Inside (d) touches neither side; Whole (e) is the entire stroke.
enum class OverlapCase { Across, AtStart, AtEnd, Side, Inside, Whole };
const char* toString(OverlapCase c);

/// Parameters of interaction synthesis. Version 1.
struct InteractionSynthesisParams {
  int version = 1;
  /// An overlap region smaller than max(min_region_pixels, (min_region_width * mean query
  /// width)^2) is discarded: thin slivers along a neighbour's edge (case c) alias (§6.3).
  int min_region_pixels = 24;
  double min_region_width = 0.4;
  /// A region's area profile along the spine is cut at a cusp: a valley below cusp_ratio
  /// times the smaller of the peaks on either side (§6.1).
  double cusp_ratio = 0.45;
  double epsilon = 0.06;  ///< §6.4 colour integration weight w = 1 / (du + ε), u units
  bool mirror = true;     ///< also match each exemplar mirrored across its spine
  /// Transparent media (InteractionIndex::transparent) glaze over the paint under them
  /// (Composite::Glaze, painting.hpp); false: every medium covers.
  bool glaze = true;
};

namespace detail {
struct InteractionData;  // private: src/interaction/interaction_data.hpp
}

/// The smear and smudge exemplars of one medium, loaded once: each exemplar's feature and
/// its operators resampled onto the interaction frame (below), so painting never touches
/// SQL or the exemplar's full-size images.
class InteractionIndex {
 public:
  /// Every extracted smear and smudge exemplar of `medium`; broken ones are skipped and
  /// named in skipped(). A medium with none gives an empty index (it paints, but does not
  /// smear or smudge). Throws IndexError for an unknown medium.
  static InteractionIndex load(const db::Library& library, const std::string& medium);
  static InteractionIndex fromData(std::shared_ptr<detail::InteractionData> data);
  /// No exemplars (a medium that does not interact).
  static InteractionIndex empty(const std::string& medium);

  const std::string& medium() const;
  int smearCount() const;
  int smudgeCount() const;
  /// The medium's pigment filters the paper rather than covering it (watercolor, ink): the
  /// mixing law extraction judged on most of its smudge pairs (derived "pigment_law").
  /// False when no pair says.
  bool transparent() const;
  const std::vector<std::string>& skipped() const;
  /// What the index holds of each pair, in load order.
  struct PairSummary {
    std::string name;
    bool smudge = false;       ///< else a smear pair
    float trailing_ratio = 0;  ///< the trail's length over the overlap's, L(Ψ) / L(Ω)
  };
  std::vector<PairSummary> pairs() const;
  /// The same index without the smear or smudge pair named `exemplar_name` (hold-one-out:
  /// rb-eval's smear and smudge studies). Throws IndexError when there is no such pair.
  InteractionIndex without(const std::string& exemplar_name) const;
  const detail::InteractionData& data() const { return *data_; }

 private:
  explicit InteractionIndex(std::shared_ptr<const detail::InteractionData> d) : data_(std::move(d)) {}
  std::shared_ptr<const detail::InteractionData> data_;
};

/// Glaze for a transparent medium (when the params allow it), cover otherwise.
enum class Composite;
Composite compositeFor(const InteractionIndex& index, const InteractionSynthesisParams& params);

/// One interaction region of a query stroke, in canvas px.
struct InteractionRegion {
  OverlapCase kind = OverlapCase::Across;
  cv::Rect rect;         ///< the stroke's rect (the frame of the masks below)
  cv::Mat omega;         ///< Ω_t^i, CV_8UC1 0/255, with the notches inside its frame filled
  cv::Mat trailing;      ///< Ψ_t^i, CV_8UC1 0/255 (may be all zero)
  derived::InteractionGeometry geometry;  ///< p1..p7 and the eight polylines, canvas px
  float u_first = 0, u_last = 0;          ///< Ω's extent along the query's u
  int area = 0;                           ///< painted px of Ω
  std::string exemplar;                   ///< matched exemplar (empty before matching)
  double distance = 0;                    ///< RMS difference of the two §6.2 squares
  bool mirrored = false;
};

/// What happened to one stroke's overlaps: regions used, and every region left out with
/// the reason ("region at u 0.41-0.44: 12 px, below the 40 px threshold").
struct InteractionReport {
  std::vector<InteractionRegion> regions;
  std::vector<std::string> discarded;
  nlohmann::json toJson() const;
};

/// §6.1 and §6.3 without matching: Ω_t = Q ∩ coverage (CV_8UC1 over stroke.rect, nonzero =
/// painted at t-1), connected components cut at cusps, small regions discarded, the rest
/// classified and vectorized, sorted by u. Trailing regions get `trailing_ratio` times
/// L(Ω) (the matched exemplar's ratio; painting passes each region's own).
InteractionReport findOverlapRegions(const SynthesizedStroke& stroke, const cv::Mat& coverage,
                                     const InteractionSynthesisParams& params = {}, double trailing_ratio = 1.0);

/// Paints a stroke with smearing (§6.5): the canvas under it is read, every overlap region
/// matched to a smear exemplar, background colours integrated and mixed into the stroke's
/// colour by the warped smearing operator, regions in order of u, then the stroke is
/// composited. Changes no pixel outside the stroke's Q. On an empty canvas, or with an
/// index without smear exemplars, the result equals paintStroke's.
InteractionReport paintSmearing(Canvas& canvas, const SynthesizedStroke& stroke, const InteractionIndex& index,
                                const InteractionSynthesisParams& params = {});

/// Smudges the canvas (§6.6) under a footprint (strokeFootprint): no new pigment; alpha
/// from the warped smudging operator times the warped attenuation mask, colour the
/// integrated background colour. Changes no pixel outside the footprint's Q. Throws
/// IndexError when the index has no smudge exemplars.
InteractionReport smudge(Canvas& canvas, const SynthesizedStroke& footprint, const InteractionIndex& index,
                         const InteractionSynthesisParams& params = {});

}  // namespace realbrush::runtime
