#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "realbrush/runtime/geometry.hpp"
#include "synthetic.hpp"

using namespace realbrush::runtime;
using namespace realbrush::runtime::test;

namespace {
cv::Mat domainOf(const cv::Mat& mask, double margin) {
  cv::Mat d;
  const int r = int(std::ceil(margin));
  cv::dilate(mask, d, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  return d;
}

// Errors at the constraint points, in image pixels: a u error is converted by the local
// px-per-u along that line (spine, left or right outline: the inner side of a bend packs
// more u into a pixel), a v error by the half width of that side.
void expectExactAtSamples(const Vectorization& v, const cv::Mat& uv, const char* name, double limit = 1.0) {
  double worst = 0;
  std::string where;
  const size_t n = v.samples.size();
  for (size_t i = 0; i < n; ++i) {
    const auto& s = v.samples[i];
    const size_t a = i == 0 ? 0 : i - 1, b = std::min(i + 1, n - 1);
    const double du = v.u[b] - v.u[a];
    auto pxPerU = [&](auto get) { return cv::norm(get(v.samples[b]) - get(v.samples[a])) / du; };
    struct C { cv::Point2f p; float v; double half; double scale; } cs[] = {
        {s.x, 0.0f, cv::norm(s.r - s.l) / 2, pxPerU([](const Sample& q) { return q.x; })},
        {s.l, -1.0f, cv::norm(s.l - s.x), pxPerU([](const Sample& q) { return q.l; })},
        {s.r, 1.0f, cv::norm(s.r - s.x), pxPerU([](const Sample& q) { return q.r; })}};
    for (const auto& c : cs) {
      // "Within a pixel": the best of the pixels around the point (outline points sit on
      // the domain's edge, where a bilinear read would lean on inner pixels only).
      double best = 1e9;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const int x = int(std::floor(c.p.x)) + dx, y = int(std::floor(c.p.y)) + dy;
          if (x < 0 || y < 0 || x >= uv.cols || y >= uv.rows) continue;
          const cv::Vec2f got = uv.at<cv::Vec2f>(y, x);
          if (!std::isfinite(got[0])) continue;
          double e = std::abs(got[0] - v.u[i]) * c.scale;
          if (c.half > 2) e = std::max(e, std::abs(got[1] - c.v) * c.half);
          best = std::min(best, e);
        }
      ASSERT_LT(best, 1e9) << name << " sample " << i << ": no u,v around it";
      if (best > worst) where = "sample " + std::to_string(i) + " of " + std::to_string(n) + (c.v < 0 ? " left" : c.v > 0 ? " right" : " spine");
      worst = std::max(worst, best);
    }
  }
  std::printf("%s: worst constraint error %.3f px (%s)\n", name, worst, where.c_str());
  EXPECT_LE(worst, limit) << name << ": worst constraint error " << worst << " px at " << where;
}

// Second differences of u and v stay small: no ripples.
void expectSmooth(const cv::Mat& uv, double length, double limit, const char* name) {
  double worst = 0;
  for (int y = 1; y + 1 < uv.rows; ++y)
    for (int x = 1; x + 1 < uv.cols; ++x) {
      const cv::Vec2f a = uv.at<cv::Vec2f>(y, x - 1), b = uv.at<cv::Vec2f>(y, x), c = uv.at<cv::Vec2f>(y, x + 1);
      if (!std::isfinite(a[0]) || !std::isfinite(b[0]) || !std::isfinite(c[0])) continue;
      // Clamping to [0, 1] at the caps is a kink by design.
      if (std::min({a[0], b[0], c[0]}) <= 0 || std::max({a[0], b[0], c[0]}) >= 1) continue;
      worst = std::max(worst, std::abs(a[0] - 2 * b[0] + c[0]) * length);
    }
  std::printf("%s: worst second difference of u %.3f px\n", name, worst);
  EXPECT_LT(worst, limit) << name << ": second difference of u " << worst << " px";
}
}  // namespace

TEST(ComputeUV, ExactSmoothAndFoldFreeOnSyntheticStrokes) {
  // Smoothness limit: second difference of u, in px of spine per px. The hairpin's inner
  // edge packs twice the spine's length into its arc and the density jumps where the straight
  // arm meets the bend, so its honest curvature of u is larger.
  struct Case { const char* name; SyntheticStroke s; double smooth_limit; };
  for (auto& c : {Case{"straight", straightStroke(), 0.5}, Case{"curved", curvedStroke(), 0.5},
                  Case{"tapered", taperedStroke(), 0.5}, Case{"tight", tightCurveStroke(), 2.0}}) {
    VectorizeParams vp;
    Vectorization v = vectorize(roughen(c.s.spine, 30, 1.5f), c.s.mask, vp);
    cv::Mat dom = domainOf(c.s.mask, vp.outline_margin);
    cv::Mat uv = computeUV(v, dom);
    ASSERT_EQ(uv.type(), CV_32FC2);
    ASSERT_EQ(uv.size(), dom.size());
    expectExactAtSamples(v, uv, c.name);
    expectSmooth(uv, v.length(), c.smooth_limit, c.name);
    FoldReport f = checkFolds(uv);
    EXPECT_GT(f.checked_pixels, 1000) << c.name;
    EXPECT_EQ(f.folded_pixels, 0) << c.name << " min det " << f.min_jacobian;
    // NaN outside the domain, in range inside.
    for (int y = 0; y < uv.rows; ++y)
      for (int x = 0; x < uv.cols; ++x) {
        const cv::Vec2f q = uv.at<cv::Vec2f>(y, x);
        if (dom.at<uchar>(y, x)) {
          ASSERT_TRUE(q[0] >= 0 && q[0] <= 1 && q[1] >= -1 && q[1] <= 1) << c.name;
        } else {
          ASSERT_TRUE(std::isnan(q[0])) << c.name;
        }
      }
  }
}

