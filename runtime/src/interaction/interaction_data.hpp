// Private: the interaction frame shared by exemplars and queries, and what an
// InteractionIndex holds in memory.
//
// The interaction frame of a region is built in the foreground stroke's own u,v: Ω spans
// v_lo..v_hi across the stroke (t = 0..1 maps that span), and at each t runs from its
// upstream boundary up(t) to its downstream boundary down(t). Those two curves and the two
// sides t = 0, t = 1 are the six overlap polylines of §6.3 expressed in u,v; the trailing
// region continues beyond down(t) for L(Ψ). A point of Π has frame coordinates (s, t):
// s = 0..1 across Ω from upstream to downstream, s = 1..2 along Ψ. Warping an operator
// from the exemplar onto the query (§6.5) maps equal (s, t) onto each other: the polylines
// are the control curves, linear interpolation in the stroke's u,v in between.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"

namespace realbrush::runtime::detail {

inline constexpr int kFrameBins = 32;      ///< t bins of up(t) / down(t)
inline constexpr int kGridS = 96;          ///< canonical operator grid: s in 0..2
inline constexpr int kGridT = 32;          ///< t in 0..1

struct RegionFrame {
  float v_lo = -1, v_hi = 1;
  std::vector<float> up, down;  ///< kFrameBins values each, u units
  float trail = 0;              ///< L(Ψ), u units (0: no trailing region)
  float vAt(float t) const { return v_lo + t * (v_hi - v_lo); }
  float upAt(float t) const;
  float downAt(float t) const;
  /// t where the spine (v = 0) runs through Ω, else the middle.
  float spineT() const;
  /// L(Ω) as §6.3: the mean u extent at the two sides and on the spine.
  float overlapLength() const;
};

/// The frame of a region from its Ω mask and the foreground u,v (CV_32FC2, NaN outside),
/// both over one frame. `open_lo` / `open_hi`: Ω goes on past its lowest / highest v under
/// another pass of the same stroke (a scribble), so the frame reaches that side of the
/// stroke (v -1 / 1). Throws GeometryError when Ω has no pixel with u,v.
RegionFrame frameOf(const cv::Mat& omega, const cv::Mat& uv, bool open_lo = false, bool open_hi = false);

/// Mean rib width (left plus right) of a vectorization, px; 0 without samples.
double meanWidth(const Vectorization& vec);

/// Trailing end u at t: down(t) + trail * taper(t), the taper curving the region's end in
/// towards p7 on the spine (§6.3).
float trailingEnd(const RegionFrame& f, float t);

/// (u, v) -> image point on a vectorization (u of its samples, v -1 left .. 1 right along
/// the ribs): the inverse of its u,v map, exact at the ribs.
cv::Point2f pointAt(const Vectorization& vec, float u, float v);

/// The key points p1..p7 and eight polylines of a frame on its stroke's vectorization.
derived::InteractionGeometry geometryOf(const RegionFrame& f, const Vectorization& vec);

/// An exemplar operator (CV_32FC1 over the crop) resampled onto the kGridT x kGridS
/// canonical grid of its frame (rows t, columns s in 0..2); 0 where the frame leaves it.
cv::Mat canonicalGrid(const cv::Mat& op, const RegionFrame& f, const Vectorization& vec);

/// Bilinear lookup in a canonical grid at (s, t); s outside 0..2 or t outside 0..1 gives 0.
float sampleGrid(const cv::Mat& grid, float s, float t);

/// Figure 11's case of a region: which sides of the stroke's outline it touches, whether it
/// reaches the stroke's start or end, and the fraction of the stroke it covers.
OverlapCase classify(bool left, bool right, bool at_start, bool at_end, double area_fraction);

/// Bounding boxes of a stroke's pixels by bins of u, over the stroke's rect: the part of the
/// raster a stretch of the stroke can touch. A scribble's raster is far larger than any
/// stretch of it; work on a region stays inside its stretch, so a stroke's cost grows with
/// its length, not with its raster times its regions.
class URects {
 public:
  URects() = default;
  URects(const cv::Mat& uv, int bins);
  /// The bins of a stroke: ~2 px of its length each (findRegions' area-profile bins).
  static int binsFor(const SynthesizedStroke& stroke);
  int bins() const { return n_; }
  int bin(float u) const { return std::clamp(static_cast<int>(u * float(n_)), 0, n_ - 1); }
  /// Box of the pixels with bin(u) in [b0, b1]; empty when there are none.
  cv::Rect ofBins(int b0, int b1) const;
  cv::Rect of(float u0, float u1) const { return ofBins(bin(u0), bin(u1)); }

 private:
  int n_ = 1;
  std::vector<cv::Vec4i> box_;  ///< x0, y0, x1, y1 inclusive; x1 < x0 when empty
};

/// A region of a query stroke while it is being worked on.
struct RegionWork {
  InteractionRegion region;
  RegionFrame frame;
  cv::Rect bounds;  ///< Π's bounding box in the stroke's rect (Ω's until setTrailing)
};

/// Overlap regions of a stroke (§6.1) with frames, without trailing regions; every region
/// left out is explained in `discarded`. `ur`: URects(stroke.uv, URects::binsFor(stroke)).
std::vector<RegionWork> findRegions(const SynthesizedStroke& stroke, const cv::Mat& coverage,
                                    const InteractionSynthesisParams& p, const URects& ur,
                                    std::vector<std::string>& discarded);

/// Gives a region its trailing region Ψ (L(Ψ) = ratio L(Ω), inside the stroke, none at the
/// stroke's end) and its key points and polylines.
void setTrailing(RegionWork& w, const SynthesizedStroke& stroke, float ratio, const URects& ur);

struct InteractionExemplar {
  std::int64_t id = 0;
  std::string name;
  bool smudge = false;     ///< else smear
  cv::Mat feature;         ///< CV_32FC1 2*size x size (channel 1 over channel 2)
  cv::Mat feature_mirror;  ///< the same mirrored across the spine
  /// Channel 1 holds the "before" photo's intensities; without one only channel 2 (the
  /// strokes around) is compared (§6.2: the feature reduces to one channel).
  bool has_before = false;
  cv::Mat op;              ///< canonical smearing or smudging operator
  cv::Mat attenuation;     ///< canonical attenuation (smudge; empty for smear)
  float trailing_ratio = 0;  ///< L(Ψ) / L(Ω) of the exemplar
};

struct InteractionData {
  std::string medium;
  std::vector<InteractionExemplar> exemplars;
  std::vector<std::string> skipped;
  int filter_votes = 0, cover_votes = 0;  ///< smudge pairs' judged mixing law
};

/// An exemplar from decoded images in its crop frame: foreground vectorization and u,v,
/// Ω and Ψ masks, operator (and attenuation for smudges), stored feature, stored
/// interaction geometry. Throws GeometryError naming what is unusable.
InteractionExemplar prepareInteraction(std::int64_t id, const std::string& name, bool smudge,
                                       const Vectorization& fg, const cv::Mat& fg_uv, const cv::Mat& omega,
                                       const cv::Mat& op, const cv::Mat& attenuation, const cv::Mat& feature,
                                       const derived::InteractionGeometry& geometry, bool has_before = true);

}  // namespace realbrush::runtime::detail
