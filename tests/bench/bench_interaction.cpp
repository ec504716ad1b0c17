// Stroke interaction speed (issue 5, §6), one core, on a 1000x1000 canvas: a paint stroke
// that smears into 0, 1, 4 and 10 overlap regions, a smudge over painted media, and a
// 2,000-stroke mixed-media painting replayed to show whether cost stays constant in stroke
// count. Media: the extracted sample library (REALBRUSH_BENCH_LIBRARY, else
// REALBRUSH_SAMPLES_DIR/extracted.rblib); there are no synthetic smear exemplars to fall
// back on, so every benchmark skips with an error naming the file when it is missing.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <time.h>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/script.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"
#include "realbrush/runtime/synthesis.hpp"

namespace fs = std::filesystem;
using namespace realbrush::runtime;

namespace {

const cv::Size kCanvas(1000, 1000);
const Rgb8 kPaper(0xf4, 0xef, 0xe4);

fs::path libraryFile() {
  if (const char* e = std::getenv("REALBRUSH_BENCH_LIBRARY")) return e;
  return fs::path(REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
}

// The library, loaded once for every benchmark; null (and the reason) when unusable.
struct Library {
  std::unique_ptr<LibraryIndex> index;
  std::string error;
  std::string label;
};

Library& library() {
  static Library l = [] {
    Library x;
    const fs::path f = libraryFile();
    if (!fs::exists(f)) {
      x.error = "no extracted sample library at " + f.string() +
                " (build the samples, or set REALBRUSH_BENCH_LIBRARY)";
      return x;
    }
    try {
      x.index = std::make_unique<LibraryIndex>(f);
      x.label = f.filename().string();
    } catch (const std::exception& e) {
      x.error = f.string() + ": " + e.what();
    }
    return x;
  }();
  return l;
}

// The library's index for `medium`, or null after SkipWithError (library missing, medium
// unknown, or without the interaction exemplars the benchmark needs).
LibraryIndex* requireMedium(benchmark::State& state, const std::string& medium, bool smear, bool smudge_) {
  Library& l = library();
  if (!l.index) {
    state.SkipWithError(l.error.c_str());
    return nullptr;
  }
  try {
    l.index->medium(medium);
    const InteractionIndex& ii = l.index->interactions(medium);
    if ((smear && ii.smearCount() == 0) || (smudge_ && ii.smudgeCount() == 0)) {
      state.SkipWithError(("medium '" + medium + "' in " + l.label + " has no " + (smear ? "smear" : "smudge") +
                           " exemplars").c_str());
      return nullptr;
    }
  } catch (const std::exception& e) {
    state.SkipWithError((l.label + ": " + e.what()).c_str());
    return nullptr;
  }
  return l.index.get();
}

// A straight line from a to b bowed sideways by `bow` px at its middle, a point every 2 px.
Polyline bowed(cv::Point2f a, cv::Point2f b, float bow) {
  const cv::Point2f d = b - a;
  const float len = std::hypot(d.x, d.y);
  const cv::Point2f n(-d.y / len, d.x / len);
  const int steps = std::max(2, static_cast<int>(len / 2));
  Polyline p;
  for (int i = 0; i <= steps; ++i) {
    const float t = float(i) / steps;
    p.push_back(a + t * d + bow * std::sin(3.14159265f * t) * n);
  }
  return p;
}

StrokeQuery queryOf(Polyline points, std::uint64_t seed) {
  StrokeQuery q;
  q.points = std::move(points);
  q.seed = seed;
  return q;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Paint stroke with smearing, as paintScript paints one: synthesizeStroke + paintSmearing.
// The query runs left to right across the middle of the canvas; N wet oil strokes, top to
// bottom and spread evenly along it, each give one overlap region (Figure 11 a); they are
// 30 px wide whatever N, so at N = 10 (70 px apart) they stay separate regions. The
// canvas is restored from a copy outside the timed part, so every iteration smears into
// the same N strokes; `regions` is what paintSmearing's report says it used.
void BM_PaintSmearing(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::string medium = "oil";
  LibraryIndex* lib = requireMedium(state, medium, true, false);
  if (!lib) return;
  const MediumIndex& index = lib->medium(medium);
  const InteractionIndex& interactions = lib->interactions(medium);
  const cv::Rect bounds({0, 0}, kCanvas);

  TiledCanvas base(kCanvas, kPaper);
  const float x0 = 150, x1 = 850;
  for (int i = 0; i < n; ++i) {
    const float x = x0 + (x1 - x0) * (i + 0.5f) / n;
    StrokeQuery bg = queryOf(bowed({x, 330}, {x + 12, 670}, 6), 1000 + i);
    bg.width = 30.f;
    paintStroke(base, synthesizeStroke(index, bg, Rgb8(30, 60, 150), {}, bounds));
  }
  const Polyline path = bowed({x0 - 40, 500}, {x1 + 40, 510}, 10);

  std::optional<TiledCanvas> canvas;
  std::vector<double> regions, discarded;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    canvas.reset();
    canvas.emplace(base);
    const StrokeQuery q = queryOf(path, seed++ % 8);  // a few seeds: a few exemplar choices
    state.ResumeTiming();
    const SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(170, 40, 30), {}, bounds);
    const InteractionReport r = paintSmearing(*canvas, s, interactions);
    benchmark::DoNotOptimize(s.alpha.data);
    state.PauseTiming();
    regions.push_back(double(r.regions.size()));
    discarded.push_back(double(r.discarded.size()));
    state.ResumeTiming();
  }
  state.counters["crossings"] = n;
  state.counters["query_width"] = index.typicalWidth();
  state.counters["regions"] = mean(regions);
  state.counters["regions_min"] = regions.empty() ? 0 : *std::min_element(regions.begin(), regions.end());
  state.counters["regions_max"] = regions.empty() ? 0 : *std::max_element(regions.begin(), regions.end());
  state.counters["discarded"] = mean(discarded);
  state.SetLabel(library().label + ":" + medium);
}
BENCHMARK(BM_PaintSmearing)->ArgName("crossings")->Arg(0)->Arg(1)->Arg(4)->Arg(10)
    ->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// A scribble (issue 11): a 600-point zig-zag in oil, a point every 2 px, legs 200 px long
// and 30 px apart (each overlaps the last, so the stroke crosses itself all along), against
// a straight stroke of the same length, both over the same wet oil wash. One iteration
// paints each from a fresh copy of the canvas; the timed figure is the zig-zag, and the
// counters give both strokes' medians (synthesis + smearing, and smearing alone) and their
// ratios. The target: the zig-zag costs at most 1.5x the straight stroke.
Polyline zigZag(cv::Point2f origin, float leg, float step, int points) {
  Polyline p{origin};
  cv::Point2f a = origin;
  for (int k = 0; static_cast<int>(p.size()) < points; ++k) {
    const cv::Point2f b(k % 2 ? origin.x : origin.x + leg, a.y + step);
    const int n = static_cast<int>(std::ceil(cv::norm(b - a) / 2));
    for (int i = 1; i <= n && static_cast<int>(p.size()) < points; ++i) p.push_back(a + (b - a) * (float(i) / n));
    a = b;
  }
  return p;
}

double lengthOf(const Polyline& p) {
  double s = 0;
  for (std::size_t i = 1; i < p.size(); ++i) s += cv::norm(p[i] - p[i - 1]);
  return s;
}

void BM_ScribbleOverWetPaint(benchmark::State& state) {
  const std::string medium = "oil";
  LibraryIndex* lib = requireMedium(state, medium, true, false);
  if (!lib) return;
  const MediumIndex& index = lib->medium(medium);
  const InteractionIndex& interactions = lib->interactions(medium);
  const cv::Rect bounds({0, 0}, kCanvas);
  TiledCanvas base(kCanvas, kPaper);
  for (int i = 0; i < 38; ++i) {
    const float y = 20.f + 26.f * i;
    paintStroke(base, synthesizeStroke(index, queryOf(bowed({20, y}, {980, y + 8}, 4), 3000 + i),
                                       Rgb8(30 + 10 * (i % 3), 60, 150), {}, bounds));
  }
  const Polyline zig = zigZag({250, 150}, 200, 30, 600);
  const double len = lengthOf(zig);
  const cv::Point2f a(120, 120), dir(0.70710678f, 0.70710678f);
  const Polyline straight = bowed(a, a + dir * float(len), 0);
  using clock = std::chrono::steady_clock;
  auto ms = [](clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  std::vector<double> zig_ms, str_ms, zig_smear, str_smear;
  std::optional<TiledCanvas> canvas;
  for (auto _ : state) {
    for (int which = 0; which < 2; ++which) {
      state.PauseTiming();
      canvas.reset();
      canvas.emplace(base);
      const StrokeQuery q = queryOf(which ? zig : straight, 5);
      if (which) state.ResumeTiming();
      const auto t0 = clock::now();
      const SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(170, 40, 30), {}, bounds);
      const auto t1 = clock::now();
      paintSmearing(*canvas, s, interactions);
      const auto t2 = clock::now();
      benchmark::DoNotOptimize(s.alpha.data);
      if (!which) state.ResumeTiming();
      state.PauseTiming();
      (which ? zig_ms : str_ms).push_back(ms(t2 - t0));
      (which ? zig_smear : str_smear).push_back(ms(t2 - t1));
      state.ResumeTiming();
    }
  }
  const double z = median(zig_ms), st = median(str_ms), zs = median(zig_smear), ss = median(str_smear);
  state.counters["length_px"] = len;
  state.counters["zigzag_ms"] = z;
  state.counters["straight_ms"] = st;
  state.counters["ratio"] = st > 0 ? z / st : 0.0;
  state.counters["zigzag_smear_ms"] = zs;
  state.counters["straight_smear_ms"] = ss;
  state.counters["smear_ratio"] = ss > 0 ? zs / ss : 0.0;
  state.SetLabel(library().label + ":" + medium + ", ratio = zig-zag / straight (target <= 1.5)");
}
BENCHMARK(BM_ScribbleOverWetPaint)->Unit(benchmark::kMillisecond)->Iterations(3)->Repetitions(1);

// A finger across a painted patch: strokeFootprint + smudge, as paintScript smudges. The
// patch is eight overlapping strokes of the same medium; the canvas is restored outside the
// timed part.
void BM_Smudge(benchmark::State& state, const std::string& medium) {
  LibraryIndex* lib = requireMedium(state, medium, false, true);
  if (!lib) return;
  const MediumIndex& index = lib->medium(medium);
  const InteractionIndex& interactions = lib->interactions(medium);
  const cv::Rect bounds({0, 0}, kCanvas);

  TiledCanvas base(kCanvas, kPaper);
  for (int i = 0; i < 8; ++i) {
    const float x = 340 + 40 * i;
    const StrokeQuery bg = queryOf(bowed({x, 330}, {x + 15, 670}, 8), 2000 + i);
    paintStroke(base, synthesizeStroke(index, bg, Rgb8(40, 35, 30), {}, bounds));
  }
  const Polyline path = bowed({300, 480}, {700, 520}, 15);

  std::optional<TiledCanvas> canvas;
  std::vector<double> regions;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    canvas.reset();
    canvas.emplace(base);
    const StrokeQuery q = queryOf(path, seed++ % 8);
    state.ResumeTiming();
    const SynthesizedStroke fp = strokeFootprint(index, q, {}, bounds);
    const InteractionReport r = smudge(*canvas, fp, interactions);
    benchmark::DoNotOptimize(fp.Q.data);
    state.PauseTiming();
    regions.push_back(double(r.regions.size()));
    state.ResumeTiming();
  }
  state.counters["regions"] = mean(regions);
  state.SetLabel(library().label + ":" + medium);
}
BENCHMARK_CAPTURE(BM_Smudge, charcoal, std::string("charcoal"))->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_Smudge, oil, std::string("oil"))->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);

