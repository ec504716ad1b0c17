// Private: what MediumIndex holds in memory for synthesis.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/color.hpp"
#include "realbrush/runtime/library_index.hpp"

namespace realbrush::runtime::detail {

/// Shape features of a sample, rotation invariant and scale free: turning angle over a
/// window, width relative to the stroke's own median, distances to the start and end in
/// samples (saturated). Samples are spaced a tenth of the stroke's rib width apart, so one
/// step along an exemplar and one along a query cover the same share of a width.
inline constexpr int kFeatureDims = 4;
inline constexpr double kSamplesPerWidth = 10.0;
/// The exemplar is sampled this far past its ribs (v beyond +-1): ragged edges and bristle
/// trails outside the rib ends come along with the piece.
inline constexpr float kVMargin = 1.25f;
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
  float spacing = 4;     ///< px between samples
  float ref_width = 1;   ///< the width that features are relative to (median paint width)
};

struct IndexedExemplar {
  ExemplarSummary summary;
  Samples samples;
  /// Opacity 0..1 resampled over (sample index, v): column c is sample c / kTexelsPerSample,
  /// row j is v = -1 + 2 j / (rows - 1). Built from lightness vs the exemplar's paper white.
  cv::Mat opacity;  // CV_32FC1
  /// Chroma deviation from the exemplar's dominant pigment, premultiplied by opacity, over the
  /// same grid (CV_32FC3: relative saturation change, a*, b* across the hue; chroma.hpp).
  /// Empty: no chroma record (paints L-only).
  cv::Mat chroma;
  int texels_per_sample = 4;
  /// The same opacity in the photo's crop frame, where samples.t's x, l, r lie: a stroke
  /// is rendered from it with one (cubic) resampling instead of two bilinear ones, so the
  /// grain's top octave and the outline's sharpness survive. Level i of the pyramid is
  /// 2^-i the size (cv::pyrDown), for pieces painted smaller than photographed. Empty: the
  /// renderer falls back to `opacity`.
  std::vector<cv::Mat> photo_opacity;  // CV_8UC1 each, 255 = opaque (the photo's own depth)
  std::vector<std::vector<float>> appearance;  ///< per sample, appearance_bins values
  std::vector<float> turning;                  ///< per sample, windowed turning angle
  /// Paint width / rib width: the ribs reach the outline plus its margin, the paint less.
  /// (samples.width is the paint width, from the paint's extent at each sample.)
  float paint_fraction = 1.f;
  /// Per sample: rib half lengths |l - x| and |r - x|, px. A query built from this piece
  /// takes these (scaled), so the stroke keeps the exemplar's outline and taper.
  std::vector<float> rib_left, rib_right;
  /// The same over about half a width on either side: the outline's course, without its
  /// raggedness (a query with explicit widths keeps only the raggedness, rib / course).
  std::vector<float> course_left, course_right;
  float median_rib_width = 1;  ///< px, |l - x| + |r - x|
  /// Per sample: 1 where the ribs fold next to it (matching pays SynthesisParams::fold_cost).
  std::vector<float> folded;
};

/// The photo (crop frame) point of an exemplar at sample `k` + fraction `s` (0..1 towards
/// k + 1) and v (-kVMargin..kVMargin; -1 the left rib's end, 1 the right's): what both the
/// (sample, v) grid and the crop-frame renderer read.
inline cv::Point2f photoPoint(const Samples& x, int k, float s, float v) {
  const Sample& a = x.t[static_cast<std::size_t>(k)];
  const Sample& b = x.t[static_cast<std::size_t>(k + 1)];
  const cv::Point2f px = a.x + (b.x - a.x) * s;
  const cv::Point2f side = v < 0 ? a.l + (b.l - a.l) * s : a.r + (b.r - a.r) * s;
  return px + (side - px) * std::abs(v);
}

/// An 8-bit opacity image (255 = opaque) read at (x, y) px with Catmull-Rom weights, 0
/// outside, clamped to 0..1: what the crop-frame renderer and the quality pass's final vote
/// read the photo opacity with.
inline float catmullRom8(const cv::Mat& A, float x, float y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < -2 || y0 < -2 || x0 > A.cols || y0 > A.rows) return 0.f;
  const auto weights = [](float t, float w[4]) {
    const float t2 = t * t, t3 = t2 * t;
    w[0] = 0.5f * (-t3 + 2 * t2 - t);
    w[1] = 0.5f * (3 * t3 - 5 * t2 + 2);
    w[2] = 0.5f * (-3 * t3 + 4 * t2 + t);
    w[3] = 0.5f * (t3 - t2);
  };
  float wx[4], wy[4];
  weights(x - x0, wx);
  weights(y - y0, wy);
  float acc = 0;
  for (int j = 0; j < 4; ++j) {
    const int yy = y0 - 1 + j;
    if (yy < 0 || yy >= A.rows) continue;
    const std::uint8_t* row = A.ptr<std::uint8_t>(yy);
    float r = 0;
    for (int i = 0; i < 4; ++i) {
      const int xx = x0 - 1 + i;
      if (xx >= 0 && xx < A.cols) r += wx[i] * row[xx];
    }
    acc += wy[j] * r;
  }
  return std::clamp(acc * (1.f / 255.f), 0.f, 1.f);
}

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
  float endpoint_saturation = 24;  ///< samples beyond which distance to an end stops mattering
  /// Median relative paint width over the exemplars at j samples from the start / the end
  /// (j = 0 is the first sample of the extension): the taper a query's end features see.
  std::vector<float> taper_start, taper_end;
  /// k nearest tree points to f (indices into points).
  void knn(const Feature& f, int k, std::vector<std::uint32_t>& idx, std::vector<float>& d2) const;
};

/// Resamples a vectorization's samples to `spacing` px along the spine, extended at both
/// ends by `extension` px (the brush tip beyond the first and last rib).
Samples resampleSamples(const std::vector<Sample>& in, double spacing, double extension);
/// Sample spacing for a stroke whose median rib width is `rib_width` px.
double spacingFor(double rib_width);
/// An exemplar from decoded images (lightness L* CV_32FC1, mask CV_8UC1, crop frame; chroma
/// offsets of the lightness image's size, optional).
/// Throws GeometryError naming what is unusable.
IndexedExemplar prepareFromImages(std::int64_t id, const std::string& name, const Vectorization& vec,
                                  const cv::Mat& L, const cv::Mat& mask, const IndexParams& p,
                                  const ChromaOffsets* chroma = nullptr);
/// Fills typical width, ink, features and the kd-tree; throws IndexError when empty.
std::shared_ptr<IndexData> finishIndex(std::shared_ptr<IndexData> d);

/// Features of samples (fills feature); `saturation` as IndexData::endpoint_saturation.
/// Uses s.spacing and s.ref_width; `width_scale` (one per sample, or empty) multiplies the
/// relative width (a query's end taper).
void computeFeatures(Samples& s, float saturation, std::vector<float>* turning,
                     const std::vector<float>& width_scale = {});

}  // namespace realbrush::runtime::detail
