// The interaction region of a crossing (§4.2, §6.3): overlap Ω = F ∩ B, trailing Ψ (the parts
// of F \ Ω beyond Ω along the foreground's u), and their vectorization into key points
// p1..p7 and eight polylines. Exemplar extraction (annotate/) and query strokes (runtime/)
// share this code so that both sides of a match are vectorized the same way.
#pragma once

#include <string>

#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::runtime {

struct InteractionRegions {
  cv::Mat overlap;   ///< Ω, CV_8UC1 0/255
  cv::Mat trailing;  ///< Ψ, CV_8UC1 0/255 (may be all zero)
};

/// Parameters of interaction vectorization. Version 1.
struct InteractionParams {
  int version = 1;
  int min_overlap_pixels = 16;  ///< a smaller Ω is refused (GeometryError "no overlap")
  float side_tolerance = 0.15f; ///< contour points within this of Ω's extreme v count as its side
};

/// Ω = F ∩ B (its largest connected component), Ψ = union of the components of F \ Ω whose
/// mean u (from the foreground's u,v) is beyond Ω's. F, B: CV_8UC1 nonzero = stroke;
/// fg_uv: CV_32FC2 as computeUV gives, same size. Throws GeometryError when Ω is empty or
/// smaller than params.min_overlap_pixels.
InteractionRegions interactionRegions(const cv::Mat& F, const cv::Mat& B, const cv::Mat& fg_uv,
                                      const InteractionParams& params = {});

/// Key points and the eight polylines of an interaction region, from Ω's and Ψ's contours
/// and the foreground's u,v: p5/p6 where the spine (v = 0) crosses Ω's upstream/downstream
/// edges, p1/p3 the upstream/downstream ends of Ω's left side (smallest v), p2/p4 of its
/// right side, p7 the far end of Ψ along the spine. Polylines follow the contours between
/// the key points (straight segments where the contour order is degenerate). With an empty
/// Ψ, p7 = p6 and the trailing polylines are empty.
derived::InteractionGeometry vectorizeInteraction(const cv::Mat& overlap, const cv::Mat& trailing,
                                                  const cv::Mat& fg_uv, const InteractionParams& params = {});

/// The §6.2 matching feature: a size x size square centred on Ω, oriented along the mean
/// foreground spine direction inside Ω (travel points down the square's rows), covering Ω
/// plus `padding` of its extent on each side; channel1 and channel2 (CV_32FC1, same size as
/// Ω) sampled into it. Returns CV_32FC1 of size x 2*size rows: channel 1 above channel 2.
/// Exemplars and queries must both use this so their squares compare.
cv::Mat interactionFeature(const cv::Mat& channel1, const cv::Mat& channel2, const cv::Mat& overlap,
                           const Vectorization& foreground, int size = 50, double padding = 0.5);

/// Checks an InteractionGeometry for use: finite key points, six non-empty Ω polylines whose
/// ends meet at the key points (within `tol` px), trailing polylines empty or ending at p7.
/// Returns an empty string when valid, else what is wrong.
std::string validateInteraction(const derived::InteractionGeometry& g, double tol = 1.5);

}  // namespace realbrush::runtime
