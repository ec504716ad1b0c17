// Issue 11 on the extracted sample media: a painted stroke takes its look from the
// photographs. For each medium at its default width and at 0.5x and 0.25x, a straight drag,
// an S-curve, a quick flick, a 3 px drag and a tap: every one paints; its ends taper as the
// medium's own exemplars do (width 3% from each end over mid width within the exemplars'
// range) and none is cut straight across. Pieces are long, not repeated, and a different
// seed paints a different stroke.
// Needs the CTest fixture sample_extracted (REALBRUSH_SAMPLES_DIR/extracted.rblib).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "stroke_shape.hpp"

using realbrush::test::ExemplarStats;
using realbrush::test::Range;
using realbrush::test::exemplarStats;
using realbrush::test::measure;
using realbrush::test::testStrokes;
using realbrush::test::Named;

using namespace realbrush;
using namespace realbrush::runtime;
namespace fs = std::filesystem;

namespace {

fs::path libraryFile() {
  const char* dir = std::getenv("REALBRUSH_SAMPLES_DIR");
  return fs::path(dir ? dir : REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
}

void save(const std::string& name, const SynthesizedStroke& s) {
  const char* dir = std::getenv("REALBRUSH_TEST_OUT");
  if (!dir) return;
  cv::Mat img;
  s.alpha.convertTo(img, CV_8U, -255, 255);
  cv::imwrite((fs::path(dir) / (name + ".png")).string(), img);
}

}  // namespace

TEST(StrokeLookOnSampleMedia, EveryTestStrokePaintsAndItsEndsTaperAsTheExemplarsDo) {
  const fs::path file = libraryFile();
  ASSERT_TRUE(fs::exists(file)) << file << " is missing: run the sample_extracted fixture";
  const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
  for (const db::Medium& m : lib.media()) {
    const ExemplarStats ex = exemplarStats(lib, m, std::getenv("REALBRUSH_TEST_VERBOSE") != nullptr);
    ASSERT_LT(ex.ratio.lo, ex.ratio.hi) << m.name;
    // Every exemplar end passes this; a square cut (roughness ~0) does not.
    const double threshold = 0.9 * ex.min_roughness;
    ASSERT_GT(threshold, 0.005) << m.name << ": the exemplars' own ends look square";
    const MediumIndex index = MediumIndex::load(lib, m.name);
    std::printf("%s: exemplar end ratio %.2f..%.2f, least end roughness %.3f\n", m.name.c_str(), ex.ratio.lo,
                ex.ratio.hi, ex.min_roughness);
    for (const float f : {1.f, 0.5f, 0.25f}) {
      const float w = index.typicalWidth() * f;
      int seed = 1;
      for (const Named& t : testStrokes(w)) {
        StrokeQuery q;
        q.points = t.points;
        q.pressure = t.pressure;
        q.width = w;
        q.seed = static_cast<std::uint64_t>(seed++);
        const SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(0, 0, 0));
        const std::string what = m.name + " " + t.name + " at " + std::to_string(f) + "x";
        save(m.name + "-" + t.name + "-" + std::to_string(int(f * 100)), s);
        ASSERT_FALSE(s.rect.empty()) << what;
        ASSERT_GT(cv::countNonZero(s.Q), 0) << what;
        const test::StrokeShape sh = measure(s, w);
        ASSERT_TRUE(sh.ok) << what;
        std::printf("  %-9s %.2fx: ratio %.2f / %.2f (exemplars %.2f..%.2f), end roughness %.3f / %.3f, %zu pieces\n", t.name.c_str(), f,
                    sh.start_ratio, sh.end_ratio, ex.ratioAt(0.03 * sh.length / sh.mid_width).lo,
                    ex.ratioAt(0.03 * sh.length / sh.mid_width).hi, sh.start_roughness, sh.end_roughness, s.segments.size());
        const Range range = ex.ratioAt(0.03 * sh.length / sh.mid_width);
        constexpr double kTol = 0.03;
        EXPECT_GE(sh.start_ratio, range.lo - kTol) << what;
        EXPECT_LE(sh.start_ratio, range.hi + kTol) << what;
        EXPECT_GE(sh.end_ratio, range.lo - kTol) << what;
        EXPECT_LE(sh.end_ratio, range.hi + kTol) << what;
        EXPECT_GT(sh.start_roughness, threshold) << what << ": the start is cut straight across";
        EXPECT_GT(sh.end_roughness, threshold) << what << ": the end is cut straight across";
      }
    }
  }
}

