#include "synthetic_interaction.hpp"

#include <cmath>
#include <memory>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "interaction_data.hpp"
#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/interaction.hpp"

namespace realbrush::test {

namespace {

runtime::detail::InteractionExemplar makeExemplar(const std::string& name, bool smudge, int band_x, int band_w) {
  using namespace realbrush::runtime;
  const cv::Size size(420, 200);
  cv::Mat F = cv::Mat::zeros(size, CV_8UC1), B = cv::Mat::zeros(size, CV_8UC1);
  cv::line(F, {40, 100}, {380, 100}, cv::Scalar(255), 40, cv::LINE_8);
  cv::rectangle(B, cv::Rect(band_x, 10, band_w, 180), cv::Scalar(255), cv::FILLED);
  Polyline spine;
  for (int x = 40; x <= 380; x += 2) spine.emplace_back(float(x), 100.f);
  const Vectorization vec = vectorize(spine, F);
  cv::Mat domain;
  cv::dilate(F, domain, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  const cv::Mat uv = computeUV(vec, domain);
  const InteractionRegions ir = interactionRegions(F, B, uv);
  const derived::InteractionGeometry g = vectorizeInteraction(ir.overlap, ir.trailing, uv);
  // Operator: background paint picked up in Ω, carried along Ψ and running out, in streaks
  // along the foreground (rows: bristles).
  cv::Mat op = cv::Mat::zeros(size, CV_32FC1);
  const float x1 = float(band_x + band_w);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      if (!F.at<uchar>(y, x)) continue;
      const float streak = 0.55f + 0.45f * std::sin(0.9f * float(y));
      if (ir.overlap.at<uchar>(y, x)) op.at<float>(y, x) = 0.8f * streak;
      else if (x > x1) op.at<float>(y, x) = 0.8f * streak * std::exp(-(float(x) - x1) / 60.f);
    }
  cv::Mat att;
  if (smudge) {
    cv::Mat pi;
    cv::Mat(ir.overlap | ir.trailing).convertTo(pi, CV_32F, 1.0 / 255);
    cv::GaussianBlur(pi, att, cv::Size(0, 0), 4.0);
  }
  cv::Mat ch1, ch2;
  B.convertTo(ch1, CV_32F, 1.0 / 255);
  cv::Mat(F | B).convertTo(ch2, CV_32F, 1.0 / 255);
  const cv::Mat feature = interactionFeature(ch1, ch2, ir.overlap, vec);
  return detail::prepareInteraction(smudge ? 2 : 1, name, smudge, vec, uv, ir.overlap, op, att, feature, g);
}

}  // namespace

runtime::InteractionIndex syntheticInteractions(const std::string& medium) {
  auto d = std::make_shared<runtime::detail::InteractionData>();
  d->medium = medium;
  d->exemplars.push_back(makeExemplar("synthetic-smear-narrow", false, 150, 30));
  d->exemplars.push_back(makeExemplar("synthetic-smear-wide", false, 130, 80));
  d->exemplars.push_back(makeExemplar("synthetic-smudge", true, 150, 40));
  return runtime::InteractionIndex::fromData(std::move(d));
}

}  // namespace realbrush::test