TEST(ComputeUV, RaggedFootprintWithTheSpineAlongItsEdgeIsFoldFreeAndExact) {
  // What smudge footprints look like: ribs of very different lengths side by side, pixels
  // beyond the sample quads, a spine a few px from the outline.
  const SyntheticStroke st = raggedFootprint();
  VectorizeParams vp;
  const cv::Mat dom = domainOf(st.mask, vp.outline_margin);
  const Vectorization v = vectorize(st.spine, st.mask, vp);
  const cv::Mat uv = computeUV(v, dom);
  const FoldReport f = checkFolds(uv);
  EXPECT_GT(f.checked_pixels, 3000);
  EXPECT_EQ(f.folded_pixels, 0) << "min det " << f.min_jacobian;
  // Rib ends cut short inside the spikes sit a little off the fitted outline.
  expectExactAtSamples(v, uv, "ragged", 1.5);

  // The same without the rib slope limit and the fold repair folds: the case is a hard one.
  VectorizeParams raw_vp = vp;
  raw_vp.max_rib_slope = 0;
  UVParams raw_uvp;
  raw_uvp.fold_repair_passes = 0;
  raw_uvp.fold_release_passes = 0;
  const FoldReport raw = checkFolds(computeUV(vectorize(st.spine, st.mask, raw_vp), dom, raw_uvp));
  EXPECT_GT(raw.folded_pixels, 0);
}

TEST(ComputeUV, FoldRepairRemovesNearlyAllOfTheFoldsOfBadRibs) {
  // Ribs cast with no slope limit on a ragged footprint: the smooth fit folds along the
  // spikes. The harmonic repair takes out nearly all of it and keeps the spine's u.
  const SyntheticStroke st = raggedFootprint(7);
  VectorizeParams vp;
  vp.max_rib_slope = 0;
  const Vectorization v = vectorize(st.spine, st.mask, vp);
  const cv::Mat dom = domainOf(st.mask, vp.outline_margin);
  UVParams off;
  off.fold_repair_passes = 0;
  off.fold_release_passes = 0;
  const int before = checkFolds(computeUV(v, dom, off)).folded_pixels;
  UVParams pinned_only;
  pinned_only.fold_release_passes = 0;
  const cv::Mat uv = computeUV(v, dom, pinned_only);
  const int after = checkFolds(uv).folded_pixels;
  std::printf("folded pixels: %d without repair, %d with\n", before, after);
  EXPECT_GT(before, 100);
  EXPECT_LE(after, before / 20);
  // The spine keeps its u and v = 0 within a pixel (pinned through the repair).
  for (size_t i = 0; i < v.samples.size(); ++i) {
    const Sample& t = v.samples[i];
    const cv::Vec2f q = uv.at<cv::Vec2f>(cvRound(t.x.y), cvRound(t.x.x));
    EXPECT_LE(std::abs(q[0] - v.u[i]) * v.length(), 1.0) << "sample " << i;
    EXPECT_LE(std::abs(q[1]) * 0.5 * cv::norm(t.r - t.l), 1.0) << "sample " << i;
  }
}

TEST(ComputeUV, VIncreasesFromLeftToRightAndUAlongTheSpine) {
  auto st = straightStroke();
  Vectorization v = vectorize(st.spine, st.mask);
  cv::Mat uv = computeUV(v, domainOf(st.mask, 2));
  EXPECT_LT(uv.at<cv::Vec2f>(32, 120)[1], -0.5f);  // above the spine = left
  EXPECT_GT(uv.at<cv::Vec2f>(48, 120)[1], 0.5f);
  EXPECT_LT(uv.at<cv::Vec2f>(40, 60)[0], uv.at<cv::Vec2f>(40, 180)[0]);
}

TEST(CheckFolds, FlaggedWhenTheParameterizationIsMirrored) {
  cv::Mat uv(20, 20, CV_32FC2);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) uv.at<cv::Vec2f>(y, x) = {x / 20.0f, (x < 10 ? y : 20 - y) / 10.0f - 1};
  FoldReport f = checkFolds(uv);
  EXPECT_GT(f.folded_pixels, 100);
  EXPECT_LT(f.min_jacobian, 0);
}

TEST(RasterizeStroke, CoversTheOutlineOfAStraightStrokeButTheCaps) {
  auto st = straightStroke();
  VectorizeParams vp;
  Vectorization v = vectorize(st.spine, st.mask, vp);
  cv::Mat r = rasterizeStroke(v, st.mask.size());
  const cv::Mat dom = domainOf(st.mask, vp.outline_margin);
  // Everything rasterized lies within the outline (1 px for the polygon edges).
  EXPECT_EQ(cv::countNonZero(r & ~domainOf(dom, 1)), 0);
  // The outline is covered but for the caps beyond the end ribs (half a half-width each).
  const double inter = cv::countNonZero(r & dom), uni = cv::countNonZero(r | dom);
  EXPECT_GT(inter / uni, 0.9);
}
