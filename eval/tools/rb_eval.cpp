// rb-eval: the automatic realism study (paper §7, Table 1) and a library's coverage report.
// eval/README.md.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "realbrush/capture/sheet.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/eval/coverage.hpp"
#include "realbrush/eval/interaction_study.hpp"
#include "realbrush/eval/realism.hpp"
#include "realbrush/eval/report.hpp"
#include "realbrush/runtime/library_index.hpp"

namespace fs = std::filesystem;
using namespace realbrush;

namespace {

// The media to study: the ones asked for, else every medium with three or more extracted
// shape exemplars.
std::vector<std::string> mediaOf(const db::Library& lib, const std::vector<std::string>& asked) {
  if (!asked.empty()) return asked;
  std::vector<std::string> out;
  for (const db::Medium& m : lib.media())
    if (lib.stats(m.id).shape.extracted >= 3) out.push_back(m.name);
  return out;
}

void progressBar(const std::string& what, int done, int total) {
  const int w = 30, f = total > 0 ? done * w / total : w;
  std::fprintf(stderr, "\r%-12s [%s%s] %d/%d", what.c_str(), std::string(f, '#').c_str(),
               std::string(w - f, ' ').c_str(), done, total);
  if (done == total) std::fputc('\n', stderr);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rb-eval: the realism study (hold-one-out, automatic observer) and a library's coverage"};
  app.require_subcommand(1);

  std::string library, out = "out/eval", title;
  std::vector<std::string> media;
  eval::RealismParams rp;
  auto* re = app.add_subcommand("realism", "Repaint every shape exemplar from the rest of its medium (RealBrush, "
                                           "naive, filter, resampled control) and let the observer judge");
  re->add_option("LIBRARY", library, "media library (.rblib)")->required()->check(CLI::ExistingFile);
  re->add_option("--medium", media, "medium (repeatable; default: every medium with >= 3 shape exemplars)");
  re->add_option("-o,--out", out, "report folder (realism.md, realism.json, contact-<medium>.png)");
  re->add_option("--trials", rp.trials_per_target, "trials per target and condition")->check(CLI::Range(1, 1000));
  re->add_option("--guide", rp.guide_size, "real strokes in each trial's guide")->check(CLI::Range(3, 1000));
  re->add_option("--max-targets", rp.max_targets, "study only the first N exemplars (0 = all)")
      ->check(CLI::Range(0, 1000000));
  re->add_option("--seed", rp.seed, "seed of trials, guides and grids");
  std::vector<std::string> studies;
  re->add_option("--study", studies,
                 "shape, smear, smudge (repeatable; default all three: smear and smudge where the medium has >= 3 pairs)")
      ->check(CLI::IsMember({"shape", "smear", "smudge"}));
  re->add_option("--control-trials", rp.control_trials, "control trials per target (default 4 x --trials)")
      ->check(CLI::Range(0, 10000));
  re->add_flag("--control-only", rp.control_only, "measure only the resampled-real control (no synthesis)");
  re->add_option("--guide-pool", rp.guide_pool,
                 "draw each guide from the target's N nearest real strokes by shape (0 = all; single strokes)")
      ->check(CLI::Range(0, 100000));
  re->add_option("--title", title, "a line naming what was measured (e.g. the commit)");

  std::string cov_library, cov_out = "out/eval", cov_title;
  std::vector<std::string> cov_media, paths;
  double canvas = 1000;
  eval::CoverageParams cp;
  auto* co = app.add_subcommand("coverage", "The library's spread over the matching features against real pen "
                                            "paths, what the DP did, and strokes to photograph next");
  co->add_option("LIBRARY", cov_library, "media library (.rblib)")->required()->check(CLI::ExistingFile);
  co->add_option("--medium", cov_media, "medium (repeatable; default: every medium with >= 3 shape exemplars)");
  co->add_option("--paths", paths, "pen paths: HelpingHand .cyn recordings or rb-paint scripts (repeatable)")
      ->required()
      ->check(CLI::ExistingFile);
  co->add_option("--canvas", canvas, ".cyn coordinates (0..1) are scaled to this many px")->check(CLI::Range(50.0, 20000.0));
  co->add_option("--max-strokes", cp.max_strokes, "query strokes painted for the DP statistics")
      ->check(CLI::Range(1, 100000));
  co->add_option("-o,--out", cov_out, "report folder (coverage-<medium>.md/.png, capture-sheet-<medium>.png)");
  co->add_option("--title", cov_title, "a line naming what was measured");

  CLI11_PARSE(app, argc, argv);

  try {
    if (*re) {
      const db::Library lib = db::Library::open(library, db::OpenMode::ReadOnly);
      std::vector<eval::RealismReport> reports;
      const auto ms = mediaOf(lib, media);
      if (ms.empty()) {
        std::cerr << "rb-eval: " << library << " has no medium with three extracted shape exemplars\n";
        return 1;
      }
      const auto want = [&](const char* s) {
        return studies.empty() || std::find(studies.begin(), studies.end(), s) != studies.end();
      };
      for (const std::string& m : ms) {
        if (want("shape")) {
          auto r = eval::runRealism(lib, m, rp, [&](int d, int t) { progressBar(m, d, t); });
          std::cout << eval::realismSummary(r);
          reports.push_back(std::move(r));
        }
        for (const eval::Study st : {eval::Study::Smear, eval::Study::Smudge}) {
          if (!want(eval::toString(st))) continue;
          // A medium with fewer than three pairs is skipped (said), unless exactly it and
          // exactly this study were asked for: then it is an error.
          if (!(media.size() == 1 && studies.size() == 1) && eval::loadPairTargets(lib, m, st).size() < 3) {
            std::cerr << "rb-eval: " << m << " has fewer than 3 " << eval::toString(st) << " pairs: no "
                      << eval::toString(st) << " study\n";
            continue;
          }
          const std::string label = m + " " + eval::toString(st);
          auto r = eval::runInteractionRealism(lib, m, st, rp, [&](int d, int t) { progressBar(label, d, t); });
          std::cout << eval::realismSummary(r);
          reports.push_back(std::move(r));
        }
      }
      const std::string t = title.empty() ? "Library: `" + fs::path(library).filename().string() + "`" : title;
      eval::writeRealismReport(reports, out, t);
      std::cout << "report: " << (fs::path(out) / "realism.md").string() << "\n";
      return 0;
    }
    if (*co) {
      const db::Library lib = db::Library::open(cov_library, db::OpenMode::ReadOnly);
      std::vector<eval::PenStroke> strokes;
      for (const auto& p : paths) {
        auto s = eval::readPenPaths(p, canvas);
        strokes.insert(strokes.end(), s.begin(), s.end());
      }
      if (strokes.empty()) {
        std::cerr << "rb-eval: the pen paths hold no strokes\n";
        return 1;
      }
      const auto ms = mediaOf(lib, cov_media);
      if (ms.empty()) {
        std::cerr << "rb-eval: " << cov_library << " has no medium with three extracted shape exemplars\n";
        return 1;
      }
      fs::create_directories(cov_out);
      for (const std::string& m : ms) {
        const eval::CoverageReport r = eval::runCoverage(lib, m, strokes, cp);
        std::cout << eval::coverageSummary(r);
        std::string sheet_name;
        if (!r.suggestions.empty()) {
          // rb-capture markers' sheet, with the suggested strokes drawn faintly in its cells.
          const capture::SheetLayout layout;
          const double ppm = 6.0;
          cv::Mat sheet = capture::renderMarkerSheet(layout, ppm);
          for (int k = 0; k < layout.cells(); ++k) {
            const cv::Rect2d c = layout.cell(k);
            const cv::Rect cell(static_cast<int>(c.x * ppm), static_cast<int>(c.y * ppm),
                                static_cast<int>(c.width * ppm), static_cast<int>(c.height * ppm));
            const std::size_t s = static_cast<std::size_t>(k) % r.suggestions.size();
            eval::drawSuggestion(sheet, cell, r.suggestions[s], static_cast<int>(s) + 1);
          }
          sheet_name = "capture-sheet-" + m + ".png";
          eval::writePngAtomically(fs::path(cov_out) / sheet_name, sheet);
        }
        const std::string t =
            cov_title.empty() ? "Library: `" + fs::path(cov_library).filename().string() + "`" : cov_title;
        eval::writeCoverageReport(r, cov_out, t, sheet_name);
        std::cout << "report: " << (fs::path(cov_out) / ("coverage-" + m + ".md")).string() << "\n";
      }
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "rb-eval: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
