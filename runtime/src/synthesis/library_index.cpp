#include "realbrush/runtime/library_index.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <numeric>

#include <nanoflann.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "../geometry/internal.hpp"
#include "chroma.hpp"
#include "index_cache.hpp"
#include "index_data.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"

namespace realbrush::runtime {
namespace detail {

struct FeatureCloud {
  const std::vector<Feature>* pts;
  std::size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i][d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};

struct KdTree {
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, FeatureCloud>,
                                                   FeatureCloud, kFeatureDims, std::uint32_t>;
  FeatureCloud cloud;
  std::unique_ptr<Tree> tree;
  explicit KdTree(const std::vector<Feature>* pts) : cloud{pts} {
    tree = std::make_unique<Tree>(kFeatureDims, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
};

void IndexData::knn(const Feature& f, int k, std::vector<std::uint32_t>& idx,
                    std::vector<float>& d2) const {
  idx.resize(static_cast<std::size_t>(k));
  d2.resize(static_cast<std::size_t>(k));
  const std::size_t n = tree->tree->knnSearch(f.data(), static_cast<std::size_t>(k), idx.data(), d2.data());
  idx.resize(n);
  d2.resize(n);
}

namespace {
cv::Point2f lerp(cv::Point2f a, cv::Point2f b, float t) { return a + (b - a) * t; }
cv::Point2f unit(cv::Point2f d) {
  const float n = std::hypot(d.x, d.y);
  return n > 1e-6f ? d * (1.f / n) : cv::Point2f(1, 0);
}
}  // namespace

double spacingFor(double rib_width) { return std::clamp(rib_width / kSamplesPerWidth, 1.5, 32.0); }

Samples resampleSamples(const std::vector<Sample>& in, double spacing, double extension) {
  Samples out;
  out.spacing = float(spacing);
  if (in.size() < 2) return out;
  std::vector<double> arc(in.size(), 0.0);
  for (std::size_t i = 1; i < in.size(); ++i) arc[i] = arc[i - 1] + cv::norm(in[i].x - in[i - 1].x);
  const double L = arc.back();
  if (L <= 1e-6) return out;
  const auto pointAt = [&](double s) {
    const auto it = std::upper_bound(arc.begin(), arc.end(), s);
    std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - arc.begin()) - 1));
    k = std::min(k, in.size() - 2);
    const double seg = arc[k + 1] - arc[k];
    const float t = seg > 1e-9 ? float(std::clamp((s - arc[k]) / seg, 0.0, 1.0)) : 0.f;
    return Sample{lerp(in[k].x, in[k + 1].x, t), lerp(in[k].l, in[k + 1].l, t), lerp(in[k].r, in[k + 1].r, t)};
  };
  // Direction at each end over about two samples: a sample spacing of noise must not tilt it.
  const double probe = std::min(L, 2.0 * spacing);
  const cv::Point2f t0 = unit(pointAt(probe).x - in.front().x);
  const cv::Point2f t1 = unit(in.back().x - pointAt(L - probe).x);
  // Extensions of a whole number of samples, the same for every stroke at one relative
  // spacing, so that exemplar and query ends line up sample for sample.
  const int ne = std::max(0, static_cast<int>(std::lround(extension / spacing)));
  const double e = ne * spacing;
  const int nm = std::max(1, static_cast<int>(std::lround(L / spacing)));
  const int n = nm + 1 + 2 * ne;
  const double step = L / nm;
  out.length = float(L);
  out.t.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double s = i < ne ? -e + i * spacing : (i > ne + nm ? L + (i - ne - nm) * spacing : (i - ne) * step);
    Sample smp;
    if (s < 0) {
      const cv::Point2f off = t0 * float(s);
      smp = {in.front().x + off, in.front().l + off, in.front().r + off};
    } else if (s > L) {
      const cv::Point2f off = t1 * float(s - L);
      smp = {in.back().x + off, in.back().l + off, in.back().r + off};
    } else {
      smp = pointAt(s);
    }
    out.t.push_back(smp);
    out.arc.push_back(float(s));
    out.width.push_back(float(cv::norm(smp.l - smp.x) + cv::norm(smp.r - smp.x)));
  }
  return out;
}

