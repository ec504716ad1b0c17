// Stroke geometry shared by exemplars (annotate/) and queries (runtime/): polylines,
// vectorization into samples t = {x, l, r} with ribs (§4.1), and the u,v parameterization.
// Lives in runtime/ because the painting runtime must stand alone (DESIGN.md).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace realbrush::runtime {

/// A geometric precondition failed (too short, self-intersecting, outside the mask...).
/// The message says what; callers add which exemplar or stroke.
class GeometryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using Polyline = std::vector<cv::Point2f>;

double polylineLength(const Polyline& p);
/// Laplacian smoothing with fixed end points; `iterations` passes of weight 0.5.
Polyline smoothPolyline(const Polyline& p, int iterations);
/// Resamples to points `spacing` apart along the arc (first and last kept).
Polyline resampleBySpacing(const Polyline& p, double spacing);
/// Resamples to exactly n >= 2 points evenly spaced along the arc.
Polyline resampleCount(const Polyline& p, int n);
/// True when two non-adjacent segments cross.
bool selfIntersects(const Polyline& p);

/// One sample of a vectorized stroke: spine point x, left and right outline points l, r.
/// "Left" is the side of the normal (d.y, -d.x) for travel direction d, in image
/// coordinates (y down): travelling +x, left is up.
struct Sample {
  cv::Point2f x, l, r;
};

/// A vectorized stroke: samples along the spine from start (u = 0) to end (u = 1).
struct Vectorization {
  std::vector<Sample> samples;
  /// u of each sample (normalized arc length of the spine), same size as samples.
  std::vector<float> u;
  /// Width at each sample, |l - x| + |r - x|.
  std::vector<float> widths() const;
  Polyline spine() const;
  double length() const;
};

/// Parameters of exemplar vectorization. Version 1.
struct VectorizeParams {
  int version = 1;
  double sample_spacing = 4.0;     ///< px between samples (clamped to keep 30..100 samples)
  int min_samples = 30;
  int max_samples = 100;
  int smooth_iterations = 8;       ///< spine smoothing before resampling
  double outline_margin = 2.0;     ///< px added outside the mask to keep boundary effects
  double spine_tolerance = 3.0;    ///< px the smoothed spine may stray outside the outline
  double min_length = 12.0;        ///< px; shorter strokes are refused as too small
  double max_overshoot = 0.25;     ///< fraction of the spine allowed past the mask's ends (trimmed)
  int recenter_iterations = 1;     ///< passes moving the spine to the middle of its ribs (0..5)
  /// Most a rib may be longer than a neighbour, per px along the spine (0 = no limit; 0..10):
  /// single ribs cast far along a ragged outline fold the u,v.
  double max_rib_slope = 1.5;
};

/// Vectorizes a stroke from its rough spine and binary mask (CV_8UC1, nonzero = stroke):
/// smooths and resamples the spine, extracts the outline (+margin), casts ribs from each
/// sample to the left and right outline, greedily, never crossing a neighbour rib.
/// Throws GeometryError when the spine leaves the mask, self-intersects, or is too short.
Vectorization vectorize(const Polyline& rough_spine, const cv::Mat& mask,
                        const VectorizeParams& params = {});

/// A vectorization for a query stroke with no mask: the spine (already smoothed and
/// resampled by the caller) with half-widths per point, ribs along the normals, shortened
/// where they would cross (tight curves).
Vectorization vectorizeFromWidths(const Polyline& spine, const std::vector<float>& half_widths);

/// Parameters of the u,v interpolation (multilevel B-spline approximation). Version 1.
struct UVParams {
  int version = 1;
  int levels = 7;          ///< MBA levels; the finest lattice is 2^(levels-1)+3 per side
  float rib_step = 1.0f;   ///< px between constraint points along each rib
  float max_fine_cell = 2.0f;  ///< px; levels are added until the finest cell is this small
  /// Where the fit folds it is re-solved as a harmonic map of the values around (the spine
  /// kept), within fold_repair_radius px of the fold, wider by as much each pass (0 = off; 0..20).
  int fold_repair_passes = 8;
  int fold_repair_radius = 3;  ///< px (1..50)
  /// Then passes of fold_repair_radius that also re-solve the spine pixels a fold sits on
  /// (trading exactness there for no fold; 0..20).
  int fold_release_passes = 6;
};

/// u,v for every pixel of `domain` (CV_8UC1, nonzero = where u,v are wanted), as CV_32FC2
/// of domain's size; NaN outside. u in [0,1] along the spine, v in [-1,1] left to right.
/// Exact at the samples' spine, outline and rib points within a pixel; fold-free when the
/// ribs do not cross; where the fit folds anyway it is repaired locally (UVParams).
cv::Mat computeUV(const Vectorization& vec, const cv::Mat& domain, const UVParams& params = {});

/// The stroke's region implied by the vectorization (union of sample quads), CV_8UC1.
cv::Mat rasterizeStroke(const Vectorization& vec, cv::Size size);

struct FoldReport {
  int checked_pixels = 0;
  int folded_pixels = 0;        ///< pixels where the Jacobian det of (u,v) has the wrong sign
  double min_jacobian = 0.0;
};
/// Checks the sign of the Jacobian of (u,v) over the valid pixels (forward differences).
/// With v = -1 on the left of travel (image y down), det d(u,v)/d(x,y) is positive on a
/// well-formed parameterization; a pixel counts as folded when its det is negative beyond
/// 1% of the median |det|. Pixels whose stencil touches a clamped value (u at 0 or 1, v at
/// -1 or 1: the tips and the margin beyond the outline) are flat there and not checked.
FoldReport checkFolds(const cv::Mat& uv);

}  // namespace realbrush::runtime