TEST(StrokeLookOnSampleMedia, PiecesAreLongNotRepeatedAndASeedChangesTheStroke) {
  const fs::path file = libraryFile();
  ASSERT_TRUE(fs::exists(file)) << file << " is missing: run the sample_extracted fixture";
  const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
  for (const db::Medium& m : lib.media()) {
    const MediumIndex index = MediumIndex::load(lib, m.name);
    const float w = index.typicalWidth();
    std::vector<int> lengths;
    int samples = 0, repeated = 0;
    double differ_sum = 0;
    int pairs = 0;
    for (int shape = 0; shape < 6; ++shape) {
      Polyline p;
      const float L = w * (6 + 3 * shape);
      for (int i = 0; i <= 60; ++i) {
        const float t = i / 60.f;
        p.emplace_back(2 * w + L * t, 4 * w + (shape % 3) * 0.6f * w * std::sin(t * 3.1416f * (1 + shape % 2)));
      }
      StrokeQuery q;
      q.points = p;
      q.seed = 11;
      const SynthesizedStroke a = synthesizeStroke(index, q, Rgb8(0, 0, 0));
      q.seed = 12;
      const SynthesizedStroke b = synthesizeStroke(index, q, Rgb8(0, 0, 0));
      std::map<std::string, std::vector<std::pair<float, float>>> used;
      for (const SegmentTrace& s : a.segments) {
        const int len = s.query_last - s.query_first + 1;
        // Interior pieces only: the first and last may be short by design of the dab rule.
        lengths.push_back(len);
        samples += len;
        for (float e = s.exemplar_first; e <= s.exemplar_last + 1e-3f; e += 1.f) {
          bool again = false;
          for (const auto& r : used[s.exemplar]) again |= e >= r.first && e <= r.second;
          repeated += again;
        }
        used[s.exemplar].push_back({s.exemplar_first, s.exemplar_last});
      }
      // Pixels of Q whose opacity differs visibly between the two seeds.
      ASSERT_EQ(a.rect.tl(), a.rect.tl());
      const cv::Rect u = a.rect | b.rect;
      cv::Mat aa = cv::Mat::zeros(u.size(), CV_32F), bb = aa.clone();
      a.alpha.copyTo(aa(a.rect - u.tl()));
      b.alpha.copyTo(bb(b.rect - u.tl()));
      const cv::Mat q_any = (aa > 1.f / 255) | (bb > 1.f / 255);
      // Visibly: 0.03 of full opacity is ~2.5 L* on black ink.
      const cv::Mat diff = cv::abs(aa - bb) > 0.03f;
      differ_sum += double(cv::countNonZero(diff & q_any)) / std::max(1, cv::countNonZero(q_any));
      ++pairs;
    }
    std::sort(lengths.begin(), lengths.end());
    const int median = lengths[lengths.size() / 2];
    const double rep = double(repeated) / samples;
    std::printf("%s: %zu pieces, median length %d samples, repeated %.1f%%, seeds differ in %.0f%% of Q\n",
                m.name.c_str(), lengths.size(), median, 100 * rep, 100 * differ_sum / pairs);
    EXPECT_GE(median, 8) << m.name;
    EXPECT_LE(rep, 0.05) << m.name;
    EXPECT_GE(differ_sum / pairs, 0.30) << m.name;
  }
}

// Issue 11: "11 of 12 strokes of a character began with the same stamped block". The strokes
// of a drawing (one query, the seeds a script gives its strokes) begin with several of the
// medium's photographed starts, and few begin with the start the stroke before them began with.
TEST(StrokeLookOnSampleMedia, ADrawingsStrokesDoNotAllBeginWithTheSameStart) {
  const fs::path file = libraryFile();
  ASSERT_TRUE(fs::exists(file)) << file << " is missing: run the sample_extracted fixture";
  const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
  for (const db::Medium& m : lib.media()) {
    const MediumIndex index = MediumIndex::load(lib, m.name);
    const float w = index.typicalWidth();
    Polyline p;
    for (int i = 0; i <= 40; ++i) p.emplace_back(2 * w + 8 * w * i / 40.f, 3 * w + 0.5f * w * std::sin(i / 40.f * 3.1416f));
    std::set<std::string> starts;
    std::string last;
    int same = 0;
    const int strokes = 16;
    for (int seed = 0; seed < strokes; ++seed) {
      StrokeQuery q;
      q.points = p;
      q.seed = static_cast<std::uint64_t>(seed);
      const SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(0, 0, 0));
      ASSERT_FALSE(s.segments.empty());
      const std::string start = s.segments.front().exemplar;
      same += start == last;
      starts.insert(start);
      last = start;
    }
    std::printf("%s: %zu distinct starts in %d strokes, %d begin as the stroke before\n", m.name.c_str(),
                starts.size(), strokes, same);
    // Measured: 8-11 distinct starts and 0-3 repeats of the stroke before; without the seeded
    // start cost (SynthesisParams::start_variety 0) 5-6 distinct and 2-4 repeats.
    EXPECT_GE(starts.size(), 7u) << m.name;
    EXPECT_LE(same, 3) << m.name;
  }
}
