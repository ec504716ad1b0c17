// The smearing and smudging rows of the realism study (paper §7, Table 1: smearing 64% vs
// 93% naive, smudging 60% vs 98%), hold-one-out over a medium's smear or smudge pairs. For
// each pair T its situation is re-created on a canvas in T's crop frame: T's "before" paint
// (the aligned before photo's background stroke) and T's foreground stroke path (spine and
// paint widths). RealBrush paints it with the runtime's interaction API and the medium's
// pairs without T; naive is the paper's baseline (a plain cross-fade for smearing, an image
// editor's smudge tool for smudging); filter is T's region in one flat value; the control is
// T resampled. The observer compares each with T's real after-photo region, a guide of the
// other pairs' real regions beside it. eval/README.md.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/eval/realism.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::db {
class Library;
}

namespace realbrush::eval {

/// A smear or smudge pair as the study shows it, in its crop frame padded by `pad` px.
struct PairTarget {
  std::int64_t id = 0;
  std::string name;
  /// What the observer judges, 0..1, 0 off the foreground stroke F. Smear: the share of
  /// background pigment in the foreground's paint (the pair's smearing operator, the
  /// paper's "1 - blue"). Smudge: the paint's opacity in the after photo inside the smudge's
  /// footprint F (its smudging operator), grey as the paper's study showed smudges.
  cv::Mat judged;
  cv::Mat before;      ///< background paint's opacity before the foreground came, 0..1
  cv::Mat foreground;  ///< F, CV_8UC1
  cv::Mat region;      ///< Π = Ω ∪ Ψ, CV_8UC1
  runtime::Polyline spine;          ///< the foreground's spine
  std::vector<float> paint_widths;  ///< per spine point, full width of F along the rib, px
  float max_rib_width = 0;
};

/// The smear (study Smear) or smudge (Smudge) pairs of `medium` that the runtime loads
/// (InteractionIndex::load's skipped ones left out), with their "before" paint: the aligned
/// before photo when the pair has one, else its background mask at full opacity. Throws
/// runtime::IndexError for an unknown medium, std::runtime_error naming the pair when a
/// record cannot be decoded.
std::vector<PairTarget> loadPairTargets(const db::Library& library, const std::string& medium, Study study,
                                        int pad = 40);

/// The naive smudge: an image editor's smudge tool dragged along `path` over `opacity`
/// (CV_32FC1): a round soft brush of the widths' median diameter, stamped every tenth of
/// its radius, as GIMP's smudge: at each stamp the carried paint takes in what is under the
/// brush (`rate` old + 1 - rate new, slightly blurred: σ 1 px), then is laid down with
/// `strength` at the brush's centre. Paint is dragged about a brush radius or two. Returns
/// the smudged opacity.
cv::Mat smudgeToolDrag(const cv::Mat& opacity, const runtime::Polyline& path, const std::vector<float>& widths,
                       double strength = 0.5, double rate = 0.8);

/// Runs the smear or smudge study on `medium` (at least three pairs). The report's targets
/// keep, per pair, the judged maps real | RealBrush | naive for the contact sheet. Throws
/// runtime::IndexError for an unknown medium or one with fewer than three usable pairs.
RealismReport runInteractionRealism(const db::Library& library, const std::string& medium, Study study,
                                    const RealismParams& params = {},
                                    const std::function<void(int, int)>& progress = {});

}  // namespace realbrush::eval
