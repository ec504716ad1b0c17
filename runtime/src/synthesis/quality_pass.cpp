// The quality pass (§5.2): constrained multiscale patch synthesis over a synthesized stroke.
//
// Patch search: exact kd-tree kNN (nanoflann, BSD, already the index's tree) over patch
// descriptors projected on their principal axes (PCA), with the warp correspondence appended
// as two weighted coordinates. The paper's constraints are filters: each index mask (interior,
// boundary) has its own tree, so an interior patch can only be matched from an exemplar's
// interior; rotations outside a class's window are never indexed; a match further than the
// distance constraint from the warp's correspondence is passed over for the next neighbour.
// Not PatchMatch (randomized correspondence, Adobe patents): the search here is the classic
// nearest-neighbour search of texture synthesis (Wei & Levoy 2000 used tree-structured VQ;
// kd-trees over PCA patches are as old), deterministic, and its cost is known in advance.
#include "realbrush/runtime/quality_pass.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <nanoflann.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "index_data.hpp"

namespace realbrush::runtime {

namespace {

using detail::IndexedExemplar;

constexpr float kPi = 3.14159265358979f;

cv::Point2f unit(cv::Point2f d) {
  const float n = std::hypot(d.x, d.y);
  return n > 1e-6f ? d * (1.f / n) : cv::Point2f(1, 0);
}
cv::Point2f rotate(cv::Point2f a, float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return {c * a.x - s * a.y, s * a.x + c * a.y};
}
float dot(cv::Point2f a, cv::Point2f b) { return a.x * b.x + a.y * b.y; }

// A unit frame at a sample: tangent along travel, normal towards the left rib (v < 0).
struct Frame {
  cv::Point2f t, n;
};
Frame frameOf(cv::Point2f along, cv::Point2f to_left) {
  Frame f;
  f.t = unit(along);
  f.n = {-f.t.y, f.t.x};
  if (dot(f.n, to_left) < 0) f.n = -f.n;
  return f;
}

std::uint64_t mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
float unitFraction(std::uint64_t z) { return float(mix(z) >> 40) * (1.f / 16777216.f); }

// Bilinear reads, 0 outside the image.
inline float read8(const cv::Mat& A, float x, float y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < -1 || y0 < -1 || x0 >= A.cols || y0 >= A.rows) return 0.f;
  const float fx = x - x0, fy = y - y0;
  const auto at = [&](int xx, int yy) -> float {
    return xx < 0 || yy < 0 || xx >= A.cols || yy >= A.rows ? 0.f : float(A.ptr<std::uint8_t>(yy)[xx]);
  };
  return ((at(x0, y0) * (1 - fx) + at(x0 + 1, y0) * fx) * (1 - fy) +
          (at(x0, y0 + 1) * (1 - fx) + at(x0 + 1, y0 + 1) * fx) * fy) *
         (1.f / 255.f);
}
inline float readF(const cv::Mat& A, float x, float y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < -1 || y0 < -1 || x0 >= A.cols || y0 >= A.rows) return 0.f;
  const float fx = x - x0, fy = y - y0;
  const auto at = [&](int xx, int yy) -> float {
    return xx < 0 || yy < 0 || xx >= A.cols || yy >= A.rows ? 0.f : A.ptr<float>(yy)[xx];
  };
  return (at(x0, y0) * (1 - fx) + at(x0 + 1, y0) * fx) * (1 - fy) +
         (at(x0, y0 + 1) * (1 - fx) + at(x0 + 1, y0 + 1) * fx) * fy;
}

// Index masks: distance from the mask's boundary, and the interior threshold tau * max.
struct IndexMask {
  cv::Mat dist;  // CV_32F
  float threshold = 0;
};
IndexMask indexMask(const cv::Mat& mask8, float tau) {
  IndexMask m;
  cv::Mat padded;
  // Pad with background so a mask touching the frame still has a boundary there.
  cv::copyMakeBorder(mask8, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat d;
  cv::distanceTransform(padded, d, cv::DIST_L2, 3);
  m.dist = d(cv::Rect(1, 1, mask8.cols, mask8.rows)).clone();
  double mx = 0;
  cv::minMaxLoc(m.dist, nullptr, &mx);
  m.threshold = tau * float(mx);
  return m;
}

// An exemplar as a source: its index mask and a frame per sample.
struct SourceExemplar {
  IndexMask mask;
  std::vector<Frame> frames;
};
SourceExemplar sourceOf(const IndexedExemplar& x, float tau) {
  SourceExemplar s;
  s.mask = indexMask(x.photo_opacity[0] > 0, tau);
  const auto& t = x.samples.t;
  const std::size_t n = t.size();
  s.frames.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const cv::Point2f a = t[k > 0 ? k - 1 : 0].x, b = t[std::min(n - 1, k + 1)].x;
    s.frames[k] = frameOf(b - a, t[k].l - t[k].x);
  }
  return s;
}

