// The realism study's observer (eval/observer.hpp) on synthetic strokes whose truth we know:
// it must tell a real stroke from a blurred, a flat and a patchwork copy (pieces of other
// strokes with visible cross-fades), and must not tell it from its own resampled copy.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/eval/observer.hpp"

using namespace realbrush;
using namespace realbrush::eval;

namespace {

constexpr int kW = 480, kH = 150;
constexpr float kX0 = 50, kX1 = 430, kY = 75;

// Smooth 1D noise: white noise blurred over `sigma` samples, unit deviation.
std::vector<float> noise1d(int n, double sigma, std::mt19937& rng) {
  cv::Mat w(1, n, CV_32F);
  cv::randn(w, 0, 1);
  std::normal_distribution<float> g(0, 1);
  for (int i = 0; i < n; ++i) w.at<float>(0, i) = g(rng);
  cv::GaussianBlur(w, w, {0, 0}, sigma, 0.01, cv::BORDER_REFLECT);
  cv::Scalar mu, sd;
  cv::meanStdDev(w, mu, sd);
  std::vector<float> v(n);
  for (int i = 0; i < n; ++i) v[i] = static_cast<float>((w.at<float>(0, i) - mu[0]) / std::max(1e-9, sd[0]));
  return v;
}

cv::Mat noise2d(std::mt19937& rng, double sx, double sy) {
  cv::Mat n(kH, kW, CV_32F);
  std::normal_distribution<float> g(0, 1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) n.at<float>(y, x) = g(rng);
  cv::GaussianBlur(n, n, {0, 0}, sx, sy, cv::BORDER_REFLECT);
  cv::Scalar mu, sd;
  cv::meanStdDev(n, mu, sd);
  return (n - mu[0]) / sd[0];
}

// A dry-brush-like stroke along y = kY (+ a gentle bend): tapered ragged ends, uneven sides,
// streaks along the stroke, grain and dry gaps.
cv::Mat syntheticStroke(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  const float W = 40 + 20 * u(rng);
  const float bend = 10 * (u(rng) - 0.5f);
  const auto top_n = noise1d(kW, 6, rng), bot_n = noise1d(kW, 6, rng);
  const auto end0 = noise1d(kH, 3, rng), end1 = noise1d(kH, 3, rng);
  const cv::Mat streak = noise2d(rng, 10, 0.9), grain = noise2d(rng, 0.6, 0.6), dry = noise2d(rng, 14, 1.2);
  cv::Mat a = cv::Mat::zeros(kH, kW, CV_32F);
  for (int x = 0; x < kW; ++x) {
    const float t = (x - kX0) / (kX1 - kX0);
    const float yc = kY + bend * std::sin(static_cast<float>(CV_PI) * std::clamp(t, 0.f, 1.f));
    const float taper = std::sqrt(std::clamp(std::min(t, 1 - t) / 0.12f, 0.f, 1.f));
    const float half = 0.5f * W * (0.35f + 0.65f * taper);
    const float yt = yc - half + 2.2f * top_n[x], yb = yc + half + 2.2f * bot_n[x];
    for (int y = 0; y < kH; ++y) {
      const float xs = kX0 + 6 * end0[y], xe = kX1 + 6 * end1[y];
      if (x < xs || x > xe || y < yt || y > yb) continue;
      float o = 0.72f + 0.14f * streak.at<float>(y, x) + 0.06f * grain.at<float>(y, x);
      if (dry.at<float>(y, x) > 1.3f) o = 0.04f;
      // Soft 1 px edge.
      const float e = std::min({y - yt, yb - y, x - xs, xe - x});
      o *= std::clamp(e + 0.5f, 0.f, 1.f);
      a.at<float>(y, x) = std::clamp(o, 0.f, 1.f);
    }
  }
  return a;
}

runtime::Polyline spine() {
  runtime::Polyline p;
  for (float x = kX0; x <= kX1; x += 4) p.emplace_back(x, kY);
  return p;
}

// A patchwork: 70 px pieces of other strokes, each cross-faded into the next over 24 px.
cv::Mat patchwork(const std::vector<cv::Mat>& sources, std::mt19937_64& rng) {
  cv::Mat out = cv::Mat::zeros(kH, kW, CV_32F);
  const int piece = 70, fade = 24;
  int k = static_cast<int>(rng() % sources.size());
  for (int x0 = 0; x0 < kW; x0 += piece) {
    const cv::Mat& s = sources[k];
    for (int x = std::max(0, x0 - fade / 2); x < std::min(kW, x0 + piece + fade / 2); ++x) {
      float w = 1.f;
      if (x0 > 0 && x < x0 + fade / 2) w = (x - (x0 - fade / 2)) / float(fade);
      if (x >= x0 + piece - fade / 2) w = std::min(w, ((x0 + piece + fade / 2) - x) / float(fade));
      w = std::clamp(w, 0.f, 1.f);
      for (int y = 0; y < kH; ++y) out.at<float>(y, x) += w * s.at<float>(y, x);
    }
    k = (k + 1 + static_cast<int>(rng() % (sources.size() - 1))) % sources.size();
  }
  return out;
}

struct Study {
  std::vector<cv::Mat> strokes;
  std::vector<std::vector<double>> features;
  std::vector<double> widths;  ///< median painted height of each stroke's columns, px
};

double medianWidth(const cv::Mat& a) {
  std::vector<int> h;
  for (int x = 0; x < a.cols; ++x) {
    const int n = cv::countNonZero(a.col(x) > 0.3f);
    if (n > 0) h.push_back(n);
  }
  std::nth_element(h.begin(), h.begin() + h.size() / 2, h.end());
  return h.empty() ? 0.0 : h[h.size() / 2];
}

const Study& study() {
  static const Study s = [] {
    Study st;
    for (unsigned i = 0; i < 18; ++i) {
      st.strokes.push_back(syntheticStroke(100 + i));
      std::mt19937_64 rng(i);
      st.features.push_back(strokeFeatures(straighten(st.strokes.back(), spine(), 48, 20, presentationGrid(rng))));
      st.widths.push_back(medianWidth(st.strokes.back()));
    }
    return st;
  }();
  return s;
}

// Accuracy of the observer on real vs make(target, rng) over every target, 6 trials each, a
// guide of 8 other strokes, presentation grids as rb-eval uses them. pool > 0: each guide is
// 5 strokes drawn from the target's `pool` nearest by width (rb-eval --guide-pool).
template <class Make>
double accuracy(Make make, bool control_grid = false, int pool = 0) {
  const Study& st = study();
  std::mt19937_64 rng(7);
  int hits = 0, n = 0;
  for (std::size_t t = 0; t < st.strokes.size(); ++t) {
    std::vector<int> others;
    for (std::size_t k = 0; k < st.strokes.size(); ++k)
      if (k != t) others.push_back(static_cast<int>(k));
    if (pool > 0) {
      std::stable_sort(others.begin(), others.end(), [&](int a, int b) {
        return std::abs(st.widths[a] - st.widths[t]) < std::abs(st.widths[b] - st.widths[t]);
      });
      others.resize(pool);
    }
    const int gs = pool > 0 ? 5 : 8;
    for (int trial = 0; trial < 6; ++trial) {
      std::shuffle(others.begin(), others.end(), rng);
      std::vector<std::vector<double>> guide;
      for (int k = 0; k < gs; ++k) guide.push_back(st.features[others[k]]);
      const Observer obs(guide);
      const cv::Mat cand = make(static_cast<int>(t), rng);
      const auto real = strokeFeatures(straighten(st.strokes[t], spine(), 48, 20, presentationGrid(rng)));
      const auto other =
          strokeFeatures(straighten(cand, spine(), 48, 20, control_grid ? controlGrid(rng) : presentationGrid(rng)));
      const bool real_first = rng() & 1u;
      const int pick = real_first ? obs.choose(real, other, rng) : obs.choose(other, real, rng);
      hits += (pick == 0) == real_first;
      ++n;
    }
  }
  return double(hits) / n;
}

}  // namespace

