// Library load (issue 17): ms to open the sample library read-only and to load one medium's
// index (24 shape exemplars each), warm from the index cache and cold from the library
// (images decoded, index built), on one core. The cache lives in a temporary folder
// (REALBRUSH_INDEX_CACHE), emptied before each cold run.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"

namespace fs = std::filesystem;
using namespace realbrush;
using namespace realbrush::runtime;

namespace {

fs::path libraryFile() {
  if (const char* e = std::getenv("REALBRUSH_BENCH_LIBRARY")) return e;
  return fs::path(REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
}

const char* kMedia[] = {"oil", "watercolor", "charcoal"};

/// The cache folder of this run, set before anything loads.
const fs::path& cacheDir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("rb-bench-load-cache-" + std::to_string(::getpid()));
    fs::create_directories(p);
    ::setenv("REALBRUSH_INDEX_CACHE", p.c_str(), 1);
    return p;
  }();
  return d;
}

bool haveLibrary(benchmark::State& state) {
  cacheDir();
  if (fs::exists(libraryFile())) return true;
  state.SkipWithError(("no library at " + libraryFile().string()).c_str());
  return false;
}

void BM_LibraryOpenReadOnly(benchmark::State& state) {
  if (!haveLibrary(state)) return;
  for (auto _ : state) {
    db::Library lib = db::Library::open(libraryFile(), db::OpenMode::ReadOnly);
    benchmark::DoNotOptimize(lib.userVersion());
  }
  state.SetLabel(libraryFile().filename().string() + ", " +
                 std::to_string(fs::file_size(libraryFile()) >> 20) + " MB");
}
BENCHMARK(BM_LibraryOpenReadOnly)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// A medium's shape index from a warm cache (the cache filled before timing).
void BM_MediumLoadWarm(benchmark::State& state) {
  if (!haveLibrary(state)) return;
  const std::string medium = kMedia[state.range(0)];
  const db::Library lib = db::Library::open(libraryFile(), db::OpenMode::ReadOnly);
  MediumIndex::load(lib, medium);
  std::size_t n = 0;
  for (auto _ : state) {
    MediumIndex idx = MediumIndex::load(lib, medium);
    n = idx.exemplars().size();
    benchmark::DoNotOptimize(idx.typicalWidth());
  }
  state.SetLabel(medium + ", " + std::to_string(n) + " exemplars");
}
BENCHMARK(BM_MediumLoadWarm)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->Repetitions(5)
    ->ReportAggregatesOnly(true);

// The same with the cache emptied before each load: images decoded and the index built (what
// every load cost before the cache), and the cache written.
void BM_MediumLoadCold(benchmark::State& state) {
  if (!haveLibrary(state)) return;
  const std::string medium = kMedia[state.range(0)];
  const db::Library lib = db::Library::open(libraryFile(), db::OpenMode::ReadOnly);
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(cacheDir());
    fs::create_directories(cacheDir());
    state.ResumeTiming();
    MediumIndex idx = MediumIndex::load(lib, medium);
    benchmark::DoNotOptimize(idx.typicalWidth());
  }
  state.SetLabel(medium);
}
BENCHMARK(BM_MediumLoadCold)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->Repetitions(3)
    ->ReportAggregatesOnly(true);

// What keys the cache: the SHA-256 of each shape exemplar's stored derived records.
void BM_MediumDigests(benchmark::State& state) {
  if (!haveLibrary(state)) return;
  const db::Library lib = db::Library::open(libraryFile(), db::OpenMode::ReadOnly);
  const auto m = lib.findMedium("oil");
  const auto ex = lib.exemplars(m->id, db::Role::Shape);
  for (auto _ : state)
    for (const auto& e : ex)
      benchmark::DoNotOptimize(lib.derivedDigest(e.id, {"lightness", "mask", "uv", "vectorization"}));
  state.SetLabel("oil, " + std::to_string(ex.size()) + " exemplars");
}
BENCHMARK(BM_MediumDigests)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// What rb-paint loads for a smearing medium: open, shape index (warm cache) and the smear
// and smudge pairs (not cached: decoded each time).
void BM_OpenAndLoadForPainting(benchmark::State& state) {
  if (!haveLibrary(state)) return;
  const std::string medium = kMedia[state.range(0)];
  { LibraryIndex warm(libraryFile()); warm.medium(medium); }
  for (auto _ : state) {
    LibraryIndex lib(libraryFile());
    benchmark::DoNotOptimize(lib.medium(medium).typicalWidth());
    benchmark::DoNotOptimize(lib.interactions(medium).smearCount());
  }
  state.SetLabel(medium);
}
BENCHMARK(BM_OpenAndLoadForPainting)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->Repetitions(3)
    ->ReportAggregatesOnly(true);

}  // namespace
