// rb-annotate: exemplar processing from the command line.
//   rb-annotate extract LIBRARY [--medium NAME] [--exemplar NAME]
//   rb-annotate show LIBRARY EXEMPLAR -o overlay.png [--medium NAME]
//   rb-annotate show LIBRARY --all -o FOLDER [--medium NAME]   (FOLDER/<medium>/<exemplar>.png)
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/annotate/overlay.hpp"
#include "realbrush/db/library.hpp"

namespace fs = std::filesystem;
using namespace realbrush;

namespace {

void progressBar(int done, int total, const annotate::ExemplarOutcome& o) {
  const int width = 30;
  const int filled = total > 0 ? done * width / total : width;
  std::fprintf(stderr, "\r[%s%s] %d/%d %-28s", std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(),
               done, total, o.name.c_str());
  if (!o.extracted) std::fprintf(stderr, "\n  failed: %s: %s\n", o.name.c_str(), o.reason.c_str());
  else if (!o.suspect.empty()) std::fprintf(stderr, "\n  suspect: %s: %s\n", o.name.c_str(), o.suspect.c_str());
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

void writeAtomically(const fs::path& file, const std::vector<uchar>& bytes) {
  const fs::path tmp = file.string() + ".tmp";
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
      out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      out.flush();
      if (!out) throw std::runtime_error(file.string() + ": write failed (disk full?)");
    }
    fs::rename(tmp, file);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);  // a full disk leaves no empty .tmp behind
    throw;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rb-annotate: turn annotated photos into exemplars (RealBrush §4)"};
  app.require_subcommand(1);
  std::string library, medium, exemplar, output;
  bool all = false;

  auto* ex = app.add_subcommand("extract", "Extract every annotated exemplar (re-runnable)");
  ex->add_option("library", library, "Library file (.rblib)")->required()->check(CLI::ExistingFile);
  ex->add_option("--medium", medium, "Only this medium");
  ex->add_option("--exemplar", exemplar, "Only this exemplar");

  auto* show = app.add_subcommand("show", "Draw an extracted exemplar's geometry and operators");
  show->add_option("library", library, "Library file (.rblib)")->required()->check(CLI::ExistingFile);
  show->add_option("exemplar", exemplar, "Exemplar name (or --all)");
  show->add_flag("--all", all, "An overlay for every extracted exemplar (of --medium, if given): -o is a folder");
  show->add_option("-o,--output", output, "PNG to write (with --all: folder, one <medium>/<exemplar>.png each)")
      ->required();
  show->add_option("--medium", medium, "Medium of the exemplar (when the name is not unique)");

  CLI11_PARSE(app, argc, argv);
  try {
    if (ex->parsed()) {
      db::Library lib = db::Library::open(library);
      annotate::ExemplarFilter f;
      if (!medium.empty()) f.medium = medium;
      if (!exemplar.empty()) f.exemplar = exemplar;
      const auto report = annotate::extractLibrary(lib, f, progressBar);
      double total = 0;
      for (const auto& o : report.outcomes) total += o.seconds;
      // Suspect exemplars are extracted but not painted with until accepted: said apart.
      std::printf("%s: %d extracted, %d suspect, %d failed (%.2f s, %.0f ms per exemplar)\n", library.c_str(),
                  report.extracted - report.suspect, report.suspect, report.failed, total,
                  report.outcomes.empty() ? 0.0 : 1000 * total / report.outcomes.size());
      if (report.suspect > 0)
        std::printf("suspect exemplars are not painted with: look at them (rb-annotate show), fix their marks, "
                    "or accept them (rb-media accept-exemplar)\n");
      return report.failed > 0 ? 2 : 0;
    }
    if (show->parsed() && all) {
      if (!exemplar.empty()) throw std::runtime_error("give an exemplar name or --all, not both");
      db::Library lib = db::Library::open(library, db::OpenMode::ReadOnly);
      std::vector<std::pair<std::string, db::Exemplar>> todo;
      for (const auto& m : lib.media()) {
        if (!medium.empty() && m.name != medium) continue;
        for (const auto& e : lib.exemplars(m.id))
          if (e.state == db::ExemplarState::Extracted || e.state == db::ExemplarState::Suspect) todo.emplace_back(m.name, e);
      }
      if (todo.empty()) throw std::runtime_error(library + ": no extracted exemplar" + (medium.empty() ? "" : " of '" + medium + "'"));
      int written = 0;
      std::vector<std::string> failed;
      for (std::size_t i = 0; i < todo.size(); ++i) {
        const auto& [mname, e] = todo[i];
        annotate::ExemplarOutcome o;
        o.name = e.name;
        try {
          // Names come from the library file: escaped into one path component each, so a
          // stored "../x" cannot write outside FOLDER.
          const fs::path dir = fs::path(output) / db::fileNameFor(mname);
          fs::create_directories(dir);
          std::vector<uchar> png;
          if (!cv::imencode(".png", annotate::renderOverlay(lib, e.id), png)) throw std::runtime_error("PNG encoding failed");
          writeAtomically(dir / (db::fileNameFor(e.name) + ".png"), png);
          o.extracted = true;
          ++written;
        } catch (const std::exception& ex) {
          o.reason = ex.what();
          failed.push_back(e.name);
        }
        progressBar(static_cast<int>(i + 1), static_cast<int>(todo.size()), o);
      }
      std::printf("%s: wrote %d overlays, %zu failed\n", output.c_str(), written, failed.size());
      return failed.empty() ? 0 : 1;
    }
    if (show->parsed()) {
      if (exemplar.empty()) throw std::runtime_error("show needs an exemplar name (or --all)");
      db::Library lib = db::Library::open(library, db::OpenMode::ReadOnly);
      std::optional<std::int64_t> id;
      for (const auto& m : lib.media()) {
        if (!medium.empty() && m.name != medium) continue;
        if (auto e = lib.findExemplar(m.id, exemplar)) {
          if (id) throw std::runtime_error("exemplar '" + exemplar + "' exists in several media; give --medium");
          id = e->id;
        }
      }
      if (!id) throw std::runtime_error(library + ": no exemplar named '" + exemplar + "'");
      const cv::Mat img = annotate::renderOverlay(lib, *id);
      std::vector<uchar> png;
      if (!cv::imencode(".png", img, png)) throw std::runtime_error("PNG encoding failed");
      writeAtomically(output, png);
      std::printf("%s\n", output.c_str());
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rb-annotate: %s\n", e.what());
    return 1;
  }
  return 0;
}