TEST(EvalObserver, StraightenFollowsTheSpineAndTheGrid) {
  // A bright line along y = 40 from x = 20 to 120 straightens to a bright row at the centre.
  cv::Mat img = cv::Mat::zeros(80, 140, CV_32F);
  cv::line(img, {20, 40}, {120, 40}, cv::Scalar(1.0), 3);
  const runtime::Polyline sp = {{20, 40}, {70, 40}, {120, 40}};
  const cv::Mat s = straighten(img, sp, 10, 5);
  EXPECT_EQ(s.rows, 21);
  EXPECT_EQ(s.cols, 111);
  EXPECT_NEAR(cv::mean(s.row(10))[0], 0.95, 0.06);
  EXPECT_LT(cv::mean(s.row(3))[0], 0.01);
  // A grid 5% coarser covers the same length with fewer columns.
  FrameGrid g;
  g.scale = 1.05;
  EXPECT_LT(straighten(img, sp, 10, 5, g).cols, 108);
  EXPECT_THROW(straighten(img, {{1, 1}, {1.5f, 1}}, 10, 5), runtime::GeometryError);
}

TEST(EvalObserver, FeaturesSeeWhatWasMade) {
  const cv::Mat real = study().strokes[0];
  cv::Mat blurred;
  cv::GaussianBlur(real, blurred, {0, 0}, 2.0);
  const auto& names = featureNames();
  const auto idx = [&](const char* n) { return std::find(names.begin(), names.end(), n) - names.begin(); };
  const auto fr = strokeFeatures(straighten(real, spine(), 48, 20));
  const auto fb = strokeFeatures(straighten(blurred, spine(), 48, 20));
  ASSERT_EQ(fr.size(), names.size());
  EXPECT_GT(fr[idx("fine_contrast")], 1.5 * fb[idx("fine_contrast")]);
  EXPECT_GT(fr[idx("dry_gap_share")], 0.02);
  EXPECT_GT(fr[idx("end_straightness_min")], 0.02);  // ragged ends
  // A rectangle has straight ends, no roughness, no gaps and no texture.
  cv::Mat rect = cv::Mat::zeros(kH, kW, CV_32F);
  rect(cv::Rect(static_cast<int>(kX0), static_cast<int>(kY) - 25, static_cast<int>(kX1 - kX0), 50)).setTo(0.7);
  const auto fq = strokeFeatures(straighten(rect, spine(), 48, 20));
  EXPECT_LT(fq[idx("end_straightness_max")], 0.01);
  EXPECT_LT(fq[idx("outline_roughness")], 0.005);
  EXPECT_LT(fq[idx("dry_gap_share")], 0.001);
  EXPECT_LT(fq[idx("fine_contrast")], 0.01);
  EXPECT_GT(fr[idx("stretch_anisotropy")], 0.2);  // streaks along: more power across
  // Empty: NaN, and the observer counts it as unlike any guide.
  const auto fe = strokeFeatures(cv::Mat::zeros(kH, kW, CV_32F));
  EXPECT_TRUE(std::isnan(fe[0]));
  const Observer obs(study().features);
  EXPECT_GT(obs.distance(fe), obs.distance(fr));
}

