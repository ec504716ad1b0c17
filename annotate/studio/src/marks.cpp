#include "realbrush/studio/marks.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"

namespace realbrush::studio {

bool Marks::operator==(const Marks& o) const {
  return region == o.region && spine == o.spine && background_spine == o.background_spine &&
         mask_threshold == o.mask_threshold;
}

Marks marksOf(const db::Annotation& a) {
  return Marks{a.region, a.spine, a.background_spine, a.mask_threshold};
}

db::Annotation withMarks(db::Annotation a, const Marks& m) {
  a.region = m.region;
  a.spine = m.spine;
  a.background_spine = m.background_spine;
  a.mask_threshold = m.mask_threshold;
  return a;
}

cv::Mat smoothedLightness(const cv::Mat& photo, const cv::Rect& area) {
  const cv::Mat L = annotate::lightnessOf(annotate::flatField(photo, area));
  cv::Mat Ls;
  cv::GaussianBlur(L, Ls, cv::Size(0, 0), 0.8);
  return Ls;
}

double autoThreshold(const cv::Mat& lightness) {
  if (lightness.empty()) return 50;
  cv::Mat L8, bin;
  lightness.convertTo(L8, CV_8U, 2.55);
  const int t = static_cast<int>(cv::threshold(L8, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU));
  int hist[256] = {0};
  for (int y = 0; y < L8.rows; ++y) {
    const uchar* r = L8.ptr<uchar>(y);
    for (int x = 0; x < L8.cols; ++x) ++hist[r[x]];
  }
  auto median = [&](int lo, int hi) {
    long total = 0, acc = 0;
    for (int i = lo; i <= hi; ++i) total += hist[i];
    for (int i = lo; i <= hi; ++i) {
      acc += hist[i];
      if (2 * acc >= total) return i / 2.55;
    }
    return (lo + hi) / 2 / 2.55;
  };
  const double stroke = median(0, t), paper = median(std::min(255, t + 1), 255);
  return paper - annotate::ExtractParams{}.mask_contrast_fraction * (paper - stroke);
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
