// Colour model of single-stroke synthesis (§5): the user's colour in CIELAB, and the
// foreground colour C_f that the lightness-only exemplars give it.
#pragma once

#include <string>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>

namespace realbrush::runtime {

/// sRGB 8-bit in R, G, B order.
using Rgb8 = cv::Vec3b;
/// CIELAB (D65): L in 0..100, a and b roughly -128..127.
using Lab = cv::Vec3f;

/// Parses "#rrggbb" or "#rgb" (case-insensitive). Throws std::invalid_argument naming the text.
Rgb8 parseHexColor(const std::string& text);
std::string toHex(Rgb8 rgb);

Lab srgbToLab(Rgb8 rgb);
Rgb8 labToSrgb(Lab lab);

/// The paper's formula: L_f = L, a_f = alpha a_t, b_f = alpha b_t, alpha = (100 - L) / 100,
/// for a synthesized lightness L and the target colour (L_t, a_t, b_t) (L_t is unused: the
/// exemplar's lightness carries the stroke's texture).
Lab foregroundColor(float L, Lab target);

/// Full-colour exemplars (past the paper's §8 limit): a stroke's chroma relative to its
/// dominant pigment, per pixel of the exemplar's crop. Painting lays them on the user's
/// colour (synthesis.hpp inkImage): the deviation along the pigment's hue (its saturation,
/// varying with thickness and light) scales with the user's colour, the deviation across it
/// (sparkles, a second load, a hue shift) is added as photographed, so gold flakes stay gold.
struct ChromaOffsets {
  /// CV_32FC2 (a*, b*) of the flat-fielded photo minus `pigment`, as photographed (not
  /// divided by density); NaN outside the stroke's domain (the mask record).
  cv::Mat offset;
  cv::Vec2f pigment{0, 0};  ///< dominant pigment (a*, b*): median over the densest half of the mask
  float noise = 0;          ///< chroma noise of the paper (a*, b* standard deviation, mean of both)
};

/// Measures the offsets of a flat-fielded crop (CIELAB CV_32FC3; paper near L* 100, a* b* 0)
/// over `domain` (CV_8UC1, nonzero = the stroke and its margin). Paper noise from the pixels
/// outside the domain (0 when fewer than 50). Throws std::invalid_argument for mismatched
/// inputs or an empty domain.
ChromaOffsets measureChroma(const cv::Mat& lab, const cv::Mat& domain);

}  // namespace realbrush::runtime
