#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mba.hpp"

using namespace realbrush::runtime::mba;

TEST(Mba, ApproximatesAPlaneFromDenseScatteredData) {
  std::vector<ScatteredPoint> pts;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> d(0, 50);
  for (int i = 0; i < 3000; ++i) {
    float x = d(rng), y = d(rng);
    pts.push_back({x, y, 0.3f * x - 0.1f * y + 2});
  }
  Params p;
  p.levels = 4;
  Surface s = approximate(pts, {0, 0, 50, 50}, p);
  for (float x = 5; x < 45; x += 7)
    for (float y = 5; y < 45; y += 7) EXPECT_NEAR(s(x, y), 0.3f * x - 0.1f * y + 2, 0.02f * 15);
}

TEST(Mba, RefinementLeavesTheSurfaceUnchanged) {
  Surface s({0, 0}, 10.0f, 3, 2);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> d(-1, 1);
  for (int j = -1; j <= 3; ++j)
    for (int i = -1; i <= 4; ++i) s.phi(i, j) = d(rng);
  Surface r = s.refined();
  EXPECT_EQ(r.m(), 6);
  EXPECT_EQ(r.n(), 4);
  for (float x = 0; x < 30; x += 1.7f)
    for (float y = 0; y < 20; y += 1.3f) EXPECT_NEAR(r(x, y), s(x, y), 1e-5f) << x << "," << y;
}

TEST(Mba, MoreLevelsFitScatteredDataCloser) {
  std::vector<ScatteredPoint> pts;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> d(0, 64);
  for (int i = 0; i < 300; ++i) {
    float x = d(rng), y = d(rng);
    pts.push_back({x, y, std::sin(x / 6.0f) * std::cos(y / 9.0f)});
  }
  auto maxErr = [&](int levels) {
    Params p;
    p.levels = levels;
    p.max_fine_cell = 1000;
    Surface s = approximate(pts, {0, 0, 64, 64}, p);
    float e = 0;
    for (const auto& q : pts) e = std::max(e, std::abs(s(q.x, q.y) - q.z));
    return e;
  };
  const float e2 = maxErr(2), e8 = maxErr(8);
  EXPECT_LT(e8, e2);
  EXPECT_LT(e8, 0.02f);
}
