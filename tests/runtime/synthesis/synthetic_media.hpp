// Synthetic shape exemplars for synthesis tests: strokes painted into a lightness image
// with seeded texture, vectorized exactly (the ribs are known), indexed in memory.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/library_index.hpp"

namespace realbrush::test {

struct SyntheticStroke {
  std::string name;
  runtime::Polyline spine;   ///< dense (~1 px), crop frame
  std::vector<float> width;  ///< full width per spine point
  cv::Mat L;                 ///< lightness L*, CV_32FC1
  cv::Mat mask;              ///< CV_8UC1, paint + 2 px margin
  cv::Mat paint;             ///< CV_8UC1, where the paint is (L below paper - 8)
  runtime::Vectorization vec;
};

/// A stroke along `spine` (any frame; it is shifted into its own crop).
SyntheticStroke paintSynthetic(const std::string& name, const runtime::Polyline& spine,
                               const std::vector<float>& width, std::uint64_t seed);

/// Twelve strokes of different curvature, width and length.
std::vector<SyntheticStroke> syntheticSet();
/// Dense points of an arc / line / S-curve (helpers for queries too).
runtime::Polyline arc(cv::Point2f c, float radius, float a0, float a1);
runtime::Polyline line(cv::Point2f a, cv::Point2f b);
runtime::Polyline sCurve(cv::Point2f a, float length, float amplitude);
std::vector<float> taper(std::size_t n, float w);

runtime::MediumIndex indexOf(const std::vector<SyntheticStroke>& strokes, const std::string& medium = "synthetic");

}  // namespace realbrush::test
