// The optional quality pass over a synthesized stroke (§5.2): multiscale patch-based texture
// synthesis that starts from the warped and merged stroke and re-synthesizes its opacity from
// the exemplar pieces it was made of, so texture that the warp stretched or bent, or that a
// cross-fade blurred, is laid again at the photographed grain. The paper's constraints:
// index masks (interior from interior, boundary from boundary), a distance constraint to the
// warp's correspondence, rotation windows about the brush's principal angle, and colour
// correction (paper stays paper outside the initial guess; at coarse scales local colour
// transfer pulls the density back to the initial guess).
#pragma once

#include <cstdint>

#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/synthesis.hpp"

namespace realbrush::runtime {

/// Parameters of the quality pass. Version 1. Lengths in px of the scale being synthesized.
struct QualityParams {
  int version = 1;
  int levels = 3;             ///< scales: 1, 1/2, 1/4 (the coarsest first)
  int patch = 7;              ///< patch side at every scale, odd
  int coarse_iterations = 3;  ///< search + vote rounds at each coarser scale
  int fine_iterations = 2;    ///< at full size
  /// Index masks: a pixel is interior when its distance from the mask's boundary is over
  /// tau times the largest such distance (in the stroke and in each exemplar alike).
  float tau = 0.25f;
  /// Rotation windows about the brush's principal angle: a matched patch turns with the
  /// exemplar's spine to the stroke's, give or take this (degrees), tried every step.
  float interior_window_deg = 30.f;
  float boundary_window_deg = 10.f;
  float rotation_step_deg = 15.f;
  /// Distance constraint: a patch comes from within this many stroke widths of the point the
  /// warp took the pixel from (measured in the stroke's own frame, along and across).
  float max_shift = 0.35f;
  /// Weight of that distance in the search, relative to the patches' typical difference: a
  /// shift of max_shift costs this share of it. 0: only the hard limit.
  float shift_weight = 0.5f;
  /// Weight of a patch's turn off the principal angle, as shift_weight: a turn to the interior
  /// window's edge costs this share of a shift of max_shift.
  float turn_weight = 1.0f;
  /// Each piece offers patches this many query samples past its ends (the melding zone;
  /// synthesis cross-dissolves over 3). Wider lets a piece's photographed continuation, which
  /// the stroke did not use, reach into its neighbour's part.
  float meld_samples = 3.f;
  int pca_dims = 8;           ///< patch descriptors are projected on this many principal axes
  int neighbours = 6;         ///< kNN per search; the first that meets the constraints is taken
  /// Approximate search: a neighbour within (1 + eps) of the nearest distance is accepted.
  float search_eps = 1.0f;
  /// The last vote at full size weighs the patches over a pixel by a Gaussian of this sigma
  /// (px) about their centres: small keeps the photographed grain, large averages it.
  float final_sigma = 0.5f;
  int colour_window = 5;      ///< local colour transfer windows, px at each coarse scale (overlapping)
};

/// What the pass did (for traces and tests).
struct QualityReport {
  int patches = 0;        ///< source patches indexed, all scales
  int searches = 0;       ///< target patches searched, all scales and rounds
  int unmatched = 0;      ///< searches with no candidate inside the constraints (kept as they were)
  double milliseconds = 0;
};

/// Re-synthesizes `stroke`'s opacity (and rescales its chroma, premultiplied, to match) in
/// place; its rect, Q's outline (Q only loses pixels whose opacity falls to nothing), u,v,
/// shape and trace are kept. `index` must be the medium the stroke was synthesized from (its
/// segments name the exemplars). Deterministic for a given seed (which jitters where source
/// patches are taken). A stroke without segments or pixels is left as it is.
QualityReport refineStroke(const MediumIndex& index, SynthesizedStroke& stroke, std::uint64_t seed,
                           const QualityParams& params = {});

}  // namespace realbrush::runtime
