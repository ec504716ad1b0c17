// The quality pass (§5.2) on a medium with structured texture: bristle streaks broken into
// dashes along the stroke. The plain warp stretches them where a piece is stretched; the pass
// re-lays them at the photographed length, keeps the stroke's mask and its density, lays no
// paint outside the initial guess, and is deterministic per seed.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "index_data.hpp"
#include <nlohmann/json.hpp>

#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/quality_pass.hpp"
#include "realbrush/runtime/script.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "synthetic_media.hpp"

using namespace realbrush::runtime;
using namespace realbrush::test;

namespace {

// Bristle streaks along a straight horizontal exemplar: rows of 4 px, each a dashed line
// (dash 6-10 px, gap 4-8 px, random phase), over the synthetic stroke's own shape.
SyntheticStroke streakyStroke(const std::string& name, float length, float width, std::uint64_t seed) {
  const Polyline spine = line({0, 0}, {length, 0});
  SyntheticStroke s = paintSynthetic(name, spine, std::vector<float>(spine.size(), width), seed);
  std::mt19937_64 rng(seed * 7 + 1);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  const int rows = s.L.rows / 4 + 1;
  std::vector<float> dash(rows), gap(rows), phase(rows), depth(rows);
  for (int b = 0; b < rows; ++b) {
    dash[b] = 6.f + 4.f * uni(rng);
    gap[b] = 4.f + 4.f * uni(rng);
    phase[b] = 20.f * uni(rng);
    depth[b] = 0.5f + 0.5f * uni(rng);
  }
  for (int y = 0; y < s.L.rows; ++y)
    for (int x = 0; x < s.L.cols; ++x) {
      if (!s.paint.at<uchar>(y, x)) continue;
      const int b = y / 4;
      const bool on = std::fmod(x + phase[b], dash[b] + gap[b]) < dash[b] && y % 4 != 3;
      float& L = s.L.at<float>(y, x);
      const float ink = 95.f - L;
      L = 95.f - ink * (on ? 1.f : 1.f - 0.8f * depth[b]);
    }
  return s;
}

MediumIndex streakyMedium(int count, float length, float width) {
  std::vector<SyntheticStroke> v;
  for (int i = 0; i < count; ++i) v.push_back(streakyStroke("streak-" + std::to_string(i), length, width, 10 + i));
  return indexOf(v, "streaks");
}

// Rows and columns well inside a horizontal stroke's paint: |v| < 0.45, middle 60% along.
cv::Rect innerBox(const cv::Mat& paint) {
  const cv::Rect b = cv::boundingRect(paint);
  return {b.x + b.width / 5, b.y + int(0.275 * b.height), b.width * 3 / 5, std::max(1, int(0.45 * b.height))};
}

// Autocorrelation length along rows: the lag (px) where the mean normalized autocorrelation
// of each row's detail (minus a wide blur) first falls to 1/2.
double autocorrelationLength(const cv::Mat& img, cv::Rect box) {
  cv::Mat f;
  img.convertTo(f, CV_32F);
  cv::Mat blur;
  cv::GaussianBlur(f, blur, cv::Size(0, 0), 8.0);
  const cv::Mat detail = f - blur;
  const int maxlag = 40;
  std::vector<double> ac(maxlag + 1, 0.0);
  for (int y = box.y; y < box.br().y; ++y) {
    const float* r = detail.ptr<float>(y);
    double var = 0;
    for (int x = box.x; x < box.br().x; ++x) var += r[x] * r[x];
    if (var <= 1e-9) continue;
    for (int lag = 0; lag <= maxlag; ++lag) {
      double s = 0;
      for (int x = box.x; x + lag < box.br().x; ++x) s += r[x] * r[x + lag];
      ac[lag] += s / var;
    }
  }
  for (int lag = 1; lag <= maxlag; ++lag)
    if (ac[lag] / ac[0] < 0.5) {
      const double a = ac[lag - 1] / ac[0], b = ac[lag] / ac[0];
      return lag - 1 + (a - 0.5) / (a - b);
    }
  return maxlag;
}

cv::Mat exemplarOpacity(const SyntheticStroke& s) { return (95.f - s.L) / 70.f; }

StrokeQuery straight(float length, float width, std::uint64_t seed = 1) {
  StrokeQuery q;
  q.points = line({40, 100}, {40 + length, 100});
  q.width = width;
  q.seed = seed;
  return q;
}

}  // namespace

