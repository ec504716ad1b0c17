// rb-samples: makes the seeded sample media and loads them into a media library.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <malloc.h>

#include <CLI/CLI.hpp>

#include "realbrush/samples/maker.hpp"

namespace {

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

std::uintmax_t directoryBytes(const std::filesystem::path& dir) {
  std::uintmax_t total = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() != ".rblib") total += e.file_size();
  return total;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rb-samples: seeded sample media (fake photographs of oil, watercolor, charcoal)"};
  app.require_subcommand(1);

  realbrush::samples::MakeOptions make;
  std::string media = "oil,watercolor,charcoal";
  auto* make_cmd = app.add_subcommand("make", "Write sample photos, sidecars and ground truth");
  make_cmd->add_option("--out", make.out, "Output directory")->required();
  make_cmd->add_option("--seed", make.seed, "Seed (same seed, same bytes)")->capture_default_str();
  make_cmd->add_option("--media", media, "Comma-separated media: oil,watercolor,charcoal (the default set), glitter,twotone (colour media, shape sheets only)")
      ->capture_default_str();
  make_cmd->add_flag("--quick", make.quick, "Small half-size subset for fast tests");

  realbrush::samples::LoadOptions load;
  auto* load_cmd = app.add_subcommand("load", "Import sample photos and annotations into a library");
  load_cmd->add_option("--samples", load.samples, "Directory written by `make`")->required();
  load_cmd->add_option("--library", load.library, "Library file (created if missing)")->required();
  load_cmd->add_flag("--replace", load.replace, "Replace sample media already in the library");

  CLI11_PARSE(app, argc, argv);
  // Photo-sized buffers come and go per photo: keep them in the heap instead of returning
  // them to the kernel each time (page faults were a third of the run time).
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1024 << 20);
  try {
    if (*make_cmd) {
      make.media = splitList(media);
      const auto t0 = std::chrono::steady_clock::now();
      const auto m = realbrush::samples::makeSamples(make);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("rb-samples: %zu photos, %zu exemplars (%s) in %s, %.1f MB, %.1f s\n", m.photos.size(),
                  m.exemplars.size(), media.c_str(), make.out.string().c_str(),
                  directoryBytes(make.out) / 1e6, secs);
    } else if (*load_cmd) {
      const auto r = realbrush::samples::loadSamples(load);
      std::printf("rb-samples: loaded %d media, %d captures, %d shape / %d smear / %d smudge exemplars into %s\n",
                  r.media, r.captures, r.shapes, r.smears, r.smudges, load.library.string().c_str());
    }
  } catch (const std::exception& e) {
    std::cerr << "rb-samples: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
