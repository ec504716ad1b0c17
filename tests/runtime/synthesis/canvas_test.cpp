#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/runtime/canvas.hpp"

using namespace realbrush::runtime;

namespace {
// A disc-shaped stroke at `centre` with radius r.
void discStroke(int r, cv::Mat& q, cv::Mat& alpha, cv::Mat& colour) {
  q = cv::Mat::zeros(2 * r + 1, 2 * r + 1, CV_8UC1);
  cv::circle(q, {r, r}, r, cv::Scalar(255), cv::FILLED);
  alpha = cv::Mat(q.size(), CV_32F, cv::Scalar(0.7));
  colour = cv::Mat(q.size(), CV_32FC3, cv::Scalar(30, 40, 10));
}
}  // namespace

TEST(Canvas, UnpaintedCanvasIsThePaperColour) {
  TiledCanvas c({300, 200}, Rgb8(0xf4, 0xef, 0xe4));
  const cv::Mat bgr = c.toBgr();
  EXPECT_EQ(bgr.size(), cv::Size(300, 200));
  EXPECT_EQ(bgr.at<cv::Vec3b>(150, 100), cv::Vec3b(0xe4, 0xef, 0xf4));
  cv::Mat lab, cov;
  c.read({10, 10, 100, 100}, lab, cov);
  EXPECT_EQ(cv::countNonZero(cov), 0);
  EXPECT_NEAR(lab.at<cv::Vec3f>(5, 5)[0], srgbToLab(Rgb8(0xf4, 0xef, 0xe4))[0], 1e-3);
  EXPECT_EQ(c.allocatedTiles(), 0u);
}

TEST(Canvas, StrokeChangesNoPixelOutsideItsQueryMask) {
  TiledCanvas c({500, 400}, Rgb8(0xf4, 0xef, 0xe4));
  cv::Mat q, a, col;
  discStroke(40, q, a, col);
  const cv::Point origin(90, 130);
  const cv::Mat before = c.toBgr();
  c.composite(origin, q, a, col);
  const cv::Mat after = c.toBgr();
  cv::Mat qfull = cv::Mat::zeros(before.size(), CV_8UC1);
  q.copyTo(qfull(cv::Rect(origin, q.size())));
  cv::Mat diff;
  cv::absdiff(before, after, diff);
  cv::Mat changed;
  cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
  changed = changed > 0;
  EXPECT_EQ(cv::countNonZero(changed & ~qfull), 0);
  EXPECT_EQ(cv::countNonZero(changed), cv::countNonZero(q));
  EXPECT_EQ(cv::countNonZero(c.coverage()), cv::countNonZero(q));
  cv::Mat lab, cov;
  c.read(cv::Rect(origin, q.size()), lab, cov);
  const float paperL = srgbToLab(Rgb8(0xf4, 0xef, 0xe4))[0];
  EXPECT_NEAR(lab.at<cv::Vec3f>(40, 40)[0], 0.3f * paperL + 0.7f * 30.f, 1e-3);
}

TEST(Canvas, TilesTouchedAreProportionalToTheStrokeNotTheCanvas) {
  TiledCanvas big({8192, 8192}, Rgb8(255, 255, 255));
  cv::Mat q, a, col;
  discStroke(50, q, a, col);  // 101 px: at most 3x3 tiles of 64
  big.composite({4000, 4000}, q, a, col);
  EXPECT_LE(big.allocatedTiles(), 9u);
  EXPECT_EQ(big.lastTouchedTiles(), big.allocatedTiles());
  // A stroke whose box crosses tiles its Q never reaches leaves them unallocated.
  cv::Mat ring_q = cv::Mat::zeros(200, 200, CV_8UC1);
  cv::line(ring_q, {0, 0}, {199, 199}, cv::Scalar(255), 3);
  cv::Mat ra(ring_q.size(), CV_32F, cv::Scalar(1.0)), rc(ring_q.size(), CV_32FC3, cv::Scalar(0, 0, 0));
  big.composite({128, 128}, ring_q, ra, rc);
  EXPECT_LE(big.lastTouchedTiles(), 10u);  // the diagonal crosses 4 tiles plus neighbours
  EXPECT_LT(big.lastTouchedTiles(), 16u);  // never the whole 4x4 block of the box
}

TEST(Canvas, PartlyOffCanvasStrokesAreClipped) {
  TiledCanvas c({100, 100}, Rgb8(255, 255, 255));
  cv::Mat q, a, col;
  discStroke(30, q, a, col);
  c.composite({-30, 70}, q, a, col);
  EXPECT_GT(cv::countNonZero(c.coverage()), 0);
  c.composite({500, 500}, q, a, col);  // wholly outside: nothing happens
  EXPECT_EQ(c.lastTouchedTiles(), 0u);
}

TEST(Canvas, SizeBeyondTheLimitIsRefused) {
  EXPECT_THROW(TiledCanvas({16385, 10}, Rgb8(0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(TiledCanvas({0, 10}, Rgb8(0, 0, 0)), std::invalid_argument);
}

TEST(Canvas, PhotoBackgroundShowsWhereUnpainted) {
  cv::Mat photo(64, 128, CV_8UC3);
  cv::randu(photo, 0, 255);
  TiledCanvas c(photo.size(), photo);
  cv::Mat q, a, col;
  discStroke(10, q, a, col);
  c.composite({20, 20}, q, a, col);
  const cv::Mat out = c.toBgr();
  cv::Mat qfull = cv::Mat::zeros(photo.size(), CV_8UC1);
  q.copyTo(qfull(cv::Rect(20, 20, q.cols, q.rows)));
  cv::Mat same = cv::Mat::zeros(photo.size(), CV_8UC1);
  for (int y = 0; y < photo.rows; ++y)
    for (int x = 0; x < photo.cols; ++x) same.at<uchar>(y, x) = out.at<cv::Vec3b>(y, x) == photo.at<cv::Vec3b>(y, x) ? 255 : 0;
  EXPECT_EQ(cv::countNonZero(~same & ~qfull), 0);
}