TEST(QualityPass, StretchedStreaksGetTheirPhotographedLengthBack) {
  // One 200 px exemplar stretched twice along (the naive baseline stretches one exemplar
  // over the whole path): the plain warp doubles the dashes' autocorrelation length.
  const SyntheticStroke ex = streakyStroke("streak-0", 200.f, 40.f, 10);
  const MediumIndex index = indexOf({ex}, "streaks");
  SynthesisParams sp;
  sp.naive = true;
  SynthesizedStroke s = synthesizeStroke(index, straight(400.f, 40.f), Rgb8(0, 0, 0), sp);
  const cv::Mat plain = s.alpha.clone();
  const QualityReport rep = refineStroke(index, s, 1);
  const double le = autocorrelationLength(exemplarOpacity(ex), innerBox(ex.paint));
  const double lp = autocorrelationLength(plain, innerBox(plain > 0.02f));
  const double lq = autocorrelationLength(s.alpha, innerBox(plain > 0.02f));
  std::printf("autocorrelation length along: exemplar %.2f px, plain warp %.2f, quality %.2f (%d patches, %d/%d "
              "searches unmatched, %.0f ms)\n",
              le, lp, lq, rep.patches, rep.unmatched, rep.searches, rep.milliseconds);
  EXPECT_GT(lp, 1.6 * le);                 // the plain warp is off by about the stretch
  EXPECT_LT(std::abs(lq - le), 0.15 * le);  // the pass is within 15%
}

