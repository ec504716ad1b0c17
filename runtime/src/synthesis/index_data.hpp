// Private: what MediumIndex holds in memory for synthesis.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/library_index.hpp"

namespace realbrush::runtime::detail {

/// Shape features of a sample, rotation invariant: turning angle over a window, width,
/// distances to the start and end (saturated). Scaled so one unit ~ one px of width error.
inline constexpr int kFeatureDims = 4;
using Feature = std::array<float, kFeatureDims>;

/// Matching samples of a stroke at fixed spacing, with ribs (x, l, r).
struct Samples {
  std::vector<Sample> t;
  std::vector<float> width;
  std::vector<Feature> feature;
  /// Arc position of each sample from the first rib, px (negative in the start extension);
  /// `length` is the unextended spine length. Endpoint features are measured from these.
  std::vector<float> arc;
  float length = 0;
};

struct IndexedExemplar {
  ExemplarSummary summary;
  Samples samples;
  /// Opacity 0..1 resampled over (sample index, v): column c is sample c / kTexelsPerSample,
  /// row j is v = -1 + 2 j / (rows - 1). Built from lightness vs the exemplar's paper white.
  cv::Mat opacity;  // CV_32FC1
  int texels_per_sample = 4;
  std::vector<std::vector<float>> appearance;  ///< per sample, appearance_bins values
  std::vector<float> turning;                  ///< per sample, windowed turning angle
  /// Paint width / rib width: the ribs reach the outline plus its margin, the paint less.
  float paint_fraction = 1.f;
  /// Per sample: paint extent |v| on the left and right (0.2..1); samples.width is paint width.
  std::vector<float> fraction_left, fraction_right;
};

struct KdTree;  // nanoflann, in library_index.cpp

struct IndexData {
  std::string medium;
  IndexParams params;
  std::vector<IndexedExemplar> exemplars;
  std::vector<std::string> skipped;
  float typical_width = 0;   ///< median paint width, px
  float paint_fraction = 1;  ///< median over exemplars; query ribs = paint half width / this
  float ink_lightness = 0;   ///< median over exemplars: the ink's L* at full opacity
  /// Flattened samples: (exemplar, sample) for each kd-tree point.
  std::vector<std::pair<int, int>> points;
  std::vector<Feature> point_features;
  std::shared_ptr<KdTree> tree;
  float endpoint_saturation = 40;  ///< px beyond which distance to an end stops mattering
  /// k nearest tree points to f (indices into points).
  void knn(const Feature& f, int k, std::vector<std::uint32_t>& idx, std::vector<float>& d2) const;
};

/// Resamples a vectorization's samples to `spacing` px along the spine, extended at both
/// ends by about a half width (the brush tip beyond the first and last rib).
Samples resampleSamples(const std::vector<Sample>& in, double spacing, bool extend_ends);
/// An exemplar from decoded images (lightness L* CV_32FC1, mask CV_8UC1, crop frame).
/// Throws GeometryError naming what is unusable.
IndexedExemplar prepareFromImages(std::int64_t id, const std::string& name, const Vectorization& vec,
                                  const cv::Mat& L, const cv::Mat& mask, const IndexParams& p);
/// Fills typical width, ink, features and the kd-tree; throws IndexError when empty.
std::shared_ptr<IndexData> finishIndex(std::shared_ptr<IndexData> d);

/// Features of samples (fills feature); `saturation` as IndexData::endpoint_saturation.
void computeFeatures(Samples& s, double spacing, float saturation, std::vector<float>* turning);

}  // namespace realbrush::runtime::detail