TEST(EvalObserver, TellsRealFromBlurred) {
  const double acc = accuracy([](int t, std::mt19937_64&) {
    cv::Mat b;
    cv::GaussianBlur(study().strokes[t], b, {0, 0}, 1.5);
    return b;
  });
  std::printf("real vs blurred: %.1f%%\n", 100 * acc);
  EXPECT_GE(acc, 0.9);
}

TEST(EvalObserver, TellsRealFromFlat) {
  const double acc = accuracy([](int t, std::mt19937_64&) {
    const cv::Mat& s = study().strokes[t];
    cv::Mat f = cv::Mat::zeros(s.size(), CV_32F);
    f.setTo(cv::mean(s, s > 0.05f)[0], s > 0.05f);
    return f;
  });
  std::printf("real vs flat: %.1f%%\n", 100 * acc);
  EXPECT_GE(acc, 0.95);
}

TEST(EvalObserver, TellsRealFromAPatchworkWithCrossFades) {
  const double acc = accuracy([](int t, std::mt19937_64& rng) {
    std::vector<cv::Mat> src;
    for (std::size_t k = 0; k < study().strokes.size(); ++k)
      if (static_cast<int>(k) != t) src.push_back(study().strokes[k]);
    return patchwork(src, rng);
  });
  std::printf("real vs patchwork: %.1f%%\n", 100 * acc);
  EXPECT_GE(acc, 0.7);  // 216 trials: 0.7 is > 5 standard errors above chance
}

