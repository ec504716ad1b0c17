// Helpers shared by the geometry sources; not part of the public API.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "realbrush/runtime/geometry.hpp"

namespace realbrush::runtime {

/// True when segments ab and cd cross properly (touching end points do not count).
bool segmentsCross(cv::Point2f a, cv::Point2f b, cv::Point2f c, cv::Point2f d);

/// Pixels (CV_8UC1, 255) where the Jacobian of a clamped u,v field is folded, by checkFolds'
/// rule; fills `report` when given.
cv::Mat foldedPixels(const cv::Mat& uv, FoldReport* report = nullptr);

/// Replaces the unclamped u,v (CV_32FC2) in `region` (CV_8UC1, within the domain) by the
/// harmonic interpolation of the values around it (Laplace equation, Eigen sparse
/// Cholesky). Returns the number of pixels re-solved.
/// `pins` (the samples' spine and rib ends) keep their exact u,v inside the region.
struct UVPin {
  cv::Point2f p;
  float u, v;
};
int repairFolds(cv::Mat& raw_uv, const cv::Mat& domain, const cv::Mat& region, const std::vector<UVPin>& pins);

}  // namespace realbrush::runtime
