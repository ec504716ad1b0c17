#include <gtest/gtest.h>

#include "realbrush/runtime/geometry.hpp"

using namespace realbrush::runtime;

TEST(Polyline, LengthSumsSegments) {
  EXPECT_DOUBLE_EQ(polylineLength({{0, 0}, {3, 4}, {3, 10}}), 11.0);
  EXPECT_DOUBLE_EQ(polylineLength({{1, 1}}), 0.0);
}

TEST(Polyline, SmoothingKeepsEndsAndFlattensAZigZag) {
  Polyline p;
  for (int i = 0; i <= 20; ++i) p.push_back({float(i), i % 2 ? 1.0f : -1.0f});
  Polyline s = smoothPolyline(p, 10);
  ASSERT_EQ(s.size(), p.size());
  EXPECT_EQ(s.front(), p.front());
  EXPECT_EQ(s.back(), p.back());
  for (size_t i = 5; i + 5 < s.size(); ++i) EXPECT_LT(std::abs(s[i].y), 0.1f) << i;
}

TEST(Polyline, ResampleCountGivesEvenSpacing) {
  Polyline p = {{0, 0}, {10, 0}, {10, 10}};
  Polyline r = resampleCount(p, 5);
  ASSERT_EQ(r.size(), 5u);
  EXPECT_NEAR(r[2].x, 10, 1e-4);
  EXPECT_NEAR(r[2].y, 0, 1e-4);
  EXPECT_NEAR(r[1].x, 5, 1e-4);
  EXPECT_NEAR(r[3].y, 5, 1e-4);
  EXPECT_THROW(resampleCount(p, 1), GeometryError);
}

TEST(Polyline, ResampleBySpacingKeepsEnds) {
  Polyline p = {{0, 0}, {100, 0}};
  Polyline r = resampleBySpacing(p, 4);
  EXPECT_EQ(r.size(), 26u);
  EXPECT_EQ(r.back(), p.back());
  EXPECT_NEAR(cv::norm(r[1] - r[0]), 4.0, 1e-4);
}

TEST(Polyline, SelfIntersectionDetected) {
  EXPECT_FALSE(selfIntersects({{0, 0}, {10, 0}, {10, 10}, {0, 10}}));
  EXPECT_TRUE(selfIntersects({{0, 0}, {10, 0}, {10, 10}, {5, -5}}));
}
