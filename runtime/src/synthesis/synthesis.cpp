#include "realbrush/runtime/synthesis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <opencv2/core.hpp>

#include "chroma.hpp"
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

// The query's path: a smoothed spine at 2 px with a paint width per point. A path shorter
// than about its width is a dab: a short straight mark about it.
struct QueryPath {
  Polyline spine;
  std::vector<float> width;
  float ref_width = 1;  // median paint width: what the query's relative widths refer to
  bool dab = false;
  bool explicit_widths = false;  // widths given per point: they are the outline's course
};

float median(std::vector<float> v) {
  if (v.empty()) return 0.f;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

QueryPath preparePath(const IndexData& d, const StrokeQuery& q, const SynthesisParams& p) {
  const std::size_t n = q.points.size();
  if (n == 0) throw GeometryError("stroke is empty");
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
    if (!pts.empty() && cv::norm(q.points[i] - pts.back()) < 1e-3) {
      pw.back() = std::max(pw.back(), std::max(1.f, wi));
      continue;
    }
    pts.push_back(q.points[i]);
    pw.push_back(std::max(1.f, wi));
  }
  QueryPath out;
  out.explicit_widths = !q.widths.empty();
  const float wmed = median(pw);
  const double len = pts.size() >= 2 ? polylineLength(pts) : 0.0;
  if (len < 1.0 * wmed) {
    // A dab: centred on the points, along their direction (rightwards for a tap).
    cv::Point2f c(0, 0);
    for (const cv::Point2f& x : pts) c += x;
    c *= 1.f / float(pts.size());
    cv::Point2f dir = pts.back() - pts.front();
    const float dn = std::hypot(dir.x, dir.y);
    dir = dn > 1e-3f ? dir * (1.f / dn) : cv::Point2f(1, 0);
    const float half = 0.5f * std::max(float(len), 0.8f * wmed);
    pts = {c - dir * half, c + dir * half};
    pw = {wmed, wmed};
    out.dab = true;
  }
  resampleWithWidths(pts, pw, 2.0, out.spine, out.width);
  if (!out.dab && p.smooth_iterations > 0) out.spine = smoothPolyline(out.spine, p.smooth_iterations);
  out.ref_width = std::max(1.f, median(out.width));
  return out;
}

// Matching samples of a query path: spacing a tenth of its rib width, ribs = paint half
// width / the medium's paint fraction, extended at the ends as exemplars are.
Samples querySamples(const IndexData& d, const QueryPath& path) {
  const double rib = path.ref_width / d.paint_fraction;
  const double spacing = std::max(d.params.sample_spacing, detail::spacingFor(rib));
  Polyline spine;
  std::vector<float> sw;
  resampleWithWidths(path.spine, path.width, spacing, spine, sw);
  for (float& x : sw) x *= 0.5f / d.paint_fraction;
  const Vectorization vec = vectorizeFromWidths(spine, sw);
  if (vec.samples.size() < 2) throw GeometryError("stroke too short to vectorize");
  Samples s = detail::resampleSamples(vec.samples, spacing, 0.5 * rib);
  if (s.t.size() < 2) throw GeometryError("stroke has zero length");
  for (float& w : s.width) w *= d.paint_fraction;  // paint width, as exemplars' features
  s.ref_width = path.ref_width;
  const int n = static_cast<int>(s.t.size());
  std::vector<float> taper(static_cast<std::size_t>(n), 1.f);
  for (int i = 0; i < n; ++i) {
    if (i < static_cast<int>(d.taper_start.size())) taper[i] *= d.taper_start[i];
    if (n - 1 - i < static_cast<int>(d.taper_end.size())) taper[i] *= d.taper_end[n - 1 - i];
  }
  detail::computeFeatures(s, d.endpoint_saturation, nullptr, taper);
  return s;
}