void computeFeatures(Samples& s, float saturation, std::vector<float>* turning,
                     const std::vector<float>& width_scale) {
  const int n = static_cast<int>(s.t.size());
  constexpr int kWindow = 2;
  constexpr float kTurnScale = 10.f;   // 0.2 rad over the window weighs like 2 units
  constexpr float kWidthScale = 8.f;   // a quarter width off weighs 2 units
  constexpr float kEndScale = 0.35f;   // per sample from an end
  s.feature.resize(static_cast<std::size_t>(n));
  if (turning) turning->resize(static_cast<std::size_t>(n));
  const float inv_w = 1.f / std::max(1e-3f, s.ref_width);
  const float inv_s = 1.f / std::max(1e-3f, s.spacing);
  for (int i = 0; i < n; ++i) {
    const cv::Point2f a = s.t[std::max(0, i - kWindow)].x, b = s.t[i].x,
                      c = s.t[std::min(n - 1, i + kWindow)].x;
    const cv::Point2f d1 = b - a, d2 = c - b;
    float ang = 0;
    if (cv::norm(d1) > 1e-4 && cv::norm(d2) > 1e-4)
      ang = std::atan2(d1.x * d2.y - d1.y * d2.x, d1.x * d2.x + d1.y * d2.y);
    // From the first and last rib, in samples, so every stroke's ends line up.
    const float ds = std::clamp(s.arc[i] * inv_s, -saturation, saturation);
    const float de = std::clamp((s.length - s.arc[i]) * inv_s, -saturation, saturation);
    const float w = s.width[i] * inv_w * (width_scale.empty() ? 1.f : width_scale[i]);
    s.feature[i] = {ang * kTurnScale, w * kWidthScale, ds * kEndScale, de * kEndScale};
    if (turning) (*turning)[i] = ang;
  }
}

namespace {

// Percentile of a CV_32F image over mask (nonzero) in 0..100 L* units, by histogram.
float percentile(const cv::Mat& L, const cv::Mat& mask, double q, int* count) {
  std::vector<int> hist(1001, 0);
  int n = 0;
  for (int y = 0; y < L.rows; ++y) {
    const float* lr = L.ptr<float>(y);
    const uchar* mr = mask.empty() ? nullptr : mask.ptr<uchar>(y);
    for (int x = 0; x < L.cols; ++x) {
      if (mr && !mr[x]) continue;
      ++hist[std::clamp(static_cast<int>(lr[x] * 10.f + 0.5f), 0, 1000)];
      ++n;
    }
  }
  if (count) *count = n;
  if (n == 0) return 0;
  const long target = static_cast<long>(q * (n - 1));
  long acc = 0;
  for (int b = 0; b <= 1000; ++b) {
    acc += hist[b];
    if (acc > target) return b / 10.f;
  }
  return 100.f;
}

IndexedExemplar prepareExemplar(const db::Library& lib, const db::Exemplar& e, const IndexParams& p) {
  const auto dj = lib.derived(e.id, derived::kVectorization);
  if (!dj || dj->json.empty()) throw GeometryError("no vectorization record");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(dj->json);
  } catch (const nlohmann::json::exception& ex) {
    throw GeometryError(std::string("vectorization is not JSON: ") + ex.what());
  }
  const Vectorization vec = derived::vectorizationFromJson(j);
  const cv::Mat l16 = lib.derivedImage(e.id, derived::kLightness);
  if (l16.type() != CV_16UC1) throw GeometryError("lightness is not a 16-bit single-channel image");
  const cv::Mat mask = lib.derivedImage(e.id, derived::kMask);
  if (mask.type() != CV_8UC1 || mask.size() != l16.size())
    throw GeometryError("mask is not 8-bit single-channel of the lightness image's size");
  const cv::Mat uv16 = lib.derivedImage(e.id, derived::kUV);
  if (uv16.type() != CV_16UC3 || uv16.size() != l16.size())
    throw GeometryError("uv is not 16-bit 3-channel of the lightness image's size");
  // The u,v image is validated but not sampled: the inverse map below comes from the same
  // ribs analytically, which needs no hole filling.
  const cv::Mat uv = derived::decodeUV(uv16);
  {
    std::vector<cv::Mat> ch;
    cv::split(uv, ch);
    if (cv::countNonZero(ch[0] == ch[0]) == 0) throw GeometryError("uv has no valid pixel");
  }
  const cv::Mat L = derived::decodeLightness(l16);
  // Full colour (optional record: libraries extracted before paint L-only).
  std::optional<ChromaOffsets> chroma;
  if (const auto c = lib.derived(e.id, derived::kChroma)) {
    chroma = derived::decodeChroma(c->image, c->json);
    if (chroma->offset.size() != l16.size()) throw GeometryError("chroma is not of the lightness image's size");
  }
  return prepareFromImages(e.id, e.name, vec, L, mask, p, chroma ? &*chroma : nullptr);
}

}  // namespace