TEST(EvalObserver, CannotTellAStrokeFromItsResampledCopy) {
  const double acc = accuracy([](int t, std::mt19937_64&) { return study().strokes[t]; }, true);
  std::printf("real vs resampled real: %.1f%%\n", 100 * acc);
  EXPECT_GE(acc, 0.38);
  EXPECT_LE(acc, 0.62);
}

// The same four validations with a guide of the nearest strokes (rb-eval --guide-pool): a
// narrower guide must still catch what is wrong and still not tell a stroke from its copy.
TEST(EvalObserver, WithANearestGuideStillTellsWhatIsWrongAndNotTheCopy) {
  const auto blurred = [](int t, std::mt19937_64&) {
    cv::Mat b;
    cv::GaussianBlur(study().strokes[t], b, {0, 0}, 1.5);
    return b;
  };
  const auto flat = [](int t, std::mt19937_64&) {
    const cv::Mat& s = study().strokes[t];
    cv::Mat f = cv::Mat::zeros(s.size(), CV_32F);
    f.setTo(cv::mean(s, s > 0.05f)[0], s > 0.05f);
    return f;
  };
  const auto patch = [](int t, std::mt19937_64& rng) {
    std::vector<cv::Mat> src;
    for (std::size_t k = 0; k < study().strokes.size(); ++k)
      if (static_cast<int>(k) != t) src.push_back(study().strokes[k]);
    return patchwork(src, rng);
  };
  const auto copy = [](int t, std::mt19937_64&) { return study().strokes[t]; };
  const double b = accuracy(blurred, false, 7), f = accuracy(flat, false, 7), p = accuracy(patch, false, 7),
               c = accuracy(copy, true, 7);
  std::printf("nearest guide: blurred %.1f%%, flat %.1f%%, patchwork %.1f%%, resampled copy %.1f%%\n", 100 * b,
              100 * f, 100 * p, 100 * c);
  EXPECT_GE(b, 0.9);
  EXPECT_GE(f, 0.95);
  EXPECT_GE(p, 0.7);
  EXPECT_GE(c, 0.38);
  EXPECT_LE(c, 0.62);
}

TEST(EvalObserver, BootstrapIntervalCoversTheMeanAndNarrowsWithTargets) {
  std::vector<std::vector<int>> few = {{1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}};
  const Accuracy a = bootstrapAccuracy(few);
  EXPECT_NEAR(a.mean, 8.0 / 12, 1e-9);
  EXPECT_LE(a.low, a.mean);
  EXPECT_GE(a.high, a.mean);
  EXPECT_EQ(a.trials, 12);
  EXPECT_EQ(a.targets, 4);
  std::vector<std::vector<int>> many;
  for (int i = 0; i < 25; ++i) many.insert(many.end(), few.begin(), few.end());
  const Accuracy b = bootstrapAccuracy(many);
  EXPECT_NEAR(b.mean, a.mean, 1e-9);
  EXPECT_LT(b.high - b.low, 0.5 * (a.high - a.low));
}
