// Spine suggested from a mask alone (batch work, the studio's first guess).
#include <algorithm>
#include <optional>
#include <cmath>
#include <deque>

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include "internal.hpp"

namespace realbrush::annotate {

namespace {

/// BFS over 8-connected skeleton pixels from `from`; returns the farthest pixel and fills
/// parents (index y*cols+x, -1 for none).
cv::Point farthest(const cv::Mat& skel, cv::Point from, std::vector<int>& parent) {
  parent.assign(static_cast<size_t>(skel.total()), -2);
  std::vector<float> dist(static_cast<size_t>(skel.total()), 0.0f);
  std::deque<cv::Point> q{from};
  parent[from.y * skel.cols + from.x] = -1;
  cv::Point best = from;
  float bestd = 0;
  // Dijkstra-like relaxation with a FIFO is enough on a thin skeleton (few cycles).
  while (!q.empty()) {
    const cv::Point p = q.front();
    q.pop_front();
    const float d0 = dist[p.y * skel.cols + p.x];
    if (d0 > bestd) { bestd = d0; best = p; }
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        const cv::Point n(p.x + dx, p.y + dy);
        if (n.x < 0 || n.y < 0 || n.x >= skel.cols || n.y >= skel.rows || !skel.at<uchar>(n)) continue;
        const size_t idx = static_cast<size_t>(n.y) * skel.cols + n.x;
        const float nd = d0 + ((dx && dy) ? 1.4142f : 1.0f);
        if (parent[idx] == -2 || nd < dist[idx] - 1e-3f) {
          parent[idx] = p.y * skel.cols + p.x;
          dist[idx] = nd;
          q.push_back(n);
        }
      }
  }
  return best;
}

float marchInside(const cv::Mat& mask, cv::Point2f p, cv::Point2f d) {
  float t = 0;
  while (true) {
    const cv::Point2f q = p + (t + 0.5f) * d;
    const int x = cvRound(q.x), y = cvRound(q.y);
    if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows || !mask.at<uchar>(y, x)) return t;
    t += 0.5f;
  }
}

}  // namespace

