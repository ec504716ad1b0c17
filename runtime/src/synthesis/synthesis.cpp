#include "realbrush/runtime/synthesis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <opencv2/core.hpp>

#include "index_data.hpp"

namespace realbrush::runtime {

namespace {

using detail::Feature;
using detail::IndexData;
using detail::IndexedExemplar;
using detail::Samples;

// SplitMix64: a fixed, portable stream from the stroke's seed (std distributions are not).
struct SplitMix {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
};

// Points and widths resampled `spacing` apart by arc length (duplicates dropped).
void resampleWithWidths(const Polyline& pts, const std::vector<float>& w, double spacing, Polyline& out_p,
                        std::vector<float>& out_w) {
  std::vector<double> arc(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) arc[i] = arc[i - 1] + cv::norm(pts[i] - pts[i - 1]);
  const double L = arc.back();
  const int n = std::max(2, static_cast<int>(std::lround(L / spacing)) + 1);
  out_p.clear();
  out_w.clear();
  std::size_t k = 0;
  for (int i = 0; i < n; ++i) {
    const double s = L * i / (n - 1);
    while (k + 2 < pts.size() && arc[k + 1] < s) ++k;
    const double seg = arc[k + 1] - arc[k];
    const float t = seg > 1e-9 ? float(std::clamp((s - arc[k]) / seg, 0.0, 1.0)) : 0.f;
    out_p.push_back(pts[k] + (pts[k + 1] - pts[k]) * t);
    out_w.push_back(w[k] + (w[k + 1] - w[k]) * t);
  }
}

// The query's rough 2D shape: smoothed spine, widths, ribs, matching samples.
Samples prepareQuery(const IndexData& d, const StrokeQuery& q, const SynthesisParams& p) {
  const std::size_t n = q.points.size();
  if (n < 2) throw GeometryError(n == 0 ? "stroke is empty" : "stroke has one point; it needs two");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(q.points[i].x) || !std::isfinite(q.points[i].y))
      throw GeometryError("point " + std::to_string(i) + " has a non-finite coordinate");
  if (!q.pressure.empty() && q.pressure.size() != n)
    throw GeometryError("pressure has " + std::to_string(q.pressure.size()) + " values for " +
                        std::to_string(n) + " points");
  if (!q.widths.empty() && q.widths.size() != n)
    throw GeometryError("widths has " + std::to_string(q.widths.size()) + " values for " +
                        std::to_string(n) + " points");
  const float base = q.width.value_or(d.typical_width) * q.brush_size;
  if (!std::isfinite(base) || base <= 0.f || base > 2000.f) throw GeometryError("brush width out of range");
  std::vector<float> w(n);
  Polyline pts;
  std::vector<float> pw;
  for (std::size_t i = 0; i < n; ++i) {
    float wi = base;
    if (!q.widths.empty()) {
      wi = q.widths[i];
    } else if (!q.pressure.empty()) {
      const float pr = q.pressure[i];
      if (!std::isfinite(pr) || pr < 0.f || pr > 1.f)
        throw GeometryError("pressure at point " + std::to_string(i) + " is outside 0..1");
      // Pressure response: a light touch still leaves a fifth of the brush width.
      wi = base * (0.2f + 0.8f * pr);
    }
    if (!std::isfinite(wi) || wi < 0.f || wi > 2000.f)
      throw GeometryError("width at point " + std::to_string(i) + " is out of range");
    if (!pts.empty() && cv::norm(q.points[i] - pts.back()) < 1e-3) continue;
    pts.push_back(q.points[i]);
    pw.push_back(std::max(1.f, wi));
  }
  if (pts.size() < 2 || polylineLength(pts) < 1.0) throw GeometryError("stroke has zero length");

