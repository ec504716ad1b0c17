// rb-look-eval: issue 11's measures on any library, for real scans (scripts/eval-look.sh).
//   rb-look-eval LIBRARY MEDIUM [--paths FILE.cyn ...] [--out DIR] [--verbose] [--no-mirror] [--scale-cost C] [--start-variety V] [--merge-seam] [--no-cut]
// Paints the test strokes (straight, S-curve, flick, 3 px drag, tap at 1x, 0.5x, 0.25x of
// the medium's width) and reports their end taper and end roughness against the medium's
// exemplars; replays real tablet pen paths (HelpingHand .cyn) and reports the pieces the DP
// used (median length, share repeating a range the stroke already used, dabs). Writes
// DIR/<medium>-test-strokes.png and DIR/<medium>-<paths>.png to look at.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "stroke_shape.hpp"

using namespace realbrush;
using namespace realbrush::runtime;
namespace fs = std::filesystem;

namespace {

struct PenStroke {
  Polyline points;
  std::vector<float> pressure;
};

// HelpingHand .cyn: header lines, the stroke count, then per stroke "stroke i", N and N rows
// "idx time x y pressure rotation tiltX tiltY" with x, y in 0..1 (y down).
std::vector<PenStroke> readCyn(const fs::path& file, float scale) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot be read");
  std::vector<PenStroke> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("stroke", 0) != 0) continue;
    int n = 0;
    if (!(in >> n) || n < 0 || n > 1000000) throw std::runtime_error(file.string() + ": bad point count");
    PenStroke s;
    for (int i = 0; i < n; ++i) {
      double idx, t, x, y, p, rot, tx, ty;
      if (!(in >> idx >> t >> x >> y >> p >> rot >> tx >> ty)) throw std::runtime_error(file.string() + ": bad row");
      s.points.emplace_back(float(x * scale), float(y * scale));
      s.pressure.push_back(float(std::clamp(p, 0.0, 1.0)));
    }
    if (!s.points.empty()) out.push_back(std::move(s));
  }
  return out;
}

void composite(cv::Mat& canvas, const SynthesizedStroke& s) {
  const cv::Rect r = s.rect & cv::Rect(0, 0, canvas.cols, canvas.rows);
  if (r.empty()) return;
  for (int y = r.y; y < r.br().y; ++y)
    for (int x = r.x; x < r.br().x; ++x) {
      const float a = s.alpha.at<float>(y - s.rect.y, x - s.rect.x);
      float& c = canvas.at<float>(y, x);
      c = c * (1 - a);
    }
}

// How much a stroke refills: its paint density (mean alpha where |v| <= 0.7) in bins one
// width long along u, then the largest rise of a bin over the driest bin before it, after the
// first fifth (the touch-down). A photographed stroke dries from where the brush came down:
// dense, dry and dense again is a refill no brush makes.
float refill(const SynthesizedStroke& s, float width) {
  if (s.uv.empty() || s.shape.samples.size() < 2) return 0.f;
  double len = 0;
  for (std::size_t i = 1; i < s.shape.samples.size(); ++i)
    len += cv::norm(s.shape.samples[i].x - s.shape.samples[i - 1].x);
  const int nb = static_cast<int>(std::lround(len / width));
  if (nb < 3) return 0.f;
  std::vector<double> sum(static_cast<std::size_t>(nb), 0.0), cnt(sum.size(), 0.0);
  for (int y = 0; y < s.uv.rows; ++y)
    for (int x = 0; x < s.uv.cols; ++x) {
      const cv::Vec2f uv = s.uv.at<cv::Vec2f>(y, x);
      if (!std::isfinite(uv[0]) || std::abs(uv[1]) > 0.7f) continue;
      const int b = std::clamp(static_cast<int>(uv[0] * nb), 0, nb - 1);
      sum[b] += s.alpha.at<float>(y, x);
      cnt[b] += 1;
    }
  double driest = 1e9, rise = 0;
  for (int b = nb / 5; b < nb; ++b) {
    const double d = cnt[b] > 0 ? sum[b] / cnt[b] : 0.0;
    rise = std::max(rise, d - driest);
    driest = std::min(driest, d);
  }
  return static_cast<float>(rise);
}