IndexedExemplar prepareFromImages(std::int64_t id, const std::string& name, const Vectorization& vec,
                                  const cv::Mat& L, const cv::Mat& mask, const IndexParams& p,
                                  const ChromaOffsets* chroma) {
  if (L.type() != CV_32FC1 || mask.type() != CV_8UC1 || mask.size() != L.size())
    throw GeometryError("lightness must be CV_32FC1 and mask CV_8UC1 of one size");
  if (vec.samples.size() < 2 || vec.u.size() != vec.samples.size())
    throw GeometryError("vectorization needs at least two samples with u");
  const cv::Rect bounds(-16, -16, L.cols + 32, L.rows + 32);
  for (std::size_t i = 0; i < vec.samples.size(); ++i) {
    const Sample& s = vec.samples[i];
    for (const cv::Point2f& q : {s.x, s.l, s.r}) {
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !bounds.contains(cv::Point(int(q.x), int(q.y))))
        throw GeometryError("vectorization sample " + std::to_string(i) + " lies outside the " +
                            std::to_string(L.cols) + "x" + std::to_string(L.rows) + " crop");
    }
  }
  std::vector<float> rw = vec.widths();
  std::nth_element(rw.begin(), rw.begin() + rw.size() / 2, rw.end());
  const float rib_med = rw[rw.size() / 2];
  if (rib_med < 1.f) throw GeometryError("median width under 1 px");
  const double spacing = std::max(p.sample_spacing, spacingFor(rib_med));
  if (vec.length() < 3 * spacing) throw GeometryError("spine shorter than three samples");

  IndexedExemplar x;
  x.summary.id = id;
  x.summary.name = name;
  x.summary.length = vec.length();
  x.median_rib_width = rib_med;
  x.samples = resampleSamples(vec.samples, spacing, 0.5 * rib_med);
  const int n = static_cast<int>(x.samples.t.size());
  if (n < 4) throw GeometryError("fewer than four matching samples");
  for (const Sample& t : x.samples.t) {
    x.rib_left.push_back(float(cv::norm(t.l - t.x)));
    x.rib_right.push_back(float(cv::norm(t.r - t.x)));
  }
  const int h = static_cast<int>(kSamplesPerWidth / 2);
  for (const auto* rib : {&x.rib_left, &x.rib_right}) {
    std::vector<float>& c = rib == &x.rib_left ? x.course_left : x.course_right;
    c.resize(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      double acc = 0;
      int cnt = 0;
      for (int j = std::max(0, k - h); j <= std::min(n - 1, k + h); ++j) acc += (*rib)[j], ++cnt;
      c[k] = std::max(0.5f, float(acc / cnt));
    }
  }

  // Paper white and ink from the lightness statistics: paper = median outside the mask,
  // ink = 2nd percentile inside. Opacity 1 at the ink, 0 at the paper minus its noise.
  int outside = 0;
  cv::Mat not_mask = mask == 0;
  float Lp = percentile(L, not_mask, 0.5, &outside);
  double noise = 1.0;
  if (outside < 50) {
    Lp = percentile(L, {}, 0.99, nullptr);
  } else {
    cv::Scalar mean, sd;
    cv::meanStdDev(L, mean, sd, not_mask);
    noise = sd[0];
  }
  int inside = 0;
  const float Li = percentile(L, mask, 0.02, &inside);
  if (inside < 20) throw GeometryError("mask is (nearly) empty");
  if (Lp - Li < 5.f)
    throw GeometryError("stroke is indistinguishable from the paper (paper L* " + std::to_string(Lp) +
                        ", ink L* " + std::to_string(Li) + ")");
  x.summary.paper_lightness = Lp;
  x.summary.ink_lightness = Li;
  const float white = Lp - float(std::min(2.0 * noise, 0.3 * (Lp - Li)));

  // Inverse map: a grid over (sample index, v), v in -kVMargin..kVMargin, holding the
  // exemplar's pixels there, about one texel per exemplar px so a 1-2 px dry gap survives.
  const int R = std::clamp(static_cast<int>(std::lround(spacing)), 1, 32);
  x.texels_per_sample = R;
  float max_hw = 0;
  for (int k = 0; k < n; ++k) max_hw = std::max({max_hw, x.rib_left[k], x.rib_right[k]});
  const int rows = std::clamp(2 * static_cast<int>(std::ceil(max_hw * kVMargin)) + 1, 9, 513);
  const int cols = (n - 1) * R + 1;
  cv::Mat mx(rows, cols, CV_32F), my(rows, cols, CV_32F);
  for (int c = 0; c < cols; ++c) {
    const int k = std::min(c / R, n - 2);
    const float s = float(c - k * R) / R;
    for (int r = 0; r < rows; ++r) {
      const float v = kVMargin * (-1.f + 2.f * r / (rows - 1));
      const cv::Point2f q = photoPoint(x.samples, k, s, v);
      mx.at<float>(r, c) = q.x;
      my.at<float>(r, c) = q.y;
    }
  }
  cv::Mat Lw, mf, mw, md;
  cv::remap(L, Lw, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(Lp));
  // The mask's own anti-aliased edge is paint too: a 2 px ring keeps it.
  cv::dilate(mask, md, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  md.convertTo(mf, CV_32F, 1.0 / 255.0);
  cv::remap(mf, mw, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  x.opacity.create(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const float a = std::clamp((white - Lw.at<float>(r, c)) / (white - Li), 0.f, 1.f);
      x.opacity.at<float>(r, c) = a * std::clamp(mw.at<float>(r, c), 0.f, 1.f);
    }
  }
  // The opacity in the crop frame, by the same rule, and its pyramid (see index_data.hpp).
  {
    cv::Mat o(L.size(), CV_8U);
    for (int y = 0; y < L.rows; ++y)
      for (int xx = 0; xx < L.cols; ++xx) {
        const float a = std::clamp((white - L.at<float>(y, xx)) / (white - Li), 0.f, 1.f);
        o.at<std::uint8_t>(y, xx) = cv::saturate_cast<std::uint8_t>(a * md.at<std::uint8_t>(y, xx));
      }
    x.photo_opacity.push_back(o);
    while (x.photo_opacity.size() < 5 && std::min(x.photo_opacity.back().cols, x.photo_opacity.back().rows) >= 16) {
      cv::Mat down;
      cv::pyrDown(x.photo_opacity.back(), down);
      x.photo_opacity.push_back(down);
    }
  }
  if (chroma) x.chroma = chromaGrid(*chroma, mx, my, x.opacity);
  const auto rowOf = [&](float v) {
    return std::clamp(static_cast<int>(std::lround((v / kVMargin + 1.f) * 0.5f * (rows - 1))), 0, rows - 1);
  };
  const int r_lo = rowOf(-1.f), r_hi = rowOf(1.f);
  // Appearance: mean opacity in bins across the ribs (v -1..1) at each sample.
  const int B = std::max(1, p.appearance_bins);
  const int span = r_hi - r_lo + 1;
  x.appearance.assign(static_cast<std::size_t>(n), std::vector<float>(static_cast<std::size_t>(B), 0.f));
  for (int k = 0; k < n; ++k) {
    const int c = k * R;
    for (int r = r_lo; r <= r_hi; ++r) {
      const int b = std::min(B - 1, (r - r_lo) * B / span);
      x.appearance[k][b] += x.opacity.at<float>(r, c) * B / span;
    }
  }
  // Paint extent across v, where the opacity profile stays above half its peak: over the
  // whole exemplar (paint_fraction) and per sample on each side.
  const auto extent = [&](int c0, int c1, float& left, float& right) {
    std::vector<double> prof(static_cast<std::size_t>(rows), 0.0);
    for (int r = 0; r < rows; ++r) prof[r] = cv::mean(x.opacity.row(r).colRange(c0, c1 + 1))[0];
    const double peak = *std::max_element(prof.begin(), prof.end());
    if (peak < 0.05) return false;
    int lo = 0, hi = rows - 1;
    while (lo < rows - 1 && prof[lo] < 0.5 * peak) ++lo;
    while (hi > 0 && prof[hi] < 0.5 * peak) --hi;
    left = std::clamp(kVMargin * (1.f - 2.f * lo / (rows - 1)), 0.2f, kVMargin);
    right = std::clamp(kVMargin * (2.f * hi / (rows - 1) - 1.f), 0.2f, kVMargin);
    return true;
  };
  {
    float l = 1, r = 1;
    if (!extent(0, cols - 1, l, r)) throw GeometryError("no paint between the ribs");
    x.paint_fraction = std::clamp((l + r) * 0.5f, 0.3f, 1.f);
    for (int k = 0; k < n; ++k) {
      // Matching compares paint widths (the paint's extent on each side of this sample, the
      // whole exemplar's where a sample has too little paint), not rib widths.
      float kl = l, kr = r;
      extent(std::max(0, (k - 2) * R), std::min(cols - 1, (k + 2) * R), kl, kr);
      x.samples.width[k] = x.rib_left[k] * kl + x.rib_right[k] * kr;
    }
    std::vector<float> pw = x.samples.width;
    std::nth_element(pw.begin(), pw.begin() + pw.size() / 2, pw.end());
    x.summary.median_width = pw[pw.size() / 2];
    if (x.summary.median_width < 1.f) throw GeometryError("median width under 1 px");
    if (x.summary.median_width > 600.f) throw GeometryError("median width over 600 px");
    x.samples.ref_width = x.summary.median_width;
  }
  // Where the ribs fold (a rib crosses its neighbour, or the outline runs backwards: a spine
  // along an edge, a hook, a turn tighter than the ribs are long), the grid maps one photo
  // area twice and the piece paints it twisted. Matching avoids those samples.
  x.folded.assign(static_cast<std::size_t>(n), 0.f);
  for (int k = 0; k + 1 < n; ++k) {
    const Sample& a = x.samples.t[k];
    const Sample& b = x.samples.t[k + 1];
    const cv::Point2f dir = b.x - a.x;
    bool fold = false;
    for (const bool left : {true, false}) {
      const cv::Point2f A = a.x + ((left ? a.l : a.r) - a.x) * kVMargin;
      const cv::Point2f B = b.x + ((left ? b.l : b.r) - b.x) * kVMargin;
      fold |= segmentsCross(a.x, A, b.x, B) || (B - A).dot(dir) < 0.f;
    }
    if (fold) x.folded[k] = x.folded[k + 1] = 1.f;
  }
  x.summary.folded_samples = static_cast<int>(std::count(x.folded.begin(), x.folded.end(), 1.f));
  x.summary.samples = n;
  return x;
}