  Polyline fine;
  std::vector<float> fine_w;
  resampleWithWidths(pts, pw, 2.0, fine, fine_w);
  if (p.smooth_iterations > 0) fine = smoothPolyline(fine, p.smooth_iterations);
  Polyline spine;
  std::vector<float> sw;
  resampleWithWidths(fine, fine_w, d.params.sample_spacing, spine, sw);
  // Requested widths are paint widths; ribs reach the outline margin beyond, as exemplars'.
  for (float& x : sw) x *= 0.5f / d.paint_fraction;
  const Vectorization vec = vectorizeFromWidths(spine, sw);
  if (vec.samples.size() < 2) throw GeometryError("stroke too short to vectorize");
  Samples s = detail::resampleSamples(vec.samples, d.params.sample_spacing, true);
  if (s.t.size() < 2) throw GeometryError("stroke has zero length");
  for (float& w : s.width) w *= d.paint_fraction;  // paint width, as exemplars' features
  detail::computeFeatures(s, d.params.sample_spacing, d.endpoint_saturation, nullptr);
  return s;
}

struct Segment {
  int exemplar = 0;
  int first = 0, last = 0;  // query samples
  float ex_first = 0;       // exemplar sample at `first`
  float scale = 1;          // exemplar samples per query sample
  // Cross-dissolve at the left and right joins: centre and half-width in query samples.
  float left_p = -1e9f, left_h = 0, right_p = 1e9f, right_h = 0;
  // Seam merge: per v row, the query sample where the join's seam runs (empty: dissolve).
  std::vector<float> left_seam, right_seam;
  static constexpr float kFeather = 0.35f;  // samples each side of a seam
  static float seamAt(const std::vector<float>& seam, float v) {
    const int r = std::clamp(static_cast<int>((v + 1.f) * 0.5f * (seam.size() - 1) + 0.5f), 0,
                             static_cast<int>(seam.size()) - 1);
    return seam[static_cast<std::size_t>(r)];
  }
  float weight(float k, float v) const {
    float w = 1.f;
    if (!left_seam.empty()) w *= std::clamp((k - seamAt(left_seam, v)) / (2 * kFeather) + 0.5f, 0.f, 1.f);
    else if (left_h > 0) w *= std::clamp((k - (left_p - left_h)) / (2 * left_h), 0.f, 1.f);
    else if (k < left_p) w = 0.f;
    if (!right_seam.empty()) w *= std::clamp((seamAt(right_seam, v) - k) / (2 * kFeather) + 0.5f, 0.f, 1.f);
    else if (right_h > 0) w *= std::clamp((right_p + right_h - k) / (2 * right_h), 0.f, 1.f);
    else if (k >= right_p) w = 0.f;
    return w;
  }
};

float sq(float x) { return x * x; }
float dist2(const Feature& a, const Feature& b) {
  float s = 0;
  for (int i = 0; i < detail::kFeatureDims; ++i) s += sq(a[i] - b[i]);
  return s;
}
float appearanceJump(const std::vector<float>& a, const std::vector<float>& b) {
  float s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += sq(a[i] - b[i]);
  return s;
}

// Viterbi over the query samples: each state is an exemplar sample; staying on the same
// exemplar at the next sample is free, any other move pays switch + appearance jump.
std::vector<Segment> matchPiecewise(const IndexData& d, const Samples& q, const SynthesisParams& p,
                                    std::uint64_t seed, double& total_cost) {
  const int N = static_cast<int>(q.t.size());
  SplitMix rng{seed};
  std::vector<float> bias(d.exemplars.size());
  for (float& b : bias) b = static_cast<float>(rng.uniform()) * p.tie_jitter;

  struct State {
    int e, i;
    float cost;
    int back;
  };
  std::vector<std::vector<State>> states(static_cast<std::size_t>(N));
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  const int K = std::max(1, std::min<int>(p.candidates, static_cast<int>(d.points.size())));
  for (int k = 0; k < N; ++k) {
    std::vector<State>& cur = states[k];
    std::unordered_map<std::uint64_t, int> seen;
    const auto add = [&](int e, int i) {
      const std::uint64_t key = (std::uint64_t(e) << 32) | std::uint32_t(i);
      if (seen.emplace(key, static_cast<int>(cur.size())).second) cur.push_back({e, i, 0.f, -1});
    };
    d.knn(q.feature[k], K, idx, d2);
    for (std::uint32_t id : idx) add(d.points[id].first, d.points[id].second);
    if (k > 0) {
      // Continuations of the best states so a segment can run on past its kNN set.
      std::vector<int> order(states[k - 1].size());
      for (std::size_t j = 0; j < order.size(); ++j) order[j] = static_cast<int>(j);
      const auto& prev = states[k - 1];
      const int M = std::min<int>(p.successors, static_cast<int>(order.size()));
      std::partial_sort(order.begin(), order.begin() + M, order.end(),
                        [&](int a, int b) { return prev[a].cost < prev[b].cost; });
      for (int j = 0; j < M; ++j) {
        const State& s = prev[order[j]];
        if (s.i + 1 < d.exemplars[s.e].summary.samples) add(s.e, s.i + 1);
      }
    }
    for (State& s : cur) {
      const IndexedExemplar& x = d.exemplars[s.e];
      const float unary = dist2(q.feature[k], x.samples.feature[s.i]) + bias[s.e];
      if (k == 0) {
        s.cost = unary;
        continue;
      }
      float best = std::numeric_limits<float>::infinity();
      int best_j = -1;
      const auto& prev = states[k - 1];
      for (std::size_t j = 0; j < prev.size(); ++j) {
        const State& r = prev[j];
        float c = r.cost;
        if (r.e == s.e && r.i + 1 == s.i) {
          // continuing the segment: free
        } else {
          const IndexedExemplar& rx = d.exemplars[r.e];
          const int next = std::min(r.i + 1, rx.summary.samples - 1);
          c += p.switch_cost + p.appearance_weight * appearanceJump(rx.appearance[next], x.appearance[s.i]);
        }
        if (c < best) {
          best = c;
          best_j = static_cast<int>(j);
        }
      }
      s.cost = unary + best;
      s.back = best_j;
    }
  }
  // Backtrack.
  int j = 0;
  for (std::size_t t = 1; t < states[N - 1].size(); ++t)
    if (states[N - 1][t].cost < states[N - 1][j].cost) j = static_cast<int>(t);
  total_cost = states[N - 1][j].cost;
  std::vector<std::pair<int, int>> path(static_cast<std::size_t>(N));
  for (int k = N - 1; k >= 0; --k) {
    const State& s = states[k][j];
    path[k] = {s.e, s.i};
    j = s.back;
  }
  std::vector<Segment> segs;
  for (int k = 0; k < N; ++k) {
    if (!segs.empty() && segs.back().exemplar == path[k].first &&
        std::lround(segs.back().ex_first) + (k - segs.back().first) == path[k].second) {
      segs.back().last = k;
      continue;
    }
    Segment s;
    s.exemplar = path[k].first;
    s.first = s.last = k;
    s.ex_first = static_cast<float>(path[k].second);
    segs.push_back(s);
  }
  return segs;
}

std::vector<Segment> matchNaive(const IndexData& d, int N, std::uint64_t seed) {
  // Nearly straight = total turning at or below the medium's median.
  std::vector<int> order(d.exemplars.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return d.exemplars[a].summary.turning < d.exemplars[b].summary.turning;
  });
  const std::size_t pool = std::max<std::size_t>(1, (order.size() + 1) / 2);
  SplitMix rng{seed};
  const int e = order[static_cast<std::size_t>(rng.next() % pool)];
  Segment s;
  s.exemplar = e;
  s.first = 0;
  s.last = N - 1;
  s.ex_first = 0;
  s.scale = N > 1 ? float(d.exemplars[e].summary.samples - 1) / float(N - 1) : 1.f;
  return {s};
}