TEST(QualityPass, KeepsTheMaskAndTheDensityAndPaintsNothingOutsideTheGuess) {
  const MediumIndex index = streakyMedium(4, 220.f, 40.f);
  StrokeQuery q;
  q.points = sCurve({40, 150}, 400.f, 50.f);
  q.width = 40.f;
  q.seed = 3;
  SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(0, 0, 0));
  const cv::Mat a0 = s.alpha.clone(), q0 = s.Q.clone();
  refineStroke(index, s, 3);
  // No paint outside the initial guess.
  cv::Mat outside = (s.alpha > 0.f) & ~q0;
  EXPECT_EQ(cv::countNonZero(outside), 0);
  const double iou = double(cv::countNonZero(s.Q & q0)) / cv::countNonZero(s.Q | q0);
  // Density: mean opacity over 5x5 windows of a quarter-size image (20 x 20 px), where the
  // window is mostly stroke, against the quick stroke's.
  cv::Mat m0, m1, c;
  cv::Mat qf;
  q0.convertTo(qf, CV_32F, 1.0 / 255);
  cv::resize(a0, m0, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
  cv::resize(s.alpha, m1, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
  cv::resize(qf, c, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
  cv::blur(m0, m0, cv::Size(5, 5));
  cv::blur(m1, m1, cv::Size(5, 5));
  cv::blur(c, c, cv::Size(5, 5));
  int windows = 0, within = 0;
  double worst = 0;
  for (int y = 2; y + 2 < c.rows; ++y)
    for (int x = 2; x + 2 < c.cols; ++x) {
      if (c.at<float>(y, x) < 0.5f) continue;
      ++windows;
      const double dlt = std::abs(m1.at<float>(y, x) - m0.at<float>(y, x));
      worst = std::max(worst, dlt);
      within += dlt <= 0.05;
    }
  std::printf("mask IoU %.4f; density per 5x5 window (20 px): %d of %d within 0.05, worst %.3f\n", iou, within,
              windows, worst);
  EXPECT_GE(iou, 0.97);
  ASSERT_GT(windows, 20);
  EXPECT_GE(within, windows * 95 / 100);
}

TEST(QualityPass, StreaksAtTheOldCrossFadesAreAsSharpAsInsideThePieces) {
  // Several short exemplars joined along a bent stroke: a cross-fade at a join lays two
  // pieces' streaks over each other at half contrast each; the pass re-lays them from the
  // photographed patches. Measured: fine energy (minus a sigma-1.5 blur) within 2 samples
  // of each join against that inside the pieces, well inside the paint.
  const MediumIndex index = streakyMedium(4, 160.f, 40.f);
  StrokeQuery q;
  q.points = arc({300, 400}, 260.f, -2.4f, -0.8f);
  q.width = 40.f;
  q.seed = 5;
  SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(0, 0, 0));
  ASSERT_GE(s.segments.size(), 3u);
  const cv::Mat plain = s.alpha.clone();
  refineStroke(index, s, 5);
  if (const char* dump = std::getenv("QP_DUMP")) {
    cv::Mat a, b;
    plain.convertTo(a, CV_8U, -255, 255);
    s.alpha.convertTo(b, CV_8U, -255, 255);
    cv::imwrite(std::string(dump) + "-plain.png", a);
    cv::imwrite(std::string(dump) + "-quality.png", b);
  }
  const int N = s.query_samples;
  cv::Mat seam = cv::Mat::zeros(s.Q.size(), CV_8U), body = seam.clone();
  for (int y = 0; y < s.Q.rows; ++y)
    for (int x = 0; x < s.Q.cols; ++x) {
      const cv::Vec2f uv = s.uv.at<cv::Vec2f>(y, x);
      if (std::isnan(uv[0]) || std::abs(uv[1]) > 0.6f) continue;
      const float k = uv[0] * (N - 1);
      float nearest = 1e9f;
      for (std::size_t j = 0; j + 1 < s.segments.size(); ++j)
        nearest = std::min(nearest, std::abs(k - (s.segments[j].query_last + 0.5f)));
      if (nearest <= 2.f) seam.at<uchar>(y, x) = 255;
      else if (nearest >= 8.f && k > 15 && k < N - 16) body.at<uchar>(y, x) = 255;
    }
  const auto energy = [](const cv::Mat& a, const cv::Mat& where) {
    cv::Mat blur;
    cv::GaussianBlur(a, blur, cv::Size(0, 0), 1.5);
    cv::Scalar m, sd;
    cv::meanStdDev(a - blur, m, sd, where);
    return sd[0] * sd[0];
  };
  ASSERT_GT(cv::countNonZero(seam), 500);
  const double plain_ratio = energy(plain, seam) / energy(plain, body);
  const double q_ratio = energy(s.alpha, seam) / energy(s.alpha, body);
  const double q_body = energy(s.alpha, body) / energy(plain, body);
  std::printf("fine energy at the joins / inside the pieces: plain %.3f, quality %.3f; quality / plain inside the "
              "pieces %.3f (%zu pieces)\n", plain_ratio, q_ratio, q_body, s.segments.size());
  // How much a cross-fade blurs depends on how alike the matched pieces are (0.75 on this
  // medium with commit 1c5fab9's matching); after the pass the joins are about as sharp as
  // the pieces' insides, and never blurrier than the plain stroke's.
  EXPECT_GT(q_ratio, 0.9);
  EXPECT_GE(q_ratio, plain_ratio);
}

TEST(QualityPass, IsDeterministicPerSeed) {
  const MediumIndex index = streakyMedium(3, 200.f, 30.f);
  StrokeQuery q;
  q.points = sCurve({40, 150}, 300.f, 40.f);
  q.width = 30.f;
  const SynthesizedStroke base = synthesizeStroke(index, q, Rgb8(0, 0, 0));
  SynthesizedStroke a = base, b = base, c = base;
  a.alpha = base.alpha.clone();
  b.alpha = base.alpha.clone();
  c.alpha = base.alpha.clone();
  refineStroke(index, a, 7);
  refineStroke(index, b, 7);
  refineStroke(index, c, 8);
  EXPECT_EQ(cv::norm(a.alpha, b.alpha, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.alpha, c.alpha, cv::NORM_L1) / cv::countNonZero(base.Q), 0.005);  // another seed, other patches
  EXPECT_GT(cv::norm(a.alpha, base.alpha, cv::NORM_L1) / cv::countNonZero(base.Q), 0.01);  // and it did something
}

TEST(QualityPass, RefusesAStrokeFromAnotherMedium) {
  const MediumIndex a = streakyMedium(2, 200.f, 30.f);
  std::vector<SyntheticStroke> other{streakyStroke("other", 200.f, 30.f, 99)};
  auto d = std::make_shared<detail::IndexData>();
  d->medium = "other";
  d->exemplars.push_back(detail::prepareFromImages(77, "other", other[0].vec, other[0].L, other[0].mask, d->params));
  const MediumIndex b = MediumIndex::fromData(d);
  SynthesizedStroke s = synthesizeStroke(a, straight(200.f, 30.f), Rgb8(0, 0, 0));
  EXPECT_THROW(refineStroke(b, s, 1), IndexError);
}

TEST(QualityPass, ScriptsAskForItPerStrokeOrForTheRun) {
  const nlohmann::json j = nlohmann::json::parse(R"({"version": 1, "canvas": {"width": 400, "height": 200},
    "strokes": [{"medium": "streaks", "quality": "high", "width": 30, "points": [[40, 60], [360, 70]]},
                {"medium": "streaks", "width": 30, "points": [[40, 140], [360, 130]]}]})");
  const Script script = parseScript(j);
  EXPECT_EQ(script.strokes[0].quality, "high");
  EXPECT_EQ(script.strokes[1].quality, "");
  nlohmann::json bad = j;
  bad["strokes"][1]["quality"] = "best";
  try {
    parseScript(bad);
    ADD_FAILURE() << "quality \"best\" was accepted";
  } catch (const ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("stroke 1"), std::string::npos) << e.what();
  }
  bad["strokes"][1]["quality"] = 2;
  EXPECT_THROW(parseScript(bad), ScriptError);

  std::vector<MediumIndex> media{streakyMedium(3, 200.f, 30.f)};
  LibraryIndex library(std::move(media));
  const auto paint = [&](const Script& s, bool high, PaintReport* rep = nullptr) {
    TiledCanvas canvas(cv::Size(s.width, s.height), s.paper);
    PaintOptions o;
    o.quality_high = high;
    const PaintReport r = paintScript(s, library, canvas, {}, o);
    if (rep) *rep = r;
    return canvas.toBgr();
  };
  Script quick = script;
  quick.strokes[0].quality = "";
  PaintReport rep;
  const cv::Mat plain = paint(quick, false), one = paint(script, false, &rep), again = paint(script, false);
  EXPECT_TRUE(rep.strokes[0].quality_high);
  EXPECT_FALSE(rep.strokes[1].quality_high);
  const cv::Rect top(0, 0, 400, 100), bottom(0, 100, 400, 100);
  EXPECT_GT(cv::norm(plain(top), one(top), cv::NORM_L1), 0.0);     // the first stroke changed
  EXPECT_EQ(cv::norm(plain(bottom), one(bottom), cv::NORM_L1), 0.0);  // the second did not
  EXPECT_EQ(cv::norm(one, again, cv::NORM_INF), 0.0);                 // the same pixels again
  // The run's --quality high reaches strokes that do not say; "quick" keeps one out.
  Script mixed = script;
  mixed.strokes[0].quality = "quick";
  const cv::Mat run = paint(mixed, true);
  EXPECT_EQ(cv::norm(plain(top), run(top), cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(plain(bottom), run(bottom), cv::NORM_L1), 0.0);
}
