// rb-paint: renders a stroke script (runtime/README.md) with a media library to a PNG.
#include <chrono>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/export.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/script.hpp"

namespace fs = std::filesystem;
using namespace realbrush::runtime;

namespace {

// A temporary sibling of `target` keeping its extension (imwrite picks the format by it).
fs::path tempSibling(const fs::path& target) {
  return target.parent_path() /
         ("." + target.stem().string() + ".tmp-" + std::to_string(::getpid()) + target.extension().string());
}

/// Every output is written to a temporary sibling first; only when all are written are they
/// renamed over their targets, so a failed run (a full disk) leaves every old output as it was.
class Outputs {
 public:
  ~Outputs() {
    std::error_code ec;
    for (const auto& [tmp, target] : staged_) fs::remove(tmp, ec);
  }
  void stage(const fs::path& target, const std::function<bool(const fs::path&)>& write) {
    const fs::path tmp = tempSibling(target);
    staged_.emplace_back(tmp, target);
    if (!write(tmp)) throw std::runtime_error(target.string() + ": cannot write (disk full, or no such folder?)");
  }
  void commit() {
    for (const auto& [tmp, target] : staged_) fs::rename(tmp, target);
    staged_.clear();
  }

 private:
  std::vector<std::pair<fs::path, fs::path>> staged_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Paint a stroke script with photographed media (RealBrush)"};
  std::string script_file, library_file, out_file, trace_file;
  bool naive = false;
  bool no_smear = false, no_glaze = false;
  std::string quality = "quick";
  std::string merge = "alpha";
  std::string colour_model = "L";
  app.add_option("script", script_file, "stroke script (JSON, see runtime/README.md)")->required();
  app.add_option("--library,-l", library_file, "media library (.rblib)")->required();
  int depth = 8;
  app.add_option("-o,--output", out_file,
                 "output: a PNG (the flattened picture), or an OpenRaster file (.ora: each layer of canvas.layers "
                 "as a PNG, with stack.xml and the merged picture; MyPaint, Krita and GIMP open it)")
      ->required();
  app.add_option("--depth", depth, "bits per channel of a PNG output: 8 (default) or 16 (.ora layers are 8-bit)")
      ->check(CLI::IsMember({8, 16}));
  app.add_option("--trace", trace_file, "write which exemplars and samples each stroke used (JSON)");
  app.add_flag("--naive", naive, "baseline: stretch one nearly straight exemplar along each stroke");
  app.add_option("--colour-model", colour_model,
                 "L (or user): paint in the user's colour, texture (lightness) from the exemplars (default); "
                 "full: also the exemplars' chroma relative to their pigment, laid on the user's colour "
                 "(sparkles, hue shifts, two-tone strokes; media extracted before paint as L); paper: the paper's "
                 "L_f = L, a_f = αa_t, b_f = αb_t (every colour as dark as the photographed ink)")
      ->check(CLI::IsMember({"L", "user", "full", "paper"}));
  app.add_flag("--no-smear", no_smear,
               "paint strokes never smear into the paint they cross (a stroke's \"smear\": false does this "
               "for one stroke; \"tool\": \"smudge\" strokes still smudge)");
  app.add_flag("--no-glaze", no_glaze,
               "transparent media (judged so on their smudge pairs, e.g. watercolor) cover the paint under them "
               "like opaque ones instead of glazing over it");
  app.add_option("--quality", quality,
                 "quick: strokes as warped and merged (default); high: each paint stroke also gets the quality "
                 "pass, multiscale patch synthesis from its exemplar pieces (§5.2; about 0.6 s of one core for a 400 x 40 px stroke). "
                 "A stroke's \"quality\" in the script overrides it")
      ->check(CLI::IsMember({"quick", "high"}));
  app.add_option("--merge", merge, "merging of matched segments: alpha (cross-dissolve) or seam")
      ->check(CLI::IsMember({"alpha", "seam"}));
  CLI11_PARSE(app, argc, argv);

