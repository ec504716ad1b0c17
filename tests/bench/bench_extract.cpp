// Extraction time per exemplar on a camera-size (3000x2000) photo, one core.
#include <cmath>

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"
#include "synthetic_smudge.hpp"

using namespace realbrush;

namespace {

const cv::Scalar kPaper(225, 235, 240);

/// A 3000x2000 "photo": lighting gradient, a curved stroke ~`len` px long, ~`w` px wide.
cv::Mat photo(db::Annotation& a, float len, int w) {
  cv::Mat img(2000, 3000, CV_8UC3, kPaper);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<cv::Vec3b>(y, x) *= 0.85 + 0.15 * x / img.cols;
  cv::RNG rng(7);
  cv::Mat noise(img.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  img += noise;
  std::vector<cv::Point> pts;
  for (int i = 0; i <= 200; ++i) {
    const float t = i / 200.0f;
    pts.emplace_back(cvRound(400 + len * t), cvRound(1000 - 0.15f * len * std::sin(3.14159f * t)));
  }
  cv::polylines(img, pts, false, cv::Scalar(120, 60, 30), w, cv::LINE_AA);
  a.region = cv::Rect(400 - 2 * w, 1000 - int(0.15f * len) - 2 * w, int(len) + 4 * w, int(0.15f * len) + 4 * w);
  for (size_t i = 0; i < pts.size(); i += 25) a.spine.emplace_back(pts[i]);
  a.spine.emplace_back(pts.back());
  return img;
}

void BM_ExtractShape(benchmark::State& st) {
  cv::setNumThreads(1);
  db::Annotation a;
  const cv::Mat img = photo(a, static_cast<float>(st.range(0)), static_cast<int>(st.range(1)));
  annotate::extractShape(img, a);  // first Lab conversion sets up tables once (FACTS.md)
  for (auto _ : st) benchmark::DoNotOptimize(annotate::extractShape(img, a));
  st.counters["region_px"] = a.region.area();
}
BENCHMARK(BM_ExtractShape)->Args({400, 30})->Args({1200, 60})->Args({2000, 120})->Unit(benchmark::kMillisecond);

void BM_ExtractSmearPair(benchmark::State& st) {
  cv::setNumThreads(1);
  cv::Mat img(2000, 3000, CV_8UC3, kPaper);
  cv::line(img, {1500, 500}, {1560, 1500}, cv::Scalar(160, 40, 20), 60, cv::LINE_AA);
  cv::line(img, {1000, 1000}, {2000, 1040}, cv::Scalar(30, 30, 200), 50, cv::LINE_AA);
  db::Annotation a;
  a.region = cv::Rect(900, 400, 1200, 1200);
  a.spine = {{1003, 1000}, {1500, 1020}, {1997, 1040}};
  a.background_spine = {{1500, 503}, {1530, 1000}, {1560, 1497}};
  annotate::extractPair(img, {}, a, db::Role::Smear);
  for (auto _ : st) benchmark::DoNotOptimize(annotate::extractPair(img, {}, a, db::Role::Smear));
}
BENCHMARK(BM_ExtractSmearPair)->Unit(benchmark::kMillisecond);

// A smudge pair with its "before" photo (footprint from the mixing law and the trail, §4.2):
// the synthetic scene of the extraction tests at 3x, a 1770x1410 px region.
void BM_ExtractSmudgePair(benchmark::State& st) {
  cv::setNumThreads(1);
  db::Annotation a;
  cv::Mat before, truth;
  const cv::Mat after = test::smudgePair(st.range(0) != 0, &before, &truth, a, 3);
  annotate::extractPair(after, before, a, db::Role::Smudge);
  for (auto _ : st) benchmark::DoNotOptimize(annotate::extractPair(after, before, a, db::Role::Smudge));
  st.counters["region_px"] = a.region.area();
}
BENCHMARK(BM_ExtractSmudgePair)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