std::shared_ptr<IndexData> finishIndex(std::shared_ptr<IndexData> d) {
  if (d->exemplars.empty()) {
    std::string msg = "medium '" + d->medium + "' has no usable extracted shape exemplars";
    if (!d->skipped.empty()) {
      msg += ":";
      for (std::size_t i = 0; i < d->skipped.size() && i < 5; ++i) msg += " [" + d->skipped[i] + "]";
    } else {
      msg += " (run rb-annotate extract on the library)";
    }
    throw IndexError(msg);
  }
  std::vector<float> widths, inks, fractions;
  for (const auto& e : d->exemplars) {
    widths.push_back(e.summary.median_width);
    inks.push_back(e.summary.ink_lightness);
    fractions.push_back(e.paint_fraction);
  }
  std::sort(widths.begin(), widths.end());
  std::sort(inks.begin(), inks.end());
  std::sort(fractions.begin(), fractions.end());
  d->paint_fraction = fractions[fractions.size() / 2];
  d->typical_width = widths[widths.size() / 2];
  d->ink_lightness = inks[inks.size() / 2];
  // Past 1.2 widths from both ends a sample is "middle": a short real stroke has middles too,
  // so a long query is not built from the one long exemplar's middle over and over.
  d->endpoint_saturation = float(1.2 * kSamplesPerWidth);
  d->points.clear();
  d->point_features.clear();
  for (std::size_t e = 0; e < d->exemplars.size(); ++e) {
    auto& x = d->exemplars[e];
    computeFeatures(x.samples, d->endpoint_saturation, &x.turning);
    double turn = 0;
    for (float a : x.turning) turn += std::abs(a);
    // The windowed angle spans two samples' turning: halve the sum for the total.
    x.summary.turning = turn / 2.0;
    for (std::size_t i = 0; i < x.samples.t.size(); ++i) {
      d->points.emplace_back(static_cast<int>(e), static_cast<int>(i));
      d->point_features.push_back(x.samples.feature[i]);
    }
  }
  d->tree = std::make_shared<KdTree>(&d->point_features);
  // The ends' taper, as relative width by samples from each end, median over exemplars:
  // a query's end features see it, so its ends match exemplar ends, not their middles.
  const int zone = static_cast<int>(2 * kSamplesPerWidth);
  d->taper_start.assign(static_cast<std::size_t>(zone), 1.f);
  d->taper_end.assign(static_cast<std::size_t>(zone), 1.f);
  for (int j = 0; j < zone; ++j) {
    std::vector<float> a, b;
    for (const auto& x : d->exemplars) {
      const int n = static_cast<int>(x.samples.width.size());
      if (j >= n / 2) continue;
      a.push_back(x.samples.width[j] / x.samples.ref_width);
      b.push_back(x.samples.width[n - 1 - j] / x.samples.ref_width);
    }
    if (a.empty()) break;
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    std::nth_element(b.begin(), b.begin() + b.size() / 2, b.end());
    d->taper_start[j] = std::min(1.f, a[a.size() / 2]);
    d->taper_end[j] = std::min(1.f, b[b.size() / 2]);
  }
  return d;
}

}  // namespace detail

