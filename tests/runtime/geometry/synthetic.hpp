// Tiny synthetic strokes with known geometry for the geometry tests.
#pragma once

#include <cmath>
#include <functional>

#include <opencv2/imgproc.hpp>

#include "realbrush/runtime/geometry.hpp"

namespace realbrush::runtime::test {

struct SyntheticStroke {
  Polyline spine;           ///< dense true spine
  std::vector<float> half;  ///< half width per spine point
  cv::Mat mask;
};

/// Draws a stroke of discs along a parametric spine c(t), t in [0,1], half width w(t).
inline SyntheticStroke makeStroke(cv::Size size, const std::function<cv::Point2f(double)>& c,
                                  const std::function<float(double)>& w, int n = 400) {
  SyntheticStroke s;
  s.mask = cv::Mat::zeros(size, CV_8UC1);
  for (int i = 0; i < n; ++i) {
    const double t = double(i) / (n - 1);
    s.spine.push_back(c(t));
    s.half.push_back(w(t));
    cv::circle(s.mask, cv::Point(cvRound(c(t).x * 16), cvRound(c(t).y * 16)), cvRound(w(t) * 16),
               cv::Scalar(255), cv::FILLED, cv::LINE_8, 4);
  }
  return s;
}

inline SyntheticStroke straightStroke() {
  return makeStroke({240, 80}, [](double t) { return cv::Point2f(30 + 180 * t, 40); },
                    [](double) { return 12.0f; });
}
inline SyntheticStroke curvedStroke() {
  return makeStroke({260, 200}, [](double t) {
    const double a = M_PI * (0.1 + 0.8 * t);
    return cv::Point2f(130 - 100 * std::cos(a), 170 - 120 * std::sin(a));
  }, [](double) { return 10.0f; });
}
inline SyntheticStroke taperedStroke() {
  return makeStroke({260, 100}, [](double t) { return cv::Point2f(30 + 200 * t, 50 + 10 * std::sin(3 * t)); },
                    [](double t) { return float(3 + 16 * std::sin(M_PI * t)); });
}
/// A hairpin: radius of curvature only a little larger than the half width.
inline SyntheticStroke tightCurveStroke() {
  return makeStroke({230, 200}, [](double t) {
    if (t < 0.35) return cv::Point2f(float(70 + 260 * (0.35 - t)), 70.0f);
    if (t > 0.65) return cv::Point2f(float(70 + 260 * (t - 0.65)), 130.0f);
    const double a = M_PI * (t - 0.35) / 0.3;  // half circle of radius 30 at (70, 100)
    return cv::Point2f(float(70 - 30 * std::sin(a)), float(100 - 30 * std::cos(a)));
  }, [](double) { return 14.0f; });
}

/// A smudge-like footprint: a band with a seeded ragged upper edge (spikes up to 40 px on a
/// 25 px band) and a blob past its right end; `spine` runs 6 px above the band's lower edge.
inline SyntheticStroke raggedFootprint(unsigned seed = 5) {
  SyntheticStroke s;
  s.mask = cv::Mat::zeros(160, 330, CV_8UC1);
  cv::rectangle(s.mask, cv::Point(30, 95), cv::Point(270, 120), cv::Scalar(255), cv::FILLED);
  cv::RNG rng(seed);
  for (int x = 34; x < 266; x += 7) {
    const int h = rng.uniform(0, 4) == 0 ? rng.uniform(25, 40) : rng.uniform(0, 10);
    cv::rectangle(s.mask, cv::Point(x, 95 - h), cv::Point(x + rng.uniform(3, 7), 95), cv::Scalar(255), cv::FILLED);
  }
  cv::circle(s.mask, cv::Point(292, 100), 22, cv::Scalar(255), cv::FILLED);
  for (int x = 40; x <= 262; x += 2) s.spine.emplace_back(float(x), 114.0f);
  return s;
}

/// A rough user spine: every k-th true point with a seeded zig-zag of amplitude a.
inline Polyline roughen(const Polyline& p, int k, float a) {
  Polyline r;
  for (size_t i = 0; i < p.size(); i += k) {
    const float s = ((i / k) % 2 ? 1.0f : -1.0f) * a;
    r.push_back(p[i] + cv::Point2f(s * 0.5f, s));
  }
  r.push_back(p.back());
  return r;
}

inline cv::Vec2f bilinear(const cv::Mat& uv, cv::Point2f p) {
  const int x = int(std::floor(p.x)), y = int(std::floor(p.y));
  const float fx = p.x - x, fy = p.y - y;
  cv::Vec2f acc(0, 0);
  float wsum = 0;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= uv.cols || yy >= uv.rows) continue;
      const cv::Vec2f v = uv.at<cv::Vec2f>(yy, xx);
      if (!std::isfinite(v[0])) continue;
      const float w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
      acc += w * v;
      wsum += w;
    }
  return wsum > 0 ? acc / wsum : cv::Vec2f(NAN, NAN);
}

}  // namespace realbrush::runtime::test
