// Colour model of single-stroke synthesis (§5): the user's colour in CIELAB, and the
// foreground colour C_f that the lightness-only exemplars give it.
#pragma once

#include <string>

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

}  // namespace realbrush::runtime
