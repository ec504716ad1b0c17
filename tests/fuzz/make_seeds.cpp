// fuzz_make_seeds OUT: writes the seeds that are made by this build's own code (so they
// follow its formats): a small library file (library_file) and index-cache entries
// (cache_entry: the body after the entry name, prefixed by the kind byte). The hand-made
// seeds and the crash reproducers are committed under tests/fuzz/corpus.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "index_cache.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "synthetic_media.hpp"

namespace db = realbrush::db;
namespace rt = realbrush::runtime;
namespace fs = std::filesystem;

namespace {
void write(const fs::path& p, const std::vector<std::uint8_t>& b) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// A cache entry's body: kind byte, then what follows the entry name (fuzz framing).
std::vector<std::uint8_t> body(std::uint8_t kind, const std::vector<std::uint8_t>& entry, const std::string& name) {
  const std::size_t skip = 16 + 8 + name.size();
  std::vector<std::uint8_t> out{kind};
  out.insert(out.end(), entry.begin() + static_cast<std::ptrdiff_t>(skip), entry.end() - 8);
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds OUT\n");
    return 2;
  }
  const fs::path out = argv[1];
  const auto strokes = realbrush::test::syntheticSet();
  // Smallest synthetic stroke: the seeds stay small.
  std::size_t k = 0;
  for (std::size_t i = 1; i < strokes.size(); ++i)
    if (strokes[i].L.total() < strokes[k].L.total()) k = i;
  const auto& s = strokes[k];
  {
    const fs::path lib_file = out / "library_file" / "seed-small.rblib";
    fs::create_directories(lib_file.parent_path());
    for (const char* x : {"", "-wal", "-shm"}) fs::remove(lib_file.string() + x);
    {
      auto lib = db::Library::create(lib_file);
      const auto m = lib.addMedium({0, "ink", "a small medium", ""});
      db::Capture c;
      c.medium_id = m;
      c.bytes = db::encodePng(cv::Mat(12, 16, CV_8UC3, cv::Scalar(240, 235, 230)));
      c.format = "png";
      c.width = 16;
      c.height = 12;
      c.original_name = "paper.png";
      const auto cap = lib.addCapture(c);
      db::Exemplar e;
      e.medium_id = m;
      e.capture_id = cap;
      e.name = "ink-01";
      e.annotation.region = {2, 2, 8, 6};
      e.annotation.spine = {{3, 3}, {8, 5}};
      e.annotation.mask = cv::Mat(6, 8, CV_8UC1, cv::Scalar(255));
      e.annotation.mask_threshold = 40;
      const auto id = lib.addExemplar(e);
      lib.replaceDerived(id, {{"crop", {}, R"({"x":2,"y":2,"w":8,"h":6})"},
                              {"mask", cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)), ""},
                              {rt::derived::kVectorization, {}, rt::derived::toJson(s.vec).dump()}},
                         db::ExemplarState::Extracted);
      e.name = "ink-02";
      lib.markFailed(lib.addExemplar(e), "spine: too short");
    }  // closing folds the WAL into the file
  }
  const std::string name = "fuzz-entry.rbx";
  rt::detail::CachedExemplar usable;
  usable.usable = true;
  usable.x = rt::detail::prepareFromImages(1, s.name, s.vec, s.L, s.mask, rt::IndexParams{});
  write(out / "cache_entry" / "seed-shape-usable", body(0, rt::detail::encodeCachedExemplar(usable, name), name));
  rt::detail::CachedExemplar broken;
  broken.failure = "mask: the paint covers none of the crop";
  write(out / "cache_entry" / "seed-shape-broken", body(0, rt::detail::encodeCachedExemplar(broken, name), name));
  std::printf("fuzz seeds in %s (stroke '%s', %dx%d)\n", out.c_str(), s.name.c_str(), s.L.cols, s.L.rows);
  return 0;
}