void writePng(const cv::Mat& f, const fs::path& p) {
  cv::Mat u8;
  f.convertTo(u8, CV_8U, 255.0);
  cv::imwrite(p.string(), u8);
  std::printf("  wrote %s\n", p.string().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s LIBRARY MEDIUM [--paths FILE.cyn ...] [--out DIR] [--verbose] [--no-mirror] [--scale-cost C] [--start-variety V] [--merge-seam] [--no-cut]\n", argv[0]);
    return 2;
  }
  try {
    const fs::path lib_file = argv[1];
    const std::string medium = argv[2];
    std::vector<fs::path> paths;
    bool verbose = false;
    SynthesisParams params;
    fs::path out = "out/eval-look";
    for (int i = 3; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--paths" && i + 1 < argc) paths.push_back(argv[++i]);
      else if (a == "--out" && i + 1 < argc) out = argv[++i];
      else if (a == "--verbose") verbose = true;
      else if (a == "--no-mirror") params.mirror_pieces = false;
      else if (a == "--scale-cost" && i + 1 < argc) params.scale_cost = std::stof(argv[++i]);
      else if (a == "--start-variety" && i + 1 < argc) params.start_variety = std::stof(argv[++i]);
      else if (a == "--merge-seam") params.merge = MergeMode::Seam;
      else if (a == "--no-cut") params.cut_disagreements = false;
      else throw std::runtime_error("unknown argument '" + a + "'");
    }
    fs::create_directories(out);
    const db::Library lib = db::Library::open(lib_file, db::OpenMode::ReadOnly);
    const auto m = lib.findMedium(medium);
    if (!m) throw std::runtime_error("no medium '" + medium + "' in " + lib_file.string());
    const test::ExemplarStats ex = test::exemplarStats(lib, *m);
    const MediumIndex index = MediumIndex::load(lib, medium);
    std::printf("%s / %s: %zu exemplars indexed (%zu skipped), width %.0f px; exemplar end ratio %.2f..%.2f, least "
                "end roughness %.3f\n",
                lib_file.string().c_str(), medium.c_str(), index.exemplars().size(), index.skipped().size(),
                index.typicalWidth(), ex.ratio.lo, ex.ratio.hi, ex.min_roughness);
    for (const ExemplarSummary& e : index.exemplars())
      if (e.folded_samples > 0)
        std::printf("  %s: ribs fold at %d of %d samples (matching avoids them)\n", e.name.c_str(), e.folded_samples,
                    e.samples);
    // Test strokes, laid out in rows of three widths.
    const float w0 = index.typicalWidth();
    cv::Mat sheet(static_cast<int>(w0 * 8.5f), static_cast<int>(w0 * 30), CV_32F, cv::Scalar(1));
    int pass = 0, total = 0;
    float y0 = 0;
    for (const float f : {1.f, 0.5f, 0.25f}) {
      const float w = w0 * f;
      float x0 = 0;
      int seed = 1;
      for (const test::Named& t : test::testStrokes(w)) {
        StrokeQuery q;
        q.points = t.points;
        q.pressure = t.pressure;
        q.width = w;
        q.seed = static_cast<std::uint64_t>(seed++);
        SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(0, 0, 0), params);
        const test::StrokeShape sh = test::measure(s, w);
        const test::Range r = ex.ratioAt(0.03 * sh.length / std::max(1.0, sh.mid_width));
        const bool ok = sh.ok && sh.start_ratio >= r.lo - 0.03 && sh.start_ratio <= r.hi + 0.03 &&
                        sh.end_ratio >= r.lo - 0.03 && sh.end_ratio <= r.hi + 0.03 &&
                        sh.start_roughness > 0.9 * ex.min_roughness && sh.end_roughness > 0.9 * ex.min_roughness;
        pass += ok;
        ++total;
        if (verbose) {
          std::printf("    profile (px from the start):");
          for (std::size_t i = 0; i < sh.profile.size(); i += std::max<std::size_t>(1, sh.profile.size() / 40))
            std::printf(" %.0f", sh.profile[i]);
          std::printf("\n    pieces:");
          for (const SegmentTrace& g : s.segments)
            std::printf(" %s%s[%.0f..%.0f]@%d", g.exemplar.c_str(), g.mirrored ? "~" : "", g.exemplar_first,
                        g.exemplar_last, g.query_first);
          std::printf("\n");
        }
        std::printf("  %-9s %.2fx: %s ratio %.2f / %.2f (exemplars %.2f..%.2f), end roughness %.3f / %.3f, %zu pieces\n",
                    t.name.c_str(), f, ok ? "ok  " : "FAIL", sh.start_ratio, sh.end_ratio, r.lo, r.hi,
                    sh.start_roughness, sh.end_roughness, s.segments.size());
        // Place it in the sheet.
        const cv::Point shift(static_cast<int>(x0) - s.rect.x + static_cast<int>(w), static_cast<int>(y0) - s.rect.y +
                                                                                        static_cast<int>(0.2f * w0));
        s.rect += shift;
        composite(sheet, s);
        x0 += s.rect.width + w;
      }
      y0 += 3.8f * w + 0.3f * w0;  // the S-curve's height, and a gap
    }
    std::printf("test strokes: %d of %d within the exemplars' end taper and not cut straight\n", pass, total);
    writePng(sheet, out / (medium + "-test-strokes.png"));

    for (const fs::path& p : paths) {
      const float scale = 1600;
      const auto pen = readCyn(p, scale);
      cv::Mat canvas(static_cast<int>(scale), static_cast<int>(scale), CV_32F, cv::Scalar(1));
      std::vector<int> lengths;
      long samples = 0, repeated = 0, mirror_reused = 0;
      int dabs = 0, strokes = 0, failed = 0;
      // Strokes that begin with the same photographed start as the stroke before them (a
      // drawing's strokes should not all begin with one stamped block), and distinct starts.
      int same_start = 0;
      std::string last_start;
      std::set<std::string> starts;
      double ms = 0;
      std::vector<float> refills;
      long ghost_at = 0, joins = 0;
      for (std::size_t i = 0; i < pen.size(); ++i) {
        StrokeQuery q;
        q.points = pen[i].points;
        q.pressure = pen[i].pressure;
        q.width = 0.35f * w0;  // a line drawing: a thinner brush than the photographed one
        q.seed = i;
        SynthesizedStroke s;
        try {
          const auto t0 = std::chrono::steady_clock::now();
          s = synthesizeStroke(index, q, Rgb8(0, 0, 0), params);
          ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        } catch (const std::exception& e) {
          std::printf("  stroke %zu: %s\n", i, e.what());
          ++failed;
          continue;
        }
        ++strokes;
        refills.push_back(refill(s, q.width.value_or(w0)));
        const auto [at, away] = test::halfOpaqueAtJoins(s, static_cast<float>(params.overlap_samples));
        ghost_at += at;
        joins += s.segments.empty() ? 0 : static_cast<long>(s.segments.size()) - 1;
        if (!s.segments.empty() && s.segments.size() > 1) {
          const std::string start = s.segments.front().exemplar;  // mirrored or not: the same block
          same_start += start == last_start;
          starts.insert(start);
          last_start = start;
        }
        // Ranges used, per exemplar and orientation: a range again the same way round is a
        // repeat; a range used before the other way round (mirrored) is counted apart.
        std::map<std::pair<std::string, bool>, std::vector<std::pair<float, float>>> used;
        const long repeated_before = repeated;
        for (const SegmentTrace& g : s.segments) {
          const int len = g.query_last - g.query_first + 1;
          lengths.push_back(len);
          samples += len;
          const float step = len > 1 ? (g.exemplar_last - g.exemplar_first) / float(len - 1) : 1.f;
          for (int k = 0; k < len; ++k) {
            const float e = g.exemplar_first + k * step;
            const auto in = [&](bool m) {
              bool again = false;
              for (const auto& r : used[{g.exemplar, m}]) again |= e >= r.first && e <= r.second;
              return again;
            };
            const bool same = in(g.mirrored);
            repeated += same;
            mirror_reused += !same && in(!g.mirrored);
          }
          used[{g.exemplar, g.mirrored}].push_back({g.exemplar_first, g.exemplar_last});
        }
        dabs += s.segments.size() == 1 && s.query_samples < 2 * 10 + 2;
        if (verbose) {
          std::printf("  stroke %zu: %d samples, %zu pieces, %ld repeated:", i, s.query_samples, s.segments.size(),
                      repeated - repeated_before);
          for (const SegmentTrace& g : s.segments)
            std::printf(" %s%s[%.0f..%.0f]", g.exemplar.substr(g.exemplar.size() - 2).c_str(), g.mirrored ? "~" : "",
                        g.exemplar_first, g.exemplar_last);
          std::printf("\n");
        }
        composite(canvas, s);
      }
      std::sort(lengths.begin(), lengths.end());
      std::printf("%s: %d strokes painted (%d failed, %d dabs), %zu pieces, median piece %d samples, %.1f%% of samples "
                  "repeat a range the stroke used the same way round (%.1f%% more reuse one mirrored), %.1f ms per stroke\n",
                  p.filename().string().c_str(), strokes, failed, dabs, lengths.size(),
                  lengths.empty() ? 0 : lengths[lengths.size() / 2], samples ? 100.0 * repeated / samples : 0.0,
                  samples ? 100.0 * mirror_reused / samples : 0.0, strokes ? ms / strokes : 0.0);
      std::printf("  starts: %zu distinct; %d of %d strokes begin with the start the stroke before began with\n",
                  starts.size(), same_start, strokes);
      std::printf("  half-opaque (0.2..0.8) pixels within a dissolve's half-width of a join: %.0f per join\n",
                  joins ? double(ghost_at) / joins : 0.0);
      std::sort(refills.begin(), refills.end());
      const auto at = [&](double f) {
        return refills.empty() ? 0.f : refills[std::min(refills.size() - 1, static_cast<std::size_t>(f * refills.size()))];
      };
      std::printf("  largest refill (a width-long bin denser than the driest before it, opacity): median %.2f, 90th percentile %.2f\n", at(0.5),
                  at(0.9));
      writePng(canvas, out / (medium + "-" + p.stem().string() + ".png"));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rb-look-eval: %s\n", e.what());
    return 1;
  }
}