// A candidate source patch: where it is read (pyramid level, centre, the level-px steps for
// one target px along and across the stroke) and where the warp would have put it.
struct Source {
  int exemplar;
  int level;
  cv::Point2f centre, along, across;
  float pos_along, pos_across;  // the query frame position it corresponds to, canvas px
  float turn;                   // radians off the brush's principal angle
};

struct Cloud {
  const std::vector<float>* pts;
  std::size_t dims;
  std::size_t kdtree_get_point_count() const { return pts->size() / dims; }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i * dims + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, -1, std::uint32_t>;

// One index mask's searchable patches at one scale.
struct ClassIndex {
  std::vector<int> source;   // into the level's sources
  std::vector<float> points; // PCA coordinates + weighted position, dims each
  Cloud cloud{nullptr, 1};
  std::unique_ptr<Tree> tree;
};

// A pixel being synthesized at one scale.
struct Target {
  int x, y;
  Frame f;
  float pos_along, pos_across;
  bool interior;
};

// The stroke's own frame per full-size pixel: query sample k, v (past the ribs too), class.
struct StrokeFrame {
  cv::Mat k, v;  // CV_32F, NaN outside
  IndexMask mask;
  std::vector<Frame> frames;  // per query sample
  std::vector<float> rib;     // per query sample, |l - x| + |r - x|
  float spacing = 1, half_width = 1, width = 1;
};

StrokeFrame strokeFrameOf(const SynthesizedStroke& s, float tau) {
  StrokeFrame sf;
  const auto& t = s.shape.samples;
  const int N = static_cast<int>(t.size());
  sf.frames.resize(static_cast<std::size_t>(N));
  sf.rib.resize(static_cast<std::size_t>(N));
  double len = 0;
  std::vector<float> ribs;
  for (int k = 0; k < N; ++k) {
    const cv::Point2f a = t[std::max(0, k - 1)].x, b = t[std::min(N - 1, k + 1)].x;
    sf.frames[k] = frameOf(b - a, t[k].l - t[k].x);
    sf.rib[k] = float(cv::norm(t[k].l - t[k].x) + cv::norm(t[k].r - t[k].x));
    ribs.push_back(sf.rib[k]);
    if (k > 0) len += cv::norm(t[k].x - t[k - 1].x);
  }
  sf.spacing = N > 1 ? float(len / (N - 1)) : 1.f;
  std::nth_element(ribs.begin(), ribs.begin() + ribs.size() / 2, ribs.end());
  sf.width = std::max(1.f, ribs[ribs.size() / 2]);
  sf.half_width = 0.5f * sf.width;
  sf.mask = indexMask(s.Q, tau);
  const cv::Size size = s.uv.size();
  sf.k.create(size, CV_32F);
  sf.v.create(size, CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < size.height; ++y) {
    const cv::Vec2f* uv = s.uv.ptr<cv::Vec2f>(y);
    float* kr = sf.k.ptr<float>(y);
    float* vr = sf.v.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      if (std::isnan(uv[x][0])) {
        kr[x] = vr[x] = nan;
        continue;
      }
      const float k = uv[x][0] * float(N - 1);
      float v = uv[x][1];
      // u,v keeps v within -1..1; past the ribs (ragged sides, trails) it is measured here.
      if (std::abs(v) > 0.999f) {
        const int ki = std::clamp(static_cast<int>(std::lround(k)), 0, N - 1);
        const cv::Point2f p(float(s.rect.x + x), float(s.rect.y + y));
        const float off = dot(p - t[ki].x, sf.frames[ki].n);  // > 0 towards the left rib
        const float side = float(cv::norm((v < 0 ? t[ki].l : t[ki].r) - t[ki].x));
        if (side > 1e-3f) v = std::copysign(std::max(1.f, std::abs(off) / side), v);
      }
      kr[x] = k;
      vr[x] = v;
    }
  }
  return sf;
}

