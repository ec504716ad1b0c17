#include "realbrush/runtime/painting.hpp"

#include <chrono>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace realbrush::runtime {

void paintStroke(Canvas& canvas, const SynthesizedStroke& stroke) {
  if (stroke.rect.empty()) return;
  canvas.composite(stroke.rect.tl(), stroke.Q, stroke.alpha, stroke.ink);
}

StrokeQuery toQuery(const ScriptStroke& s) {
  StrokeQuery q;
  q.points = s.points;
  q.pressure = s.pressure;
  q.width = s.width;
  q.brush_size = s.brush_size;
  q.seed = s.seed;
  return q;
}

nlohmann::json PaintReport::traceJson(bool naive) const {
  nlohmann::json strokes_j = nlohmann::json::array();
  for (const StrokeReport& s : strokes) {
    nlohmann::json segs = nlohmann::json::array();
    for (const SegmentTrace& t : s.segments) {
      segs.push_back({{"exemplar", t.exemplar},
                      {"exemplar_id", t.exemplar_id},
                      {"query_samples", {t.query_first, t.query_last}},
                      {"exemplar_samples", {t.exemplar_first, t.exemplar_last}}});
    }
    strokes_j.push_back({{"index", s.index},
                         {"medium", s.medium},
                         {"tool", s.tool},
                         {"interactions", s.interactions.toJson()},
                         {"seed", s.seed},
                         {"mode", naive ? "naive" : "piecewise"},
                         {"skipped", s.skipped},
                         {"rect", {s.rect.x, s.rect.y, s.rect.width, s.rect.height}},
                         {"milliseconds", s.milliseconds},
                         {"segments", segs}});
  }
  return {{"version", 1}, {"strokes", strokes_j}, {"warnings", warnings}};
}

PaintReport paintScript(const Script& script, LibraryIndex& library, Canvas& canvas,
                        const SynthesisParams& params, const PaintOptions& options) {
  // Every medium first: a typo in stroke 40 fails before 39 strokes of work.
  for (const ScriptStroke& s : script.strokes) {
    if (s.tool == "dry") continue;
    try {
      library.medium(s.medium);
      if (s.tool == "smudge" && library.interactions(s.medium).smudgeCount() == 0)
        throw IndexError("medium '" + s.medium + "' has no smudge exemplars to smudge with");
      if (options.smear && s.smear) library.interactions(s.medium);
    } catch (const std::exception& e) {
      throw ScriptError("stroke " + std::to_string(s.index) + ": " + e.what());
    }
  }
  PaintReport report;
  const cv::Rect bounds(0, 0, canvas.size().width, canvas.size().height);
  for (const ScriptStroke& s : script.strokes) {
    const auto t0 = std::chrono::steady_clock::now();
    StrokeReport r;
    r.index = s.index;
    r.medium = s.medium;
    r.seed = s.seed;
    r.tool = s.tool;
    if (s.tool == "dry") {
      canvas.dry();
      r.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      report.strokes.push_back(std::move(r));
      continue;
    }
    const bool smudging = s.tool == "smudge";
    SynthesizedStroke out;
    try {
      out = smudging ? strokeFootprint(library.medium(s.medium), toQuery(s), params, bounds)
                     : synthesizeStroke(library.medium(s.medium), toQuery(s), s.color, params, bounds);
    } catch (const std::exception& e) {
      throw ScriptError("stroke " + std::to_string(s.index) + ": " + e.what());
    }
    r.rect = out.rect;
    r.segments = out.segments;
    if (out.rect.empty() || cv::countNonZero(out.Q) == 0) {
      r.skipped = true;
      report.warnings.push_back("stroke " + std::to_string(s.index) + " lies wholly outside the " +
                                std::to_string(bounds.width) + "x" + std::to_string(bounds.height) +
                                " canvas; skipped");
    } else {
      try {
        if (smudging) {
          r.interactions = smudge(canvas, out, library.interactions(s.medium), options.interaction);
        } else if (options.smear && s.smear) {
          r.interactions = paintSmearing(canvas, out, library.interactions(s.medium), options.interaction);
        } else {
          paintStroke(canvas, out);
        }
      } catch (const std::exception& e) {
        throw ScriptError("stroke " + std::to_string(s.index) + ": " + e.what());
      }
    }
    r.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    report.strokes.push_back(std::move(r));
  }
  return report;
}

}  // namespace realbrush::runtime
