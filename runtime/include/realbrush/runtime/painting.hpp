// Painting a script: each stroke synthesized from its medium's index and composited onto a
// canvas. What rb-paint runs; a painting app calls paintStroke per pen-up instead.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/quality_pass.hpp"
#include "realbrush/runtime/script.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"
#include "realbrush/runtime/synthesis.hpp"

namespace realbrush::runtime {

/// How a stroke's colour combines with the paint under it: the paper's fourth basis,
/// "composite", which it leaves to future work. Cover lays the stroke over what is there
/// (opaque media). Glaze filters it (transparent media): the result is what is under times
/// the stroke's transmittance, the stroke over bare paper divided by the paper, per linear
/// RGB channel (Beer-Lambert: densities add), so blue over yellow goes green and over bare
/// paper both modes give the same colour.
enum class Composite { Cover, Glaze };

/// Composites a synthesized stroke: where Q, canvas = (1 - alpha) canvas + alpha ink
/// (Cover), or the glaze of the ink. Over white paper this reproduces C_f exactly
/// (alpha = (100 - L) / (100 - L_ink)).
void paintStroke(Canvas& canvas, const SynthesizedStroke& stroke, Composite mode = Composite::Cover);

/// The per-pixel colour (CIELAB CV_32FC3, alpha's size) that Canvas::composite with `alpha`
/// turns into the glaze of `colour` over `under` (the canvas's CIELAB there; `paper` is the
/// canvas's paper colour).
cv::Mat glazeColour(const cv::Mat& under, Lab paper, const cv::Mat& alpha, const cv::Mat& colour);

StrokeQuery toQuery(const ScriptStroke& s);

struct StrokeReport {
  int index = 0;
  std::string medium;
  std::string tool = "paint";
  std::string composite = "cover";    ///< "cover" or "glaze" (paint strokes)
  InteractionReport interactions;     ///< overlap regions smeared or smudged, and those left out (their masks released)
  std::uint64_t seed = 0;
  cv::Rect rect;                      ///< clipped to the canvas
  std::vector<SegmentTrace> segments;
  bool skipped = false;               ///< wholly off the canvas
  double milliseconds = 0;
  bool quality_high = false;          ///< the quality pass ran on it
};

struct PaintReport {
  std::vector<StrokeReport> strokes;
  std::vector<std::string> warnings;  ///< e.g. "stroke 7 lies wholly outside ...; skipped"
  /// {"strokes":[{"index","medium","seed","mode","rect","segments":[{"exemplar",...}]}]}
  nlohmann::json traceJson(bool naive) const;
};

/// What painting a script does besides synthesis.
struct PaintOptions {
  bool smear = true;  ///< smear where paint crosses paint of a medium with smear exemplars
  InteractionSynthesisParams interaction;
  /// Every paint stroke gets the quality pass (a stroke's "quality" overrides this either way).
  bool quality_high = false;
  QualityParams quality;
};

/// Paints every stroke in order: "paint" strokes are synthesized and smear into the paint
/// they cross (unless the stroke or the options turn it off), "smudge" strokes smudge.
/// Media are loaded before the first stroke is painted. Throws ScriptError naming the
/// stroke by index and the cause (unknown medium, a medium without usable exemplars, a
/// smudge with a medium that has no smudge exemplars, a stroke that cannot be synthesized).
PaintReport paintScript(const Script& script, LibraryIndex& library, Canvas& canvas,
                        const SynthesisParams& params = {}, const PaintOptions& options = {});

/// The same on a painting's layers (Script::layers, bottom first; layers[0] the background):
/// each stroke paints, smears and smudges on layers[stroke.layer] only; a "dry" entry dries
/// every layer. Throws ScriptError when a stroke names a layer beyond `layers`.
PaintReport paintScript(const Script& script, LibraryIndex& library, const std::vector<Canvas*>& layers,
                        const SynthesisParams& params = {}, const PaintOptions& options = {});

// --- Layers (runtime/README.md, "Layers") ----------------------------------------------------
// A painting is a stack of TiledCanvases, bottom first. [0] is the background: the paper or
// photo canvas every script without layers paints on. Each paint layer above it is a
// TiledCanvas on the document's paper colour, so its pixel l with opacity A holds the paint
// colour P = (l - (1 - A) paper) / A at alpha A: paint composites on it exactly as on the
// background, and it is transparent where nothing is painted.

/// One layer as it is flattened.
struct LayerImage {
  const TiledCanvas* canvas = nullptr;
  float opacity = 1.0f;  ///< 0..1, multiplies the layer's own alpha
  bool visible = true;
};

/// The layers flattened over `rect` (inside the canvas), in CIELAB "over": premultiplied
/// C' = o (l - (1 - A) paper) + (1 - A o) C' per paint layer, so a paint layer at opacity 1
/// over paper is exactly its own pixels. `background_bgr` is the background as it was before
/// any paint (the photo, CV_8UC3 canvas size) or empty for the paper colour `paper`: pixels no
/// layer painted keep its exact bytes, and with one visible opaque layer the result equals
/// TiledCanvas::toBgr. depth CV_8U or CV_16U; 3 channels (BGR, the background visible and
/// opaque), or 4 (BGRA) when with_alpha.
cv::Mat flattenLayers(const std::vector<LayerImage>& layers, const cv::Mat& background_bgr, Rgb8 paper,
                      const cv::Rect& rect, int depth = CV_8U, bool with_alpha = false);
/// Is the flattened picture opaque everywhere (the background visible at opacity 1)?
bool flattensOpaque(const std::vector<LayerImage>& layers);
/// A paint layer's own pixels as straight-alpha BGRA (CV_8UC4 or CV_16UC4): alpha A and the
/// colour that, laid over the paper in sRGB with alpha A (as Krita, GIMP and MyPaint lay an
/// OpenRaster layer), gives the layer as painted; 0 where it holds no paint.
cv::Mat paintLayerBgra(const TiledCanvas& layer, int depth = CV_8U);

}  // namespace realbrush::runtime
