#include <gtest/gtest.h>

#include "realbrush/runtime/script.hpp"

using namespace realbrush::runtime;

TEST(SvgPath, AbsoluteLinesGiveTheirVertices) {
  const auto p = parseSvgPath("M 10 20 L 30 20 L 30,50");
  ASSERT_EQ(p.size(), 1u);
  ASSERT_EQ(p[0].size(), 3u);
  EXPECT_EQ(p[0][2], cv::Point2f(30, 50));
}

TEST(SvgPath, RelativeAndHorizontalVerticalCommands) {
  const auto p = parseSvgPath("m10 10 l5 0 h10 v-4 H0 V0");
  ASSERT_EQ(p[0].size(), 6u);
  EXPECT_EQ(p[0][1], cv::Point2f(15, 10));
  EXPECT_EQ(p[0][2], cv::Point2f(25, 10));
  EXPECT_EQ(p[0][3], cv::Point2f(25, 6));
  EXPECT_EQ(p[0][4], cv::Point2f(0, 6));
  EXPECT_EQ(p[0][5], cv::Point2f(0, 0));
}

TEST(SvgPath, ImplicitLinetoAfterMoveto) {
  const auto p = parseSvgPath("M0 0 10 0 10 10");
  ASSERT_EQ(p[0].size(), 3u);
  EXPECT_EQ(p[0][2], cv::Point2f(10, 10));
  const auto r = parseSvgPath("m1 1 2 0 0 2");
  EXPECT_EQ(r[0][2], cv::Point2f(3, 3));
}

TEST(SvgPath, CubicEndsAtItsEndPointAndPassesTheMidpoint) {
  const auto p = parseSvgPath("M0 0 C 0 100 100 100 100 0", 1.0);
  ASSERT_GT(p[0].size(), 50u);
  EXPECT_EQ(p[0].back(), cv::Point2f(100, 0));
  // B(1/2) = (P0 + 3P1 + 3P2 + P3) / 8 = (50, 75); it is a vertex when n is even.
  bool found = false;
  for (const auto& q : p[0]) found |= cv::norm(q - cv::Point2f(50, 75)) < 0.6;
  EXPECT_TRUE(found);
  for (std::size_t i = 1; i < p[0].size(); ++i) EXPECT_LE(cv::norm(p[0][i] - p[0][i - 1]), 1.01);
}

TEST(SvgPath, SmoothCubicReflectsTheControlPoint) {
  const auto a = parseSvgPath("M0 0 C 10 10 20 10 30 0 S 50 -10 60 0");
  const auto b = parseSvgPath("M0 0 C 10 10 20 10 30 0 C 40 -10 50 -10 60 0");
  ASSERT_EQ(a[0].size(), b[0].size());
  for (std::size_t i = 0; i < a[0].size(); ++i) EXPECT_LT(cv::norm(a[0][i] - b[0][i]), 1e-3);
}

TEST(SvgPath, QuadraticAndRelativeQuadratic) {
  const auto p = parseSvgPath("M0 0 Q 50 100 100 0 t 100 0");
  EXPECT_EQ(p[0].back(), cv::Point2f(200, 0));
  bool below = false;
  for (const auto& q : p[0]) below |= q.y < -40;  // the reflected control bends the other way
  EXPECT_TRUE(below);
}

TEST(SvgPath, CloseReturnsToTheSubpathStartAndSubpathsSplit) {
  const auto p = parseSvgPath("M0 0 L 10 0 L 10 10 Z M 50 50 l 5 5");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].back(), cv::Point2f(0, 0));
  EXPECT_EQ(p[1][0], cv::Point2f(50, 50));
  EXPECT_EQ(p[1][1], cv::Point2f(55, 55));
}

TEST(SvgPath, BadDataIsRefusedWithTheCause) {
  EXPECT_THROW(parseSvgPath("L 10 10"), ScriptError);            // no moveto
  EXPECT_THROW(parseSvgPath("10 10"), ScriptError);
  EXPECT_THROW(parseSvgPath("M 0 0 A 5 5 0 0 1 10 10"), ScriptError);
  EXPECT_THROW(parseSvgPath("M 0 0 L 10"), ScriptError);
  EXPECT_THROW(parseSvgPath("M 0 0 X 1 1"), ScriptError);
  EXPECT_THROW(parseSvgPath("M 0 0 L 1 1 Z 5 5"), ScriptError);
  EXPECT_THROW(parseSvgPath("M 0 0 L nan 5"), ScriptError);
  try {
    parseSvgPath("M 0 0 A 5 5 0 0 1 10 10");
  } catch (const ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("arc"), std::string::npos);
  }
  EXPECT_TRUE(parseSvgPath("").empty());
}
