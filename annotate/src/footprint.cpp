// The smudge footprint F (§4.2): where the finger passed and pigment is left, from the
// "before" and "after" photos and the finger's rough spine.
//
// Two parts. Downstream of the background stroke B the finger lays the pigment it picked up:
// the trail is where the after photo holds more pigment than the before photo. Inside B a
// smudge hardly changes the photo (dense paint stays dense), so the footprint there is the
// band the finger sweeps, its width measured on the trail where it leaves B.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace realbrush::annotate::detail {

cv::Vec3f opticalDensity(const cv::Vec3f& c) {
  cv::Vec3f od;
  for (int k = 0; k < 3; ++k) od[k] = -std::log(std::clamp(c[k], 0.02f, 1.5f));
  return od;
}

namespace {

float percentile(std::vector<float> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

cv::Vec3f quantileOver(const cv::Mat& colour, const cv::Mat& mask, double q, cv::Vec3f (*f)(const cv::Vec3f&)) {
  std::vector<float> ch[3];
  for (int y = 0; y < colour.rows; ++y) {
    const cv::Vec3f* c = colour.ptr<cv::Vec3f>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < colour.cols; ++x)
      if (m[x]) {
        const cv::Vec3f v = f(c[x]);
        for (int k = 0; k < 3; ++k) ch[k].push_back(v[k]);
      }
  }
  return cv::Vec3f(percentile(ch[0], q), percentile(ch[1], q), percentile(ch[2], q));
}

namespace {

cv::Vec3f drop(const cv::Vec3f& c) { return cv::Vec3f(1, 1, 1) - c; }

float cosine(const cv::Vec3f& a, const cv::Vec3f& b) {
  const float n = std::sqrt(a.dot(a) * b.dot(b));
  return n > 1e-9f ? a.dot(b) / n : 1.0f;
}

/// Pigment density relative to B's full density under the medium's mixing law.
cv::Mat densityMap(const cv::Mat& colour, const PigmentLaw& law) {
  cv::Mat d(colour.size(), CV_32FC1);
  const float norm = law.full.dot(law.full);
  for (int y = 0; y < colour.rows; ++y) {
    const cv::Vec3f* c = colour.ptr<cv::Vec3f>(y);
    float* o = d.ptr<float>(y);
    for (int x = 0; x < colour.cols; ++x) {
      const cv::Vec3f v = law.subtractive ? opticalDensity(c[x]) : drop(c[x]);
      o[x] = norm > 1e-9f ? v.dot(law.full) / norm : 0;
    }
  }
  return d;
}

/// The same blurred a little (grain and JPEG noise).
cv::Mat blurred(const cv::Mat& d) {
  cv::Mat out;
  cv::GaussianBlur(d, out, cv::Size(0, 0), 1.0);
  return out;
}

float bilinear(const cv::Mat& m, cv::Point2f q) {
  const int x0 = static_cast<int>(std::floor(q.x)), y0 = static_cast<int>(std::floor(q.y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return std::nanf("");
  const float fx = q.x - x0, fy = q.y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

/// Where the averaged cross profile of the trail reaches zero on one side: where √profile
/// falls below 10% of √peak (1% of the peak deposit), interpolated between px. The deposit
/// falls off towards the finger's edge about as the square of its contact, so √profile falls
/// on a near-straight line there; but lens blur and the finger's soft landing round its foot
/// off, and a line extrapolated from higher up (50% to 15%) overshot the edge by 1-3 px a side
/// on the sample media (inside-B IoU 0.950 mean, against 0.959 for the crossing).
float edgeOf(const std::vector<float>& prof, int centre, int step, float peak) {
  constexpr float kFoot = 0.1f;
  const float sp = std::sqrt(std::max(peak, 1e-6f));
  auto level = [&](int i) { return std::sqrt(std::max(prof[i], 0.0f)) / sp; };
  for (int i = centre + step; i >= 0 && i < static_cast<int>(prof.size()); i += step) {
    if (level(i) >= kFoot) continue;
    const float above = level(i - step), below = level(i);
    const float t = above - below > 1e-6f ? (above - kFoot) / (above - below) : 0.0f;
    return static_cast<float>(i - step - centre) + t * static_cast<float>(step);
  }
  return std::nanf("");
}

}  // namespace

PigmentLaw pigmentLaw(const cv::Mat& before, const cv::Mat& after, const cv::Mat& B, const cv::Mat& trail) {
  PigmentLaw law;
  // Full density: what the stroke holds over most of its area. Not the median: granulation,
  // streaks and paper showing through pull that below the stroke's body.
  const cv::Vec3f full_drop = quantileOver(before, B, 0.85, drop), full_od = quantileOver(before, B, 0.85, opticalDensity);
  // Light tints tell the mixing laws apart: an opaque medium covers the paper (the colour
  // moves on a straight line from paper to pigment), a transparent one filters it (optical
  // densities scale). Whichever keeps the tints' direction closer to the full stroke's.
  double wc = 0, ws = 0, w = 0;
  for (int y = 0; y < after.rows; ++y) {
    const cv::Vec3f* c = after.ptr<cv::Vec3f>(y);
    const uchar* m = trail.ptr<uchar>(y);
    for (int x = 0; x < after.cols; ++x)
      if (m[x]) {
        const cv::Vec3f d = drop(c[x]);
        const float weight = std::max(0.0f, d.dot(full_drop)) / std::max(1e-6f, full_drop.dot(full_drop));
        wc += weight * (1 - cosine(d, full_drop));
        ws += weight * (1 - cosine(opticalDensity(c[x]), full_od));
        w += weight;
      }
  }
  law.tint_pixels = cv::countNonZero(trail);
  law.cover_residual = w > 0 ? wc / w : 0;
  law.filter_residual = w > 0 ? ws / w : 0;
  law.subtractive = w > 0 && law.filter_residual < law.cover_residual;
  law.full = law.subtractive ? full_od : full_drop;
  return law;
}

Footprint smudgeFootprint(const cv::Mat& after, const cv::Mat& before, const cv::Mat& B,
                          const runtime::Polyline& spine, const ExtractParams& p) {
  Footprint fp;
  cv::Mat Bgrow;  // the before photo is aligned to a px or two
  cv::dilate(B, Bgrow, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));

  // Tints for the mixing law: what the smudge added outside B, first judged as cover.
  PigmentLaw cover;
  cover.full = quantileOver(before, B, 0.5, drop);
  const cv::Mat added0 = blurred(densityMap(after, cover)) - blurred(densityMap(before, cover));
  const cv::Mat tints = (added0 > 2 * p.footprint_density) & ~Bgrow;
  fp.law = pigmentLaw(before, after, B, tints);

  const cv::Mat Da_sharp = densityMap(after, fp.law), Db_sharp = densityMap(before, fp.law);
  const cv::Mat Da = blurred(Da_sharp), Db = blurred(Db_sharp);
  const cv::Mat added = Da - Db;
  // The cross profile is averaged along the trail, so it needs no blur (blur would widen it).
  const cv::Mat added_sharp = Da_sharp - Db_sharp;
  const float thr = static_cast<float>(p.footprint_density);

  // The finger's path: the rough spine smoothed hard (a person's line wobbles by a few px).
  runtime::Polyline sp = runtime::resampleBySpacing(spine, 8.0);
  sp = runtime::resampleBySpacing(runtime::smoothPolyline(sp, 30), 2.0);
  const int n = static_cast<int>(sp.size());
  std::vector<cv::Point2f> nrm(n);
  for (int k = 0; k < n; ++k) {
    const cv::Point2f t = sp[std::min(n - 1, k + 2)] - sp[std::max(0, k - 2)];
    const float len = std::max(1e-6f, static_cast<float>(cv::norm(t)));
    nrm[k] = cv::Point2f(-t.y / len, t.x / len);
  }
  auto inside = [](const cv::Mat& m, cv::Point2f q) {
    const int x = cvRound(q.x), y = cvRound(q.y);
    return x >= 0 && y >= 0 && x < m.cols && y < m.rows && m.at<uchar>(y, x) != 0;
  };
  int last_in_b = -1;
  for (int k = 0; k < n; ++k)
    if (inside(Bgrow, sp[k])) last_in_b = k;
  if (last_in_b < 0) throw ExtractError("smudge footprint: the finger's spine does not cross the background stroke");

  // Trail cross profile, averaged over the trail's first stretch (up to 120 px) while it holds pigment.
  const int R = static_cast<int>(std::ceil(std::hypot(after.cols, after.rows) / 4));
  std::vector<float> prof(2 * R + 1, 0.0f);
  std::vector<int> cnt(2 * R + 1, 0);
  int used = 0;
  for (int k = last_in_b + 1; k < n && used < 60; ++k) {
    const float c = bilinear(added, sp[k]);
    if (!(c > thr)) {
      if (used > 0) break;
      continue;
    }
    ++used;
    for (int j = -R; j <= R; ++j) {
      const float v = bilinear(added_sharp, sp[k] + static_cast<float>(j) * nrm[k]);
      if (!std::isfinite(v) || inside(Bgrow, sp[k] + static_cast<float>(j) * nrm[k])) continue;
      prof[j + R] += v;
      ++cnt[j + R];
    }
  }
  for (int i = 0; i <= 2 * R; ++i) prof[i] = cnt[i] > 0 ? prof[i] / cnt[i] : 0.0f;

  // Downstream of B: the trail, where the smudge added pigment.
  cv::Mat F = (added > thr) & ~Bgrow;
  if (used < 3)
    throw ExtractError("smudge footprint: no trail past the background stroke to measure the finger's width "
                       "(the finger's spine must run on into the trail; or give a foreground mask)");
  float peak = 0;
  int centre = R;
  for (int j = -R / 4; j <= R / 4; ++j)
    if (prof[j + R] > peak) { peak = prof[j + R]; centre = j + R; }
  const float left = edgeOf(prof, centre, -1, peak), right = edgeOf(prof, centre, +1, peak);
  if (!std::isfinite(left) || !std::isfinite(right))
    throw ExtractError("smudge footprint: the trail's edges could not be found across the finger's path "
                       "(give a foreground mask)");
  fp.left = left + static_cast<float>(centre - R);
  fp.right = right + static_cast<float>(centre - R);
  // Where the finger lifted pigment inside B (media whose dense paint shows it), slide the
  // band sideways onto it: a person's spine is off by a few px. (One shift for the whole way
  // through B: separate shifts for its two halves were noisier on the sample media.)
  {
    cv::Mat Bcore;
    cv::erode(B, Bcore, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
    const cv::Mat lifted = Db - Da;
    int first_in_b = -1;
    for (int k = 0; k <= last_in_b; ++k)
      if (inside(Bcore, sp[k])) { first_in_b = k; break; }
    const int max_shift = std::max(2, static_cast<int>(0.15f * (fp.right - fp.left)));
    const int l0 = static_cast<int>(std::lround(fp.left)), r0 = static_cast<int>(std::lround(fp.right));
    if (first_in_b >= 0 && last_in_b > first_in_b) {
      std::vector<double> lp(2 * R + 1, 0.0);
      std::vector<int> lc(2 * R + 1, 0);
      for (int k = first_in_b; k <= last_in_b; ++k) {
        if (!inside(Bcore, sp[k])) continue;
        for (int j = -R; j <= R; ++j) {
          const cv::Point2f q = sp[k] + static_cast<float>(j) * nrm[k];
          const float v = inside(Bcore, q) ? bilinear(lifted, q) : std::nanf("");
          if (!std::isfinite(v)) continue;
          lp[j + R] += v;
          ++lc[j + R];
        }
      }
      auto score = [&](int sh) {
        double in = 0;
        for (int j = l0 + sh; j <= r0 + sh; ++j)
          if (j >= -R && j <= R && lc[j + R] > 0) in += lp[j + R] / lc[j + R];
        return in;
      };
      int best = 0;
      double best_score = score(0);
      for (int sh = -max_shift; sh <= max_shift; ++sh)
        if (const double sc = score(sh); sc > best_score) { best_score = sc; best = sh; }
      fp.shift = static_cast<float>(best);
    }
  }
  const float left_edge = fp.left + fp.shift, right_edge = fp.right + fp.shift;
  // The band the finger swept inside B, on until both its edges are past B (B's far edge
  // crosses the band at a slant).
  std::vector<cv::Point> poly;
  int end = last_in_b;
  while (end + 1 < n && (inside(Bgrow, sp[end] + left_edge * nrm[end]) || inside(Bgrow, sp[end] + right_edge * nrm[end])))
    ++end;
  end = std::min(n - 1, end + 1);
  for (int k = 0; k <= end; ++k) {
    const cv::Point2f q = sp[k] + left_edge * nrm[k];
    poly.emplace_back(cvRound(q.x), cvRound(q.y));
  }
  for (int k = end; k >= 0; --k) {
    const cv::Point2f q = sp[k] + right_edge * nrm[k];
    poly.emplace_back(cvRound(q.x), cvRound(q.y));
  }
  cv::Mat band = cv::Mat::zeros(after.size(), CV_8UC1);
  cv::fillPoly(band, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255), cv::LINE_8);
  F |= band & (Da > thr);
  // Close pinholes only: a wider closing bridged the gaps between a streaky trail's lanes
  // (sample oil: worst IoU 0.896 with 5 px, 0.907 with 3 px).
  cv::morphologyEx(F, F, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  fp.mask = F;
  return fp;
}

}  // namespace realbrush::annotate::detail
