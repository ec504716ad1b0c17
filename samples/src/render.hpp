// Rendering of fake "photographs" of real media: paper, strokes in three media, smears and
// smudges, camera look. Private to samples/ (tests include it through the src dir).
//
// All sheet coordinates are pixels with integer coordinates at pixel centres.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace realbrush::samples::detail {

/// Glitter (a lip gloss with gold sparkles) and TwoTone (a flat brush loaded with two
/// colours side by side) are the colour media (issue 14): shape sheets only, no pairs.
enum class Medium { Oil, Watercolor, Charcoal, Glitter, TwoTone };
/// "oil", "watercolor", "charcoal", "glitter", "twotone"
Medium mediumFromName(const std::string& name);
const char* mediumName(Medium m);
bool isWet(Medium m);
/// A colour medium: its strokes are more than one colour (no smear or smudge pairs are made).
bool isColourMedium(Medium m);

/// Deterministic per-item seed: the same (seed, text) always gives the same stream.
std::uint64_t itemSeed(std::uint64_t seed, const std::string& item);

/// A stroke as painted: dense spine (~1 px spacing), full width at each spine point, and
/// the knobs of its texture.
struct StrokeSpec {
  std::vector<cv::Point2f> spine;
  std::vector<float> width;
  std::vector<float> pressure;  ///< 0..1 per spine point: pigment load / contact
  std::uint64_t seed = 0;
  bool dry_end = false;         ///< dry-brush gaps toward the end (paint runs out)
  int blobs = 0;                ///< oil impasto blobs
};

/// Random spine and width profile. `length` in px, `width` the nominal full width.
struct SpineParams {
  cv::Point2f start;
  float angle = 0;         ///< radians, direction of travel
  float length = 500;
  float bend = 0;          ///< -0.4..0.4: sideways offset of the Bezier handles / length
  float s_curve = 0;       ///< -0.4..0.4: opposite offset of the second handle
  float width = 60;
  float start_taper = 0.1f, end_taper = 0.2f;  ///< fractions of length
  float tip = 0.3f;        ///< width at the tips as a fraction of width
  float pressure_var = 0.2f;
};
StrokeSpec makeStroke(const SpineParams& p, std::mt19937& rng);

/// Per-pixel stroke coordinates over a box of the sheet: s = arclength of the closest spine
/// point (px), d = signed distance (px, left positive), hw = half-width there. NaN outside.
struct StrokeField {
  cv::Rect box;
  cv::Mat s, d, hw;  ///< CV_32F, box size
  float length = 0;
};
StrokeField computeField(const StrokeSpec& st, cv::Size sheet, float pad);

/// The paper: colour (CV_32FC3 linear-ish RGB 0..1, BGR order) and tooth height (CV_32F 0..1).
struct Paper {
  cv::Mat rgb;
  cv::Mat tooth;
};
Paper makePaper(cv::Size size, std::uint64_t seed);

/// Pigment density 0..~1.3 of one stroke (box frame) in the medium's character; `height`
/// (optional, oil) receives the impasto height for shading.
cv::Mat strokeDensity(const StrokeSpec& st, const StrokeField& f, Medium m, const Paper& paper,
                      cv::Mat* height = nullptr);

/// Pigment colours (BGR, 0..1 at full density on white).
cv::Vec3f shapeColour(Medium m, std::mt19937& rng);
cv::Vec3f blueColour(Medium m);
/// Colour media: the second colour (sparkles; the right-hand tone) and, in the stroke's box
/// frame, its share at each pixel (CV_32F 0..1; compositeLayer's `mix`).
cv::Vec3f secondColour(Medium m, std::mt19937& rng);
cv::Mat colourMix(const StrokeSpec& st, const StrokeField& f, Medium m);
cv::Vec3f redColour(Medium m);

/// Composites one pigment layer onto the sheet inside `box`. density: CV_32F box frame;
/// mix: optional CV_32F fraction of colour b (0 = all colour a); height: optional impasto.
void compositeLayer(Paper& paper, const cv::Rect& box, const cv::Mat& density, Medium m,
                    cv::Vec3f colour_a, cv::Vec3f colour_b = {}, const cv::Mat& mix = {},
                    const cv::Mat& height = {});

/// Drag of background density along a moving tool (§4.2 smear / smudge, physically loose):
/// walks each lane of the tool stroke from start to end, picking up background pigment and
/// laying it down downstream. Returns, in the tool's box frame:
///   carried: fraction of background pigment in the paint (smear operator), and
///   remaining: background density after the pass (for smudges).
struct Drag {
  cv::Mat carried;    ///< CV_32F
  cv::Mat remaining;  ///< CV_32F, background density after the pass
};
struct DragParams {
  float pickup = 0.5f;      ///< fraction of the background picked per px of travel (x density)
  float decay_px = 150;     ///< e-folding length of what the tool carries
  float keep = 0.6f;        ///< smear: weight of the original background in the mix
  float lane_var = 0.4f;    ///< per-lane variation (bristle streaks)
  float soft_edge = 0.0f;   ///< smudge: fraction of the width where the tool's contact fades
  bool smooth = false;      ///< finger: blurs across lanes
};
Drag dragBackground(const StrokeSpec& tool, const StrokeField& tf, const cv::Mat& bg_density,
                    const cv::Rect& bg_box, const DragParams& p, std::uint64_t seed);

/// The camera: lighting gradient, vignetting, colour cast, sensor noise, crop. Returns 8-bit BGR.
struct CameraLook {
  cv::Vec3f cast{1, 1, 1};
  float vignette = 0.2f;
  cv::Point2f gradient{0, 0};  ///< relative brightness change across the frame
  float exposure = 1.0f;
  float noise = 0.01f;
};
CameraLook randomCamera(std::mt19937& rng);
cv::Mat photograph(const Paper& sheet, const cv::Rect& crop, const CameraLook& cam,
                   std::uint64_t noise_seed);

/// Encodes JPEG quality 90 (deterministic).
std::vector<std::uint8_t> encodeJpeg(const cv::Mat& bgr8);

/// Resamples a polyline to spacing ~px.
std::vector<cv::Point2f> resample(const std::vector<cv::Point2f>& pts, float px);

}  // namespace realbrush::samples::detail