MediumIndex MediumIndex::load(const db::Library& library, const std::string& medium,
                              const IndexParams& params) {
  if (params.sample_spacing < 1.0 || params.sample_spacing > 32.0)
    throw IndexError("index: sample_spacing must be in 1..32 px");
  const auto m = library.findMedium(medium);
  if (!m) {
    std::string names;
    for (const auto& x : library.media()) names += (names.empty() ? "" : ", ") + x.name;
    throw IndexError("unknown medium '" + medium + "' in " + library.file().string() +
                     " (media: " + (names.empty() ? "none" : names) + ")");
  }
  auto d = std::make_shared<detail::IndexData>();
  d->medium = medium;
  d->params = params;
  // Each extracted exemplar from the index cache (index_cache.hpp) where its stored records
  // still hash to an entry; the others are built from their images, in parallel, and cached.
  std::vector<std::string> unreadable;  // rows failing db's read checks: skipped and named, as below
  const std::vector<db::Exemplar> shapes = library.exemplars(m->id, db::Role::Shape, unreadable);
  std::vector<detail::CachedExemplar> prepared(shapes.size());
  std::vector<std::string> entries(shapes.size());
  std::vector<std::size_t> misses;
  const std::optional<std::filesystem::path> cache = params.use_cache ? detail::indexCacheDir() : std::nullopt;
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    if (shapes[i].state != db::ExemplarState::Extracted) continue;
    if (cache) {
      try {
        entries[i] = detail::cacheEntryName(library.derivedDigest(shapes[i].id, {}), params);
        if (auto c = detail::readCachedExemplar(*cache, entries[i], params)) {
          prepared[i] = std::move(*c);
          continue;
        }
      } catch (const std::exception&) {
        entries[i].clear();  // unreadable records: building names the problem
      }
    }
    misses.push_back(i);
  }
  detail::parallelFor(misses.size(), [&](std::size_t k) {
    const std::size_t i = misses[k];
    detail::CachedExemplar& c = prepared[i];
    try {
      c.x = detail::prepareExemplar(library, shapes[i], params);
      c.usable = true;
    } catch (const GeometryError& ex) {
      c.failure = ex.what();  // the exemplar's own content: cached like a result
    } catch (const std::exception& ex) {
      c.failure = ex.what();
      entries[i].clear();  // a read error may pass: not cached
    }
    if (cache && !entries[i].empty()) detail::writeCachedExemplar(*cache, entries[i], c);
  });
  if (cache && !misses.empty()) detail::pruneCache(*cache, entries);
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const db::Exemplar& e = shapes[i];
    const std::string who = "exemplar '" + e.name + "' (id " + std::to_string(e.id) + ")";
    if (e.state != db::ExemplarState::Extracted) {
      d->skipped.push_back(who + ": not extracted (" + db::toString(e.state) +
                           (e.failure_reason.empty() ? "" : ": " + e.failure_reason) + ")");
    } else if (!prepared[i].usable) {
      d->skipped.push_back(who + ": " + prepared[i].failure);
    } else {
      prepared[i].x.summary.id = e.id;
      prepared[i].x.summary.name = e.name;
      d->exemplars.push_back(std::move(prepared[i].x));
    }
  }
  d->skipped.insert(d->skipped.end(), unreadable.begin(), unreadable.end());
  return MediumIndex(detail::finishIndex(std::move(d)));
}