void planJoins(const IndexData& d, std::vector<Segment>& segs, int overlap) {
  for (std::size_t s = 0; s + 1 < segs.size(); ++s) {
    Segment& a = segs[s];
    Segment& b = segs[s + 1];
    const float p = a.last + 0.5f;
    const float a_max = a.first + (d.exemplars[a.exemplar].summary.samples - 1 - a.ex_first) / a.scale;
    const float b_min = b.first - b.ex_first / b.scale;
    const float h = std::max(0.f, std::min({float(overlap), a_max - p, p - b_min}));
    a.right_p = b.left_p = p;
    a.right_h = b.left_h = h;
  }
}

// Bilinear lookup in an exemplar's opacity grid at (exemplar sample, v).
float sampleOpacity(const IndexedExemplar& x, float ie, float v, float paint_fraction) {
  const cv::Mat& A = x.opacity;
  // The exemplar's local paint extent in v is stretched onto the query's.
  const std::size_t i = static_cast<std::size_t>(std::clamp(static_cast<int>(ie + 0.5f), 0, x.summary.samples - 1));
  v *= (v < 0 ? x.fraction_left[i] : x.fraction_right[i]) / paint_fraction;
  const float c = std::clamp(ie, 0.f, float(x.summary.samples - 1)) * x.texels_per_sample;
  const float r = std::clamp((v + 1.f) * 0.5f, 0.f, 1.f) * (A.rows - 1);
  const int c0 = std::min(static_cast<int>(c), A.cols - 2), r0 = std::min(static_cast<int>(r), A.rows - 2);
  const float fc = c - c0, fr = r - r0;
  const float* p0 = A.ptr<float>(r0);
  const float* p1 = A.ptr<float>(r0 + 1);
  return (p0[c0] * (1 - fc) + p0[c0 + 1] * fc) * (1 - fr) + (p1[c0] * (1 - fc) + p1[c0 + 1] * fc) * fr;
}

