// The smear and smudge studies' naive smudge (eval/interaction_study.hpp): an image editor's
// smudge tool drags paint along the path, and touches nothing off it.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/eval/interaction_study.hpp"

using namespace realbrush;

namespace {

// A vertical bar of paint (x 90..110) on paper, and a drag across it from x 60 to x 200 at y 100.
cv::Mat bar() {
  cv::Mat a = cv::Mat::zeros(200, 260, CV_32F);
  a(cv::Rect(90, 20, 20, 160)).setTo(0.9f);
  return a;
}

runtime::Polyline drag() {
  runtime::Polyline p;
  for (float x = 60; x <= 200; x += 5) p.emplace_back(x, 100.f);
  return p;
}

}  // namespace

TEST(EvalSmudgeTool, DragsPaintDownstreamAndLeavesTheRestAlone) {
  const cv::Mat a = bar();
  const std::vector<float> widths(drag().size(), 30.f);
  const cv::Mat s = eval::smudgeToolDrag(a, drag(), widths);
  ASSERT_EQ(s.size(), a.size());
  // Downstream of the bar, on the path: paint that was not there.
  const double after = cv::mean(s(cv::Rect(115, 95, 30, 10)))[0];
  EXPECT_GT(after, 0.1) << "no paint dragged beyond the bar";
  EXPECT_LT(cv::mean(a(cv::Rect(115, 95, 30, 10)))[0], 1e-6);
  // Upstream of the bar: the brush carried paper, nothing to lay down.
  EXPECT_LT(cv::mean(s(cv::Rect(62, 95, 20, 10)))[0], 0.02);
  // The bar where the brush crossed it lost paint (paper was laid into it), and far from the
  // path (more than the brush's radius) nothing changed.
  EXPECT_LT(cv::mean(s(cv::Rect(92, 96, 8, 8)))[0], 0.85);
  cv::Mat far = cv::Mat::ones(a.size(), CV_8U);
  far(cv::Rect(0, 100 - 18, a.cols, 36)).setTo(0);
  double diff = 0;
  cv::minMaxLoc(cv::abs(s - a), nullptr, &diff, nullptr, nullptr, far);
  EXPECT_LT(diff, 1e-6);
}

TEST(EvalSmudgeTool, RefusesAWrongImageAndKeepsAShortPath) {
  EXPECT_THROW(eval::smudgeToolDrag(cv::Mat::zeros(10, 10, CV_8U), drag(), {}), std::invalid_argument);
  const cv::Mat a = bar();
  const cv::Mat s = eval::smudgeToolDrag(a, {cv::Point2f(100, 100)}, {20.f});
  EXPECT_EQ(cv::countNonZero(s != a), 0);
}
