#include "realbrush/runtime/painting.hpp"

#include <chrono>
#include <cstdio>
#include <set>

#include <algorithm>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace realbrush::runtime {

cv::Mat glazeColour(const cv::Mat& under, Lab p, const cv::Mat& alpha, const cv::Mat& colour) {
  CV_Assert(alpha.type() == CV_32FC1 && colour.type() == CV_32FC3 && alpha.size() == colour.size() &&
            under.type() == CV_32FC3 && under.size() == alpha.size());
  const cv::Rect rect({0, 0}, alpha.size());
  // The stroke over bare paper, as Canvas::composite lays it: its transmittance is that over
  // the paper, in linear RGB.
  cv::Mat over(rect.size(), CV_32FC3);
  for (int y = 0; y < rect.height; ++y) {
    const float* a = alpha.ptr<float>(y);
    const cv::Vec3f* c = colour.ptr<cv::Vec3f>(y);
    cv::Vec3f* o = over.ptr<cv::Vec3f>(y);
    for (int x = 0; x < rect.width; ++x) o[x] = cv::Vec3f(p[0], p[1], p[2]) * (1.f - a[x]) + c[x] * a[x];
  }
  cv::Mat ul, ol, pl;
  cv::cvtColor(under, ul, cv::COLOR_Lab2LBGR);
  cv::cvtColor(over, ol, cv::COLOR_Lab2LBGR);
  cv::cvtColor(cv::Mat(1, 1, CV_32FC3, cv::Scalar(p[0], p[1], p[2])), pl, cv::COLOR_Lab2LBGR);
  const cv::Vec3f paper_lin = pl.at<cv::Vec3f>(0, 0);
  cv::Mat g(rect.size(), CV_32FC3);
  for (int y = 0; y < rect.height; ++y) {
    const cv::Vec3f* u = ul.ptr<cv::Vec3f>(y);
    const cv::Vec3f* o = ol.ptr<cv::Vec3f>(y);
    cv::Vec3f* r = g.ptr<cv::Vec3f>(y);
    for (int x = 0; x < rect.width; ++x)
      for (int k = 0; k < 3; ++k)
        r[x][k] = std::clamp(u[x][k] * std::clamp(o[x][k] / std::max(paper_lin[k], 1e-4f), 0.f, 1.f), 0.f, 1.f);
  }
  cv::Mat glab;
  cv::cvtColor(g, glab, cv::COLOR_LBGR2Lab);
  // composite() lays (1 - a) under + a X: the X that lands on the glaze.
  cv::Mat out(rect.size(), CV_32FC3);
  for (int y = 0; y < rect.height; ++y) {
    const float* a = alpha.ptr<float>(y);
    const cv::Vec3f* u = under.ptr<cv::Vec3f>(y);
    const cv::Vec3f* t = glab.ptr<cv::Vec3f>(y);
    const cv::Vec3f* c = colour.ptr<cv::Vec3f>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < rect.width; ++x) o[x] = a[x] > 1e-3f ? (t[x] - u[x] * (1.f - a[x])) * (1.f / a[x]) : c[x];
  }
  return out;
}

void paintStroke(Canvas& canvas, const SynthesizedStroke& stroke, Composite mode) {
  if (stroke.rect.empty()) return;
  if (mode == Composite::Cover) {
    if (!stroke.chroma.empty()) canvas.composite(stroke.rect.tl(), stroke.Q, stroke.alpha, inkImage(stroke));
    else canvas.composite(stroke.rect.tl(), stroke.Q, stroke.alpha, stroke.ink);
    return;
  }
  const Lab p = canvas.paper();
  cv::Mat under(stroke.rect.size(), CV_32FC3, cv::Scalar(p[0], p[1], p[2]));
  const cv::Rect in = stroke.rect & cv::Rect(0, 0, canvas.size().width, canvas.size().height);
  if (!in.empty()) {
    cv::Mat lab, cov;
    canvas.read(in, lab, cov);
    lab.copyTo(under(in - stroke.rect.tl()));
  }
  canvas.composite(stroke.rect.tl(), stroke.Q, stroke.alpha, glazeColour(under, p, stroke.alpha, inkImage(stroke)));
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
                      {"exemplar_samples", {t.exemplar_first, t.exemplar_last}},
                      {"scale", t.scale},
                      {"mirrored", t.mirrored}});
    }
    strokes_j.push_back({{"index", s.index},
                         {"medium", s.medium},
                         {"tool", s.tool},
                         {"composite", s.composite},
                         {"interactions", s.interactions.toJson()},
                         {"seed", s.seed},
                         {"mode", naive ? "naive" : "piecewise"},
                         {"skipped", s.skipped},
                         {"rect", {s.rect.x, s.rect.y, s.rect.width, s.rect.height}},
                         {"milliseconds", s.milliseconds},
                         {"quality", s.quality_high ? "high" : "quick"},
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
      if (s.tool == "paint" && ((options.smear && s.smear) || options.interaction.glaze)) library.interactions(s.medium);
    } catch (const std::exception& e) {
      throw ScriptError("stroke " + std::to_string(s.index) + ": " + e.what());
    }
  }
  PaintReport report;
  const cv::Rect bounds(0, 0, canvas.size().width, canvas.size().height);
  // Exemplars a medium's index could not use (a broken blob, a bad vectorization) are named
  // once per medium a stroke uses, before painting; the medium paints with the rest.
  std::set<std::string> told;
  for (const ScriptStroke& s : script.strokes) {
    if (s.tool != "dry" && told.insert(s.medium).second) {
      try {
        for (const std::string& why : library.medium(s.medium).skipped())
          if (why.find(": not extracted (") == std::string::npos)  // failed or suspect: said at extraction
            report.warnings.push_back("medium '" + s.medium + "': " + why + "; painting without it");
      } catch (const std::exception&) {
        // An unusable medium is the stroke's error, below.
      }
    }
  }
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
    SynthesisParams sp = params;  // a stroke's own colour model, when it names one
    if (s.colour_model == "full") sp.colour_model = SynthesisParams::ColourModel::Full;
    else if (s.colour_model == "paper") sp.colour_model = SynthesisParams::ColourModel::Paper;
    else if (!s.colour_model.empty()) sp.colour_model = SynthesisParams::ColourModel::UserLightness;
    try {
      out = smudging ? strokeFootprint(library.medium(s.medium), toQuery(s), sp, bounds)
                     : synthesizeStroke(library.medium(s.medium), toQuery(s), s.color, sp, bounds);
    } catch (const std::exception& e) {
      throw ScriptError("stroke " + std::to_string(s.index) + ": " + e.what());
    }
    // The quality pass (§5.2), when asked for: the stroke's texture re-synthesized from its pieces.
    if (!smudging && (s.quality == "high" || (s.quality.empty() && options.quality_high))) {
      refineStroke(library.medium(s.medium), out, s.seed, options.quality);
      r.quality_high = true;
    }
    r.rect = out.rect;
    r.segments = out.segments;
    // Only a paint stroke that may glaze asks the medium's interactions how it mixes.
    const Composite mode = !smudging && options.interaction.glaze
                               ? compositeFor(library.interactions(s.medium), options.interaction)
                               : Composite::Cover;
    if (mode == Composite::Glaze) r.composite = "glaze";
    if (out.rect.empty() || cv::countNonZero(out.Q) == 0) {
      r.skipped = true;
      // Off the canvas, or on it but too thin to cover a pixel: each said as it is.
      if ((out.rect & bounds).empty()) {
        report.warnings.push_back("stroke " + std::to_string(s.index) + " lies wholly outside the " +
                                  std::to_string(bounds.width) + "x" + std::to_string(bounds.height) +
                                  " canvas; skipped");
      } else {
        char w[32];
        std::snprintf(w, sizeof w, "%.3g", double(s.width.value_or(library.medium(s.medium).typicalWidth()) * s.brush_size));
        report.warnings.push_back("stroke " + std::to_string(s.index) + " covers no pixel of the canvas (width " +
                                  w + " px is too thin to paint); skipped");
      }
    } else {
      try {
        if (smudging) {
          r.interactions = smudge(canvas, out, library.interactions(s.medium), options.interaction);
        } else if (options.smear && s.smear) {
          r.interactions = paintSmearing(canvas, out, library.interactions(s.medium), options.interaction);
        } else {
          paintStroke(canvas, out, mode);
        }
      } catch (const std::exception& e) {
        throw ScriptError("stroke " + std::to_string(s.index) + ": " + e.what());
      }
    }
    // The report keeps what the trace says of each region, not its masks (a stroke's Ω and
    // Ψ over its rect): a long painting's memory stays flat in its stroke count.
    for (InteractionRegion& g : r.interactions.regions) {
      g.omega.release();
      g.trailing.release();
    }
    r.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    report.strokes.push_back(std::move(r));
  }
  return report;
}

}  // namespace realbrush::runtime