// Rasterizes the query's rib quads (two triangles per half quad) into (sample index, v).
// Graph-cut style seams (§5.1 option): in each join's overlap strip, over a (v, k) grid,
// the path across the stroke that minimizes the opacity difference of the two segments
// (dynamic programming: exact for a strip whose seam crosses each row once), feathered.
void planSeams(const IndexData& d, std::vector<Segment>& segs) {
  constexpr int kRows = 33, kColsPerSample = 4;
  for (std::size_t j = 0; j + 1 < segs.size(); ++j) {
    Segment& a = segs[j];
    Segment& b = segs[j + 1];
    const float h = a.right_h;
    if (h <= 0.5f) continue;
    const float k0 = a.right_p - h + Segment::kFeather, k1 = a.right_p + h - Segment::kFeather;
    const int cols = std::max(2, static_cast<int>((k1 - k0) * kColsPerSample) + 1);
    std::vector<float> cost(static_cast<std::size_t>(kRows * cols)), acc(cost.size());
    std::vector<int> from(cost.size());
    for (int r = 0; r < kRows; ++r) {
      const float v = -1.f + 2.f * r / (kRows - 1);
      for (int c = 0; c < cols; ++c) {
        const float k = k0 + (k1 - k0) * c / (cols - 1);
        const float oa = sampleOpacity(d.exemplars[a.exemplar], a.ex_first + (k - a.first) * a.scale, v, d.paint_fraction);
        const float ob = sampleOpacity(d.exemplars[b.exemplar], b.ex_first + (k - b.first) * b.scale, v, d.paint_fraction);
        cost[r * cols + c] = std::abs(oa - ob);
      }
    }
    for (int c = 0; c < cols; ++c) acc[c] = cost[c];
    for (int r = 1; r < kRows; ++r)
      for (int c = 0; c < cols; ++c) {
        int best = c;
        for (int dc = -1; dc <= 1; ++dc) {
          const int cc = c + dc;
          if (cc >= 0 && cc < cols && acc[(r - 1) * cols + cc] < acc[(r - 1) * cols + best]) best = cc;
        }
        acc[r * cols + c] = cost[r * cols + c] + acc[(r - 1) * cols + best];
        from[r * cols + c] = best;
      }
    int c = 0;
    for (int cc = 1; cc < cols; ++cc)
      if (acc[(kRows - 1) * cols + cc] < acc[(kRows - 1) * cols + c]) c = cc;
    std::vector<float> seam(kRows);
    for (int r = kRows - 1; r >= 0; --r) {
      seam[r] = k0 + (k1 - k0) * c / (cols - 1);
      if (r > 0) c = from[r * cols + c];
    }
    a.right_seam = seam;
    b.left_seam = seam;
  }
}