struct Segment {
  int exemplar = 0;
  int first = 0, last = 0;  // query samples
  float ex_first = 0;       // exemplar sample at `first`
  float step = 1;           // exemplar samples per query sample
  float scale = 1;          // query px per exemplar px
  int level = 0;            // photo-opacity pyramid level the piece is read from: levelFor(scale)
  bool mirror = false;      // used mirrored across its spine: v -> -v, left and right ribs swapped
  float vOf(float v) const { return mirror ? -v : v; }
  // Cross-dissolve at the left and right joins: centre and half-width in query samples.
  float left_p = -1e9f, left_h = 0, right_p = 1e9f, right_h = 0;
  // Seam merge: per v row, the query sample where the join's seam runs (empty: dissolve).
  std::vector<float> left_seam, right_seam;
  static constexpr float kFeather = 0.35f;  // samples each side of a seam
  static float seamAt(const std::vector<float>& seam, float v) {
    const float t = (std::clamp(v, -1.f, 1.f) + 1.f) * 0.5f;
    const int r = std::clamp(static_cast<int>(t * (seam.size() - 1) + 0.5f), 0, static_cast<int>(seam.size()) - 1);
    return seam[static_cast<std::size_t>(r)];
  }
  // A non-linear map from query to exemplar samples (a dab), as (k, exemplar sample)
  // knots; empty: linear, ex_first + (k - first) * step.
  std::vector<cv::Point2f> knots;
  float exemplarAt(float k) const {
    if (knots.empty()) return ex_first + (k - first) * step;
    std::size_t i = 1;
    while (i + 1 < knots.size() && knots[i].x < k) ++i;
    const cv::Point2f a = knots[i - 1], b = knots[i];
    const float t = b.x > a.x ? std::clamp((k - a.x) / (b.x - a.x), 0.f, 1.f) : 0.f;
    return a.y + (b.y - a.y) * t;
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
// Across-profile difference of two samples, each read mirrored (bins reversed) if so used.
float appearanceJump(const std::vector<float>& a, bool ma, const std::vector<float>& b, bool mb) {
  const std::size_t n = a.size();
  float s = 0;
  for (std::size_t i = 0; i < n; ++i) s += sq(a[ma ? n - 1 - i : i] - b[mb ? n - 1 - i : i]);
  return s;
}
// A sample's feature as used mirrored: it turns the other way.
detail::Feature mirrored(detail::Feature f) {
  f[0] = -f[0];
  return f;
}

// Viterbi over the query samples: each state is an exemplar sample, used as photographed or
// mirrored across its spine (when params.mirror_pieces). Staying on the same exemplar at the
// next sample is free; another move pays switch + appearance jump and is allowed only after
// min_piece samples. The first sample must be an exemplar's start and the last an exemplar's
// end, so the stroke's ends are photographed ends. Each state remembers its path's pieces, so
// repeating a range already used costs reuse_cost a sample (half that when the range was
// used the other way round: a mirrored copy is less plain to see, but still a copy).
std::vector<Segment> matchPiecewise(const IndexData& d, const Samples& q, const SynthesisParams& p,
                                    std::uint64_t seed, double& total_cost) {
  const int N = static_cast<int>(q.t.size());
  const int E = static_cast<int>(d.exemplars.size());
  const int M = p.mirror_pieces ? 2 : 1;  // orientations
  SplitMix rng{seed * 0x2545F4914F6CDD1Dull + 0x1234567ull};
  std::vector<float> bias(static_cast<std::size_t>(2 * E), 0.f);
  // A mirrored piece costs a little more than the same piece as photographed: mirroring is
  // for fresh material where the photographed one is used up, not a coin toss.
  for (int e = 0; e < E; ++e) {
    const float ls = std::log(std::max(q.ref_width, 1e-3f) / std::max(d.exemplars[e].samples.ref_width, 1e-3f));
    bias[2 * e] = static_cast<float>(rng.uniform()) * p.variety + p.scale_cost * ls * ls;
    bias[2 * e + 1] = bias[2 * e] + p.mirror_cost;
  }
  // Each exemplar start, as photographed and mirrored, gets its own seeded cost: the best
  // starts lie within a few percent of each other, and without it every stroke of a drawing
  // began with the same photographed block.
  std::vector<float> start_bias(static_cast<std::size_t>(2 * E), 0.f);
  for (float& b : start_bias) b = static_cast<float>(rng.uniform()) * p.start_variety;
  const int min_piece = std::clamp(N / 2 - 1, 1, std::max(1, p.min_piece));
  constexpr int kEndSlack = 1;  // samples an end state may sit from the exemplar's very end

  struct Piece {
    int e, m, i_start, parent, parent_end;
  };
  std::vector<Piece> pieces;
  struct State {
    int e, m, i;
    float cost;
    int back, run, piece;
  };
  std::vector<std::vector<State>> states(static_cast<std::size_t>(N));
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  const int K = std::max(1, std::min<int>(p.candidates, static_cast<int>(d.points.size())));
  const auto nsamples = [&](int e) { return d.exemplars[e].summary.samples; };
  // The reuse cost of (e, m, i) on the path through piece `piece`, now at sample `end` of
  // it; `current` includes that piece itself. Same orientation: reuse_cost; mirrored: half.
  const auto reuse = [&](int piece, int end, int e, int m, int i, bool current) {
    float c = 0;
    for (int j = piece; j >= 0; end = pieces[j].parent_end, j = pieces[j].parent) {
      if (j == piece && !current) continue;
      if (pieces[j].e == e && i >= pieces[j].i_start - 1 && i <= end + 1) {
        if (pieces[j].m == m) return p.reuse_cost;
        c = 0.5f * p.reuse_cost;
      }
    }
    return c;
  };
  for (int k = 0; k < N; ++k) {
    std::vector<State>& cur = states[k];
    std::unordered_map<std::uint64_t, int> seen;
    const auto add = [&](int e, int m, int i) {
      if (i < 0 || i >= nsamples(e) || m >= M) return;
      const std::uint64_t key = (std::uint64_t(e) << 33) | (std::uint64_t(m) << 32) | std::uint32_t(i);
      if (seen.emplace(key, static_cast<int>(cur.size())).second) cur.push_back({e, m, i, 0.f, -1, 0, -1});
    };
    if (k == 0) {
      for (int e = 0; e < E; ++e)
        for (int m = 0; m < M; ++m) add(e, m, 0);
    } else {
      for (int m = 0; m < M; ++m) {
        // Mirrored candidates (samples whose mirror image has the query's feature), half as
        // many: they are the fallback when the photographed ones are used up.
        d.knn(m ? mirrored(q.feature[k]) : q.feature[k], m ? std::max(1, K / 2) : K, idx, d2);
        for (std::uint32_t id : idx) add(d.points[id].first, m, d.points[id].second);
      }
      const auto& prev = states[k - 1];
      std::vector<int> order(prev.size());
      for (std::size_t j = 0; j < order.size(); ++j) order[j] = static_cast<int>(j);
      // Continuations: of every state while pieces are young, else of the best.
      const int S = k < 2 * min_piece + 2 ? static_cast<int>(order.size())
                                          : std::min<int>(p.successors, static_cast<int>(order.size()));
      std::partial_sort(order.begin(), order.begin() + S, order.end(),
                        [&](int a, int b) { return prev[a].cost < prev[b].cost; });
      for (int j = 0; j < S; ++j)
        if (std::isfinite(prev[order[j]].cost)) add(prev[order[j]].e, prev[order[j]].m, prev[order[j]].i + 1);
      // Near the end, every exemplar's end aligned with the query's.
      if (N - 1 - k <= min_piece + 2)
        for (int e = 0; e < E; ++e)
          for (int m = 0; m < M; ++m) add(e, m, nsamples(e) - 1 - (N - 1 - k));
    }
    const auto unaryOf = [&](const State& s) {
      const detail::Feature& f = d.exemplars[s.e].samples.feature[s.i];
      return dist2(q.feature[k], s.m ? mirrored(f) : f) + bias[2 * s.e + s.m] +
             p.fold_cost * d.exemplars[s.e].folded[s.i];
    };
    if (k == 0) {
      for (State& s : cur) {
        s.cost = unaryOf(s) + start_bias[2 * s.e + s.m];
        s.run = 1;
        s.piece = static_cast<int>(pieces.size());
        pieces.push_back({s.e, s.m, s.i, -1, 0});
      }
      continue;
    }
    const auto& prev = states[k - 1];
    // A switch only out of a piece at least min_piece long; only if no state at this sample
    // can be reached so (a query too twisted for the candidates) is any switch allowed.
    const auto relax = [&](State& s, int pass) {
      const IndexedExemplar& x = d.exemplars[s.e];
      float best = std::numeric_limits<float>::infinity();
      int best_j = -1;
      bool best_cont = false;
      for (std::size_t j = 0; j < prev.size(); ++j) {
        const State& r = prev[j];
        if (!std::isfinite(r.cost)) continue;
        float c = r.cost;
        const bool cont = r.e == s.e && r.m == s.m && r.i + 1 == s.i;
        if (!cont) {
          if (pass == 0 && r.run < min_piece) continue;
          const IndexedExemplar& rx = d.exemplars[r.e];
          const int next = std::min(r.i + 1, rx.summary.samples - 1);
          c += p.switch_cost + p.appearance_weight * appearanceJump(rx.appearance[next], r.m, x.appearance[s.i], s.m);
        }
        // Reuse only adds: walk the path's pieces only for a move that can still win.
        if (c < best) c += reuse(r.piece, r.i, s.e, s.m, s.i, !cont);
        if (c < best) {
          best = c;
          best_j = static_cast<int>(j);
          best_cont = cont;
        }
      }
      s.cost = best_j < 0 ? std::numeric_limits<float>::infinity() : unaryOf(s) + best;
      s.back = best_j;
      s.run = 0;
      s.piece = -1;
      if (best_j < 0) return false;
      const State& r = prev[best_j];
      if (best_cont) {
        s.run = r.run + 1;
        s.piece = r.piece;
      } else {
        s.run = 1;
        s.piece = -2 - best_j;  // a new piece, made below once the sample is settled
      }
      return true;
    };
    bool any = false;
    for (State& s : cur) any |= relax(s, 0);
    if (!any)
      for (State& s : cur) relax(s, 1);
    for (State& s : cur) {
      if (s.piece > -2) continue;
      const State& r = prev[static_cast<std::size_t>(-2 - s.piece)];
      s.piece = static_cast<int>(pieces.size());
      pieces.push_back({s.e, s.m, s.i, r.piece, r.i});
    }
  }
  // The best end state: an exemplar's end, after a piece long enough when one is.
  int j = -1;
  for (int pass = 0; pass < 3 && j < 0; ++pass) {
    const auto& last = states[N - 1];
    for (std::size_t t = 0; t < last.size(); ++t) {
      const State& s = last[t];
      if (!std::isfinite(s.cost)) continue;
      if (pass < 2 && s.i < nsamples(s.e) - 1 - kEndSlack) continue;
      if (pass < 1 && s.run < min_piece) continue;
      if (j < 0 || s.cost < last[j].cost) j = static_cast<int>(t);
    }
  }
  if (j < 0) throw GeometryError("no exemplar piece fits the stroke");
  total_cost = states[N - 1][j].cost;
  struct At {
    int e, m, i;
  };
  std::vector<At> path(static_cast<std::size_t>(N));
  for (int k = N - 1; k >= 0; --k) {
    const State& s = states[k][j];
    path[k] = {s.e, s.m, s.i};
    j = s.back;
  }
  std::vector<Segment> segs;
  for (int k = 0; k < N; ++k) {
    if (!segs.empty() && segs.back().exemplar == path[k].e && segs.back().mirror == (path[k].m != 0) &&
        std::lround(segs.back().ex_first) + (k - segs.back().first) == path[k].i) {
      segs.back().last = k;
      continue;
    }
    Segment s;
    s.exemplar = path[k].e;
    s.mirror = path[k].m != 0;
    s.first = s.last = k;
    s.ex_first = static_cast<float>(path[k].i);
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
  s.step = N > 1 ? float(d.exemplars[e].summary.samples - 1) / float(N - 1) : 1.f;
  return {s};
}

// A dab: one whole exemplar, among the three stubbiest (seeded): its start and its end
// pressed a little, its body pressed along to fit between them, scaled to the brush across.
std::vector<Segment> matchDab(const IndexData& d, int N, std::uint64_t seed, bool mirror_ok) {
  std::vector<int> order(d.exemplars.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  const auto aspect = [&](int e) { return d.exemplars[e].summary.length / d.exemplars[e].summary.median_width; };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return aspect(a) < aspect(b); });
  SplitMix rng{seed * 0x9E3779B97F4A7C15ull + 7};
  const int e = order[static_cast<std::size_t>(rng.next() % std::min<std::size_t>(3, order.size()))];
  Segment s;
  s.exemplar = e;
  s.mirror = mirror_ok && (rng.next() & 1) != 0;
  s.first = 0;
  s.last = N - 1;
  const int n = d.exemplars[e].summary.samples;
  s.step = N > 1 ? float(n - 1) / float(N - 1) : 1.f;
  // The ends: the extension and two samples more, unless the dab is too short for them.
  const int m = std::min({(N - 1) / 2, (n - 1) / 2, static_cast<int>(0.5 * detail::kSamplesPerWidth) + 2});
  // Each end is pressed just enough that its taper (to 70% of the median width) fits in the
  // dab's end, up to 2.5x: a long taper kept at its own scale is a thin tip on a wide body
  // (a diamond), a blunt end pressed is cut straight.
  const IndexedExemplar& x = d.exemplars[e];
  const auto taper = [&](int from, int dir) {
    int j = 0;
    while (j < n / 2 && x.samples.width[from + dir * j] < 0.7f * x.samples.ref_width) ++j;
    return std::clamp(float(j) / std::max(1, m), 1.f, std::min(2.5f, 0.4f * float(n - 1) / std::max(1, m)));
  };
  const float c0 = taper(0, 1), c1 = taper(n - 1, -1);
  if (m > 0 && N - 1 - m > m)
    s.knots = {{0.f, 0.f}, {float(m), c0 * m}, {float(N - 1 - m), float(n - 1) - c1 * m}, {float(N - 1), float(n - 1)}};
  return {s};
}

void planJoins(const IndexData& d, std::vector<Segment>& segs, int overlap) {
  for (std::size_t s = 0; s + 1 < segs.size(); ++s) {
    Segment& a = segs[s];
    Segment& b = segs[s + 1];
    const float p = a.last + 0.5f;
    const float a_max = a.first + (d.exemplars[a.exemplar].summary.samples - 1 - a.ex_first) / a.step;
    const float b_min = b.first - b.ex_first / b.step;
    const float h = std::max(0.f, std::min({float(overlap), a_max - p, p - b_min}));
    a.right_p = b.left_p = p;
    a.right_h = b.left_h = h;
  }
}

// Bilinear lookup in an exemplar's opacity grid at (exemplar sample, v), v in
// -kVMargin..kVMargin: the piece as photographed, its outline and gaps included.
float sampleOpacity(const IndexedExemplar& x, float ie, float v) {
  const cv::Mat& A = x.opacity;
  const float c = std::clamp(ie, 0.f, float(x.summary.samples - 1)) * x.texels_per_sample;
  const float r = std::clamp((v / detail::kVMargin + 1.f) * 0.5f, 0.f, 1.f) * (A.rows - 1);
  const int c0 = std::min(static_cast<int>(c), A.cols - 2), r0 = std::min(static_cast<int>(r), A.rows - 2);
  const float fc = c - c0, fr = r - r0;
  const float* p0 = A.ptr<float>(r0);
  const float* p1 = A.ptr<float>(r0 + 1);
  return (p0[c0] * (1 - fc) + p0[c0 + 1] * fc) * (1 - fr) + (p1[c0] * (1 - fc) + p1[c0 + 1] * fc) * fr;
}

// Opacity at (exemplar sample, v) read from the photo's crop frame (one cubic resampling)
// at the point the grid would hold there (detail::photoPoint), from pyramid level `level`
// (Segment::level). Falls back to the grid where there is no photo frame.
float sampleOpacityPhoto(const IndexedExemplar& x, float ie, float v, int level) {
  if (x.photo_opacity.empty()) return sampleOpacity(x, ie, v);
  const int n = static_cast<int>(x.samples.t.size());
  const float c = std::clamp(ie, 0.f, float(n - 1));
  const int k = std::min(static_cast<int>(c), n - 2);
  const cv::Point2f q = detail::photoPoint(x.samples, k, c - k, std::clamp(v, -detail::kVMargin, detail::kVMargin));
  const int lv = std::min(level, static_cast<int>(x.photo_opacity.size()) - 1);
  const cv::Mat& A = x.photo_opacity[static_cast<std::size_t>(lv)];
  const float f = 1.f / float(1 << lv);
  return detail::catmullRom8(A, q.x * f, q.y * f);
}

// The pyramid level for a piece painted at `scale` canvas px per photo px: the finest level
// that is not sampled more sparsely than one texel a canvas px.
int levelFor(float scale) {
  return scale >= 1.f ? 0 : static_cast<int>(std::floor(std::log2(1.f / std::max(scale, 1e-3f))));
}

float lerpAt(const std::vector<float>& a, float i) {
  const float c = std::clamp(i, 0.f, float(a.size() - 1));
  const int i0 = std::min(static_cast<int>(c), static_cast<int>(a.size()) - 2);
  const float f = c - i0;
  return a[i0] * (1 - f) + a[i0 + 1] * f;
}

// The query's ribs from its pieces: each sample takes the matched exemplar samples' rib
// lengths, scaled by the piece's scale and the pressure, blended across joins as the
// texture is. The stroke's outline is the exemplars', not a ribbon of the pen's width.
Samples ribsFromPieces(const IndexData& d, const Samples& q, std::vector<Segment>& segs, bool explicit_widths) {
  const int N = static_cast<int>(q.t.size());
  for (Segment& s : segs) {
    s.scale = q.spacing / (d.exemplars[s.exemplar].samples.spacing * s.step);
    s.level = levelFor(s.scale);
  }
  std::vector<float> hl(static_cast<std::size_t>(N), 0.f), hr(static_cast<std::size_t>(N), 0.f);
  const float hw = 0.5f * q.ref_width / d.paint_fraction;
  int ext = 0;  // samples of the start extension (before the first rib)
  while (ext < N && q.arc[ext] < 0.f) ++ext;
  // Explicit widths are the outline's course: smoothed over about a width, since a width
  // measured rib by rib on a ragged stroke would step the outline twice over.
  std::vector<float> course(q.width);
  if (explicit_widths) {
    const int h = static_cast<int>(detail::kSamplesPerWidth / 2);
    for (int k = 0; k < N; ++k) {
      double acc = 0;
      int cnt = 0;
      for (int j = std::max(0, k - h); j <= std::min(N - 1, k + h); ++j) acc += q.width[j], ++cnt;
      course[k] = float(acc / cnt);
    }
  }
  // Pressure narrows the piece; within 1.5 widths of either end it holds the value it has
  // there, so the end taper is the exemplar's own and not pressure's on top of it.
  const int zone = static_cast<int>(1.5 * detail::kSamplesPerWidth) + ext;
  for (int k = 0; k < N; ++k) {
    float wl = 0, wr = 0, ws = 0;
    for (const Segment& s : segs) {
      const float w = segs.size() == 1 ? 1.f : s.weight(float(k), 0.f);
      if (w <= 0.f) continue;
      const IndexedExemplar& x = d.exemplars[s.exemplar];
      const float ie = s.exemplarAt(float(k));
      // A mirrored piece's left side is the exemplar's right.
      const auto& rib_l = s.mirror ? x.rib_right : x.rib_left;
      const auto& rib_r = s.mirror ? x.rib_left : x.rib_right;
      if (explicit_widths) {
        // The query's own width profile, with the piece's raggedness on it.
        const float hq = 0.5f * course[k] / d.paint_fraction;
        wl += w * hq * lerpAt(rib_l, ie) / lerpAt(s.mirror ? x.course_right : x.course_left, ie);
        wr += w * hq * lerpAt(rib_r, ie) / lerpAt(s.mirror ? x.course_left : x.course_right, ie);
      } else {
        // Across, the piece scales with the query's width over the exemplar's (not the
        // spacings' ratio: a query under 15 px wide has its spacing clamped at 1.5 px).
        const float across = q.ref_width / d.paint_fraction / x.median_rib_width;
        wl += w * across * lerpAt(rib_l, ie);
        wr += w * across * lerpAt(rib_r, ie);
      }
      ws += w;
    }
    const int kp = std::clamp(k, std::min(zone, N - 1), std::max(0, std::max(zone, N - 1 - zone)));
    const float pr = std::clamp(q.width[std::min(kp, N - 1)] / std::max(1e-3f, q.ref_width), 0.05f, 4.f);
    const float f = explicit_widths ? 1.f : pr;
    hl[k] = (ws > 0 ? wl / ws : hw) * f;
    hr[k] = (ws > 0 ? wr / ws : hw) * f;
  }
  // Rib lengths one sample apart can jump on a ragged exemplar outline; one light pass.
  std::vector<float> sl = hl, sr = hr;
  for (int k = 1; k + 1 < N; ++k) {
    sl[k] = 0.25f * hl[k - 1] + 0.5f * hl[k] + 0.25f * hl[k + 1];
    sr[k] = 0.25f * hr[k - 1] + 0.5f * hr[k] + 0.25f * hr[k + 1];
  }
  Samples out = q;
  for (int k = 0; k < N; ++k) {
    const cv::Point2f a = q.t[std::max(0, k - 1)].x, b = q.t[std::min(N - 1, k + 1)].x;
    cv::Point2f t = b - a;
    const float tn = std::hypot(t.x, t.y);
    t = tn > 1e-6f ? t * (1.f / tn) : cv::Point2f(1, 0);
    const cv::Point2f nl(t.y, -t.x);  // left of travel (geometry.hpp)
    out.t[k].l = q.t[k].x + nl * sl[k];
    out.t[k].r = q.t[k].x - nl * sr[k];
  }
  return out;
}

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
        const float oa = sampleOpacity(d.exemplars[a.exemplar], a.exemplarAt(k), a.vOf(v));
        const float ob = sampleOpacity(d.exemplars[b.exemplar], b.exemplarAt(k), b.vOf(v));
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

// Rasterizes the query's rib quads, widened to v = +-vmax, into (sample index, v): uv is
// the top layer, under the layer a later pass of a self-crossing stroke covered (NaN where
// none). Within a pass, where ribs fold at tight curves the sample nearer the spine wins;
// a pass more than `cross` samples later lies over the earlier one, as it was laid down.
void rasterizeQueryUV(const Samples& q, cv::Rect rect, float vmax, float cross, cv::Mat& uv, cv::Mat* under,
                      std::vector<cv::Vec2i>& spans) {
  uv.create(rect.size(), CV_32FC2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  uv.setTo(cv::Scalar(nan, nan));
  if (under) {
    under->create(rect.size(), CV_32FC2);
    under->setTo(cv::Scalar(nan, nan));
  }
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
      cv::Vec2f* urow = under ? under->ptr<cv::Vec2f>(y - rect.y) : nullptr;
      cv::Vec2i& span = spans[y - rect.y];
      for (int x = x0; x <= x1; ++x) {
        const float w1 = ((x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (y - p0.y)) * inv;
        const float w2 = ((p1.x - p0.x) * (y - p0.y) - (x - p0.x) * (p1.y - p0.y)) * inv;
        const float w0 = 1.f - w1 - w2;
        if (w0 < eps || w1 < eps || w2 < eps) continue;
        const cv::Vec2f val(w0 * a0[0] + w1 * a1[0] + w2 * a2[0], w0 * a0[1] + w1 * a1[1] + w2 * a2[1]);
        cv::Vec2f& px = row[x - rect.x];
        if (!std::isnan(px[0])) {
          if (val[0] - px[0] > cross) {
            if (urow) urow[x - rect.x] = px;  // a later pass over an earlier one
          } else if (std::abs(val[1]) >= std::abs(px[1])) {
            continue;
          }
        }
        px = val;
        span[0] = std::min(span[0], x - rect.x);
        span[1] = std::max(span[1], x - rect.x);
      }
    }
  };
  for (std::size_t k = 0; k + 1 < q.t.size(); ++k) {
    const Sample& a = q.t[k];
    const Sample& b = q.t[k + 1];
    const float ka = float(k), kb = float(k + 1);
    const cv::Point2f al = a.x + (a.l - a.x) * vmax, ar = a.x + (a.r - a.x) * vmax;
    const cv::Point2f bl = b.x + (b.l - b.x) * vmax, br = b.x + (b.r - b.x) * vmax;
    tri(a.x, b.x, bl, {ka, 0}, {kb, 0}, {kb, -vmax});
    tri(a.x, bl, al, {ka, 0}, {kb, -vmax}, {ka, -vmax});
    tri(a.x, b.x, br, {ka, 0}, {kb, 0}, {kb, vmax});
    tri(a.x, br, ar, {ka, 0}, {kb, vmax}, {ka, vmax});
  }
}

// Pixels the query's quads can reach, limited to `clip` when given.
cv::Rect queryRect(const Samples& q, float vmax, cv::Rect clip) {
  float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
  for (const Sample& s : q.t)
    for (const cv::Point2f& p : {s.x, s.x + (s.l - s.x) * vmax, s.x + (s.r - s.x) * vmax}) {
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

// Opacity at query (sample k, v) from the pieces covering k: their exemplars' opacity at
// the matching exemplar sample, cross-dissolved at the joins.
struct PieceSampler {
  const IndexData& d;
  const std::vector<Segment>& segs;
  std::vector<std::vector<int>> at;  // segments with weight at each interval [k, k+1]
  PieceSampler(const IndexData& data, const std::vector<Segment>& s, int N) : d(data), segs(s) {
    at.resize(static_cast<std::size_t>(N));
    for (std::size_t i = 0; i < segs.size(); ++i) {
      const float lo = segs[i].left_h > 0 ? segs[i].left_p - segs[i].left_h : (i == 0 ? 0.f : segs[i].left_p);
      const float hi = segs[i].right_h > 0 ? segs[i].right_p + segs[i].right_h
                                           : (i + 1 == segs.size() ? float(N) : segs[i].right_p);
      for (int k = std::max(0, static_cast<int>(std::floor(lo)) - 1);
           k < std::min(N, static_cast<int>(std::ceil(hi)) + 1); ++k)
        at[k].push_back(static_cast<int>(i));
    }
  }
  // Where two pieces cross-dissolve and disagree (one paints, the other shows paper: their
  // outlines or dry gaps differ), a linear dissolve lays a half-opaque ghost of each. There
  // the pixel goes to the piece that weighs more (a cut at the dissolve's middle); where
  // they agree (dense in both), it dissolves. The share of the cut is the disagreement:
  // |a1 - a2| = 1 cuts, 0.3 (streaks in dense paint) cuts a third and dissolves the rest.
  float operator()(float k, float v) const {
    const int ki = std::clamp(static_cast<int>(k), 0, static_cast<int>(at.size()) - 1);
    float acc = 0, wsum = 0, lo = 1, hi = 0;
    int n = 0;
    for (int s : at[ki]) {
      const Segment& sg = segs[s];
      const float w = segs.size() == 1 ? 1.f : sg.weight(k, v);
      if (w <= 0.f) continue;
      const float a = sampleOpacityPhoto(d.exemplars[sg.exemplar], sg.exemplarAt(k), sg.vOf(v), sg.level);
      acc += w * a;
      wsum += w;
      lo = std::min(lo, a);
      hi = std::max(hi, a);
      ++n;
    }
    if (wsum <= 0) return 0.f;
    const float m = acc / wsum;
    if (n < 2 || !cut_disagreements) return m;
    const float dis = std::clamp(hi - lo, 0.f, 1.f);
    const float cut = m >= 0.5f * (lo + hi) ? hi : lo;
    return m + dis * (cut - m);
  }
  bool cut_disagreements = true;
  /// The pieces' chroma deviation (premultiplied by opacity, chroma.hpp) at (k, v), weighted
  /// as the opacity is, so colour and opacity cross-dissolve together.
  cv::Vec3f chroma(float k, float v) const {
    const int ki = std::clamp(static_cast<int>(k), 0, static_cast<int>(at.size()) - 1);
    cv::Vec3f acc(0, 0, 0);
    float wsum = 0;
    for (int s : at[ki]) {
      const Segment& sg = segs[s];
      const float w = segs.size() == 1 ? 1.f : sg.weight(k, v);
      if (w <= 0.f) continue;
      acc += w * detail::sampleChroma(d.exemplars[sg.exemplar], sg.exemplarAt(k), sg.vOf(v));
      wsum += w;
    }
    return wsum > 0 ? acc * (1.f / wsum) : cv::Vec3f(0, 0, 0);
  }
};

// Gradient-domain compositing across each seam (§5.1 after Kwatra et al. 2003): in the
// join's strip the opacity is re-solved so that its gradients are the owning piece's (the
// mean of both pieces' across the seam itself), with the strip's border fixed to what the
// seam merge laid there. A piece that is denser than its neighbour no longer leaves a step
// at the seam; the texture on either side is kept. One sparse SPD solve per join (Eigen).
void blendSeamsInGradientDomain(const IndexData& d, const std::vector<Segment>& segs, const cv::Mat& k_of,
                                const cv::Mat& v_of, cv::Mat& alpha) {
  const int W = alpha.cols, H = alpha.rows;
  for (std::size_t j = 0; j + 1 < segs.size(); ++j) {
    const Segment& a = segs[j];
    const Segment& b = segs[j + 1];
    if (a.right_seam.empty() || a.right_h <= 0.5f) continue;
    const float k0 = a.right_p - a.right_h, k1 = a.right_p + a.right_h;
    cv::Mat id(H, W, CV_32S, cv::Scalar(-1));
    std::vector<cv::Point> px;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const float k = k_of.at<float>(y, x);
        if (!std::isnan(k) && k > k0 && k < k1) {
          id.at<int>(y, x) = static_cast<int>(px.size());
          px.emplace_back(x, y);
        }
      }
    if (px.size() < 4) continue;
    const auto piece = [&](const Segment& s, int x, int y) {
      return sampleOpacityPhoto(d.exemplars[s.exemplar], s.exemplarAt(k_of.at<float>(y, x)), s.vOf(v_of.at<float>(y, x)),
                                s.level);
    };
    std::vector<float> oa(px.size()), ob(px.size());
    std::vector<char> own_a(px.size());
    for (std::size_t i = 0; i < px.size(); ++i) {
      oa[i] = piece(a, px[i].x, px[i].y);
      ob[i] = piece(b, px[i].x, px[i].y);
      own_a[i] = k_of.at<float>(px[i]) < Segment::seamAt(a.right_seam, v_of.at<float>(px[i]));
    }
    const int n = static_cast<int>(px.size());
    std::vector<Eigen::Triplet<double>> t;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      int deg = 0;
      for (const cv::Point dlt : {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
        const cv::Point q = px[i] + dlt;
        if (q.x < 0 || q.y < 0 || q.x >= W || q.y >= H || std::isnan(k_of.at<float>(q))) continue;
        ++deg;
        const int m = id.at<int>(q);
        if (m < 0) {
          rhs[i] += alpha.at<float>(q);  // the strip's border: fixed
          // Guidance to the border from the owner at i.
          const float g = own_a[i] ? oa[i] - piece(a, q.x, q.y) : ob[i] - piece(b, q.x, q.y);
          rhs[i] += g;
          continue;
        }
        t.emplace_back(i, m, -1.0);
        const float g = own_a[i] == own_a[m] ? (own_a[i] ? oa[i] - oa[m] : ob[i] - ob[m])
                                             : 0.5f * ((oa[i] - oa[m]) + (ob[i] - ob[m]));
        rhs[i] += g;
      }
      t.emplace_back(i, i, double(std::max(deg, 1)));
    }
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(t.begin(), t.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
    if (solver.info() != Eigen::Success) continue;
    const Eigen::VectorXd f = solver.solve(rhs);
    if (solver.info() != Eigen::Success) continue;
    for (int i = 0; i < n; ++i) alpha.at<float>(px[i]) = std::clamp(float(f[i]), 0.f, 1.f);
  }
}

// Samples apart beyond which two passes over one pixel are a self-crossing, not a fold.
constexpr float kCrossSamples = float(1.5 * detail::kSamplesPerWidth);

}  // namespace

SynthesizedStroke synthesizeStroke(const MediumIndex& index, const StrokeQuery& query, Rgb8 colour,
                                   const SynthesisParams& params, cv::Rect clip) {
  const IndexData& d = index.data();
  const QueryPath path = preparePath(d, query, params);
  const Samples q0 = querySamples(d, path);
  const int N = static_cast<int>(q0.t.size());
  SynthesizedStroke out;
  out.query_samples = N;
  std::vector<Segment> segs;
  if (params.naive) {
    segs = matchNaive(d, N, query.seed);
  } else if (path.dab) {
    segs = matchDab(d, N, query.seed, params.mirror_pieces);
  } else {
    segs = matchPiecewise(d, q0, params, query.seed, out.cost);
  }
  planJoins(d, segs, std::max(0, params.overlap_samples));
  const Samples q = ribsFromPieces(d, q0, segs, path.explicit_widths);
  if (params.merge == MergeMode::Seam) planSeams(d, segs);
  for (const Segment& s : segs) {
    const IndexedExemplar& x = d.exemplars[s.exemplar];
    out.segments.push_back({x.summary.name, x.summary.id, s.first, s.last, s.ex_first,
                            s.ex_first + (s.last - s.first) * s.step, s.scale, s.mirror});
  }

  const float vmax = detail::kVMargin;
  out.rect = queryRect(q, vmax, clip);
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
  cv::Mat under;
  rasterizeQueryUV(q, rect, vmax, kCrossSamples, out.uv, &under, spans);
  PieceSampler opacity(d, segs, N);
  opacity.cut_disagreements = params.cut_disagreements;
  const bool gradient_domain = params.merge == MergeMode::Seam && params.gradient_domain && segs.size() > 1;
  cv::Mat raw_k, raw_v;  // the top layer's (sample, v), for the gradient-domain step
  if (gradient_domain) {
    std::vector<cv::Mat> ch;
    cv::split(out.uv, ch);
    raw_k = ch[0];
    raw_v = cv::max(cv::min(ch[1], vmax), -vmax);
  }
  out.Q = cv::Mat::zeros(rect.size(), CV_8UC1);
  out.alpha = cv::Mat::zeros(rect.size(), CV_32F);
  if (params.colour_model == SynthesisParams::ColourModel::Full &&
      std::any_of(segs.begin(), segs.end(), [&](const Segment& s) { return !d.exemplars[s.exemplar].chroma.empty(); }))
    out.chroma = cv::Mat::zeros(rect.size(), CV_32FC3);
  const float inv_n = N > 1 ? 1.f / float(N - 1) : 0.f;
  for (int y = 0; y < rect.height; ++y) {
    cv::Vec2f* uvr = out.uv.ptr<cv::Vec2f>(y);
    const cv::Vec2f* ur = under.ptr<cv::Vec2f>(y);
    uchar* qr = out.Q.ptr<uchar>(y);
    float* ar = out.alpha.ptr<float>(y);
    for (int x = spans[y][0]; x <= spans[y][1]; ++x) {
      const float k = uvr[x][0];
      if (std::isnan(k)) continue;
      float a = opacity(k, std::clamp(uvr[x][1], -vmax, vmax));
      const float a_top = a;
      // A self-crossing: the later pass is laid over the earlier one.
      if (!std::isnan(ur[x][0])) a = 1.f - (1.f - a) * (1.f - opacity(ur[x][0], std::clamp(ur[x][1], -vmax, vmax)));
      if (!out.chroma.empty() && a > 1.f / 255.f) {
        cv::Vec3f c = opacity.chroma(k, std::clamp(uvr[x][1], -vmax, vmax));
        if (!std::isnan(ur[x][0])) c += (1.f - a_top) * opacity.chroma(ur[x][0], std::clamp(ur[x][1], -vmax, vmax));
        out.chroma.at<cv::Vec3f>(y, x) = c;
      }
      uvr[x] = cv::Vec2f(std::clamp(k * inv_n, 0.f, 1.f), std::clamp(uvr[x][1], -1.f, 1.f));
      if (a > 1.f / 255.f) {
        qr[x] = 255;
        ar[x] = a;
      }
    }
  }
  if (gradient_domain) {
    blendSeamsInGradientDomain(d, segs, raw_k, raw_v, out.alpha);
    out.Q = out.alpha > 1.f / 255.f;
  }
  return out;
}

SynthesizedStroke strokeFootprint(const MediumIndex& index, const StrokeQuery& query, const SynthesisParams& params,
                                  cv::Rect clip) {
  const IndexData& d = index.data();
  const Samples q = querySamples(d, preparePath(d, query, params));
  const int N = static_cast<int>(q.t.size());
  SynthesizedStroke out;
  out.query_samples = N;
  out.rect = queryRect(q, 1.f, clip);
  out.shape = shapeOf(q);
  if (out.rect.empty()) return out;
  std::vector<cv::Vec2i> spans;
  rasterizeQueryUV(q, out.rect, 1.f, kCrossSamples, out.uv, nullptr, spans);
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