runtime::Polyline suggestSpine(const cv::Mat& mask_in, std::optional<cv::Point2f> start_hint) {
  if (mask_in.empty() || cv::countNonZero(mask_in) == 0) throw ExtractError("cannot suggest a spine: mask is empty");
  cv::Mat mask = detail::toMask8(mask_in);
  // Smooth the outline first: every bump of a ragged edge would grow a skeleton spur.
  // Close the gaps between dry-brush lanes first, then smooth the outline.
  cv::Mat soft;
  cv::morphologyEx(mask, soft, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
  cv::GaussianBlur(soft, soft, cv::Size(0, 0), 2.0);
  soft = soft > 127;
  if (cv::countNonZero(soft) == 0) soft = mask;
  // Largest component only.
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(soft, labels, stats, cents, 8, CV_32S);
  int best = 1;
  for (int i = 2; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
  soft = labels == best;
  cv::Mat skel;
  cv::ximgproc::thinning(soft, skel, cv::ximgproc::THINNING_ZHANGSUEN);
  std::vector<cv::Point> pts;
  cv::findNonZero(skel, pts);
  if (pts.empty()) throw ExtractError("cannot suggest a spine: mask has no skeleton");
  std::vector<int> parent;
  const cv::Point a = farthest(skel, pts.front(), parent);
  const cv::Point b = farthest(skel, a, parent);
  runtime::Polyline path;
  for (int idx = b.y * skel.cols + b.x; idx >= 0; idx = parent[idx])
    path.emplace_back(static_cast<float>(idx % skel.cols), static_cast<float>(idx / skel.cols));
  if (path.size() < 2) {
    const cv::Point2f c(static_cast<float>(cents.at<double>(best, 0)), static_cast<float>(cents.at<double>(best, 1)));
    path = {c - cv::Point2f(1, 0), c + cv::Point2f(1, 0)};
  }

  // The skeleton forks into the corners of a blunt tip: cut each end back by the stroke's
  // half width there, then run straight on along the tangent to the tip.
  cv::Mat dist;
  cv::distanceTransform(soft, dist, cv::DIST_L2, 3);
  const double len = runtime::polylineLength(path);
  auto halfWidthAt = [&](cv::Point2f p) {
    const int x = std::clamp(cvRound(p.x), 0, dist.cols - 1), y = std::clamp(cvRound(p.y), 0, dist.rows - 1);
    return dist.at<float>(y, x);
  };
  runtime::Polyline dense = runtime::resampleBySpacing(path, 1.0);
  const cv::Point2f skel_front = dense.front(), skel_back = dense.back();
  auto cutFront = [&](runtime::Polyline& p) {
    // Half width a little inside the end, where the fork has not started.
    const size_t probe = std::min(p.size() - 1, static_cast<size_t>(p.size() / 10));
    const float hw = halfWidthAt(p[probe]);
    size_t k = 0;
    double acc = 0;
    while (k + 2 < p.size() && acc < hw && acc < 0.2 * len) { acc += cv::norm(p[k + 1] - p[k]); ++k; }
    p.erase(p.begin(), p.begin() + static_cast<long>(k));
  };
  cutFront(dense);
  std::reverse(dense.begin(), dense.end());
  cutFront(dense);
  std::reverse(dense.begin(), dense.end());
  dense = runtime::smoothPolyline(runtime::resampleBySpacing(dense, 3.0), 6);
  // An end of the polyline: its point e, the point f three samples in, the unit tangent d
  // out of the end; none for a polyline too short or degenerate there.
  struct End {
    cv::Point2f e, f, d;
  };
  auto endOf = [](const runtime::Polyline& p, bool at_front) -> std::optional<End> {
    if (p.size() < 3) return std::nullopt;
    const size_t k = std::min<size_t>(3, p.size() - 1);
    End x{at_front ? p.front() : p.back(), at_front ? p[k] : p[p.size() - 1 - k], {}};
    const cv::Point2f d = x.e - x.f;
    const double dn = cv::norm(d);
    if (dn < 1e-6) return std::nullopt;
    x.d = d * static_cast<float>(1.0 / dn);
    return x;
  };
  // Extend along the end tangents, stopping half a half-width short of the tip (as vectorize).
  auto extend = [&](runtime::Polyline& p, bool at_front) {
    const auto end = endOf(p, at_front);
    if (!end) return;
    const cv::Point2f e = end->e, d = end->d;
    const float t = marchInside(soft, e, d) - 0.5f * halfWidthAt(e);
    if (t > 1.0f) {
      if (at_front) p.insert(p.begin(), e + t * d);
      else p.push_back(e + t * d);
    }
  };
  extend(dense, true);
  extend(dense, false);
  // A pointed tip that bends away from the end tangent: the tangent leaves the mask early,
  // while the skeleton ran on into the point. Go on to the skeleton's end when it lies well
  // beyond (the corners of a blunt tip lie beside the end, not beyond it).
  auto reach = [&](runtime::Polyline& p, bool at_front, cv::Point2f skel_end) {
    const auto end = endOf(p, at_front);
    if (!end) return;
    const cv::Point2f e = end->e, f = end->f, d = end->d;
    const cv::Point2f off = skel_end - e;
    const float along = off.dot(d), across = std::abs(off.x * d.y - off.y * d.x);
    if (along > std::max(4.0f, 0.5f * halfWidthAt(f)) && across < along) {
      if (at_front) p.insert(p.begin(), skel_end);
      else p.push_back(skel_end);
    }
  };
  const size_t before = dense.size();
  reach(dense, true, skel_front);
  reach(dense, false, skel_back);
  if (dense.size() != before) dense = runtime::smoothPolyline(runtime::resampleBySpacing(dense, 3.0), 3);

  // Direction: from the end nearer the hint, else from the end nearer the top-left.
  const cv::Point2f s = dense.front(), e = dense.back();
  const bool flip = start_hint ? cv::norm(e - *start_hint) < cv::norm(s - *start_hint) : (e.x + e.y) < (s.x + s.y);
  if (flip) std::reverse(dense.begin(), dense.end());
  return dense;
}

}  // namespace realbrush::annotate
