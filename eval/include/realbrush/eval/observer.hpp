// The automatic observer of the realism study (paper §7, Table 1): it plays the subject of a
// two-alternative forced choice. Shown a guide of real strokes and a pair of strokes, it picks
// the one more like the guide, from statistics a person sees: outline roughness, end shape,
// texture spectra along and across the stroke, dry gaps, fine contrast, seams, stretch and
// the opacity distribution. Everything is measured in the stroke's own frame (straightened
// along its spine at 1 px), so a curved stroke and a straight one compare. eval/README.md.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/geometry.hpp"

namespace realbrush::eval {

/// How the stroke frame samples the image: a grid of `scale` px cells, shifted by
/// offset_u / offset_v px and with its across axis turned by `angle` radians. The identity
/// grid presents a stroke; a jittered one makes the "differently resampled copy" control.
struct FrameGrid {
  double scale = 1.0;
  double offset_u = 0.0, offset_v = 0.0;
  double angle = 0.0;
};

/// A presentation grid: every stroke the observer sees (guide, real, candidates) is
/// re-rasterized once on a random grid: sub-pixel offset, scale 1 +- 2%, turned up to +-1
/// degree. So no stroke is sharper for being shown pixel-aligned, and the observer cannot
/// judge absolute scale finer than a person looking at a screen does.
FrameGrid presentationGrid(std::mt19937_64& rng);
/// The control's grid: another, independent presentation grid (the control is T
/// re-rasterized a second time: same stroke, same texture, other pixels).
FrameGrid controlGrid(std::mt19937_64& rng);

/// A stroke's opacity (CV_32FC1, 0..1, image frame) resampled into its frame: column k is
/// the point at arc length -margin + (k + offset_u) * scale along `spine` (extended straight
/// past its ends), row j the point (j - half_rows + offset_v) * scale along the left normal.
/// Prefiltered (Gaussian, sigma 0.6 px: prefilter()) and bilinear, 0 outside the image; an
/// image shown many times may be prefiltered once and passed with `prefiltered` true.
/// Throws runtime::GeometryError for a spine shorter than 2 px.
cv::Mat straighten(const cv::Mat& opacity, const runtime::Polyline& spine, double half_height,
                   double margin, const FrameGrid& grid = {}, bool prefiltered = false);
/// straighten's prefilter.
cv::Mat prefilter(const cv::Mat& opacity);

/// Names of the statistics strokeFeatures returns, in order.
const std::vector<std::string>& featureNames();

/// The statistics of one straightened stroke (see featureNames and eval/README.md). All are
/// scale-free (ratios, or lengths over the stroke's median width). An empty stroke (no
/// opacity) gives NaN everywhere.
std::vector<double> strokeFeatures(const cv::Mat& straight);

/// Parameters of the observer. Version 1.
struct ObserverParams {
  int version = 1;
  double clip_z = 4.0;        ///< a feature's |z| counts at most this much
  double min_spread = 0.05;   ///< floor of a feature's spread, times |its centre| (+1e-4)
  /// Distance = (mean over features of min(|z|, clip_z)^power)^(1/power): above 2 the most
  /// abnormal statistics weigh most, as a person notices the one thing that is off.
  double power = 4.0;
};

/// The observer: a guide of real strokes' statistics; a candidate's distance is a power mean
/// of its clipped z-scores over the features the guide measured (robust centre and spread:
/// median and 1.4826 MAD, floored at the guide's standard deviation / 2 and min_spread |centre|).
class Observer {
 public:
  explicit Observer(const std::vector<std::vector<double>>& guide, const ObserverParams& p = {});
  double distance(const std::vector<double>& features) const;
  /// Per feature z-score (signed, unclipped): what gave a candidate away.
  std::vector<double> zScores(const std::vector<double>& features) const;
  /// 0 when `a` is more like the guide, 1 when `b` is; an exact tie is broken by `rng`.
  int choose(const std::vector<double>& a, const std::vector<double>& b, std::mt19937_64& rng) const;

 private:
  std::vector<double> centre_, spread_;
  std::vector<bool> used_;
  ObserverParams params_;
};

/// Accuracy with a 95% bootstrap interval over targets (each target's trials stay together).
struct Accuracy {
  double mean = 0, low = 0, high = 0;
  int trials = 0, targets = 0;
};
/// `correct[t]` holds target t's trials (1 = the observer picked the real stroke).
Accuracy bootstrapAccuracy(const std::vector<std::vector<int>>& correct, int resamples = 2000,
                           std::uint64_t seed = 1);

}  // namespace realbrush::eval