// 2,000 seeded random strokes of a painting session: lengths 60-450 px (log-uniform), gently
// curved, brush sizes 0.6-1.5x the medium's typical width, oil / watercolor / charcoal, ~3%
// smudges. Anywhere on the canvas, so later strokes cross more paint.
Script randomPainting(int count) {
  std::mt19937_64 rng(20130721);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  const char* media[] = {"oil", "watercolor", "charcoal"};
  const Rgb8 palette[] = {{170, 40, 30}, {30, 60, 150}, {220, 180, 40}, {40, 120, 60},
                          {30, 30, 30},  {240, 240, 235}, {120, 70, 140}, {200, 110, 50}};
  Script s;
  s.width = kCanvas.width;
  s.height = kCanvas.height;
  for (int i = 0; i < count; ++i) {
    ScriptStroke st;
    st.index = i;
    st.seed = std::uint64_t(i);
    const float m = unit(rng);
    st.medium = media[m < 0.45f ? 0 : m < 0.7f ? 1 : 2];
    st.tool = unit(rng) < 0.03f ? "smudge" : "paint";
    st.color = palette[std::uniform_int_distribution<int>(0, 7)(rng)];
    st.brush_size = 0.6f + 0.9f * unit(rng);
    const float length = 60.f * std::pow(7.5f, unit(rng));
    const float heading = 6.2831853f * unit(rng);
    const float bend = 1.2f * (unit(rng) - 0.5f);  // total turning, radians
    cv::Point2f p(50 + 900 * unit(rng), 50 + 900 * unit(rng));
    const int steps = static_cast<int>(length / 2);
    for (int k = 0; k <= steps; ++k) {
      st.points.push_back(p);
      const float a = heading + bend * float(k) / steps;
      p += cv::Point2f(2 * std::cos(a), 2 * std::sin(a));
    }
    s.strokes.push_back(std::move(st));
  }
  return s;
}

