#include "realbrush/studio/marks.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"

namespace realbrush::studio {

cv::Mat& Marks::maskOf(MaskLayer l) {
  switch (l) {
    case MaskLayer::Shape: return mask;
    case MaskLayer::Foreground: return foreground_mask;
    case MaskLayer::Background: return background_mask;
    case MaskLayer::Attenuation: return attenuation_mask;
  }
  return mask;
}

const cv::Mat& Marks::maskOf(MaskLayer l) const { return const_cast<Marks*>(this)->maskOf(l); }

bool sameMask(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || b.empty()) return a.empty() == b.empty();
  if (a.data == b.data && a.size() == b.size() && a.step == b.step) return true;
  if (a.size() != b.size() || a.type() != b.type()) return false;
  cv::Mat d = a != b;
  return cv::countNonZero(d.reshape(1)) == 0;
}

bool Marks::operator==(const Marks& o) const {
  return region == o.region && spine == o.spine && background_spine == o.background_spine &&
         mask_threshold == o.mask_threshold && sameMask(mask, o.mask) &&
         sameMask(foreground_mask, o.foreground_mask) && sameMask(background_mask, o.background_mask) &&
         sameMask(attenuation_mask, o.attenuation_mask) && before_alignment == o.before_alignment &&
         footprint_density == o.footprint_density;
}

namespace {
/// Annotation masks may come as 0/1 or 16-bit from other tools; the studio edits 8-bit.
cv::Mat as8(const cv::Mat& m, bool grey) {
  if (m.empty()) return {};
  cv::Mat c = m.channels() == 1 ? m : cv::Mat();
  if (c.empty()) cv::extractChannel(m, c, 0);
  if (c.depth() == CV_16U) c.convertTo(c, CV_8U, 1.0 / 257.0);
  else if (c.depth() != CV_8U) c.convertTo(c, CV_8U);
  if (!grey) c = c != 0;
  return c;
}
}  // namespace

Marks marksOf(const db::Annotation& a) {
  Marks m{a.region, a.spine, a.background_spine, a.mask_threshold, as8(a.mask, false),
          as8(a.foreground_mask, false), as8(a.background_mask, false), as8(a.attenuation_mask, true),
          a.before_alignment, a.footprint_density};
  return m;
}

db::Annotation withMarks(db::Annotation a, const Marks& m) {
  a.region = m.region;
  a.spine = m.spine;
  a.background_spine = m.background_spine;
  a.mask_threshold = m.mask_threshold;
  a.mask = m.mask;
  a.foreground_mask = m.foreground_mask;
  a.background_mask = m.background_mask;
  a.attenuation_mask = m.attenuation_mask;
  a.before_alignment = m.before_alignment;
  a.footprint_density = m.footprint_density;
  return a;
}

cv::Mat refitMask(const cv::Mat& m, const cv::Rect& from, const cv::Rect& to) {
  if (m.empty() || to.empty()) return {};
  cv::Mat out = cv::Mat::zeros(to.size(), m.type());
  const cv::Rect both = from & to;
  if (!both.empty()) m(both - from.tl()).copyTo(out(both - to.tl()));
  return out;
}

void paintSegment(cv::Mat& m, cv::Point2f a, cv::Point2f b, float radius, uchar value) {
  CV_Assert(m.type() == CV_8UC1);
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x, b.x) - radius - 1)));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y, b.y) - radius - 1)));
  const int x1 = std::min(m.cols - 1, static_cast<int>(std::ceil(std::max(a.x, b.x) + radius + 1)));
  const int y1 = std::min(m.rows - 1, static_cast<int>(std::ceil(std::max(a.y, b.y) + radius + 1)));
  const cv::Point2f d = b - a;
  const float len2 = d.dot(d), r2 = radius * radius;
  for (int y = y0; y <= y1; ++y) {
    uchar* row = m.ptr<uchar>(y);
    for (int x = x0; x <= x1; ++x) {
      const cv::Point2f c(x + 0.5f, y + 0.5f);
      const float t = len2 > 0 ? std::clamp((c - a).dot(d) / len2, 0.0f, 1.0f) : 0.0f;
      const cv::Point2f e = c - (a + t * d);
      if (e.dot(e) <= r2) row[x] = value;
    }
  }
}

std::array<double, 9> translationHomography(cv::Point2f d) { return {1, 0, d.x, 0, 1, d.y, 0, 0, 1}; }

cv::Point2f translationOf(const std::array<double, 9>& h) {
  const double w = std::abs(h[8]) > 1e-12 ? h[8] : 1.0;
  return {static_cast<float>(h[2] / w), static_cast<float>(h[5] / w)};
}

cv::Mat smoothedLightness(const cv::Mat& photo, const cv::Rect& area, double* auto_threshold) {
  const cv::Mat L = annotate::lightnessOf(annotate::flatField(photo, area));
  // As extraction does: the automatic threshold from the unsmoothed lightness, the mask
  // from the smoothed one.
  if (auto_threshold) *auto_threshold = L.empty() ? 50 : annotate::autoMaskThreshold(L);
  cv::Mat Ls;
  cv::GaussianBlur(L, Ls, cv::Size(0, 0), 0.8);
  return Ls;
}

cv::Mat thresholdMask(const cv::Mat& lightness, double threshold) {
  cv::Mat m = lightness < threshold;
  return m;
}

cv::Mat strokeUnder(const cv::Mat& mask, const runtime::Polyline& spine) {
  if (mask.empty()) return {};
  cv::Mat m;
  cv::morphologyEx(mask, m, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(m, labels, stats, cents, 8, CV_32S);
  if (n <= 1) return cv::Mat::zeros(mask.size(), CV_8UC1);
  std::vector<int> votes(n, 0);
  const auto dense = spine.size() >= 2 ? runtime::resampleBySpacing(spine, 2.0) : spine;
  for (const auto& q : dense) {
    const int x = cvRound(q.x), y = cvRound(q.y);
    if (x >= 0 && y >= 0 && x < m.cols && y < m.rows) ++votes[labels.at<int>(y, x)];
  }
  int best = 1;
  for (int i = 2; i < n; ++i)
    if (votes[i] > votes[best] ||
        (votes[i] == votes[best] && stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)))
      best = i;
  cv::Mat out = labels == best;
  return out;
}

int nearestPoint(const runtime::Polyline& line, cv::Point2f p, double max_dist) {
  int best = -1;
  double bd = max_dist;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const double d = std::hypot(line[i].x - p.x, line[i].y - p.y);
    if (d <= bd) {
      bd = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

}  // namespace realbrush::studio
