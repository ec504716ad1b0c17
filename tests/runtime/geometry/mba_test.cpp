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

TEST(Mba, CroppedSurfaceKeepsItsValuesOverTheKeptCells) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> d(-1, 1);
  Surface s({10, 20}, 4.0f, 8, 8);
  for (int j = -1; j <= 9; ++j)
    for (int i = -1; i <= 9; ++i) s.phi(i, j) = d(rng);
  const Surface c = s.cropped(8, 3);
  EXPECT_EQ(c.m(), 8);
  EXPECT_EQ(c.n(), 3);
  for (float x = 10; x < 42; x += 0.9f)
    for (float y = 20; y < 32; y += 0.7f) EXPECT_EQ(c(x, y), s(x, y)) << x << "," << y;
}

TEST(Mba, ALongThinDomainGetsALatticeOnlyOverItself) {
  // 2000 x 100 px: the coarsest cell spans 2000 px both ways; refined square, the finest
  // lattice would be ~1024 x 1024 cells, of which 95% lie off the domain.
  std::vector<ScatteredPoint> pts;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> dx(0, 2000), dy(0, 100);
  for (int i = 0; i < 4000; ++i) {
    const float x = dx(rng), y = dy(rng);
    pts.push_back({x, y, std::sin(x / 50.0f) + y / 100.0f});
  }
  Params p;
  p.levels = 3;
  p.max_fine_cell = 2.0f;
  const Surface s = approximate(pts, {0, 0, 2000, 100}, p);
  EXPECT_LE(s.cell(), 2.0f);
  EXPECT_GE(s.n() * s.cell(), 100.0f) << "the lattice covers the domain";
  EXPECT_LE(s.n() * s.cell(), 100.0f + 4 + 2 * s.cell()) << "and not the square around it";
  float e = 0;
  for (const auto& q : pts) e = std::max(e, std::abs(s(q.x, q.y) - q.z));
  EXPECT_LT(e, 0.05f);
}

TEST(Mba, ChannelsFittedTogetherEqualEachFittedAlone) {
  std::vector<ScatteredPoint> a, b;
  std::vector<cv::Point2f> at;
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> dx(0, 300), dy(0, 40);
  for (int i = 0; i < 2000; ++i) {
    const float x = dx(rng), y = dy(rng);
    at.push_back({x, y});
    a.push_back({x, y, x / 300.0f});
    b.push_back({x, y, std::cos(y / 7.0f)});
  }
  std::vector<std::vector<float>> z(2);
  for (int i = 0; i < 2000; ++i) {
    z[0].push_back(a[i].z);
    z[1].push_back(b[i].z);
  }
  Params p;
  const cv::Rect2f dom(0, 0, 300, 40);
  const std::vector<Surface> both = approximate(at, z, dom, p);
  ASSERT_EQ(both.size(), 2u);
  const Surface sa = approximate(a, dom, p), sb = approximate(b, dom, p);
  for (float x = 0; x < 300; x += 3.1f)
    for (float y = 0; y < 40; y += 1.7f) {
      EXPECT_EQ(both[0](x, y), sa(x, y));
      EXPECT_EQ(both[1](x, y), sb(x, y));
    }
  z[1].pop_back();
  EXPECT_THROW(approximate(at, z, dom, p), std::invalid_argument) << "a channel of the wrong size";
}
