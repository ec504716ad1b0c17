// Checks shared by the interaction tests: a region's vectorization is usable.
#pragma once

#include <cmath>
#include <string>

#include <opencv2/core.hpp>

#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/interaction.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"

#include <opencv2/imgproc.hpp>

namespace realbrush::test {

using runtime::InteractionRegion;
using runtime::SynthesizedStroke;
using runtime::TiledCanvas;
using runtime::validateInteraction;

/// Lab of the whole canvas.
inline cv::Mat labOf(const TiledCanvas& c) {
  cv::Mat lab, cov;
  c.read(cv::Rect({0, 0}, c.size()), lab, cov);
  return lab;
}

/// Proper crossing of segments ab and cd.
inline bool segmentsCross(cv::Point2f a, cv::Point2f b, cv::Point2f c, cv::Point2f d, cv::Point2f& at) {
  auto cross = [](cv::Point2f u, cv::Point2f v) { return u.x * v.y - u.y * v.x; };
  const cv::Point2f r = b - a, s = d - c;
  const float den = cross(r, s);
  if (std::abs(den) < 1e-6f) return false;
  const float t = cross(c - a, s) / den, u = cross(c - a, r) / den;
  if (t <= 1e-3f || t >= 1 - 1e-3f || u <= 1e-3f || u >= 1 - 1e-3f) return false;
  at = a + r * t;
  return true;
}

/// Empty when the region's vectorization is usable: valid, inside the query stroke (the
/// ribbon its ribs span, within 1.5 px: the paint's own edge is ragged and its tips round),
/// polylines not crossing.
inline std::string checkRegion(const InteractionRegion& r, const SynthesizedStroke& s, const cv::Mat& dist_to_ribbon) {
  if (std::string why = validateInteraction(r.geometry); !why.empty()) return why;
  if (!(r.u_first <= r.u_last)) return "u range reversed";
  for (const auto& pl : r.geometry.polylines)
    for (const cv::Point2f& p : pl) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) return "non-finite polyline point";
      const cv::Point q(cvRound(p.x) - s.rect.x, cvRound(p.y) - s.rect.y);
      if (q.x < 0 || q.y < 0 || q.x >= dist_to_ribbon.cols || q.y >= dist_to_ribbon.rows)
        return "polyline point outside the stroke's rect";
      if (dist_to_ribbon.at<float>(q) > 1.5f)
        return "polyline point " + std::to_string(dist_to_ribbon.at<float>(q)) + " px outside the stroke";
    }
  if (cv::countNonZero(r.trailing & ~s.Q) > 0) return "trailing region outside Q";
  if (cv::countNonZero(r.omega & ~s.Q) > 0) return "overlap region outside Q";
  const auto& pls = r.geometry.polylines;
  for (std::size_t i = 0; i < pls.size(); ++i)
    for (std::size_t j = i + 1; j < pls.size(); ++j)
      for (std::size_t a = 0; a + 1 < pls[i].size(); ++a)
        for (std::size_t b = 0; b + 1 < pls[j].size(); ++b) {
          cv::Point2f at;
          if (!segmentsCross(pls[i][a], pls[i][a + 1], pls[j][b], pls[j][b + 1], at)) continue;
          bool near_key = false;
          for (int k = 1; k <= 7; ++k) near_key |= cv::norm(at - r.geometry.p[k]) < 2.5;
          if (!near_key) return "polylines " + std::to_string(i) + " and " + std::to_string(j) + " cross";
        }
  return {};
}

/// Distance to the stroke's ribbon (where its u,v is defined), CV_32FC1 over its rect.
inline cv::Mat distanceToRibbon(const SynthesizedStroke& s) {
  std::vector<cv::Mat> uvc;
  cv::split(s.uv, uvc);
  cv::Mat d;
  cv::distanceTransform(~(uvc[0] == uvc[0]), d, cv::DIST_L2, 3);
  return d;
}

}  // namespace realbrush::test
