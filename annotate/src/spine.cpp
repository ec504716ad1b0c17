// Spine suggested from a mask alone (batch work, the studio's first guess).
#include <algorithm>
#include <optional>
#include <cmath>
#include <deque>
#include <functional>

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

namespace {

/// The stroke as a solid body: dry-brush lanes bridged, holes filled, hairs off the split
/// end trimmed; the largest piece. `width` is its width estimate (px).
cv::Mat filledBody(const cv::Mat& mask, double* width) {
  auto largest = [](const cv::Mat& m) {
    cv::Mat labels, stats, cents;
    const int n = cv::connectedComponentsWithStats(m, labels, stats, cents, 8, CV_32S);
    if (n <= 1) return m.clone();
    int best = 1;
    for (int i = 2; i < n; ++i)
      if (stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
    return cv::Mat(labels == best);
  };
  auto disc = [](int d) { d = std::max(3, d | 1); return cv::getStructuringElement(cv::MORPH_ELLIPSE, {d, d}); };
  // First a small closing gives the width; then gaps up to a quarter of it are bridged.
  cv::Mat body;
  cv::morphologyEx(mask, body, cv::MORPH_CLOSE, disc(9), {-1, -1}, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  body = detail::filledHoles(largest(body | mask));
  cv::Mat dist;
  cv::distanceTransform(body, dist, cv::DIST_L2, 3);
  double maxd = 0;
  cv::minMaxLoc(dist, nullptr, &maxd);
  const double w0 = std::max(4.0, 2 * maxd);
  cv::Mat closed;
  cv::morphologyEx(mask, closed, cv::MORPH_CLOSE, disc(cvRound(0.3 * w0)), {-1, -1}, 1, cv::BORDER_CONSTANT,
                   cv::Scalar(0));
  closed = detail::filledHoles(largest(closed | mask));
  // Hairs and specks off the split end: an opening about a fifth of the width.
  cv::Mat opened;
  cv::morphologyEx(closed, opened, cv::MORPH_OPEN, disc(cvRound(0.2 * w0)));
  if (cv::countNonZero(opened) > 0.5 * cv::countNonZero(closed)) closed = largest(opened);
  cv::Mat soft;
  cv::GaussianBlur(closed, soft, cv::Size(0, 0), std::max(1.0, 0.04 * w0));
  soft = soft > 127;
  if (cv::countNonZero(soft) > 0) closed = largest(soft);
  cv::distanceTransform(closed, dist, cv::DIST_L2, 3);
  cv::minMaxLoc(dist, nullptr, &maxd);
  if (width) *width = std::max(4.0, 2 * maxd);
  return closed;
}

/// Nearest point of a polyline to p: arc length t along it and squared distance.
struct Projection {
  double t = 0, d2 = 0;
};
Projection project(const runtime::Polyline& c, const std::vector<double>& acc, cv::Point2f p) {
  Projection best{0, 1e300};
  for (size_t i = 0; i + 1 < c.size(); ++i) {
    const cv::Point2f a = c[i], ab = c[i + 1] - c[i];
    const double l2 = ab.dot(ab);
    double s = l2 > 0 ? (p - a).dot(ab) / l2 : 0;
    s = std::clamp(s, 0.0, 1.0);
    const cv::Point2f q = a + static_cast<float>(s) * ab;
    const double d2 = (p - q).dot(p - q);
    if (d2 < best.d2) best = {acc[i] + s * std::sqrt(l2), d2};
  }
  return best;
}

std::vector<double> arcLengths(const runtime::Polyline& c) {
  std::vector<double> acc(c.size(), 0);
  for (size_t i = 1; i < c.size(); ++i) acc[i] = acc[i - 1] + cv::norm(c[i] - c[i - 1]);
  return acc;
}

/// Puts one end of a spine running down a solid body where a user clicks it: the midpoint of
/// the two corners where the stroke's long edges stop. The curve's last half width is not
/// trusted (a principal curve's end bends into a corner of a blunt end or shrinks back) and
/// is cut off. Each side's long edge is the line through its edge points (across the curve)
/// over the next half width in; the stroke's axis runs between the two lines. Marching on
/// along that axis, a side's edge stops where its edge point leaves its line inwards by
/// kCorner of the width for good (not a notch: a tenth of the width further on it is still
/// off). On a square end the corners are its edge's ends; on a slanted one the end lies
/// mid-slant; a round tip ends about half its radius past its centre; a taper where the body
/// is kTaper as wide as where the march began (the skeleton's reach, below, follows a long
/// pointed tip on).
void placeEnd(runtime::Polyline& c, const cv::Mat& body, double width, bool at_front) {
  constexpr double kCorner = 0.1, kTaper = 0.5;
  if (c.size() < 3 || width <= 0) return;
  runtime::Polyline q = runtime::resampleBySpacing(c, 1.0);
  if (at_front) std::reverse(q.begin(), q.end());
  if (q.size() < 10) return;
  // Keep at least the middle 40% of the curve.
  const size_t cut0 = static_cast<size_t>(std::min(0.5 * width, 0.3 * static_cast<double>(q.size())));
  q.resize(q.size() - cut0);
  const size_t n_ref = static_cast<size_t>(std::clamp(0.5 * width, 3.0, 0.3 * static_cast<double>(q.size())));
  if (q.size() < n_ref + 2) return;
  // Edge points across the curve over its last n_ref points.
  std::vector<cv::Point2f> left, right;
  for (size_t i = q.size() - n_ref; i < q.size(); ++i) {
    cv::Point2f d = q[std::min(i + 2, q.size() - 1)] - q[i - 2];
    const double dn = cv::norm(d);
    if (dn < 1e-6) continue;
    d *= static_cast<float>(1.0 / dn);
    const cv::Point2f n(-d.y, d.x);
    left.push_back(q[i] + marchInside(body, q[i], n) * n);
    right.push_back(q[i] - marchInside(body, q[i], -n) * n);
  }
  if (left.size() < 3) return;
  cv::Point2f tend = q.back() - q[q.size() - n_ref];
  if (cv::norm(tend) < 1e-6) return;
  struct Line {
    cv::Point2f m, u;
  };
  auto fit = [&](std::vector<cv::Point2f>& pts) {
    cv::Mat data(static_cast<int>(pts.size()), 2, CV_32F, pts.data());
    cv::PCA pca(data, cv::Mat(), cv::PCA::DATA_AS_ROW);
    Line l{{pca.mean.at<float>(0), pca.mean.at<float>(1)}, {pca.eigenvectors.at<float>(0, 0), pca.eigenvectors.at<float>(0, 1)}};
    if (l.u.dot(tend) < 0) l.u = -l.u;
    return l;
  };
  const Line lL = fit(left), lR = fit(right);
  cv::Point2f u = lL.u + lR.u;
  if (cv::norm(u) < 1e-6) return;
  u *= static_cast<float>(1.0 / cv::norm(u));
  const cv::Point2f nrm(-u.y, u.x);
  // The axis starts level with the last trusted point, midway between the side lines.
  auto onLine = [&](const Line& l, cv::Point2f p) {  // where the line meets the normal through p
    const float den = l.u.dot(u);
    return l.m + ((p - l.m).dot(u) / (std::abs(den) > 1e-3f ? den : 1.0f)) * l.u;
  };
  const cv::Point2f c0 = 0.5f * (onLine(lL, q.back()) + onLine(lR, q.back()));
  const float tol = static_cast<float>(std::max(2.0, kCorner * width));
  const float hold = static_cast<float>(std::max(2.0, 0.1 * width));
  struct Station {
    cv::Point2f l, r;
    float off_l, off_r;
  };
  std::vector<Station> st;
  auto off = [&](const Line& l, cv::Point2f e, cv::Point2f p) {  // e's distance from l towards p
    const cv::Point2f ln(-l.u.y, l.u.x);
    const float pe = (e - l.m).dot(ln), pp = (p - l.m).dot(ln);
    return pp > 0 ? pe : -pe;
  };
  for (float t = 0; t < 4 * width; t += 1) {
    const cv::Point2f p = c0 + t * u;
    const int x = cvRound(p.x), y = cvRound(p.y);
    if (x < 0 || y < 0 || x >= body.cols || y >= body.rows || !body.at<uchar>(y, x)) break;
    Station s;
    s.l = p + marchInside(body, p, nrm) * nrm;
    s.r = p - marchInside(body, p, -nrm) * nrm;
    s.off_l = off(lL, s.l, p);
    s.off_r = off(lR, s.r, p);
    // A taper or a tongue of bristle tips: where the body is under half as wide as where the
    // march began, it has ended (a long pointed tip is followed by the skeleton, below).
    if (!st.empty() && cv::norm(s.l - s.r) < kTaper * cv::norm(st.front().l - st.front().r)) break;
    st.push_back(s);
  }
  if (st.empty()) return;
  auto corner = [&](bool is_left) {
    for (size_t i = 0; i < st.size(); ++i) {
      bool off_for_good = true;
      for (size_t j = i; j < st.size() && static_cast<float>(j - i) <= hold; ++j)
        if ((is_left ? st[j].off_l : st[j].off_r) <= tol) { off_for_good = false; break; }
      if (off_for_good) {
        const size_t k = i > 0 ? i - 1 : 0;
        return is_left ? st[k].l : st[k].r;
      }
    }
    return is_left ? st.back().l : st.back().r;
  };
  const cv::Point2f e = 0.5f * (corner(true) + corner(false));
  // The curve up to level with c0, then straight on to e.
  while (q.size() > 2 && (q.back() - c0).dot(u) > 0) q.pop_back();
  runtime::Polyline out = q;
  out.push_back(e);
  if (at_front) std::reverse(out.begin(), out.end());
  c = runtime::resampleBySpacing(out, 3.0);
}

/// Whether two points of the curve more than two widths apart along it lie within kFold of a
/// width of each other: a spine that turns back on itself inside a stroke that wide.
bool foldsBack(const runtime::Polyline& c, double width) {
  constexpr double kFold = 0.7;
  if (c.size() < 2 || width <= 0) return false;
  const double step = std::max(1.0, width / 4);
  const runtime::Polyline q = runtime::resampleBySpacing(c, step);
  const size_t gap = static_cast<size_t>(std::ceil(2 * width / step));
  for (size_t i = 0; i < q.size(); ++i)
    for (size_t j = i + gap; j < q.size(); ++j)
      if (cv::norm(q[i] - q[j]) < kFold * width) return true;
  return false;
}

// An end of a polyline: its point e, the point f three samples in, the unit tangent d out of
// the end; none for a polyline too short or degenerate there.
struct CurveEnd {
  cv::Point2f e, f, d;
};
std::optional<CurveEnd> curveEnd(const runtime::Polyline& p, bool at_front) {
  if (p.size() < 3) return std::nullopt;
  const size_t k = std::min<size_t>(3, p.size() - 1);
  CurveEnd x{at_front ? p.front() : p.back(), at_front ? p[k] : p[p.size() - 1 - k], {}};
  const cv::Point2f d = x.e - x.f;
  const double dn = cv::norm(d);
  if (dn < 1e-6) return std::nullopt;
  x.d = d * static_cast<float>(1.0 / dn);
  return x;
}

/// Principal curve (Hastie & Stuetzle): each vertex moves to the kernel-weighted mean of the
/// body's pixels that project near it, repeatedly. Returns the curve and the mean squared
/// distance of the pixels to it.
/// Each end of the curve run on along its tangent to the body's edge. The kernel means pull a
/// principal curve's ends in at every pass (the pixels beyond an end are averaged with those
/// inside it); on a stroke about as wide as long the curve shrinks to a point without this.
void reachBodyEdge(runtime::Polyline& c, const cv::Mat& body) {
  for (const bool at_front : {true, false}) {
    const auto end = curveEnd(c, at_front);
    if (!end) continue;
    const cv::Point2f e = end->e, d = end->d;
    const float t = marchInside(body, e, d);
    if (t > 1.0f) {
      if (at_front) c.insert(c.begin(), e + t * d);
      else c.push_back(e + t * d);
    }
  }
}

runtime::Polyline principalCurve(runtime::Polyline c, const std::vector<cv::Point2f>& pts, double bandwidth,
                                 const cv::Mat& body, bool reach_edges, double* residual) {
  double res = 0;
  for (int it = 0; it < 14; ++it) {
    const double len = runtime::polylineLength(c);
    if (len < 2) break;
    const double step = std::max(1.5, std::min(bandwidth / 2, len / 60));
    c = runtime::resampleBySpacing(c, step);
    const auto acc = arcLengths(c);
    const int bins = static_cast<int>(c.size());
    std::vector<double> sx(bins, 0), sy(bins, 0), n(bins, 0);
    res = 0;
    for (const auto& p : pts) {
      const Projection pr = project(c, acc, p);
      res += pr.d2;
      const int b = std::clamp(static_cast<int>(std::lround(pr.t / len * (bins - 1))), 0, bins - 1);
      sx[b] += p.x;
      sy[b] += p.y;
      n[b] += 1;
    }
    res /= std::max<size_t>(1, pts.size());
    // Gaussian kernel over the bins (sigma = bandwidth along the arc).
    const double sig = std::max(0.5, bandwidth / (len / std::max(1, bins - 1)));
    const int rad = static_cast<int>(std::ceil(2.5 * sig));
    runtime::Polyline next;
    for (int b = 0; b < bins; ++b) {
      double wx = 0, wy = 0, wn = 0;
      for (int k = std::max(0, b - rad); k <= std::min(bins - 1, b + rad); ++k) {
        const double w = std::exp(-0.5 * (k - b) * (k - b) / (sig * sig));
        wx += w * sx[k];
        wy += w * sy[k];
        wn += w * n[k];
      }
      if (wn > 1e-9) next.emplace_back(static_cast<float>(wx / wn), static_cast<float>(wy / wn));
    }
    if (next.size() < 2) break;
    c = runtime::smoothPolyline(next, 2);
    if (reach_edges) reachBodyEdge(c, body);
  }
  if (residual) *residual = res;
  return c;
}

/// The skeleton's longest path (pixel chain) of a solid mask.
runtime::Polyline skeletonPath(const cv::Mat& solid) {
  cv::Mat skel;
  cv::ximgproc::thinning(solid, skel, cv::ximgproc::THINNING_ZHANGSUEN);
  std::vector<cv::Point> pts;
  cv::findNonZero(skel, pts);
  if (pts.empty()) return {};
  std::vector<int> parent;
  const cv::Point a = farthest(skel, pts.front(), parent);
  const cv::Point b = farthest(skel, a, parent);
  runtime::Polyline path;
  for (int idx = b.y * skel.cols + b.x; idx >= 0; idx = parent[idx])
    path.emplace_back(static_cast<float>(idx % skel.cols), static_cast<float>(idx / skel.cols));
  return path;
}

/// Hausdorff distance of two polylines (their points 1 px apart).
double polylineHausdorff(const runtime::Polyline& a, const runtime::Polyline& b) {
  const auto da = runtime::resampleBySpacing(a, 1.0), db = runtime::resampleBySpacing(b, 1.0);
  auto directed = [](const runtime::Polyline& x, const runtime::Polyline& y) {
    const auto acc = arcLengths(y);
    double worst = 0;
    for (const auto& p : x) worst = std::max(worst, project(y, acc, p).d2);
    return std::sqrt(worst);
  };
  return std::max(directed(da, db), directed(db, da));
}

/// Share of the body's pixels near one end (arc length within `span` of it) that the raw
/// mask covers: a dry, split end leaves paper between its bristle lanes.
double endCoverage(const runtime::Polyline& c, const cv::Mat& body, const cv::Mat& raw, bool front, double span) {
  const auto acc = arcLengths(c);
  const double len = acc.back();
  double in = 0, all = 0;
  // A grid of at most ~20000 of the body's pixels is enough.
  const int step = std::max(1, static_cast<int>(std::sqrt(cv::countNonZero(body) / 20000.0)) + 1);
  for (int y = 0; y < body.rows; y += step) {
    const uchar* b = body.ptr<uchar>(y);
    const uchar* r = raw.ptr<uchar>(y);
    for (int x = 0; x < body.cols; x += step) {
      if (!b[x]) continue;
      const double t = project(c, acc, cv::Point2f(static_cast<float>(x), static_cast<float>(y))).t;
      if (front ? t > span : t < len - span) continue;
      all += 1;
      if (r[x]) in += 1;
    }
  }
  return all > 0 ? in / all : 0;
}

}  // namespace

namespace {
/// The skeleton-based suggestion (kept for long, narrow strokes, where it is within 3% of the
/// sample media's true spines): the longest path of the smoothed mask's skeleton, forked ends
/// trimmed and run on along their tangents. Starts at the end nearer start_hint or the top-left.
runtime::Polyline skeletonSpine(const cv::Mat& mask_in, std::optional<cv::Point2f> start_hint) {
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
  // Extend along the end tangents, stopping half a half-width short of the tip (as vectorize).
  auto extend = [&](runtime::Polyline& p, bool at_front) {
    const auto end = curveEnd(p, at_front);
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
    const auto end = curveEnd(p, at_front);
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


/// The skeleton suggestion of the full-resolution mask, in the frame suggestAtScale works in.
using SkeletonAtScale = std::function<runtime::Polyline()>;
SpineSuggestion suggestAtScale(const cv::Mat& mask, std::optional<cv::Point2f> start_hint, const SkeletonAtScale& skeleton);
}  // namespace

SpineSuggestion suggestSpineFor(const cv::Mat& mask_in, std::optional<cv::Point2f> start_hint) {
  if (mask_in.empty() || cv::countNonZero(mask_in) == 0) throw ExtractError("cannot suggest a spine: mask is empty");
  const cv::Mat mask = detail::toMask8(mask_in);
  // The shape of the body is all that counts: a big mask is fitted at most 480 px across
  // (the curve's cost grows with its pixels and its kernels with the width).
  const cv::Rect bb = cv::boundingRect(mask);
  const double f = std::min(1.0, 480.0 / std::max(bb.width, bb.height));
  // The skeleton's path is found on the mask at full resolution (a long, narrow stroke needs
  // every pixel of it: downscaled, its tips move by more than 3% of its length).
  auto fullSkeleton = [&] { return skeletonSpine(mask, std::nullopt); };
  if (f >= 0.999) return suggestAtScale(mask, start_hint, fullSkeleton);
  const cv::Rect pad = cv::Rect(bb.x - 4, bb.y - 4, bb.width + 8, bb.height + 8) & cv::Rect(0, 0, mask.cols, mask.rows);
  cv::Mat small;
  cv::resize(mask(pad), small, cv::Size(), f, f, cv::INTER_AREA);
  small = small > 127;
  if (cv::countNonZero(small) == 0) return suggestAtScale(mask, start_hint, fullSkeleton);
  std::optional<cv::Point2f> hint;
  if (start_hint) hint = (*start_hint - cv::Point2f(pad.tl())) * static_cast<float>(f);
  runtime::Polyline full_sk;
  SpineSuggestion s = suggestAtScale(small, hint, [&] {
    full_sk = skeletonSpine(mask, std::nullopt);
    runtime::Polyline sk = full_sk;
    for (auto& q : sk) q = (q - cv::Point2f(pad.tl())) * static_cast<float>(f);
    return sk;
  });
  if (!s.principal_curve && full_sk.size() >= 2) {
    // The skeleton's own points, turned the way the suggestion runs.
    const cv::Point2f front = s.spine.front() * static_cast<float>(1.0 / f) + cv::Point2f(pad.tl());
    if (cv::norm(full_sk.back() - front) < cv::norm(full_sk.front() - front)) std::reverse(full_sk.begin(), full_sk.end());
    s.spine = full_sk;
  } else {
    for (auto& q : s.spine) q = q * static_cast<float>(1.0 / f) + cv::Point2f(pad.tl());
    s.spine = runtime::resampleBySpacing(s.spine, 3.0);
  }
  s.width /= f;
  return s;
}

namespace {
SpineSuggestion suggestAtScale(const cv::Mat& mask, std::optional<cv::Point2f> start_hint, const SkeletonAtScale& skeleton) {
  double width = 0;
  const cv::Mat body = filledBody(mask, &width);
  std::vector<cv::Point> px;
  cv::findNonZero(body, px);
  if (px.empty()) throw ExtractError("cannot suggest a spine: mask has no body");
  // The body's pixels (at most ~20000, evenly thinned) are what the curve is fitted to.
  std::vector<cv::Point2f> pts;
  const size_t stride = std::max<size_t>(1, px.size() / 20000);
  for (size_t i = 0; i < px.size(); i += stride) pts.emplace_back(px[i]);

  // Two starts: the principal axis (a wide, short, straight stroke; its skeleton runs corner
  // to corner) and the skeleton's longest path (a curved stroke). The curve nearer to all
  // the body's pixels wins.
  cv::Mat data(static_cast<int>(pts.size()), 2, CV_32F, pts.data());
  cv::PCA pca(data, cv::Mat(), cv::PCA::DATA_AS_ROW);
  const cv::Point2f mean(pca.mean.at<float>(0), pca.mean.at<float>(1));
  const cv::Point2f axis(pca.eigenvectors.at<float>(0, 0), pca.eigenvectors.at<float>(0, 1));
  float lo = 0, hi = 0;
  for (const auto& p : pts) {
    const float t = (p - mean).dot(axis);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  const double bandwidth = std::max(2.0, 0.35 * width);
  std::vector<runtime::Polyline> starts;
  if (hi - lo > 2) starts.push_back({mean + lo * axis, mean + hi * axis});
  runtime::Polyline sk = skeletonPath(body);
  if (sk.size() >= 2 && runtime::polylineLength(sk) > 4) starts.push_back(runtime::smoothPolyline(runtime::resampleBySpacing(sk, 2.0), 4));
  if (starts.empty()) {
    const cv::Point2f c = mean;
    starts.push_back({c - cv::Point2f(1, 0), c + cv::Point2f(1, 0)});
  }
  // The axis's curve is kept unless the skeleton's is much nearer (a curved stroke): on a
  // blob about as wide as long a curve that bends back on itself is always a little nearer.
  runtime::Polyline best;
  double best_res = 1e300;
  bool best_reached = false;
  constexpr double kCollapsed = 0.3;  // of the body's extent along its principal axis
  for (size_t i = 0; i < starts.size(); ++i) {
    double res = 0;
    runtime::Polyline c = principalCurve(starts[i], pts, bandwidth, body, false, &res);
    // The kernel means pull the curve's ends in at every pass; on a stroke about as wide as
    // long (a bandwidth a third of the length) they meet. Such a curve is fitted again with
    // its ends run on to the body's edge after every pass, and its ends placed anew (placeEnd).
    bool reached = false;
    if (runtime::polylineLength(c) < kCollapsed * (hi - lo)) {
      c = principalCurve(starts[i], pts, bandwidth, body, true, &res);
      reached = true;
    }
    if (i > 0) res *= 2.0;
    // A curve that turns back on itself (two of its points far apart along it lie closer than
    // kFold of the width: its ribs would overlap) followed a split dry half out and back.
    if (i > 0 && foldsBack(c, width)) continue;
    if (c.size() >= 2 && res < best_res) {
      best_res = res;
      best = std::move(c);
      best_reached = reached;
    }
  }
  if (best.size() < 2) throw ExtractError("cannot suggest a spine: no curve through the mask");
  // Down the middle: each point to the midpoint of the body's chord along its normal.
  for (int pass = 0; pass < 5; ++pass) {
    best = runtime::resampleBySpacing(best, std::max(2.0, 0.1 * width));
    if (best.size() < 3) break;
    runtime::Polyline mid = best;
    for (size_t i = 0; i < best.size(); ++i) {
      cv::Point2f d = best[std::min(i + 1, best.size() - 1)] - best[i > 0 ? i - 1 : 0];
      const double dn = cv::norm(d);
      if (dn < 1e-6) continue;
      d *= static_cast<float>(1.0 / dn);
      const cv::Point2f nrm(-d.y, d.x);
      const float a = marchInside(body, best[i], nrm), b = marchInside(body, best[i], -nrm);
      if (a + b < 1) continue;
      mid[i] = best[i] + 0.5f * (a - b) * nrm;
    }
    best = runtime::smoothPolyline(mid, 4);
  }
  if (!best_reached) {
  // Run each end on along its tangent while the body across it is at least kEndChord as wide
  // as at the end: a blunt, slanted end stops near the middle of its edge, not in its far
  // corner; a round tip stops short of its point (0.87 of its radius past the centre).
  constexpr float kEndChord = 0.5f;
  best = runtime::resampleBySpacing(best, 3.0);
  auto extend = [&](bool at_front) {
    const auto end = curveEnd(best, at_front);
    if (!end) return;
    const cv::Point2f e = end->e, d = end->d;
    const cv::Point2f nrm(-d.y, d.x);
    auto chord = [&](cv::Point2f q) { return marchInside(body, q, nrm) + marchInside(body, q, -nrm); };
    const float w0 = chord(e);
    float t = 0;
    while (true) {
      const cv::Point2f q = e + (t + 1.0f) * d;
      const int x = cvRound(q.x), y = cvRound(q.y);
      if (x < 0 || y < 0 || x >= body.cols || y >= body.rows || !body.at<uchar>(y, x)) break;
      if (chord(q) < kEndChord * w0) break;
      t += 1.0f;
    }
    if (t > 1.0f) {
      if (at_front) best.insert(best.begin(), e + t * d);
      else best.push_back(e + t * d);
    }
  };
  extend(true);
  extend(false);
  } else {
    // A curve run on to the body's edge at both ends: each end where a user clicks it, the
    // middle of the end edge between the two corners where the long edges stop.
    best = runtime::resampleBySpacing(best, 3.0);
    placeEnd(best, body, width, true);
    placeEnd(best, body, width, false);
  }
  best = runtime::resampleBySpacing(best, 3.0);
  // A pointed tip: the chord falls below half before the point, where the body's skeleton runs
  // on into it. Go on to the skeleton's end where it lies well beyond the curve's end and
  // nearly straight ahead (a blunt end's skeleton forks into its corners, beside the end).
  if (sk.size() >= 2 && best.size() >= 3) {
    cv::Mat bdist;
    cv::distanceTransform(body, bdist, cv::DIST_L2, 3);
    auto reach = [&](bool at_front) {
      const auto end = curveEnd(best, at_front);
      if (!end) return;
      const cv::Point2f e = end->e, f = end->f, d = end->d;
      const cv::Point2f tip = cv::norm(sk.front() - e) < cv::norm(sk.back() - e) ? sk.front() : sk.back();
      const cv::Point2f off = tip - e;
      const float along = off.dot(d), across = std::abs(off.x * d.y - off.y * d.x);
      const int fx = std::clamp(cvRound(f.x), 0, bdist.cols - 1), fy = std::clamp(cvRound(f.y), 0, bdist.rows - 1);
      if (along > std::max(4.0f, 0.5f * bdist.at<float>(fy, fx)) && across < 0.5f * along) {
        if (at_front) best.insert(best.begin(), tip);
        else best.push_back(tip);
      }
    };
    const size_t before = best.size();
    reach(true);
    reach(false);
    if (best.size() != before) best = runtime::smoothPolyline(runtime::resampleBySpacing(best, 3.0), 3);
  }

  // A long, narrow stroke (width under kWideStroke of its length): the skeleton's path
  // follows it well (the sample media hold it within 3%); the principal curve is for the
  // wide, short ones, whose skeleton runs corner to corner.
  bool principal = true;
  // A wide stroke whose skeleton runs down its middle anyway (a clean, tapered one) keeps the
  // skeleton's path, which follows its tips: the two curves agree within kSkeletonAgrees of
  // the width. Where they part, the skeleton runs corner to corner or zig-zags through a
  // dry end.
  bool skeleton_ok = width < kWideStroke * runtime::polylineLength(best);
  runtime::Polyline sk_full;
  if (!skeleton_ok) {
    sk_full = skeleton();
    if (sk_full.size() >= 2) {
      const double apart = polylineHausdorff(sk_full, best);
          skeleton_ok = apart < kSkeletonAgrees * width;
    }
  }
  if (skeleton_ok) {
    runtime::Polyline sk = sk_full.size() >= 2 ? sk_full : skeleton();
    if (sk.size() >= 2) {
      best = sk;
      principal = false;
    }
  }
  SpineSuggestion out;
  const double len = runtime::polylineLength(best);
  const double span = std::min(0.25 * len, std::max(width, 0.15 * len));
  out.front_coverage = endCoverage(best, body, mask, true, span);
  out.back_coverage = endCoverage(best, body, mask, false, span);
  bool flip = false;
  if (start_hint) {
    flip = cv::norm(best.back() - *start_hint) < cv::norm(best.front() - *start_hint);
    out.direction = SpineDirection::Hint;
  } else if (std::abs(out.front_coverage - out.back_coverage) >= kDenseEndMargin) {
    // The brush touched down where the paint is dense and left through its dry, split end.
    flip = out.back_coverage > out.front_coverage;
    out.direction = SpineDirection::DenseEnd;
  } else {
    flip = (best.back().x + best.back().y) < (best.front().x + best.front().y);
    out.direction = SpineDirection::Guess;
  }
  if (flip) {
    std::reverse(best.begin(), best.end());
    std::swap(out.front_coverage, out.back_coverage);
  }
  out.spine = std::move(best);
  out.width = width;
  out.principal_curve = principal;
  return out;
}
}  // namespace

runtime::Polyline suggestSpine(const cv::Mat& mask, std::optional<cv::Point2f> start_hint) {
  return suggestSpineFor(mask, start_hint).spine;
}

const char* toString(SpineDirection d) {
  switch (d) {
    case SpineDirection::Hint: return "from the start hint";
    case SpineDirection::DenseEnd: return "from the dense end to the dry end";
    case SpineDirection::Guess: return "a guess (both ends equally dense; the end nearer the top-left first)";
  }
  return "?";
}

}  // namespace realbrush::annotate
