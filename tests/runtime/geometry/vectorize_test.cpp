#include <gtest/gtest.h>

#include "internal.hpp"
#include "realbrush/runtime/geometry.hpp"
#include "synthetic.hpp"

using namespace realbrush::runtime;
using namespace realbrush::runtime::test;

namespace {
void expectNoCrossingRibs(const Vectorization& v) {
  const auto& s = v.samples;
  for (size_t i = 0; i < s.size(); ++i)
    for (size_t j = i + 1; j < s.size() && j < i + 8; ++j) {
      EXPECT_FALSE(segmentsCross(s[i].x, s[i].l, s[j].x, s[j].l)) << "left ribs " << i << "," << j;
      EXPECT_FALSE(segmentsCross(s[i].x, s[i].r, s[j].x, s[j].r)) << "right ribs " << i << "," << j;
    }
}
}  // namespace

TEST(Vectorize, StraightStrokeRibsReachTheOutline) {
  auto st = straightStroke();
  VectorizeParams p;
  Vectorization v = vectorize(roughen(st.spine, 40, 2.0f), st.mask, p);
  ASSERT_GE(v.samples.size(), 30u);
  ASSERT_LE(v.samples.size(), 100u);
  EXPECT_FLOAT_EQ(v.u.front(), 0.0f);
  EXPECT_FLOAT_EQ(v.u.back(), 1.0f);
  // Spine extended into the rounded caps, stopping half a half-width short of each tip.
  EXPECT_NEAR(v.length(), 180 + (12 + p.outline_margin), 4.0);
  const auto w = v.widths();
  for (size_t i = 5; i + 5 < v.samples.size(); ++i) {
    EXPECT_NEAR(w[i], 24 + 2 * p.outline_margin, 2.0) << i;
    // Travelling +x, left is up (smaller y).
    EXPECT_LT(v.samples[i].l.y, v.samples[i].x.y);
    EXPECT_GT(v.samples[i].r.y, v.samples[i].x.y);
  }
  expectNoCrossingRibs(v);
}

TEST(Vectorize, CurvedAndTightStrokesHaveNonCrossingRibs) {
  for (const auto& st : {curvedStroke(), taperedStroke(), tightCurveStroke()}) {
    Vectorization v = vectorize(roughen(st.spine, 25, 1.5f), st.mask);
    ASSERT_GE(v.samples.size(), 30u);
    expectNoCrossingRibs(v);
    for (const auto& s : v.samples) {
      EXPECT_GT(st.mask.at<uchar>(cvRound(s.x.y), cvRound(s.x.x)), 0);
    }
  }
}

TEST(Vectorize, RibLengthsOnARaggedOutlineChangeNoFasterThanTheSlopeLimit) {
  const SyntheticStroke st = raggedFootprint();
  auto steepest = [&](const VectorizeParams& p) {
    const Vectorization v = vectorize(st.spine, st.mask, p);
    expectNoCrossingRibs(v);
    double worst = 0;
    for (size_t i = 1; i < v.samples.size(); ++i) {
      const auto& a = v.samples[i - 1];
      const auto& b = v.samples[i];
      const double ds = cv::norm(b.x - a.x);
      worst = std::max({worst, std::abs(cv::norm(b.l - b.x) - cv::norm(a.l - a.x)) / ds,
                        std::abs(cv::norm(b.r - b.x) - cv::norm(a.r - a.x)) / ds});
    }
    return worst;
  };
  VectorizeParams p;
  EXPECT_LE(steepest(p), p.max_rib_slope + 0.05);
  p.max_rib_slope = 0;  // off: the spikes cast ribs far out
  EXPECT_GT(steepest(p), 3.0);
}

TEST(Vectorize, SpineOutsideMaskIsRefused) {
  auto st = straightStroke();
  Polyline off = {{40, 10}, {200, 10}};  // 30 px above a 12 px half-width stroke
  try {
    vectorize(off, st.mask);
    FAIL() << "expected GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos) << e.what();
  }
  Polyline leaves = {{40, 40}, {120, 40}, {130, 5}, {200, 5}};
  EXPECT_THROW(vectorize(leaves, st.mask), GeometryError);
}

TEST(Vectorize, SelfIntersectingSpineIsRefused) {
  cv::Mat mask = cv::Mat::zeros(200, 200, CV_8UC1);
  cv::rectangle(mask, cv::Rect(20, 20, 160, 160), cv::Scalar(255), cv::FILLED);
  Polyline loop = {{40, 40}, {160, 40}, {160, 160}, {100, 160}, {100, 20 + 5}};
  loop.push_back({100, 30});
  Polyline cross = {{40, 100}, {160, 100}, {160, 160}, {100, 160}, {100, 30}};
  try {
    vectorize(cross, mask);
    FAIL() << "expected GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("intersects itself"), std::string::npos) << e.what();
  }
}

TEST(Vectorize, TooShortStrokeIsRefused) {
  cv::Mat mask = cv::Mat::zeros(40, 40, CV_8UC1);
  cv::circle(mask, {20, 20}, 3, cv::Scalar(255), cv::FILLED);
  EXPECT_THROW(vectorize({{19, 20}, {21, 20}}, mask), GeometryError);
  EXPECT_THROW(vectorize({{19, 20}, {21, 20}}, cv::Mat::zeros(40, 40, CV_8UC1)), GeometryError);
}

TEST(VectorizeFromWidths, RibsFollowNormalsAndAreShortenedOnTightCurves) {
  Polyline spine;
  for (int i = 0; i <= 40; ++i) spine.push_back({float(10 + 5 * i), 50});
  Vectorization v = vectorizeFromWidths(spine, std::vector<float>(spine.size(), 8.0f));
  ASSERT_EQ(v.samples.size(), spine.size());
  EXPECT_NEAR(v.samples[10].l.y, 42, 1e-4);
  EXPECT_NEAR(v.samples[10].r.y, 58, 1e-4);
  // A small circle of radius 10 with half width 15: inner ribs would meet past the centre.
  Polyline circle;
  for (int i = 0; i <= 30; ++i) {
    const double a = M_PI * i / 30;
    circle.push_back({float(100 + 10 * std::cos(a)), float(100 + 10 * std::sin(a))});
  }
  Vectorization c = vectorizeFromWidths(circle, std::vector<float>(circle.size(), 15.0f));
  expectNoCrossingRibs(c);
  EXPECT_THROW(vectorizeFromWidths(spine, {1.0f}), GeometryError);
}