// Thread CPU time, ms: on a shared machine wall time also counts other processes' turns.
double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

// The painting replayed stroke by stroke through paintScript (smearing on), one iteration.
// Each stroke is its own one-stroke script on the same canvas, so it is painted exactly as
// in a whole script and can be timed alone: CPU ms of the thread (the figures) and
// paintScript's own wall ms. Counters: median ms of the first and last 200 strokes, their
// ratio, and per stroke in each window the mean overlap regions and overlap px (more paint
// crossed means more smearing work, whatever the stroke count); canvas coverage after
// stroke 200; the median of strokes 200-399; and the last/first ratio for charcoal paint
// strokes, which never smear. REALBRUSH_BENCH_REPLAY_CSV=file writes every stroke's figures.
void BM_ReplayPainting2000(benchmark::State& state) {
  constexpr int kStrokes = 2000, kWindow = 200;
  for (const char* m : {"oil", "watercolor", "charcoal"})
    if (!requireMedium(state, m, false, false)) return;
  LibraryIndex& lib = *library().index;
  const Script script = randomPainting(kStrokes);
  std::vector<double> cpu_ms, wall_ms, regions, overlap_px;
  double coverage_at_window = 0, total_s = 0;
  int smudges = 0, skipped = 0;
  for (auto _ : state) {
    cpu_ms.clear(), wall_ms.clear(), regions.clear(), overlap_px.clear();
    smudges = skipped = 0;
    TiledCanvas canvas(kCanvas, script.paper);
    Script one = script;
    const auto t0 = std::chrono::steady_clock::now();
    for (const ScriptStroke& st : script.strokes) {
      one.strokes.assign(1, st);
      const double c0 = threadCpuMs();
      PaintReport r;
      try {
        r = paintScript(one, lib, canvas);
      } catch (const std::exception& e) {
        state.SkipWithError(e.what());
        return;
      }
      cpu_ms.push_back(threadCpuMs() - c0);
      const StrokeReport& sr = r.strokes.front();
      wall_ms.push_back(sr.milliseconds);
      regions.push_back(double(sr.interactions.regions.size()));
      double px = 0;
      for (const InteractionRegion& g : sr.interactions.regions) px += g.area;
      overlap_px.push_back(px);
      smudges += sr.tool == "smudge";
      skipped += sr.skipped;
      if (st.index == kWindow - 1) {
        state.PauseTiming();
        coverage_at_window = double(cv::countNonZero(canvas.coverage())) / kCanvas.area();
        state.ResumeTiming();
      }
    }
    total_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  // Per-stroke figures for a closer look (plotting cost against stroke index).
  if (const char* csv = std::getenv("REALBRUSH_BENCH_REPLAY_CSV")) {
    std::ofstream out(csv);
    out << "stroke,medium,tool,cpu_ms,wall_ms,regions,overlap_px\n";
    for (std::size_t i = 0; i < cpu_ms.size(); ++i)
      out << i << ',' << script.strokes[i].medium << ',' << script.strokes[i].tool << ',' << cpu_ms[i] << ','
          << wall_ms[i] << ',' << regions[i] << ',' << overlap_px[i] << '\n';
  }
  auto win = [&](const std::vector<double>& v, bool last) {
    return std::vector<double>(last ? v.end() - kWindow : v.begin(), last ? v.end() : v.begin() + kWindow);
  };
  const double f = median(win(cpu_ms, false)), l = median(win(cpu_ms, true));
  const double fw = median(win(wall_ms, false)), lw = median(win(wall_ms, true));
  // Strokes 200-399: the canvas is already covered by then, so against the last 200 this
  // separates stroke-count growth from the coverage ramp of the first 200.
  const double s2 = median(std::vector<double>(cpu_ms.begin() + kWindow, cpu_ms.begin() + 2 * kWindow));
  // Charcoal paint strokes (no smear exemplars, so never smeared; the same share of each
  // window): synthesis and compositing alone, first window against last.
  auto plain = [&](bool last) {
    std::vector<double> v;
    const int a = last ? kStrokes - kWindow : 0;
    for (int i = a; i < a + kWindow; ++i) {
      const ScriptStroke& st = script.strokes[std::size_t(i)];
      if (st.medium == "charcoal" && st.tool == "paint") v.push_back(cpu_ms[std::size_t(i)]);
    }
    return median(v);
  };
  const double pf = plain(false), pl = plain(true);
  state.counters["strokes"] = kStrokes;
  state.counters["smudges"] = smudges;
  state.counters["second200_med_ms"] = s2;
  state.counters["charcoal_last_over_first"] = pf > 0 ? pl / pf : 0.0;
  state.counters["skipped"] = skipped;
  state.counters["first200_med_ms"] = f;
  state.counters["last200_med_ms"] = l;
  state.counters["last_over_first"] = f > 0 ? l / f : 0.0;
  state.counters["wall_last_over_first"] = fw > 0 ? lw / fw : 0.0;
  state.counters["first200_regions"] = mean(win(regions, false));
  state.counters["last200_regions"] = mean(win(regions, true));
  state.counters["first200_overlap_px"] = mean(win(overlap_px, false));
  state.counters["last200_overlap_px"] = mean(win(overlap_px, true));
  state.counters["coverage_at_200"] = coverage_at_window;
  state.counters["all_med_ms"] = median(cpu_ms);
  state.counters["total_s"] = total_s / double(state.iterations());
  state.SetLabel(library().label + ":oil+watercolor+charcoal, ms = thread CPU");
}
BENCHMARK(BM_ReplayPainting2000)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(1);

}  // namespace
