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
  return paintScript(script, library, std::vector<Canvas*>{&canvas}, params, options);
}

PaintReport paintScript(const Script& script, LibraryIndex& library, const std::vector<Canvas*>& layers,
                        const SynthesisParams& params, const PaintOptions& options) {
  if (layers.empty() || !layers[0]) throw std::invalid_argument("paintScript: no canvas to paint on");
  // Every medium first: a typo in stroke 40 fails before 39 strokes of work.
  for (const ScriptStroke& s : script.strokes) {
    if (s.tool == "dry") continue;
    if (s.layer < 0 || static_cast<std::size_t>(s.layer) >= layers.size() || !layers[s.layer])
      throw ScriptError("stroke " + std::to_string(s.index) + ": layer " + std::to_string(s.layer) +
                        " is not one of the " + std::to_string(layers.size()) + " layers painted on");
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
  const cv::Rect bounds(0, 0, layers[0]->size().width, layers[0]->size().height);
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
      for (Canvas* c : layers)  // all the paint dries, on every layer
        if (c) c->dry();
      r.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      report.strokes.push_back(std::move(r));
      continue;
    }
    const bool smudging = s.tool == "smudge";
    Canvas& canvas = *layers[s.layer];  // a stroke smears and smudges its own layer's paint only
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


// --- Layers ------------------------------------------------------------------------------------

bool flattensOpaque(const std::vector<LayerImage>& layers) {
  return !layers.empty() && layers[0].visible && layers[0].opacity >= 1.0f;
}

namespace {

// Float BGR 0..1 to the output depth: as TiledCanvas::toBgr for 8 bits (convertTo rounds).
void toDepth(const cv::Mat& bgr_f, int depth, cv::Mat& out) {
  bgr_f.convertTo(out, depth, depth == CV_16U ? 65535.0 : 255.0);
}

}  // namespace

cv::Mat flattenLayers(const std::vector<LayerImage>& layers, const cv::Mat& background_bgr, Rgb8 paper,
                      const cv::Rect& rect, int depth, bool with_alpha) {
  if (layers.empty() || !layers[0].canvas) throw std::invalid_argument("flattenLayers: no background layer");
  if (depth != CV_8U && depth != CV_16U) throw std::invalid_argument("flattenLayers: depth must be 8 or 16 bits");
  const TiledCanvas& bg = *layers[0].canvas;
  if ((rect & cv::Rect({0, 0}, bg.size())) != rect || rect.empty())
    throw std::out_of_range("flattenLayers: the rectangle is not inside the canvas");
  CV_Assert(background_bgr.empty() || (background_bgr.type() == CV_8UC3 && background_bgr.size() == bg.size()));
  // The background's own bytes where it is unpainted, its Lab converted as toBgr converts it
  // where it is: the picture of a painting without paint layers is the background's, exactly.
  cv::Mat base8;
  if (background_bgr.empty()) base8 = cv::Mat(rect.size(), CV_8UC3, cv::Scalar(paper[2], paper[1], paper[0]));
  else base8 = background_bgr(rect).clone();
  cv::Mat out;
  base8.convertTo(out, depth, depth == CV_16U ? 257.0 : 1.0);
  cv::Mat lab0, cov0;
  bg.read(rect, lab0, cov0);
  {
    cv::Mat f, d;
    cv::cvtColor(lab0, f, cv::COLOR_Lab2BGR);
    toDepth(f, depth, d);
    d.copyTo(out, cov0);
  }
  // Premultiplied CIELAB and alpha, bottom up; `mixed` marks pixels the stack changes.
  const float o0 = layers[0].visible ? std::clamp(layers[0].opacity, 0.f, 1.f) : 0.f;
  cv::Mat cp = lab0 * o0;
  cv::Mat alpha(rect.size(), CV_32FC1, cv::Scalar(o0));
  cv::Mat mixed(rect.size(), CV_8UC1, cv::Scalar(o0 < 1.f ? 255 : 0));
  for (std::size_t i = 1; i < layers.size(); ++i) {
    const LayerImage& li = layers[i];
    const float o = std::clamp(li.opacity, 0.f, 1.f);
    if (!li.canvas || !li.visible || o <= 0.f) continue;
    CV_Assert(li.canvas->size() == bg.size());
    cv::Mat l, cov, a;
    li.canvas->read(rect, l, cov);
    li.canvas->readOpacity(rect, a);
    const Lab p = li.canvas->paper();
    for (int y = 0; y < rect.height; ++y) {
      const cv::Vec3f* lr = l.ptr<cv::Vec3f>(y);
      const float* ar = a.ptr<float>(y);
      cv::Vec3f* cr = cp.ptr<cv::Vec3f>(y);
      float* alr = alpha.ptr<float>(y);
      uchar* mr = mixed.ptr<uchar>(y);
      for (int x = 0; x < rect.width; ++x) {
        const float A = ar[x];
        if (A <= 0.f) continue;
        const float ao = A * o;
        for (int k = 0; k < 3; ++k) cr[x][k] = o * (lr[x][k] - (1.f - A) * p[k]) + (1.f - ao) * cr[x][k];
        alr[x] = ao + (1.f - ao) * alr[x];
        mr[x] = 255;
      }
    }
  }
  cv::Mat straight(rect.size(), CV_32FC3);
  for (int y = 0; y < rect.height; ++y) {
    const cv::Vec3f* cr = cp.ptr<cv::Vec3f>(y);
    const float* alr = alpha.ptr<float>(y);
    cv::Vec3f* sr = straight.ptr<cv::Vec3f>(y);
    for (int x = 0; x < rect.width; ++x)
      sr[x] = alr[x] >= 1.f ? cr[x] : alr[x] > 1e-6f ? cr[x] * (1.f / alr[x]) : cv::Vec3f(100.f, 0.f, 0.f);
  }
  {
    cv::Mat f, d;
    cv::cvtColor(straight, f, cv::COLOR_Lab2BGR);
    toDepth(f, depth, d);
    d.copyTo(out, mixed);
  }
  if (!with_alpha) return out;
  cv::Mat a_out;
  alpha.convertTo(a_out, depth, depth == CV_16U ? 65535.0 : 255.0);
  cv::Mat ch[4];
  cv::split(out, ch);
  ch[3] = a_out;
  cv::Mat bgra;
  cv::merge(ch, 4, bgra);
  return bgra;
}

cv::Mat paintLayerBgra(const TiledCanvas& layer, int depth) {
  if (depth != CV_8U && depth != CV_16U) throw std::invalid_argument("paintLayerBgra: depth must be 8 or 16 bits");
  const cv::Rect all({0, 0}, layer.size());
  cv::Mat l, cov, a;
  layer.read(all, l, cov);
  layer.readOpacity(all, a);
  // Un-composited in sRGB, not CIELAB: other programs (Krita, GIMP, MyPaint) lay an
  // OpenRaster layer over what is under it in sRGB, and over the paper this gives back the
  // layer as painted here (to 8-bit rounding).
  const Lab p = layer.paper();
  cv::Mat c, pc;
  cv::cvtColor(l, c, cv::COLOR_Lab2BGR);
  cv::cvtColor(cv::Mat(1, 1, CV_32FC3, cv::Scalar(p[0], p[1], p[2])), pc, cv::COLOR_Lab2BGR);
  const cv::Vec3f paper_bgr = pc.at<cv::Vec3f>(0, 0);
  cv::Mat f(all.size(), CV_32FC3, cv::Scalar(0.f, 0.f, 0.f));
  for (int y = 0; y < all.height; ++y) {
    const cv::Vec3f* cr = c.ptr<cv::Vec3f>(y);
    const float* ar = a.ptr<float>(y);
    cv::Vec3f* fr = f.ptr<cv::Vec3f>(y);
    for (int x = 0; x < all.width; ++x) {
      const float A = ar[x];
      if (A <= 0.f) continue;
      for (int k = 0; k < 3; ++k) fr[x][k] = std::clamp((cr[x][k] - (1.f - A) * paper_bgr[k]) / A, 0.f, 1.f);
    }
  }
  cv::Mat bgr, a_out;
  toDepth(f, depth, bgr);
  a.convertTo(a_out, depth, depth == CV_16U ? 65535.0 : 255.0);
  cv::Mat ch[4];
  cv::split(bgr, ch);
  ch[3] = a_out;
  for (int k = 0; k < 3; ++k) ch[k].setTo(0, a_out == 0);
  cv::Mat bgra;
  cv::merge(ch, 4, bgra);
  return bgra;
}

}  // namespace realbrush::runtime
