#include "synthetic_media.hpp"

#include <cmath>
#include <memory>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "index_data.hpp"

namespace realbrush::test {

using runtime::Polyline;

Polyline arc(cv::Point2f c, float radius, float a0, float a1) {
  Polyline p;
  const int n = std::max(2, static_cast<int>(std::abs(a1 - a0) * radius));
  for (int i = 0; i <= n; ++i) {
    const float a = a0 + (a1 - a0) * i / n;
    p.emplace_back(c.x + radius * std::cos(a), c.y + radius * std::sin(a));
  }
  return p;
}

Polyline line(cv::Point2f a, cv::Point2f b) {
  Polyline p;
  const int n = std::max(2, static_cast<int>(cv::norm(b - a)));
  for (int i = 0; i <= n; ++i) p.push_back(a + (b - a) * (float(i) / n));
  return p;
}

Polyline sCurve(cv::Point2f a, float length, float amplitude) {
  Polyline p;
  const int n = static_cast<int>(length);
  for (int i = 0; i <= n; ++i)
    p.emplace_back(a.x + i, a.y + amplitude * std::sin(2.f * float(CV_PI) * i / length));
  return p;
}

std::vector<float> taper(std::size_t n, float w) {
  std::vector<float> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float t = float(i) / float(std::max<std::size_t>(1, n - 1));
    out[i] = w * (0.75f + 0.25f * std::sin(float(CV_PI) * t));
  }
  return out;
}

SyntheticStroke paintSynthetic(const std::string& name, const Polyline& spine_in,
                               const std::vector<float>& width, std::uint64_t seed) {
  SyntheticStroke s;
  s.name = name;
  s.width = width;
  float wmax = 0;
  for (float w : width) wmax = std::max(wmax, w);
  const cv::Rect box = cv::boundingRect(spine_in);
  const int pad = static_cast<int>(wmax) + 20;
  const cv::Point2f shift(float(pad - box.x), float(pad - box.y));
  for (const auto& p : spine_in) s.spine.push_back(p + shift);
  const cv::Size size(box.width + 2 * pad, box.height + 2 * pad);

  // Density: discs along the spine, streaked along the stroke by seeded bristle noise.
  cv::Mat density = cv::Mat::zeros(size, CV_32F);
  for (std::size_t i = 0; i < s.spine.size(); ++i)
    cv::circle(density, cv::Point(cvRound(s.spine[i].x * 4), cvRound(s.spine[i].y * 4)),
               cvRound(width[i] * 0.5f * 4), cv::Scalar(1.0), cv::FILLED, cv::LINE_AA, 2);
  cv::GaussianBlur(density, density, cv::Size(3, 3), 0.8);
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> nd(0.f, 1.f);
  cv::Mat noise(size, CV_32F);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) noise.at<float>(y, x) = nd(rng);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  s.L.create(size, CV_32F);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const float d = std::clamp(density.at<float>(y, x), 0.f, 1.f);
      const float tex = std::clamp(0.85f + 0.5f * noise.at<float>(y, x), 0.4f, 1.f);
      s.L.at<float>(y, x) = 95.f - d * tex * 70.f + 0.5f * nd(rng);
    }
  s.paint = s.L < 87.f;
  cv::Mat dense = density > 0.08f;
  cv::dilate(dense, s.mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));

  // Exact ribs every ~4 px: the outline is the disc envelope plus the 2 px margin.
  const runtime::Polyline sp = runtime::resampleBySpacing(s.spine, 4.0);
  std::vector<double> arcs{0};
  for (std::size_t i = 1; i < s.spine.size(); ++i) arcs.push_back(arcs.back() + cv::norm(s.spine[i] - s.spine[i - 1]));
  const auto widthAt = [&](cv::Point2f p) {
    std::size_t best = 0;
    double bd = 1e30;
    for (std::size_t i = 0; i < s.spine.size(); ++i) {
      const double d = cv::norm(s.spine[i] - p);
      if (d < bd) { bd = d; best = i; }
    }
    return width[best];
  };
  double total = 0;
  for (std::size_t i = 1; i < sp.size(); ++i) total += cv::norm(sp[i] - sp[i - 1]);
  double acc = 0;
  for (std::size_t i = 0; i < sp.size(); ++i) {
    if (i > 0) acc += cv::norm(sp[i] - sp[i - 1]);
    const cv::Point2f d = sp[std::min(i + 1, sp.size() - 1)] - sp[i > 0 ? i - 1 : 0];
    const float n = std::hypot(d.x, d.y);
    const cv::Point2f left(d.y / n, -d.x / n);
    const float hw = widthAt(sp[i]) * 0.5f + 2.f;
    s.vec.samples.push_back({sp[i], sp[i] + left * hw, sp[i] - left * hw});
    s.vec.u.push_back(static_cast<float>(acc / total));
  }
  return s;
}

std::vector<SyntheticStroke> syntheticSet() {
  std::vector<SyntheticStroke> out;
  std::uint64_t seed = 1;
  const auto add = [&](const std::string& name, const Polyline& p, float w) {
    out.push_back(paintSynthetic(name, p, taper(p.size(), w), seed++));
  };
  add("line-a", line({0, 0}, {260, 0}), 22);
  add("line-b", line({0, 0}, {200, 40}), 16);
  add("line-c", line({0, 0}, {320, -30}), 28);
  add("arc-left-100", arc({0, 0}, 100, 0.f, 2.2f), 20);
  add("arc-right-100", arc({0, 0}, 100, 2.2f, 0.f), 20);
  add("arc-left-180", arc({0, 0}, 180, 0.3f, 1.9f), 24);
  add("arc-right-180", arc({0, 0}, 180, 1.9f, 0.3f), 18);
  add("arc-left-60", arc({0, 0}, 60, 0.f, 3.0f), 14);
  add("arc-right-60", arc({0, 0}, 60, 3.0f, 0.f), 16);
  add("s-curve-a", sCurve({0, 0}, 300, 30), 22);
  add("s-curve-b", sCurve({0, 0}, 240, -25), 18);
  add("line-d", line({0, 0}, {150, 10}), 24);
  return out;
}

runtime::MediumIndex indexOf(const std::vector<SyntheticStroke>& strokes, const std::string& medium) {
  auto d = std::make_shared<runtime::detail::IndexData>();
  d->medium = medium;
  std::int64_t id = 1;
  for (const SyntheticStroke& s : strokes)
    d->exemplars.push_back(runtime::detail::prepareFromImages(id++, s.name, s.vec, s.L, s.mask, d->params));
  return runtime::MediumIndex::fromData(d);
}

}  // namespace realbrush::test
