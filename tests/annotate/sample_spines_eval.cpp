// Issue 3's spine bar on the sample media, quickly: each shape exemplar's mask made as
// extraction makes it (flat field, threshold, the stroke under the marks), the spine suggested
// from it (started at the end nearer the marks' start) against the true spine, H/L.
//   sample_spines_eval SAMPLES_DIR
// (annotate.samples_ground_truth checks the same bar after a whole extraction; this takes
// seconds, not minutes, and prints the principal-curve / skeleton choice per stroke.)
#include <algorithm>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "real_strokes.hpp"
#include "realbrush/samples/ground_truth.hpp"

using namespace realbrush;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SAMPLES_DIR [--out DIR] [NAME...]\n", argv[0]);
    return 2;
  }
  std::filesystem::path out;
  std::vector<std::string> only;
  for (int i = 2; i < argc; ++i) {
    if (std::string(argv[i]) == "--out" && i + 1 < argc) out = argv[++i];
    else only.push_back(argv[i]);
  }
  if (!out.empty()) std::filesystem::create_directories(out);
  const samples::SampleManifest man = samples::readManifest(argv[1]);
  int n = 0, met = 0;
  double worst = 0, worst_iou = 1;
  for (const auto& se : man.exemplars) {
    if (se.role != "shape") continue;
    if (!only.empty() && std::find(only.begin(), only.end(), se.name) == only.end()) continue;
    const cv::Mat photo = cv::imread((man.dir / se.photo_file).string(), cv::IMREAD_COLOR);
    const cv::Rect region = se.region & cv::Rect(0, 0, photo.cols, photo.rows);
    const cv::Mat L = annotate::lightnessOf(annotate::flatField(photo, region));
    runtime::Polyline rough;
    for (const auto& q : se.rough_spine) rough.push_back(q - cv::Point2f(region.tl()));
    const cv::Mat mask = annotate::strokeMask(annotate::paintMask(L, annotate::autoMaskThreshold(L)), rough, {}, annotate::faintPaint(L, annotate::autoMaskThreshold(L)));
    const annotate::SpineSuggestion s = annotate::suggestSpineFor(mask, rough.front());
    runtime::Polyline sug = s.spine;
    for (auto& q : sug) q += cv::Point2f(region.tl());
    const double len = runtime::polylineLength(se.foreground.spine);
    const double h = test::hausdorff(sug, se.foreground.spine) / len;
    const cv::Mat gt = samples::readMask(man, se, se.foreground.mask_file);
    const double iou = double(cv::countNonZero(gt & mask)) / std::max(1, cv::countNonZero(gt | mask));
    worst_iou = std::min(worst_iou, iou);
    ++n;
    met += h <= 0.03;
    worst = std::max(worst, h);
    if (!out.empty()) {
      runtime::Polyline truth;
      for (const auto& q : se.foreground.spine) truth.push_back(q - cv::Point2f(region.tl()));
      cv::imwrite((out / (se.name + ".png")).string(), test::drawSpines(photo(region), mask, truth, s.spine));
    }
    std::printf("%-22s mask IoU %.3f H/L %.3f %s width/length %.2f %s\n", se.name.c_str(), iou, h, h <= 0.03 ? "ok  " : "OVER",
                s.width / std::max(1.0, runtime::polylineLength(s.spine)), s.principal_curve ? "principal curve" : "skeleton");
  }
  std::printf("sample spines within 3%%: %d/%d, worst %.3f; mask IoU worst %.3f\n", met, n, worst, worst_iou);
  return met == n ? 0 : 1;
}
