// Painting speed (issue 4): ms per stroke on one core. Media: the extracted sample library
// (REALBRUSH_BENCH_LIBRARY, else REALBRUSH_SAMPLES_DIR/extracted.rblib) when present, else
// the synthetic test media; the label says which.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include <opencv2/core.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "bench_media.hpp"

namespace fs = std::filesystem;
using namespace realbrush::runtime;

namespace {

using realbrush::bench::curve;
using realbrush::bench::Media;
using realbrush::bench::libraryFile;
using realbrush::bench::media;
using realbrush::bench::mediumName;

void paintOne(benchmark::State& state, cv::Size canvas_size, float length) {
  Media& m = media();
  TiledCanvas canvas(canvas_size, Rgb8(0xf4, 0xef, 0xe4));
  const cv::Point2f origin(canvas_size.width / 2.f - 0.45f * length, canvas_size.height / 2.f);
  StrokeQuery q;
  q.points = curve(origin, length);
  const cv::Rect bounds(0, 0, canvas_size.width, canvas_size.height);
  std::uint64_t seed = 0;
  for (auto _ : state) {
    q.seed = seed++;
    const SynthesizedStroke s = synthesizeStroke(*m.index, q, Rgb8(160, 40, 30), {}, bounds);
    paintStroke(canvas, s);
    benchmark::DoNotOptimize(s.alpha.data);
  }
  state.SetLabel(m.label);
}

void BM_Stroke1000(benchmark::State& state) { paintOne(state, {1000, 1000}, float(state.range(0))); }
BENCHMARK(BM_Stroke1000)->Arg(150)->Arg(400)->Arg(1200)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Stroke8192(benchmark::State& state) { paintOne(state, {8192, 8192}, float(state.range(0))); }
BENCHMARK(BM_Stroke8192)->Arg(400)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// What the query's u,v would cost through MBA (computeUV) instead of the analytic rib
// triangles synthesizeStroke uses: vectorize + rasterize + computeUV for the same stroke.
void BM_QueryUVByMBA(benchmark::State& state) {
  const float length = float(state.range(0));
  const Polyline spine = resampleBySpacing(curve({100, 500}, length), 4.0);
  const std::vector<float> hw(spine.size(), 0.5f * media().index->typicalWidth());
  for (auto _ : state) {
    const Vectorization vec = vectorizeFromWidths(spine, hw);
    const cv::Mat domain = rasterizeStroke(vec, {1000, 1000});
    const cv::Mat uv = computeUV(vec, domain);
    benchmark::DoNotOptimize(uv.data);
  }
}
BENCHMARK(BM_QueryUVByMBA)->Arg(400)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_IndexLoad(benchmark::State& state) {
  const fs::path f = libraryFile();
  if (!fs::exists(f)) {
    state.SkipWithError(("no library at " + f.string()).c_str());
    return;
  }
  for (auto _ : state) {
    MediumIndex idx = MediumIndex::load(f, mediumName());
    benchmark::DoNotOptimize(idx.typicalWidth());
  }
  state.SetLabel(f.filename().string() + ":" + mediumName());
}
BENCHMARK(BM_IndexLoad)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

// libmypaint's recorded tablet session: strokes split where the pen lifts (pressure 0).
void BM_ReplayPainting30sec(benchmark::State& state) {
  const fs::path f = fs::path(REALBRUSH_SHARED_DATA_DIR) / "painting30sec.dat";
  std::ifstream in(f);
  if (!in) {
    state.SkipWithError(("recorded session not found: " + f.string()).c_str());
    return;
  }
  std::vector<StrokeQuery> strokes;
  StrokeQuery cur;
  double t, x, y, p;
  while (in >> t >> x >> y >> p) {
    if (p > 0) {
      cur.points.emplace_back(float(x), float(y));
      cur.pressure.push_back(float(std::min(1.0, p)));
    } else if (!cur.points.empty()) {
      strokes.push_back(cur);
      cur = {};
    }
  }
  if (!cur.points.empty()) strokes.push_back(cur);
  Media& m = media();
  const cv::Rect bounds(0, 0, 1000, 1000);
  int painted = 0;
  double total_ms = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    TiledCanvas canvas(bounds.size(), Rgb8(0xf4, 0xef, 0xe4));
    painted = 0;
    for (std::size_t i = 0; i < strokes.size(); ++i) {
      strokes[i].seed = i;
      try {
        paintStroke(canvas, synthesizeStroke(*m.index, strokes[i], Rgb8(30, 30, 30), {}, bounds));
        ++painted;
      } catch (const GeometryError&) {
        // Taps (zero-length strokes) are refused; the session has a few.
      }
    }
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  state.counters["strokes"] = painted;
  state.counters["ms_per_stroke"] = painted > 0 ? total_ms / double(state.iterations()) / painted : 0.0;
  state.SetLabel(m.label);
}
BENCHMARK(BM_ReplayPainting30sec)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace
