#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "realbrush/runtime/interaction.hpp"
#include "synthetic.hpp"

using namespace realbrush::runtime;
using namespace realbrush::runtime::test;

namespace {
struct Crossing {
  SyntheticStroke fg;
  Vectorization vec;
  cv::Mat uv, B;
};
/// Foreground travelling +x at y = 40; a vertical background band at x = 100..130.
Crossing crossing() {
  Crossing c;
  c.fg = straightStroke();
  c.vec = vectorize(c.fg.spine, c.fg.mask);
  cv::Mat dom;
  cv::dilate(c.fg.mask, dom, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  c.uv = computeUV(c.vec, dom);
  c.B = cv::Mat::zeros(c.fg.mask.size(), CV_8UC1);
  cv::rectangle(c.B, cv::Rect(100, 0, 31, c.B.rows), cv::Scalar(255), cv::FILLED);
  return c;
}
}  // namespace

TEST(InteractionVectorization, CrossingGivesKeyPointsInOrderAndEightPolylines) {
  Crossing c = crossing();
  const InteractionRegions r = interactionRegions(c.fg.mask, c.B, c.uv);
  EXPECT_EQ(cv::countNonZero(r.overlap), cv::countNonZero(c.fg.mask & c.B));
  // Ψ: the part of the stroke after the crossing (x > 130), not the part before it.
  EXPECT_GT(r.trailing.at<uchar>(40, 180), 0);
  EXPECT_EQ(r.trailing.at<uchar>(40, 60), 0);
  const auto g = vectorizeInteraction(r.overlap, r.trailing, c.uv);
  EXPECT_EQ(validateInteraction(g), "");
  // Upstream edge at x = 100, downstream at x = 130; left (v < 0) is up.
  EXPECT_NEAR(g.p[5].x, 100, 1.5);
  EXPECT_NEAR(g.p[6].x, 130, 1.5);
  EXPECT_NEAR(g.p[5].y, 40, 2.0);
  EXPECT_LT(g.p[1].y, g.p[2].y);
  EXPECT_LT(g.p[3].y, g.p[4].y);
  EXPECT_GT(g.p[7].x, 190);  // the far end of Ψ, near the stroke's end
  EXPECT_NEAR(g.overlap_length, 30.0 / c.vec.length(), 0.03);
  EXPECT_GT(g.trailing_length, g.overlap_length);
  cv::Mat ch1, ch2;
  c.B.convertTo(ch1, CV_32F, 1.0 / 255);
  c.fg.mask.convertTo(ch2, CV_32F, 1.0 / 255);
  const cv::Mat f = interactionFeature(ch1, ch2, r.overlap, c.vec);
  // Channel 2 (strokes around) is on at the square's centre, where Ω is.
  EXPECT_GT(f.at<float>(75, 25), 0.5f);
  EXPECT_EQ(f.size(), cv::Size(50, 100));
}

TEST(InteractionVectorization, NoOverlapIsRefused) {
  Crossing c = crossing();
  cv::Mat far = cv::Mat::zeros(c.B.size(), CV_8UC1);
  cv::rectangle(far, cv::Rect(0, 70, 20, 10), cv::Scalar(255), cv::FILLED);
  EXPECT_THROW(interactionRegions(c.fg.mask, far, c.uv), GeometryError);
}

TEST(InteractionVectorization, ValidationNamesBrokenPolylines) {
  realbrush::runtime::derived::InteractionGeometry g;
  for (int i = 1; i <= 7; ++i) g.p[i] = {float(i), 0};
  EXPECT_NE(validateInteraction(g).find("polylines"), std::string::npos);
}
