// Helpers shared by the geometry sources; not part of the public API.
#pragma once

#include <opencv2/core/types.hpp>

namespace realbrush::runtime {

/// True when segments ab and cd cross properly (touching end points do not count).
bool segmentsCross(cv::Point2f a, cv::Point2f b, cv::Point2f c, cv::Point2f d);

}  // namespace realbrush::runtime
