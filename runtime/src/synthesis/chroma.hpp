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
/// (mx, my), minus the opacity times the grid's own dominant pigment (median of chroma per
/// unit opacity over the densest texels), cored by twice the photo's chroma noise. CV_32FC2,
/// `opacity`'s size; linear in the paint like opacity, so pieces cross-dissolve it the same way.
cv::Mat chromaGrid(const ChromaOffsets& c, const cv::Mat& mx, const cv::Mat& my, const cv::Mat& opacity);

/// Bilinear sample of x.chroma at (exemplar sample ie, v), as sampleOpacity samples opacity.
/// (0, 0) when the exemplar has no chroma.
cv::Vec2f sampleChroma(const IndexedExemplar& x, float ie, float v);

}  // namespace realbrush::runtime::detail
