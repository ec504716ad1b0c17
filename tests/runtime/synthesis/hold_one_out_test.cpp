// Hold-one-out on the extracted sample media (issue 4, "done when"): every shape exemplar's
// own spine is synthesized from the rest of its medium; the silhouette must match the real
// one (IoU >= 0.85 on average) and the lightness statistics must be closer to the real
// stroke's than the naive mode's, on average over the library.
// Needs the CTest fixture sample_extracted (REALBRUSH_SAMPLES_DIR/extracted.rblib).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "index_data.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/synthesis.hpp"

using namespace realbrush;
using namespace realbrush::runtime;
namespace fs = std::filesystem;

namespace {

fs::path libraryFile() {
  const char* dir = std::getenv("REALBRUSH_SAMPLES_DIR");
  return fs::path(dir ? dir : REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
}

struct Score {
  double iou = 0, err_dp = 0, err_naive = 0;
  int n = 0;
};

// Opacity of real lightness with the index's own model, thresholded at 1/4: the silhouette.
cv::Mat silhouette(const cv::Mat& alpha) { return alpha > 0.25f; }

}  // namespace

TEST(HoldOneOutOnSampleMedia, SilhouettesMatchAndLightnessBeatsTheNaiveMode) {
  const fs::path file = libraryFile();
  ASSERT_TRUE(fs::exists(file)) << file << " is missing: run the sample_extracted fixture";
  const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
  const char* out_env = std::getenv("REALBRUSH_TEST_OUT");
  Score total;
  for (const db::Medium& m : lib.media()) {
    MediumIndex full = MediumIndex::load(lib, m.name);
    ASSERT_GE(full.exemplars().size(), 3u) << m.name;
    Score med;
    for (const ExemplarSummary& ex : full.exemplars()) {
      const MediumIndex rest = full.without(ex.name);
      const Vectorization vec = derived::vectorizationFromJson(
          nlohmann::json::parse(lib.derived(ex.id, derived::kVectorization)->json));
      const cv::Mat L = derived::decodeLightness(lib.derivedImage(ex.id, derived::kLightness));
      const detail::IndexedExemplar* held = nullptr;
      for (const auto& e : full.data().exemplars)
        if (e.summary.name == ex.name) held = &e;
      ASSERT_NE(held, nullptr);
      // Real opacity with the same paper/ink model the index uses.
      cv::Mat real_alpha = (ex.paper_lightness - L) / (ex.paper_lightness - ex.ink_lightness);
      real_alpha = cv::max(0.0, cv::min(1.0, real_alpha));
      const cv::Mat real = silhouette(real_alpha);

      StrokeQuery q;
      q.points = vec.spine();
      for (const float w : vec.widths()) q.widths.push_back(w * held->paint_fraction);
      q.seed = 1;
      SynthesisParams naive;
      naive.naive = true;
      const cv::Rect frame(0, 0, L.cols, L.rows);
      SynthesisParams params;
      const SynthesizedStroke dp = synthesizeStroke(rest, q, Rgb8(0, 0, 0), params, frame);
      const SynthesizedStroke nv = synthesizeStroke(rest, q, Rgb8(0, 0, 0), naive, frame);
      const auto placedAlpha = [&](const SynthesizedStroke& s) {
        cv::Mat a = cv::Mat::zeros(L.size(), CV_32F);
        if (!s.rect.empty()) s.alpha.copyTo(a(s.rect));
        return a;
      };
      const cv::Mat a_dp = placedAlpha(dp), a_nv = placedAlpha(nv);
      const cv::Mat syn = silhouette(a_dp);
      const double iou = double(cv::countNonZero(real & syn)) / std::max(1, cv::countNonZero(real | syn));
      // Lightness on the exemplar's paper, inside the real stroke: mean and deviation.
      const float ink = full.data().ink_lightness;
      const auto stats = [&](const cv::Mat& a) {
        const cv::Mat onPaper = (1.0 - a) * ex.paper_lightness + a * ink;
        cv::Scalar mu, sd;
        cv::meanStdDev(onPaper, mu, sd, real);
        return std::pair<double, double>(mu[0], sd[0]);
      };
      cv::Scalar rmu, rsd;
      cv::meanStdDev(L, rmu, rsd, real);
      const auto [dmu, dsd] = stats(a_dp);
      const auto [nmu, nsd] = stats(a_nv);
      med.iou += iou;
      med.err_dp += std::abs(dmu - rmu[0]) + std::abs(dsd - rsd[0]);
      med.err_naive += std::abs(nmu - rmu[0]) + std::abs(nsd - rsd[0]);
      ++med.n;
      if (out_env) {
        cv::Mat row;
        const cv::Mat sd = (1.0 - a_dp) * ex.paper_lightness + a_dp * ink;
        const cv::Mat sn = (1.0 - a_nv) * ex.paper_lightness + a_nv * ink;
        cv::hconcat(std::vector<cv::Mat>{L, sd, sn}, row);
        row.convertTo(row, CV_8U, 2.55);
        cv::imwrite(std::string(out_env) + "/holdout-" + ex.name + ".png", row);
      }
      std::printf("%-22s iou %.3f segs %zu  L real %.1f/%.1f dp %.1f/%.1f naive %.1f/%.1f\n", ex.name.c_str(), iou,
                  dp.segments.size(), rmu[0], rsd[0], dmu, dsd, nmu, nsd);
    }
    std::printf("== %s: %d exemplars, mean IoU %.3f, lightness error dp %.2f naive %.2f\n", m.name.c_str(), med.n,
                med.iou / med.n, med.err_dp / med.n, med.err_naive / med.n);
    total.iou += med.iou;
    total.err_dp += med.err_dp;
    total.err_naive += med.err_naive;
    total.n += med.n;
  }
  ASSERT_GT(total.n, 0);
  EXPECT_GE(total.iou / total.n, 0.85);
  EXPECT_LT(total.err_dp / total.n, total.err_naive / total.n);
}
