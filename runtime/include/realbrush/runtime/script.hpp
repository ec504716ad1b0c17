// Stroke scripts: what rb-paint renders (format documented in runtime/README.md), and SVG
// path data as stroke input so drawings made elsewhere can be painted.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "realbrush/runtime/color.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::runtime {

/// A malformed script or path; the message names the stroke by index and the cause.
class ScriptError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bounds checked while SVG path data is read, before any curve is flattened: every end and
/// control point within the box, and at most max_points points in all.
struct SvgLimits {
  double min_x = -1e6, min_y = -1e6, max_x = 1e6, max_y = 1e6;
  std::size_t max_points = 1'000'000;
  std::string area = "the allowed area";  ///< how messages name the box
};

/// Flattens SVG path data (M L H V C S Q T Z, absolute and relative) into polylines, one per
/// subpath; curves are subdivided so chords are at most `max_chord` px. Arcs (A) are refused.
/// Throws ScriptError naming the offending command and its position.
std::vector<Polyline> parseSvgPath(const std::string& d, double max_chord = 2.0, const SvgLimits& limits = {});

struct ScriptStroke {
  int index = 0;             ///< position in the script's "strokes" array
  std::string medium;
  Rgb8 color{0, 0, 0};
  /// "paint", "smudge" (a finger: no pigment, §6.6) or "dry" (not a stroke: the paint so
  /// far dries and no longer smears or smudges; no medium, no points)
  std::string tool = "paint";
  bool smear = true;           ///< paint smears into wet paint it crosses (§6.5) when the medium can
  /// "L" (or "user"), "full" or "paper": this stroke's colour model (SynthesisParams::
  /// ColourModel); empty: the run's (rb-paint --colour-model).
  std::string colour_model;
  /// "high": the stroke gets the quality pass (texture synthesis, §5.2; quality_pass.hpp);
  /// "quick": it does not; empty: the run's (rb-paint --quality).
  std::string quality;
  std::uint64_t seed = 0;    ///< defaults to the index
  /// Which of Script::layers it paints on (0, the default: the background, as every script
  /// without layers paints). A stroke smears and smudges only the paint of its own layer.
  int layer = 0;
  std::optional<float> width;  ///< base width in px; default: the medium's typical width
  float brush_size = 1.0f;   ///< multiplies the base width
  Polyline points;
  std::vector<float> pressure;  ///< empty, or one per point in 0..1
  double length = 0;            ///< of the path, px (filled by parseScript)
};

/// One layer of a script's canvas.layers, bottom first. Layer 0 is the background (the
/// paper or photo, painted on as a canvas without layers is); the others are transparent
/// paint layers. How they flatten: runtime/README.md, "Layers".
struct ScriptLayer {
  std::string name;
  float opacity = 1.0f;  ///< 0..1
  bool visible = true;
};

struct Script {
  static constexpr int kMaxLayers = 64;
  static constexpr int kMaxStrokes = 100000;
  static constexpr int kMaxPointsPerStroke = 100000;
  /// Work bounds, checked while the script is read (before anything is allocated for it):
  /// points (and SVG control points) lie within the canvas and a margin of its larger side
  /// each way; a stroke's path is at most kMaxStrokeLength px long (synthesis samples it about
  /// every pixel, and its matching grows faster than the length); all strokes together at
  /// most kMaxScriptLength px and kMaxScriptPoints points.
  static constexpr double kMaxStrokeLength = 25000;
  static constexpr double kMaxScriptLength = 500000;
  static constexpr long long kMaxScriptPoints = 2'000'000;
  int width = 0, height = 0;    ///< 1..TiledCanvas::kMaxSide
  Rgb8 paper{244, 239, 228};
  std::filesystem::path background_photo;  ///< empty: plain paper
  std::vector<ScriptStroke> strokes;
  /// At least one: [0] the background. A script without "layers" has just that one.
  std::vector<ScriptLayer> layers{ScriptLayer{"Background"}};
  /// Did the script name its layers (canvas.layers)? rb-paint then renders through them.
  bool layered = false;
};

/// Validates everything that does not need the library (media are checked when painting).
/// Relative photo paths resolve against base_dir.
Script parseScript(const nlohmann::json& j, const std::filesystem::path& base_dir = {});
Script loadScript(const std::filesystem::path& file);

}  // namespace realbrush::runtime