  try {
    const auto t0 = std::chrono::steady_clock::now();
    const Script script = loadScript(script_file);
    const cv::Size size(script.width, script.height);
    const std::string ext = fs::path(out_file).extension().string();
    const bool ora = ext == ".ora" || ext == ".ORA";
    if (ora && depth != 8) throw std::runtime_error(out_file + ": --depth 16 is for PNG output; .ora layers are 8-bit");
    std::unique_ptr<TiledCanvas> canvas;
    cv::Mat resized;  // the background photo at the canvas size, if any
    if (script.background_photo.empty()) {
      canvas = std::make_unique<TiledCanvas>(size, script.paper);
    } else {
      const cv::Mat photo = cv::imread(script.background_photo.string(), cv::IMREAD_COLOR);
      if (photo.empty())
        throw ScriptError("canvas: background photo " + script.background_photo.string() + " cannot be read");
      cv::resize(photo, resized, size, 0, 0, cv::INTER_AREA);
      canvas = std::make_unique<TiledCanvas>(size, resized);
    }
    // canvas.layers: one transparent paint layer on the paper colour per layer above the background.
    std::vector<std::unique_ptr<TiledCanvas>> paint_layers;
    std::vector<Canvas*> layers{canvas.get()};
    for (std::size_t i = 1; i < script.layers.size(); ++i) {
      paint_layers.push_back(std::make_unique<TiledCanvas>(size, script.paper));
      layers.push_back(paint_layers.back().get());
    }
    if (!fs::exists(library_file)) throw std::runtime_error(library_file + ": no such library file");
    LibraryIndex library(library_file);
    SynthesisParams params;
    params.naive = naive;
    params.merge = merge == "seam" ? MergeMode::Seam : MergeMode::Alpha;
    params.colour_model = colour_model == "paper"  ? SynthesisParams::ColourModel::Paper
                          : colour_model == "full" ? SynthesisParams::ColourModel::Full
                                                   : SynthesisParams::ColourModel::UserLightness;
    PaintOptions options;
    options.smear = !no_smear;
    options.quality_high = quality == "high";
    options.interaction.glaze = !no_glaze;
    const PaintReport report = paintScript(script, library, layers, params, options);
    for (const std::string& w : report.warnings) std::cerr << "rb-paint: warning: " << w << "\n";
    std::vector<LayerImage> stack;
    for (std::size_t i = 0; i < layers.size(); ++i)
      stack.push_back({static_cast<const TiledCanvas*>(i == 0 ? canvas.get() : paint_layers[i - 1].get()),
                       script.layers[i].opacity, script.layers[i].visible});
    const cv::Rect all({0, 0}, size);
    const bool opaque = flattensOpaque(stack);
    Outputs outputs;
    if (ora) {
      std::vector<OraLayer> ora_layers;
      for (std::size_t i = 0; i < stack.size(); ++i) {
        // The background as itself (opaque); paint layers as their own straight-alpha paint.
        cv::Mat px = i == 0 ? flattenLayers({{stack[0].canvas, 1.f, true}}, resized, script.paper, all, CV_8U, true)
                            : paintLayerBgra(*stack[i].canvas);
        ora_layers.push_back({script.layers[i].name, px, script.layers[i].opacity, script.layers[i].visible});
      }
      const cv::Mat merged = flattenLayers(stack, resized, script.paper, all, CV_8U, !opaque);
      outputs.stage(out_file, [&](const fs::path& p) {
        try {
          writeOpenRaster(p, ora_layers, merged);
        } catch (const ExportError& e) {
          // Named as the target, not the temporary it was writing.
          std::string m = e.what();
          if (const auto at = m.find(p.string()); at != std::string::npos) m.replace(at, p.string().size(), out_file);
          throw std::runtime_error(m);
        }
        return true;
      });
    } else if (!script.layered && depth == 8) {
      // A script without layers: the canvas as it always was written.
      const cv::Mat image = canvas->toBgr();
      outputs.stage(out_file, [&](const fs::path& p) { return cv::imwrite(p.string(), image); });
    } else {
      const cv::Mat image = flattenLayers(stack, resized, script.paper, all, depth == 16 ? CV_16U : CV_8U, !opaque);
      outputs.stage(out_file, [&](const fs::path& p) { return cv::imwrite(p.string(), image); });
    }
    if (!trace_file.empty()) {
      const std::string text = report.traceJson(naive).dump(1);
      outputs.stage(trace_file, [&](const fs::path& p) {
        std::ofstream o(p, std::ios::binary);
        o << text << "\n";
        o.close();
        return !o.fail();
      });
    }
    outputs.commit();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "rb-paint: wrote " << out_file << " (" << script.strokes.size() << " strokes, "
              << static_cast<int>(ms) << " ms)\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rb-paint: " << e.what() << "\n";
    return 1;
  }
}
