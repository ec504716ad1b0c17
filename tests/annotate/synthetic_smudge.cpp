#include "synthetic_smudge.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

namespace realbrush::test {

cv::Mat smudgePair(bool filter, cv::Mat* before, cv::Mat* truth, db::Annotation& a, int k) {
  const float K = static_cast<float>(k);
  const cv::Size size(600 * k, 480 * k);
  const cv::Vec3f paper(0.88f, 0.92f, 0.94f), pigment(0.55f, 0.22f, 0.08f);  // BGR reflectance
  cv::Mat dens_before(size, CV_32F, cv::Scalar(0)), dens_after;
  for (int y = 120 * k; y < 200 * k; ++y)
    for (int x = 20 * k; x < 580 * k; ++x) dens_before.at<float>(y, x) = 1.0f;
  dens_after = dens_before.clone();
  cv::Mat foot = cv::Mat::zeros(size, CV_8UC1);
  const float cx = 300 * K, hw = 30 * K;
  for (int x = 0; x < size.width; ++x) {
    const float w = std::clamp((1 - std::abs(x + 0.5f - cx) / hw) / 0.35f, 0.0f, 1.0f);  // soft contact
    if (w <= 0) continue;
    float mass = 0;
    for (int y = 60 * k; y < 420 * k; ++y) {
      const float bg = dens_before.at<float>(y, x), pick = 0.4f * w;
      const float dep = mass * (1 - std::exp(-1.0f / (60 * K))) * w;
      const float left = bg * (1 - pick) + dep;
      mass += bg * pick - dep;
      dens_after.at<float>(y, x) = left;
      if (left > 0.08f) foot.at<uchar>(y, x) = 255;
    }
  }
  auto render = [&](const cv::Mat& d) {
    cv::Mat img(size, CV_8UC3);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        const float v = d.at<float>(y, x);
        cv::Vec3b& o = img.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) {
          const float r = filter ? paper[c] * std::pow(pigment[c] / paper[c], v)
                                 : paper[c] * (1 - 0.95f * std::min(1.0f, v)) + pigment[c] * 0.95f * std::min(1.0f, v);
          o[c] = cv::saturate_cast<uchar>(255 * r + ((x * 7 + y * 13) % 5 - 2));  // a little deterministic noise
        }
      }
    return img;
  };
  *before = render(dens_before);
  *truth = foot;
  a = db::Annotation{};
  a.region = cv::Rect(5 * k, 5 * k, size.width - 10 * k, size.height - 10 * k);
  a.spine = {{303 * K, 62 * K}, {298 * K, 150 * K}, {302 * K, 250 * K}, {299 * K, 330 * K}, {301 * K, 410 * K}};
  a.background_spine = {{30 * K, 162 * K}, {300 * K, 158 * K}, {570 * K, 161 * K}};
  a.before_alignment = std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1};  // flat images: no features to register
  return render(dens_after);
}

}  // namespace realbrush::test