// The rotations a class may use about the principal angle: 0, every step, the window's ends.
std::vector<float> rotationsWithin(float window_deg, float step_deg) {
  std::vector<float> r{0.f};
  const float step = std::max(1.f, step_deg);
  for (float a = step; a < window_deg - 1e-3f; a += step) r.insert(r.end(), {a, -a});
  if (window_deg > 0) r.insert(r.end(), {window_deg, -window_deg});
  for (float& a : r) a *= kPi / 180.f;
  return r;
}

// Local colour transfer (after Pitié et al. 2007) on overlapping w x w windows: in each,
// the current opacities take the initial guess's distribution (1D: the rank-preserving map,
// the exact optimal transport); overlaps are blended with tent weights.
void matchDensityLocally(cv::Mat& E, const cv::Mat& initial, const cv::Mat& mask, int w) {
  const int W = E.cols, H = E.rows, h = w / 2, stride = std::max(1, h);
  cv::Mat acc = cv::Mat::zeros(E.size(), CV_32F), wsum = cv::Mat::zeros(E.size(), CV_32F);
  std::vector<std::pair<float, int>> cur;
  std::vector<float> ref;
  for (int cy = 0; cy < H + stride; cy += stride)
    for (int cx = 0; cx < W + stride; cx += stride) {
      cur.clear();
      ref.clear();
      for (int y = std::max(0, cy - h); y <= std::min(H - 1, cy + h); ++y)
        for (int x = std::max(0, cx - h); x <= std::min(W - 1, cx + h); ++x)
          if (mask.at<uchar>(y, x)) {
            cur.emplace_back(E.at<float>(y, x), y * W + x);
            ref.push_back(initial.at<float>(y, x));
          }
      if (cur.size() < 2) continue;
      std::sort(cur.begin(), cur.end());
      std::sort(ref.begin(), ref.end());
      for (std::size_t i = 0; i < cur.size(); ++i) {
        const int y = cur[i].second / W, x = cur[i].second % W;
        const float wt = float(h + 1 - std::abs(x - cx)) * float(h + 1 - std::abs(y - cy));
        if (wt <= 0) continue;
        acc.at<float>(y, x) += wt * ref[i];
        wsum.at<float>(y, x) += wt;
      }
    }
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (mask.at<uchar>(y, x) && wsum.at<float>(y, x) > 0) E.at<float>(y, x) = acc.at<float>(y, x) / wsum.at<float>(y, x);
}

}  // namespace

