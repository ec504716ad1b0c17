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
#include "synthetic_media.hpp"

namespace fs = std::filesystem;
using namespace realbrush::runtime;

namespace {

struct Media {
  std::optional<MediumIndex> index;
  std::string label;
};

Media& media() {
  static Media m = [] {
    Media x;
    const fs::path f = std::getenv("REALBRUSH_BENCH_LIBRARY") ? fs::path(std::getenv("REALBRUSH_BENCH_LIBRARY"))
                                                              : fs::path(REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
    const std::string medium = std::getenv("REALBRUSH_BENCH_MEDIUM") ? std::getenv("REALBRUSH_BENCH_MEDIUM") : "oil";
    if (fs::exists(f)) {
      try {
        x.index = MediumIndex::load(f, medium);
        x.label = f.filename().string() + ":" + medium;
        return x;
      } catch (const std::exception&) {
      }
    }
    x.index = realbrush::test::indexOf(realbrush::test::syntheticSet());
    x.label = "synthetic";
    return x;
  }();
  return m;
}

// A gentle S-curve of about `length` px (as bench_paint's).
Polyline curve(cv::Point2f origin, float length) {
  Polyline p;
  const int n = static_cast<int>(length / 2);
  for (int i = 0; i <= n; ++i) {
    const float t = float(i) / n;
    p.emplace_back(origin.x + 0.9f * length * t, origin.y + 0.12f * length * std::sin(6.2832f * t));
  }
  return p;
}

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