MediumIndex MediumIndex::load(const std::filesystem::path& file, const std::string& medium,
                              const IndexParams& params) {
  const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
  return load(lib, medium, params);
}

MediumIndex MediumIndex::fromData(std::shared_ptr<detail::IndexData> d) {
  return MediumIndex(detail::finishIndex(std::move(d)));
}

const std::string& MediumIndex::medium() const { return data_->medium; }
const IndexParams& MediumIndex::params() const { return data_->params; }
const std::vector<std::string>& MediumIndex::skipped() const { return data_->skipped; }
float MediumIndex::typicalWidth() const { return data_->typical_width; }

std::vector<ExemplarSummary> MediumIndex::exemplars() const {
  std::vector<ExemplarSummary> out;
  for (const auto& e : data_->exemplars) out.push_back(e.summary);
  return out;
}

MediumIndex MediumIndex::without(const std::string& exemplar_name) const {
  auto d = std::make_shared<detail::IndexData>();
  d->medium = data_->medium;
  d->params = data_->params;
  d->skipped = data_->skipped;
  for (const auto& e : data_->exemplars)
    if (e.summary.name != exemplar_name) d->exemplars.push_back(e);
  if (d->exemplars.size() == data_->exemplars.size())
    throw IndexError("medium '" + data_->medium + "' has no exemplar '" + exemplar_name + "'");
  return MediumIndex(detail::finishIndex(std::move(d)));
}

