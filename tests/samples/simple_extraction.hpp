// The "simple extraction" the sample media promise to survive: white balance from the paper,
// then Otsu on lightness, inside the exemplar's region. Tests only.
#pragma once

#include <algorithm>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace realbrush::samples::testing {

/// CIELAB (CV_32FC3) of a photo crop (8-bit BGR), white-balanced on its paper: the 90th
/// percentile of each channel (most of a region is paper) is taken as 0.95.
inline cv::Mat whiteBalancedLab(const cv::Mat& bgr_crop) {
  cv::Mat f;
  bgr_crop.convertTo(f, CV_32FC3, 1.0 / 255);
  std::vector<cv::Mat> ch;
  cv::split(f, ch);
  for (auto& c : ch) {
    std::vector<float> v(c.begin<float>(), c.end<float>());
    auto k = v.begin() + static_cast<long>(v.size() * 9 / 10);
    std::nth_element(v.begin(), k, v.end());
    c *= 0.95f / std::max(1e-3f, *k);
  }
  cv::merge(ch, f);
  cv::min(f, 1.0f, f);
  cv::Mat lab;
  cv::cvtColor(f, lab, cv::COLOR_BGR2Lab);
  return lab;
}

/// Stroke mask (CV_8UC1 0/255) of a photo crop (8-bit BGR).
inline cv::Mat simpleStrokeMask(const cv::Mat& bgr_crop) {
  const cv::Mat lab = whiteBalancedLab(bgr_crop);
  cv::Mat L;
  cv::extractChannel(lab, L, 0);
  cv::Mat L8;
  L.convertTo(L8, CV_8U, 255.0 / 100.0);
  cv::Mat mask;
  cv::threshold(L8, mask, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
  return mask;
}

inline double iou(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 1.0;
}

}  // namespace realbrush::samples::testing