QualityReport refineStroke(const MediumIndex& index, SynthesizedStroke& stroke, std::uint64_t seed,
                           const QualityParams& p) {
  const auto t0 = std::chrono::steady_clock::now();
  QualityReport report;
  const detail::IndexData& d = index.data();
  if (stroke.rect.empty() || stroke.alpha.empty() || stroke.segments.empty() || stroke.shape.samples.size() < 2 ||
      cv::countNonZero(stroke.Q) == 0)
    return report;
  // The pieces' exemplars, by id (the trace names them so).
  std::unordered_map<std::int64_t, int> by_id;
  for (std::size_t i = 0; i < d.exemplars.size(); ++i) by_id[d.exemplars[i].summary.id] = static_cast<int>(i);
  std::vector<int> seg_ex;
  for (const SegmentTrace& g : stroke.segments) {
    const auto it = by_id.find(g.exemplar_id);
    if (it == by_id.end())
      throw IndexError("quality pass: exemplar '" + g.exemplar + "' (id " + std::to_string(g.exemplar_id) +
                       ") is not in medium '" + d.medium + "'");
    if (d.exemplars[it->second].photo_opacity.empty()) return report;  // no photo frame to synthesize from
    seg_ex.push_back(it->second);
  }
  std::unordered_map<int, SourceExemplar> sources_of;
  for (int e : seg_ex)
    if (!sources_of.count(e)) sources_of.emplace(e, sourceOf(d.exemplars[e], p.tau));

  const int patch = std::max(3, p.patch | 1), h = patch / 2, D0 = patch * patch;
  const StrokeFrame sf = strokeFrameOf(stroke, p.tau);
  const int N = static_cast<int>(stroke.shape.samples.size());
  const float R = std::max(1.f, p.max_shift * sf.width);  // distance constraint, canvas px
  const std::vector<float> rot_in = rotationsWithin(p.interior_window_deg, p.rotation_step_deg);
  const std::vector<float> rot_bd = rotationsWithin(p.boundary_window_deg, p.rotation_step_deg);
  const cv::Mat A0 = stroke.alpha.clone();
  const cv::Mat Q0 = stroke.Q.clone();
  const int levels = std::max(1, p.levels);

  cv::Mat E;  // the current estimate at the scale being synthesized
  for (int lv = levels - 1; lv >= 0; --lv) {
    const int f = 1 << lv;
    const cv::Size size((A0.cols + f - 1) / f, (A0.rows + f - 1) / f);
    // The initial guess and its footprint at this scale.
    cv::Mat init, foot;
    if (f == 1) {
      init = A0;
      foot = Q0;
    } else {
      cv::Mat padA, padQ;
      cv::copyMakeBorder(A0, padA, 0, size.height * f - A0.rows, 0, size.width * f - A0.cols, cv::BORDER_CONSTANT, 0);
      cv::copyMakeBorder(Q0, padQ, 0, size.height * f - Q0.rows, 0, size.width * f - Q0.cols, cv::BORDER_CONSTANT, 0);
      cv::resize(padA, init, size, 0, 0, cv::INTER_AREA);
      cv::Mat qf;
      padQ.convertTo(qf, CV_32F, 1.0 / 255.0);
      cv::resize(qf, qf, size, 0, 0, cv::INTER_AREA);
      foot = qf > 0.f;
    }
    if (E.empty()) {
      E = init.clone();
    } else {
      cv::Mat up;
      cv::resize(E, up, size, 0, 0, cv::INTER_LINEAR);
      E = up;
    }
    E.setTo(0, ~foot);

    // Targets: every footprint pixel, with the stroke's frame at the full-size pixel nearest
    // its block's centre that has one.
    std::vector<Target> targets;
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        if (!foot.at<uchar>(y, x)) continue;
        int bx = -1, by = -1;
        float best = 1e9f;
        const float cx = x * f + 0.5f * (f - 1), cy = y * f + 0.5f * (f - 1);
        for (int yy = y * f; yy < std::min(A0.rows, y * f + f); ++yy)
          for (int xx = x * f; xx < std::min(A0.cols, x * f + f); ++xx) {
            if (std::isnan(sf.k.at<float>(yy, xx))) continue;
            const float dd = (xx - cx) * (xx - cx) + (yy - cy) * (yy - cy);
            if (dd < best) best = dd, bx = xx, by = yy;
          }
        if (bx < 0) continue;
        const float k = sf.k.at<float>(by, bx);
        const int ki = std::clamp(static_cast<int>(std::lround(k)), 0, N - 1);
        targets.push_back({x, y, sf.frames[ki], k * sf.spacing, sf.v.at<float>(by, bx) * sf.half_width,
                           sf.mask.dist.at<float>(by, bx) > sf.mask.threshold});
      }
    if (targets.empty()) continue;

    // Source patches: each piece's exemplar over the query samples it covers and a half width
    // past them (the melding zone), one a target px apart in the query's frame, read
    // isotropically at the pieces' width scale (the texture as photographed, not as warped),
    // turned by every rotation its class allows.
    const auto tl = std::chrono::steady_clock::now();
    std::vector<Source> sources;
    std::vector<char> source_interior;
    std::vector<float> desc;
    for (std::size_t g = 0; g < stroke.segments.size(); ++g) {
      const SegmentTrace& tr = stroke.segments[g];
      const int e = seg_ex[g];
      const IndexedExemplar& x = d.exemplars[e];
      const SourceExemplar& se = sources_of.at(e);
      const int ne = static_cast<int>(x.samples.t.size());
      if (ne < 2) continue;
      const float step = tr.query_last > tr.query_first
                             ? (tr.exemplar_last - tr.exemplar_first) / float(tr.query_last - tr.query_first)
                             : sf.spacing / (std::max(1e-3f, x.samples.spacing) * std::max(1e-3f, tr.scale));
      const float margin = std::max(0.f, p.meld_samples);
      const float lo = std::max(0.f, tr.query_first - margin), hi = std::min(float(N - 1), tr.query_last + margin);
      const float dk = float(f) / sf.spacing, dv = float(f) / sf.half_width;
      // The piece's size across (its median rib over the query's, over the samples it
      // covers): one scale for the whole piece, both ways, so a piece stretched along is
      // read at its photographed proportions. Local rib ratios would magnify the texture
      // wherever an exemplar's rib is cut short (a dry stretch).
      std::vector<float> ribs_q(sf.rib.begin() + std::clamp(tr.query_first, 0, N - 1),
                                sf.rib.begin() + std::clamp(tr.query_last, 0, N - 1) + 1);
      std::nth_element(ribs_q.begin(), ribs_q.begin() + ribs_q.size() / 2, ribs_q.end());
      const float rib_q = std::max(1e-3f, ribs_q[ribs_q.size() / 2]);
      const float photo_per_canvas = std::max(1e-3f, x.median_rib_width) / rib_q;
      const std::uint64_t salt = seed * 0x9E37ull + std::uint64_t(lv) * 131 + g;
      const float jk = unitFraction(salt), jv = unitFraction(salt ^ 0x5555ull);
      for (float kq = lo + jk * dk; kq <= hi; kq += dk) {
        const float ie = tr.exemplar_first + (kq - tr.query_first) * step;
        if (ie < 0.f || ie > float(ne - 1)) continue;
        const int k0 = std::min(static_cast<int>(ie), ne - 2);
        const float fr = ie - k0;
        // Photo px per target px, and the pyramid level that is not sampled sparser than that.
        const float r = float(f) * photo_per_canvas;
        const int plv = std::clamp(r >= 1.f ? static_cast<int>(std::floor(std::log2(r))) : 0, 0,
                                   static_cast<int>(x.photo_opacity.size()) - 1);
        const float rl = r / float(1 << plv);
        const cv::Mat& P = x.photo_opacity[static_cast<std::size_t>(plv)];
        const Frame fe0 = se.frames[static_cast<std::size_t>(std::lround(ie))];
        const cv::Point2f te = fe0.t, nrm = tr.mirrored ? -fe0.n : fe0.n;
        for (float v = -detail::kVMargin + jv * dv; v <= detail::kVMargin; v += dv) {
          const cv::Point2f c0 = detail::photoPoint(x.samples, k0, fr, tr.mirrored ? -v : v);
          const int px = static_cast<int>(std::lround(c0.x)), py = static_cast<int>(std::lround(c0.y));
          if (px < 0 || py < 0 || px >= se.mask.dist.cols || py >= se.mask.dist.rows) continue;
          const float dist = se.mask.dist.at<float>(py, px);
          if (dist <= 0.f) continue;  // the source's centre lies on the exemplar's paint
          const bool interior = dist > se.mask.threshold;
          const cv::Point2f c = c0 * (1.f / float(1 << plv));
          for (float a : interior ? rot_in : rot_bd) {
            const cv::Point2f ta = rotate(te, a) * rl, na = rotate(nrm, a) * rl;
            sources.push_back({e, plv, c, ta, na, kq * sf.spacing, v * sf.half_width, a});
            source_interior.push_back(interior);
            for (int j = -h; j <= h; ++j)
              for (int i = -h; i <= h; ++i) {
                const cv::Point2f q = c + ta * float(i) + na * float(j);
                desc.push_back(read8(P, q.x, q.y));
              }
          }
        }
      }
    }
    const int S = static_cast<int>(sources.size());
    if (S == 0) continue;
    const auto tb = std::chrono::steady_clock::now();
    report.patches += S;

    // Principal axes of the source patches (a deterministic subsample of at most 20000).
    const int stride = std::max(1, S / 20000);
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(D0);
    int m = 0;
    for (int s = 0; s < S; s += stride, ++m) mean += Eigen::Map<const Eigen::VectorXf>(&desc[std::size_t(s) * D0], D0).cast<double>();
    mean /= m;
    Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(D0, D0);
    for (int s = 0; s < S; s += stride) {
      const Eigen::VectorXd dv = Eigen::Map<const Eigen::VectorXf>(&desc[std::size_t(s) * D0], D0).cast<double>() - mean;
      cov.noalias() += dv * dv.transpose();
    }
    cov /= std::max(1, m - 1);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
    const int PD = std::clamp(p.pca_dims, 1, D0);
    const Eigen::MatrixXf axes = eig.eigenvectors().rightCols(PD).transpose().cast<float>();  // PD x D0
    const Eigen::VectorXf meanf = mean.cast<float>();
    const double variance = std::max(1e-6, cov.trace());
    // A shift of R costs shift_weight of two random patches' mean squared difference (2 var).
    const float wpos = float(std::sqrt(2.0 * std::max(0.f, p.shift_weight) * variance)) / R;
    // Within its window a patch turned further costs more: at the interior window's edge as
    // much as a shift of R (so bristles keep to the stroke's direction where they can).
    const float wrot = wpos * R / std::max(1e-3f, p.interior_window_deg * kPi / 180.f) * std::sqrt(std::max(0.f, p.turn_weight));
    const int dims = PD + 3;
    ClassIndex cls[2];  // 0 boundary, 1 interior
    Eigen::VectorXf proj(PD);
    for (int s = 0; s < S; ++s) {
      ClassIndex& ci = cls[source_interior[s] ? 1 : 0];
      proj.noalias() = axes * (Eigen::Map<const Eigen::VectorXf>(&desc[std::size_t(s) * D0], D0) - meanf);
      ci.source.push_back(s);
      for (int k = 0; k < PD; ++k) ci.points.push_back(proj[k]);
      ci.points.push_back(wpos * sources[s].pos_along);
      ci.points.push_back(wpos * sources[s].pos_across);
      ci.points.push_back(wrot * sources[s].turn);
    }
    desc.clear();
    desc.shrink_to_fit();
    for (ClassIndex& ci : cls) {
      if (ci.source.empty()) continue;
      ci.cloud = {&ci.points, std::size_t(dims)};
      ci.tree = std::make_unique<Tree>(dims, ci.cloud, nanoflann::KDTreeSingleIndexAdaptorParams(12));
    }

    const auto tt = std::chrono::steady_clock::now();
    // Voting weights: a Gaussian over the patch, so a pixel takes most from the patches
    // centred near it (sharper than a flat average where neighbours' matches disagree).
    std::vector<float> gw(static_cast<std::size_t>(D0));
    const float sigma = 0.5f * h + 0.5f;
    for (int j = -h; j <= h; ++j)
      for (int i = -h; i <= h; ++i) gw[(j + h) * patch + (i + h)] = std::exp(-(i * i + j * j) / (2 * sigma * sigma));

    // The match of each target: a source patch, from the tree or carried over from a
    // neighbour's match shifted by the step between them (coherence, after Ashikhmin 2001),
    // so neighbouring pixels read the same photographed texture and votes agree.
    std::vector<float> gw_last(static_cast<std::size_t>(D0));
    for (int j = -h; j <= h; ++j)
      for (int i = -h; i <= h; ++i)
        gw_last[(j + h) * patch + (i + h)] = std::exp(-(i * i + j * j) / (2 * p.final_sigma * p.final_sigma));
    std::vector<Source> nnf(targets.size());
    std::vector<char> has(targets.size(), 0);
    cv::Mat at(size, CV_32S, cv::Scalar(-1));
    for (std::size_t t = 0; t < targets.size(); ++t) at.at<int>(targets[t].y, targets[t].x) = static_cast<int>(t);
    const int rounds = lv == 0 ? p.fine_iterations : p.coarse_iterations;
    const int K = std::max(1, p.neighbours);
    std::vector<std::uint32_t> idx(static_cast<std::size_t>(K));
    std::vector<float> d2(static_cast<std::size_t>(K));
    Eigen::VectorXf td(D0);
    std::vector<float> query(static_cast<std::size_t>(dims));
    std::vector<float> sd(static_cast<std::size_t>(D0));
    // Squared difference of the target's patch (td) and a source's, plus the position term.
    const auto cost = [&](const Target& tg, const Source& s) {
      const cv::Mat& P = d.exemplars[s.exemplar].photo_opacity[static_cast<std::size_t>(s.level)];
      float c = 0;
      for (int j = -h, n = 0; j <= h; ++j)
        for (int i = -h; i <= h; ++i, ++n) {
          const cv::Point2f q = s.centre + s.along * float(i) + s.across * float(j);
          const float dd = read8(P, q.x, q.y) - td[n];
          c += dd * dd;
        }
      const float da = s.pos_along - tg.pos_along, dc = s.pos_across - tg.pos_across;
      return c + wpos * wpos * (da * da + dc * dc) + wrot * wrot * s.turn * s.turn;
    };
    // Does a carried-over source keep the constraints: the distance, and its centre on the
    // exemplar's paint in the target's own index mask?
    const auto allowed = [&](const Target& tg, const Source& s) {
      if (std::hypot(s.pos_along - tg.pos_along, s.pos_across - tg.pos_across) > R) return false;
      const IndexMask& m = sources_of.at(s.exemplar).mask;
      const float sc = float(1 << s.level);
      const int px = static_cast<int>(std::lround(s.centre.x * sc)), py = static_cast<int>(std::lround(s.centre.y * sc));
      if (px < 0 || py < 0 || px >= m.dist.cols || py >= m.dist.rows) return false;
      const float dist = m.dist.at<float>(py, px);
      return dist > 0.f && (dist > m.threshold) == tg.interior;
    };
    for (int round = 0; round < rounds; ++round) {
      // Search in scanline order: the nearest source patch of the target's class within the
      // distance constraint, unless a neighbour's match shifted fits about as well.
      for (std::size_t t = 0; t < targets.size(); ++t) {
        const Target& tg = targets[t];
        ClassIndex& ci = cls[tg.interior ? 1 : 0];
        for (int j = -h, n = 0; j <= h; ++j)
          for (int i = -h; i <= h; ++i, ++n) {
            const cv::Point2f q = cv::Point2f(float(tg.x), float(tg.y)) + tg.f.t * float(i) + tg.f.n * float(j);
            td[n] = readF(E, q.x, q.y);
          }
        ++report.searches;
        bool found = false;
        Source best{};
        float best_cost = std::numeric_limits<float>::infinity();
        if (ci.tree) {
          proj.noalias() = axes * (td - meanf);
          for (int k = 0; k < PD; ++k) query[k] = proj[k];
          query[PD] = wpos * tg.pos_along;
          query[PD + 1] = wpos * tg.pos_across;
          query[PD + 2] = 0.f;
          // Approximate: a neighbour within (1 + eps) of the nearest distance will do, since
          // coherence and the next round refine it; several times faster than exact.
          nanoflann::KNNResultSet<float, std::uint32_t> res(static_cast<std::uint32_t>(K));
          res.init(idx.data(), d2.data());
          ci.tree->findNeighbors(res, query.data(), nanoflann::SearchParams(32, p.search_eps));
          const std::size_t got = res.size();
          for (std::size_t c = 0; c < got; ++c) {
            const Source& s = sources[ci.source[idx[c]]];
            if (std::hypot(s.pos_along - tg.pos_along, s.pos_across - tg.pos_across) > R) continue;
            best = s;
            best_cost = cost(tg, s);
            found = true;
            break;
          }
        }
        // Coherence: the four neighbours' matches, each moved by the step from it to here.
        for (const cv::Point nb : {cv::Point(-1, 0), cv::Point(0, -1), cv::Point(1, 0), cv::Point(0, 1)}) {
          const int nx = tg.x + nb.x, ny = tg.y + nb.y;
          if (nx < 0 || ny < 0 || nx >= size.width || ny >= size.height) continue;
          const int u = at.at<int>(ny, nx);
          if (u < 0 || !has[static_cast<std::size_t>(u)]) continue;
          const Target& tn = targets[static_cast<std::size_t>(u)];
          const Source& sn = nnf[static_cast<std::size_t>(u)];
          const cv::Point2f off{float(-nb.x), float(-nb.y)};  // from the neighbour to here
          const float i = dot(off, tn.f.t), j = dot(off, tn.f.n);
          Source s = sn;
          s.centre = sn.centre + sn.along * i + sn.across * j;
          s.pos_along = sn.pos_along + i * float(f);
          s.pos_across = sn.pos_across + j * float(f);
          if (!allowed(tg, s)) continue;
          const float c = cost(tg, s);
          if (c < best_cost) best = s, best_cost = c, found = true;
        }
        if (!found) {
          ++report.unmatched;
          continue;
        }
        nnf[t] = best;
        has[t] = 1;
      }
      // Vote: each pixel is the weighted mean of what the patches over it read there. The last
      // round at full size reads the photo with a cubic (as the plain renderer does) and
      // weighs the patch centred on the pixel most, so the grain is not averaged away.
      const bool last = lv == 0 && round + 1 == rounds;
      cv::Mat acc = cv::Mat::zeros(size, CV_32F), wsum = cv::Mat::zeros(size, CV_32F);
      for (std::size_t t = 0; t < targets.size(); ++t) {
        if (!has[t]) continue;
        const Target& tg = targets[t];
        const Source& s = nnf[t];
        const cv::Mat& P = d.exemplars[s.exemplar].photo_opacity[static_cast<std::size_t>(s.level)];
        for (int dy = -h; dy <= h; ++dy) {
          const int y = tg.y + dy;
          if (y < 0 || y >= size.height) continue;
          const uchar* fr = foot.ptr<uchar>(y);
          float* ar = acc.ptr<float>(y);
          float* wr = wsum.ptr<float>(y);
          for (int dx = -h; dx <= h; ++dx) {
            const int x = tg.x + dx;
            if (x < 0 || x >= size.width || !fr[x]) continue;
            const cv::Point2f off{float(dx), float(dy)};
            const float i = dot(off, tg.f.t), j = dot(off, tg.f.n);
            const cv::Point2f q = s.centre + s.along * i + s.across * j;
            const float w = (last ? gw_last : gw)[(dy + h) * patch + (dx + h)];
            ar[x] += w * (last ? detail::catmullRom8(P, q.x, q.y) : read8(P, q.x, q.y));
            wr[x] += w;
          }
        }
      }
      for (int y = 0; y < size.height; ++y) {
        const uchar* fr = foot.ptr<uchar>(y);
        const float* ar = acc.ptr<float>(y);
        const float* wr = wsum.ptr<float>(y);
        float* er = E.ptr<float>(y);
        const float* ir = init.ptr<float>(y);
        // A pixel no matched patch covers keeps what it has; at full size, the initial guess.
        for (int x = 0; x < size.width; ++x)
          er[x] = !fr[x] ? 0.f : wr[x] > 0 ? ar[x] / wr[x] : lv == 0 ? ir[x] : er[x];
      }
      // Colour correction at the coarse scales: the density follows the initial guess.
      if (lv > 0) matchDensityLocally(E, init, foot, std::max(3, p.colour_window | 1));
    }
    if (std::getenv("REALBRUSH_QUALITY_TIMING"))
      std::fprintf(stderr, "[quality] level %d: %zu targets, %d sources, sources %.0f ms, pca+trees %.0f ms, rounds %.0f ms\n",
                   lv, targets.size(), S, std::chrono::duration<double, std::milli>(tb - tl).count(),
                   std::chrono::duration<double, std::milli>(tt - tb).count(),
                   std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tt).count());
  }

  // Outside the initial guess the result stays paper; chroma (premultiplied) follows the
  // new opacity so each pixel keeps its colour per unit of paint.
  cv::Mat alpha = cv::Mat::zeros(A0.size(), CV_32F);
  E(cv::Rect(0, 0, A0.cols, A0.rows)).copyTo(alpha, Q0);
  alpha = cv::min(cv::max(alpha, 0.f), 1.f);
  if (!stroke.chroma.empty()) {
    stroke.chroma = stroke.chroma.clone();  // may be shared with a copy of the stroke
    for (int y = 0; y < alpha.rows; ++y) {
      const float* a0 = A0.ptr<float>(y);
      const float* a1 = alpha.ptr<float>(y);
      cv::Vec3f* c = stroke.chroma.ptr<cv::Vec3f>(y);
      for (int x = 0; x < alpha.cols; ++x)
        c[x] *= a0[x] > 1e-3f ? std::min(4.f, a1[x] / a0[x]) : 0.f;
    }
  }
  stroke.alpha = alpha;
  // A new matrix: the stroke's Q may share its pixels with a copy of the stroke.
  cv::Mat q = Q0 & (alpha > 1.f / 255.f);
  stroke.Q = q;
  report.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace realbrush::runtime
