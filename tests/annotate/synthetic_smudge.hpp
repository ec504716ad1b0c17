// A smudge pair on synthetic photos with a known footprint: used by the extraction tests and
// the extraction benchmark.
#pragma once

#include <opencv2/core/mat.hpp>

#include "realbrush/db/records.hpp"

namespace realbrush::test {

/// A blue stroke across the frame, a finger dragged down through it that lifts pigment
/// inside the stroke and lays it down below as a trail fading with distance and towards
/// the finger's sides. `filter`: the pigment filters the paper (transparent, densities add);
/// otherwise it covers it (opaque). All lengths are `k` times those of the 600x480 base
/// scene (stroke rows 120..200, finger 60 px wide at x 300 from y 60 to 420). Returns the
/// after photo; the before photo, the true footprint (density > 0.08 where the finger
/// passed) and the annotation (spines, region, identity alignment) come back through the
/// other arguments.
cv::Mat smudgePair(bool filter, cv::Mat* before, cv::Mat* truth, db::Annotation& a, int k = 1);

}  // namespace realbrush::test
