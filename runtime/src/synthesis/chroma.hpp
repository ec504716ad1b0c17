// Private: full-colour exemplars in the index and in synthesis (chroma.cpp).
#pragma once

#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/color.hpp"

namespace realbrush::runtime::detail {

struct IndexedExemplar;

/// Opacity below which a pixel's chroma deviation is spread over this much paint when it is
/// painted (the ink colour is the deviation / max(alpha, this)): faint edges and paper
/// noise cannot ask for colours far outside the gamut.
inline constexpr float kChromaMinOpacity = 0.25f;

/// The exemplar's chroma deviation over its (sample, v) grid: the observed chroma remapped by
/// (mx, my), minus the opacity times the grid's own dominant pigment p (median of chroma per
/// unit opacity over the densest texels), cored by twice the photo's chroma noise, and split
/// by what it is. Along p's hue it is the pigment's own saturation (thickness, the light on
/// its ridges): kept relative to |p| (channel 0), it scales with the colour painted. Across
/// p's hue, and wholly where the paint's hue turns 15-30 degrees or more from p's (flakes, a
/// second load), it is colour of its own, kept as the a*, b* photographed (channels 1, 2). A grey pigment (|p| under ~8) keeps all of it as is.
/// CV_32FC3 of opacity's size, premultiplied by opacity like opacity itself, so pieces
/// cross-dissolve it as they do opacity.
cv::Mat chromaGrid(const ChromaOffsets& c, const cv::Mat& mx, const cv::Mat& my, const cv::Mat& opacity);

/// Bilinear sample of x.chroma at (exemplar sample ie, v), as sampleOpacity samples opacity.
/// Zero when the exemplar has no chroma.
cv::Vec3f sampleChroma(const IndexedExemplar& x, float ie, float v);

}  // namespace realbrush::runtime::detail