// uv holds (sample index, v) and NaN where no quad reaches; spans[y] the row's touched x range.
void rasterizeQueryUV(const Samples& q, cv::Rect rect, cv::Mat& uv, std::vector<cv::Vec2i>& spans) {
  uv.create(rect.size(), CV_32FC2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  uv.setTo(cv::Scalar(nan, nan));
  spans.assign(static_cast<std::size_t>(rect.height), cv::Vec2i(rect.width, -1));
  const auto tri = [&](cv::Point2f p0, cv::Point2f p1, cv::Point2f p2, cv::Vec2f a0, cv::Vec2f a1, cv::Vec2f a2) {
    const float area = (p1.x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (p1.y - p0.y);
    if (std::abs(area) < 1e-6f) return;
    const int x0 = std::max(rect.x, static_cast<int>(std::floor(std::min({p0.x, p1.x, p2.x}))));
    const int x1 = std::min(rect.br().x - 1, static_cast<int>(std::ceil(std::max({p0.x, p1.x, p2.x}))));
    const int y0 = std::max(rect.y, static_cast<int>(std::floor(std::min({p0.y, p1.y, p2.y}))));
    const int y1 = std::min(rect.br().y - 1, static_cast<int>(std::ceil(std::max({p0.y, p1.y, p2.y}))));
    const float inv = 1.f / area;
    constexpr float eps = -1e-4f;
    for (int y = y0; y <= y1; ++y) {
      cv::Vec2f* row = uv.ptr<cv::Vec2f>(y - rect.y);
      cv::Vec2i& span = spans[y - rect.y];
      for (int x = x0; x <= x1; ++x) {
        const float w1 = ((x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (y - p0.y)) * inv;
        const float w2 = ((p1.x - p0.x) * (y - p0.y) - (x - p0.x) * (p1.y - p0.y)) * inv;
        const float w0 = 1.f - w1 - w2;
        if (w0 < eps || w1 < eps || w2 < eps) continue;
        const float v = w0 * a0[1] + w1 * a1[1] + w2 * a2[1];
        // Where ribs fold over at tight curves, the sample nearer the spine wins.
        cv::Vec2f& px = row[x - rect.x];
        if (!std::isnan(px[0]) && std::abs(v) >= std::abs(px[1])) continue;
        px = cv::Vec2f(w0 * a0[0] + w1 * a1[0] + w2 * a2[0], v);
        span[0] = std::min(span[0], x - rect.x);
        span[1] = std::max(span[1], x - rect.x);
      }
    }
  };
  for (std::size_t k = 0; k + 1 < q.t.size(); ++k) {
    const Sample& a = q.t[k];
    const Sample& b = q.t[k + 1];
    const float ka = float(k), kb = float(k + 1);
    tri(a.x, b.x, b.l, {ka, 0}, {kb, 0}, {kb, -1});
    tri(a.x, b.l, a.l, {ka, 0}, {kb, -1}, {ka, -1});
    tri(a.x, b.x, b.r, {ka, 0}, {kb, 0}, {kb, 1});
    tri(a.x, b.r, a.r, {ka, 0}, {kb, 1}, {ka, 1});
  }
}

// Pixels the query's quads can reach, limited to `clip` when given.
cv::Rect queryRect(const Samples& q, cv::Rect clip) {
  float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
  for (const Sample& s : q.t)
    for (const cv::Point2f& p : {s.x, s.l, s.r}) {
      x0 = std::min(x0, p.x); y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x); y1 = std::max(y1, p.y);
    }
  cv::Rect rect(static_cast<int>(std::floor(x0)) - 1, static_cast<int>(std::floor(y0)) - 1, 0, 0);
  rect.width = static_cast<int>(std::ceil(x1)) + 2 - rect.x;
  rect.height = static_cast<int>(std::ceil(y1)) + 2 - rect.y;
  if (!clip.empty()) rect &= clip;
  return rect;
}

Vectorization shapeOf(const Samples& q) {
  Vectorization v;
  v.samples = q.t;
  const std::size_t n = q.t.size();
  v.u.resize(n);
  for (std::size_t i = 0; i < n; ++i) v.u[i] = n > 1 ? float(i) / float(n - 1) : 0.f;
  return v;
}

}  // namespace

SynthesizedStroke synthesizeStroke(const MediumIndex& index, const StrokeQuery& query, Rgb8 colour,
                                   const SynthesisParams& params, cv::Rect clip) {
  const IndexData& d = index.data();
  const Samples q = prepareQuery(d, query, params);
  const int N = static_cast<int>(q.t.size());
  SynthesizedStroke out;
  out.query_samples = N;
  std::vector<Segment> segs;
  if (params.naive) {
    segs = matchNaive(d, N, query.seed);
  } else {
    segs = matchPiecewise(d, q, params, query.seed, out.cost);
  }
  planJoins(d, segs, std::max(0, params.overlap_samples));
  if (params.merge == MergeMode::Seam) planSeams(d, segs);
  for (const Segment& s : segs) {
    const IndexedExemplar& x = d.exemplars[s.exemplar];
    out.segments.push_back({x.summary.name, x.summary.id, s.first, s.last, s.ex_first,
                            s.ex_first + (s.last - s.first) * s.scale});
  }

  out.rect = queryRect(q, clip);
  const cv::Rect rect = out.rect;
  out.shape = shapeOf(q);
  const Lab target = srgbToLab(colour);
  out.target = target;
  const float ink_L = d.ink_lightness;
  const float ink_alpha = (100.f - ink_L) / 100.f;
  out.ink = params.colour_model == SynthesisParams::ColourModel::Paper
                ? Lab(ink_L, ink_alpha * target[1], ink_alpha * target[2])
                : target;
  if (rect.empty()) return out;

  std::vector<cv::Vec2i> spans;
  rasterizeQueryUV(q, rect, out.uv, spans);
  // Segments with weight at each query sample interval [k, k+1].
  std::vector<std::vector<int>> segs_at(static_cast<std::size_t>(N));
  for (std::size_t s = 0; s < segs.size(); ++s) {
    const float lo = segs[s].left_h > 0 ? segs[s].left_p - segs[s].left_h : (s == 0 ? 0.f : segs[s].left_p);
    const float hi = segs[s].right_h > 0 ? segs[s].right_p + segs[s].right_h
                                         : (s + 1 == segs.size() ? float(N) : segs[s].right_p);
    for (int k = std::max(0, static_cast<int>(std::floor(lo)) - 1);
         k < std::min(N, static_cast<int>(std::ceil(hi)) + 1); ++k)
      segs_at[k].push_back(static_cast<int>(s));
  }
  out.Q = cv::Mat::zeros(rect.size(), CV_8UC1);
  out.alpha = cv::Mat::zeros(rect.size(), CV_32F);
  const float inv_n = N > 1 ? 1.f / float(N - 1) : 0.f;
  for (int y = 0; y < rect.height; ++y) {
    cv::Vec2f* uvr = out.uv.ptr<cv::Vec2f>(y);
    uchar* qr = out.Q.ptr<uchar>(y);
    float* ar = out.alpha.ptr<float>(y);
    for (int x = spans[y][0]; x <= spans[y][1]; ++x) {
      const float k = uvr[x][0];
      if (std::isnan(k)) continue;
      const float v = std::clamp(uvr[x][1], -1.f, 1.f);  // barycentric round-off at edges
      uvr[x] = cv::Vec2f(std::clamp(k * inv_n, 0.f, 1.f), v);
      const int ki = std::clamp(static_cast<int>(k), 0, N - 1);
      float acc = 0, wsum = 0;
      for (int s : segs_at[ki]) {
        const Segment& sg = segs[s];
        const float w = segs.size() == 1 ? 1.f : sg.weight(k, v);
        if (w <= 0.f) continue;
        const float ie = sg.ex_first + (k - sg.first) * sg.scale;
        acc += w * sampleOpacity(d.exemplars[sg.exemplar], ie, v, d.paint_fraction);
        wsum += w;
      }
      const float a = wsum > 0 ? acc / wsum : 0.f;
      if (a > 1.f / 255.f) {
        qr[x] = 255;
        ar[x] = a;
      }
    }
  }
  return out;
}

SynthesizedStroke strokeFootprint(const MediumIndex& index, const StrokeQuery& query, const SynthesisParams& params,
                                  cv::Rect clip) {
  const Samples q = prepareQuery(index.data(), query, params);
  const int N = static_cast<int>(q.t.size());
  SynthesizedStroke out;
  out.query_samples = N;
  out.rect = queryRect(q, clip);
  out.shape = shapeOf(q);
  if (out.rect.empty()) return out;
  std::vector<cv::Vec2i> spans;
  rasterizeQueryUV(q, out.rect, out.uv, spans);
  out.Q = cv::Mat::zeros(out.rect.size(), CV_8UC1);
  out.alpha = cv::Mat::zeros(out.rect.size(), CV_32F);
  const float inv_n = N > 1 ? 1.f / float(N - 1) : 0.f;
  for (int y = 0; y < out.rect.height; ++y) {
    cv::Vec2f* uvr = out.uv.ptr<cv::Vec2f>(y);
    for (int x = spans[y][0]; x <= spans[y][1]; ++x) {
      if (std::isnan(uvr[x][0])) continue;
      uvr[x] = cv::Vec2f(std::clamp(uvr[x][0] * inv_n, 0.f, 1.f), std::clamp(uvr[x][1], -1.f, 1.f));
      out.Q.at<uchar>(y, x) = 255;
      out.alpha.at<float>(y, x) = 1.f;
    }
  }
  return out;
}

cv::Mat lightnessOf(const SynthesizedStroke& s) {
  cv::Mat L;
  if (s.alpha.empty()) return L;
  s.alpha.convertTo(L, CV_32F, -(100.0 - s.ink[0]), 100.0);
  return L;
}

cv::Mat foregroundColourOf(const SynthesizedStroke& s) {
  const cv::Mat L = lightnessOf(s);
  cv::Mat out(L.size(), CV_32FC3);
  for (int y = 0; y < L.rows; ++y)
    for (int x = 0; x < L.cols; ++x) out.at<cv::Vec3f>(y, x) = foregroundColor(L.at<float>(y, x), s.target);
  return out;
}

}  // namespace realbrush::runtime