struct LibraryIndex::Impl {
  std::optional<db::Library> lib;
  IndexParams params;
  std::map<std::string, MediumIndex> media;
  std::map<std::string, InteractionIndex> interactions;
};

LibraryIndex::LibraryIndex(const std::filesystem::path& file, IndexParams params)
    : impl_(std::make_unique<Impl>(Impl{db::Library::open(file, db::OpenMode::ReadOnly), params, {}, {}})) {}
LibraryIndex::LibraryIndex(std::vector<MediumIndex> media) : impl_(std::make_unique<Impl>()) {
  for (MediumIndex& m : media) impl_->media.emplace(m.medium(), std::move(m));
}
LibraryIndex::~LibraryIndex() = default;
LibraryIndex::LibraryIndex(LibraryIndex&&) noexcept = default;

const MediumIndex& LibraryIndex::medium(const std::string& name) {
  auto it = impl_->media.find(name);
  if (it == impl_->media.end()) {
    if (!impl_->lib) {
      std::string names;
      for (const auto& [n, m] : impl_->media) names += (names.empty() ? "" : ", ") + n;
      throw IndexError("unknown medium '" + name + "' (media: " + (names.empty() ? "none" : names) + ")");
    }
    it = impl_->media.emplace(name, MediumIndex::load(*impl_->lib, name, impl_->params)).first;
  }
  return it->second;
}

const InteractionIndex& LibraryIndex::interactions(const std::string& name) {
  auto it = impl_->interactions.find(name);
  if (it == impl_->interactions.end()) {
    medium(name);  // an unknown medium fails here, with the list of media
    it = impl_->interactions
             .emplace(name, impl_->lib ? InteractionIndex::load(*impl_->lib, name) : InteractionIndex::empty(name))
             .first;
  }
  return it->second;
}

std::vector<std::string> LibraryIndex::mediaNames() const {
  std::vector<std::string> out;
  if (!impl_->lib) {
    for (const auto& [n, m] : impl_->media) out.push_back(n);
    return out;
  }
  for (const auto& m : impl_->lib->media()) out.push_back(m.name);
  return out;
}

}  // namespace realbrush::runtime
