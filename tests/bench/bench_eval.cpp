// A whole `rb-eval realism` run on one medium (issue 13): hold-one-out repainting of every
// shape exemplar in three conditions plus the control, and the observer's trials. Library:
// REALBRUSH_BENCH_LIBRARY, else REALBRUSH_SAMPLES_DIR/extracted.rblib; medium:
// REALBRUSH_BENCH_MEDIUM, else oil. One iteration, one repetition: a run takes minutes.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

#include "realbrush/db/library.hpp"
#include "realbrush/eval/interaction_study.hpp"
#include "realbrush/eval/realism.hpp"

namespace fs = std::filesystem;
using namespace realbrush;

namespace {

void BM_RealismOneMedium(benchmark::State& state) {
  const fs::path file = std::getenv("REALBRUSH_BENCH_LIBRARY") ? fs::path(std::getenv("REALBRUSH_BENCH_LIBRARY"))
                                                               : fs::path(REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
  const std::string medium = std::getenv("REALBRUSH_BENCH_MEDIUM") ? std::getenv("REALBRUSH_BENCH_MEDIUM") : "oil";
  if (!fs::exists(file)) {
    state.SkipWithError(("no library at " + file.string() + " (run the sample_extracted fixture)").c_str());
    return;
  }
  const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
  eval::RealismParams p;
  p.keep_images = false;
  int targets = 0, trials = 0;
  for (auto _ : state) {
    const eval::RealismReport r = eval::runRealism(lib, medium, p);
    targets = r.accuracy[0].targets;
    trials = 0;
    for (const auto& a : r.accuracy) trials += a.trials;
  }
  state.counters["targets"] = targets;
  state.counters["trials"] = trials;
  state.SetLabel(medium + " @ " + file.filename().string());
}
BENCHMARK(BM_RealismOneMedium)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(1)->UseRealTime();

// The smear and smudge studies on the same medium (Table 1's rows 2 and 3): every pair
// re-created and painted hold-one-out, naive and filter, the control, the trials.
void BM_SmearSmudgeOneMedium(benchmark::State& state) {
  const fs::path file = std::getenv("REALBRUSH_BENCH_LIBRARY") ? fs::path(std::getenv("REALBRUSH_BENCH_LIBRARY"))
                                                               : fs::path(REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
  const std::string medium = std::getenv("REALBRUSH_BENCH_MEDIUM") ? std::getenv("REALBRUSH_BENCH_MEDIUM") : "oil";
  if (!fs::exists(file)) {
    state.SkipWithError(("no library at " + file.string() + " (run the sample_extracted fixture)").c_str());
    return;
  }
  const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
  eval::RealismParams p;
  p.keep_images = false;
  int targets = 0, trials = 0;
  for (auto _ : state) {
    targets = trials = 0;
    for (const eval::Study st : {eval::Study::Smear, eval::Study::Smudge}) {
      if (eval::loadPairTargets(lib, medium, st).size() < 3) continue;
      const eval::RealismReport r = eval::runInteractionRealism(lib, medium, st, p);
      targets += r.accuracy[0].targets;
      for (const auto& a : r.accuracy) trials += a.trials;
    }
  }
  state.counters["targets"] = targets;
  state.counters["trials"] = trials;
  state.SetLabel(medium + " @ " + file.filename().string());
}
BENCHMARK(BM_SmearSmudgeOneMedium)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(1)->UseRealTime();

}  // namespace
