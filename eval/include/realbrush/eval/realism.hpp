// The realism study (paper §7, Table 1) on one medium of a library, hold-one-out: every
// shape exemplar T's own spine and paint width profile is repainted from the library
// without T, as RealBrush, as the naive baseline and as a filter (T's mask, one flat
// opacity); the control is T resampled on a different grid. The observer (observer.hpp)
// sees each against the real T with a guide of other real strokes. eval/README.md.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/eval/observer.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::db {
class Library;
}

namespace realbrush::eval {

/// A shape exemplar as the study shows it: opacity on white paper in its crop frame (padded
/// by `pad` px each side), masked to the stroke; spine and paint widths in the same frame.
struct ShapeTarget {
  std::int64_t id = 0;
  std::string name;
  cv::Mat opacity;                ///< CV_32FC1 0..1, 0 off the stroke
  cv::Mat mask;                   ///< CV_8UC1, the exemplar's mask, same frame
  runtime::Polyline spine;        ///< the vectorization's spine
  std::vector<float> paint_widths;  ///< per spine point, full width of paint along the rib, px
  std::vector<float> rib_widths;    ///< per spine point, |l - x| + |r - x| (the index's feature width)
  float max_rib_width = 0;
  float paper_lightness = 0, ink_lightness = 0;
};

/// Loads every extracted shape exemplar of `medium` that the runtime can index (its
/// skipped ones are left out). Throws runtime::IndexError for an unknown medium and
/// std::runtime_error naming the exemplar when a derived record cannot be decoded.
std::vector<ShapeTarget> loadShapeTargets(const db::Library& library, const std::string& medium, int pad = 40);

/// The conditions, in report order.
enum class Condition { RealBrush = 0, Naive = 1, Filter = 2, Control = 3 };
inline constexpr int kConditions = 4;
const char* toString(Condition c);

/// Parameters of the study. Version 1.
struct RealismParams {
  int version = 1;
  int trials_per_target = 12; ///< each with a fresh guide and fresh sampling grids
  int guide_size = 10;        ///< real strokes in a guide (other exemplars, at most all)
  /// A trial's guide is drawn from the target's `guide_pool` nearest other real strokes by
  /// shape (paint width, length, width / length, turning, end taper: what the repainted
  /// stroke shares with T), so the guide shows strokes like T, as a person would compare a
  /// stroke with its kind. 0 = from all other strokes.
  int guide_pool = 0;
  int max_targets = 0;        ///< 0 = every exemplar
  /// Control trials per target (0 = 4 x trials_per_target). The control needs no synthesis,
  /// and its expected accuracy is exactly 50%: more trials make it a sharper noise gauge.
  int control_trials = 0;
  bool control_only = false;  ///< measure only the control (no synthesis; seeds studies of the noise)
  std::uint64_t seed = 1;
  ObserverParams observer;
  bool keep_images = true;    ///< keep each target's grey renderings (contact sheet)
};

struct TargetResult {
  std::string name;
  std::string error;  ///< non-empty when the target could not be repainted (then no trials)
  std::array<std::vector<int>, kConditions> correct;  ///< per trial: 1 = the real one picked
  cv::Mat real, realbrush, naive, filter;             ///< opacity, padded crop frame (keep_images)
  int segments = 0;                                   ///< RealBrush pieces
};

/// Which of Table 1's studies a report is: single strokes, smearing (a stroke across wet
/// paint) or smudging (a finger through it). interaction_study.hpp runs the other two.
enum class Study { Shape = 0, Smear = 1, Smudge = 2 };
const char* toString(Study s);

struct RealismReport {
  std::string medium;
  Study study = Study::Shape;
  std::vector<TargetResult> targets;
  std::array<Accuracy, kConditions> accuracy;
  /// Per condition: mean over trials of z^2(candidate) - z^2(real), per feature (what gave
  /// the candidate away; positive = the candidate is further from the guide).
  std::array<std::vector<double>, kConditions> giveaway;
  double seconds = 0;
};

/// Runs the study. `progress(done, total)` after each target. Throws runtime::IndexError
/// for an unknown medium or one with fewer than three usable shape exemplars.
RealismReport runRealism(const db::Library& library, const std::string& medium, const RealismParams& params = {},
                         const std::function<void(int, int)>& progress = {});

/// "oil", "oil smear", "oil smudge": the report's row label.
std::string studyLabel(const RealismReport& r);
/// "oil", "oil-smear", "oil-smudge": the report's file names.
std::string studyKey(const RealismReport& r);

/// The stroke frame used for a target: spine, half height and margin (px).
struct TargetFrame {
  double half_height = 0, margin = 0;
};
TargetFrame frameFor(const ShapeTarget& t);

/// Grey rendering as the paper showed strokes: 255 paper, darker where opaque (CV_8UC1).
cv::Mat grey(const cv::Mat& opacity);

/// The contact sheet: per target a row real | RealBrush | naive, same scale within a row,
/// labelled. Empty when no target kept images.
cv::Mat contactSheet(const RealismReport& report, int max_width = 1500);

}  // namespace realbrush::eval
