// Private to eval/: what the shape study (realism.cpp) and the smear and smudge studies
// (interaction_study.cpp) share: the trial loop, and small helpers.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/eval/realism.hpp"

namespace realbrush::eval::detail {

/// Paint extent along a rib from x towards `side`: the farthest mask pixel before the
/// stroke is left for good (a gap shorter than 3 px is crossed).
float extentAlong(const cv::Mat& mask, cv::Point2f x, cv::Point2f side);

std::uint64_t hashName(const std::string& s);

/// One target's trials: `real` and the three candidates (RealBrush, naive, filter; an empty
/// Mat = not shown) straightened along `spine` in `frame`; each trial draws a guide of
/// params.guide_size strokes out of `pool` (features of other real strokes, nearest first
/// when a guide pool is asked for). Adds to res.correct and rep.giveaway / giveaway_n.
void runTrials(const cv::Mat& real, const std::array<cv::Mat, 3>& candidates, const runtime::Polyline& spine,
               const TargetFrame& frame, const std::vector<const std::vector<double>*>& pool,
               const RealismParams& params, std::mt19937_64& rng, TargetResult& res, RealismReport& rep,
               std::array<int, kConditions>& giveaway_n);

/// Divides the giveaway sums and bootstraps each condition's accuracy.
void finishReport(RealismReport& rep, const std::array<int, kConditions>& giveaway_n, const RealismParams& params);

}  // namespace realbrush::eval::detail
