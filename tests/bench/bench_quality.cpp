// The quality pass (issue 14, §5.2): seconds per stroke at three lengths, 40 px wide, one
// core. Media: the extracted sample library (REALBRUSH_BENCH_LIBRARY, else
// REALBRUSH_SAMPLES_DIR/extracted.rblib; medium REALBRUSH_BENCH_MEDIUM, default oil) when
// present, else the synthetic test media; the label says which. Synthesis itself is done once
// outside the timed loop: only the pass is timed.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>

#include <opencv2/core.hpp>

#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/quality_pass.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "bench_media.hpp"

namespace fs = std::filesystem;
using namespace realbrush::runtime;

namespace {

using realbrush::bench::curve;
using realbrush::bench::Media;
using realbrush::bench::media;

void BM_QualityPass(benchmark::State& state) {
  Media& m = media();
  const float length = float(state.range(0));
  StrokeQuery q;
  q.points = curve({100, 500}, length);
  q.width = 40.f;
  q.seed = 1;
  const SynthesizedStroke quick = synthesizeStroke(*m.index, q, Rgb8(160, 40, 30));
  std::uint64_t seed = 0;
  QualityReport rep;
  for (auto _ : state) {
    SynthesizedStroke s = quick;
    s.alpha = quick.alpha.clone();
    rep = refineStroke(*m.index, s, seed++);
    benchmark::DoNotOptimize(s.alpha.data);
  }
  state.counters["pixels"] = cv::countNonZero(quick.Q);
  state.counters["patches"] = rep.patches;
  state.SetLabel(m.label);
}
BENCHMARK(BM_QualityPass)->Arg(150)->Arg(400)->Arg(1200)->Unit(benchmark::kMillisecond)->Iterations(1)
    ->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
