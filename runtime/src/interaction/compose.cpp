// Matching (§6.2), colour integration (§6.4), smearing (§6.5) and smudging (§6.6).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "interaction_data.hpp"
#include "realbrush/runtime/interaction.hpp"
#include "realbrush/runtime/painting.hpp"

namespace realbrush::runtime {

namespace {

using detail::InteractionExemplar;
using detail::RegionFrame;
using detail::RegionWork;

constexpr int kFeatureSize = 50;       // annotate's default; exemplars of another size are matched at theirs
constexpr double kFeaturePadding = 0.5;

/// The canvas under a rect (which may reach past the canvas: unpainted there).
struct Patch {
  cv::Mat lab;       // CV_32FC3
  cv::Mat coverage;  // CV_8UC1, wet paint (what this stroke can move)
  cv::Mat opacity;   // CV_32FC1, the paint's opacity where it is wet, 0 elsewhere
  Lab paper;
};

Patch readUnder(const Canvas& canvas, cv::Rect rect) {
  Patch p;
  p.lab = cv::Mat::zeros(rect.size(), CV_32FC3);
  p.coverage = cv::Mat::zeros(rect.size(), CV_8UC1);
  p.opacity = cv::Mat::zeros(rect.size(), CV_32FC1);
  p.paper = canvas.paper();
  const cv::Rect in = rect & cv::Rect(0, 0, canvas.size().width, canvas.size().height);
  if (in.empty()) return p;
  // Only wet paint smears and smudges: coverage here is the wet part of the canvas.
  cv::Mat lab, cov, opa;
  canvas.read(in, lab, cov);
  canvas.readWet(in, cov);
  canvas.readOpacity(in, opa);
  opa.setTo(0.f, cov == 0);
  lab.copyTo(p.lab(in - rect.tl()));
  cov.copyTo(p.coverage(in - rect.tl()));
  opa.copyTo(p.opacity(in - rect.tl()));
  return p;
}

/// Copies the part of `src` (placed at src_origin) that falls into a frame at dst_origin.
void place(const cv::Mat& src, cv::Point src_origin, cv::Mat& dst, cv::Point dst_origin) {
  const cv::Rect a(src_origin, src.size()), b(dst_origin, dst.size());
  const cv::Rect both = a & b;
  if (both.empty()) return;
  src(both - src_origin).copyTo(dst(both - dst_origin));
}

/// §6.2: the query region's two-channel square, channel 1 the background's alpha matte
/// (the canvas's paint opacity at t-1), channel 2 every stroke around (coverage and Q).
cv::Mat queryFeature(const Canvas& canvas, const SynthesizedStroke& s, const cv::Mat& omega, cv::Rect omega_box,
                     int size) {
  const cv::Rect bb = omega_box + s.rect.tl();
  const double half = 0.5 * std::hypot(double(bb.width), double(bb.height)) * (1 + kFeaturePadding) * 1.42 + 2;
  const cv::Point c(bb.x + bb.width / 2, bb.y + bb.height / 2);
  const int h = static_cast<int>(std::ceil(half));
  const cv::Rect R = cv::Rect(c.x - h, c.y - h, 2 * h + 1, 2 * h + 1) & cv::Rect(0, 0, canvas.size().width, canvas.size().height);
  const Patch under = readUnder(canvas, R);
  cv::Mat q = cv::Mat::zeros(R.size(), CV_8UC1), om = cv::Mat::zeros(R.size(), CV_8UC1);
  place(s.Q, s.rect.tl(), q, R.tl());
  place(omega, s.rect.tl(), om, R.tl());
  cv::Mat ch2;
  cv::Mat(under.coverage | q).convertTo(ch2, CV_32F, 1.0 / 255);
  const cv::Mat& ch1 = under.opacity;
  Vectorization vec = s.shape;
  const cv::Point2f off(static_cast<float>(R.x), static_cast<float>(R.y));
  for (Sample& t : vec.samples) { t.x -= off; t.l -= off; t.r -= off; }
  return interactionFeature(ch1, ch2, om, vec, size, kFeaturePadding);
}

struct Match {
  const InteractionExemplar* x = nullptr;
  double distance = std::numeric_limits<double>::infinity();
  bool mirrored = false;
};

/// Mean squared difference of two features: both channels when the exemplar has its
/// "before" channel, else channel 2 only.
double featureDistance(const cv::Mat& query, const cv::Mat& ex, bool both) {
  const int size = ex.cols;
  const cv::Rect part = both ? cv::Rect(0, 0, size, 2 * size) : cv::Rect(0, size, size, size);
  return cv::norm(query(part), ex(part), cv::NORM_L2SQR) / double(part.area());
}

/// L2 nearest neighbour over the exemplars of one kind, each also mirrored.
Match match(const Canvas& canvas, const SynthesizedStroke& s, const cv::Mat& omega, cv::Rect omega_box,
            const detail::InteractionData& d, bool smudge, bool mirror) {
  std::map<int, cv::Mat> features;  // by square size
  Match best;
  for (const InteractionExemplar& x : d.exemplars) {
    if (x.smudge != smudge) continue;
    const int size = x.feature.cols;
    auto it = features.find(size);
    if (it == features.end()) it = features.emplace(size, queryFeature(canvas, s, omega, omega_box, size)).first;
    const double dist = featureDistance(it->second, x.feature, x.has_before);
    if (dist < best.distance) best = {&x, dist, false};
    if (mirror) {
      const double dm = featureDistance(it->second, x.feature_mirror, x.has_before);
      if (dm < best.distance) best = {&x, dm, true};
    }
  }
  if (best.x) best.distance = std::sqrt(best.distance);
  return best;
}

/// §6.4: for every pixel of Π, C_b = Σ w_i c_i / Σ w_i over the painted pixels of Ω with
/// smaller u and the same v, w_i = 1 / (du + ε). Same v is a bin of the stroke's v; u bins
/// are ~1.5 px. Pixels with nothing upstream keep no C_b (valid 0). c_i is the paint's own
/// colour, un-composited from the paper with the canvas's opacity, and w_i also counts that
/// opacity: a faint stroke edge carries little and does not carry paper along as paint.
///
/// The sum runs over everything upstream, so summed directly it costs (bins along)² per
/// row: 0.4 s for one 1400 px region. The weight is a Laplace transform, 1 / (x + ε) =
/// ∫ e^(-s ε) e^(-s x) ds, so a few exponentials with log-spaced rates reproduce it (to 1e-4
/// relative on 0..1) and each of them is a running sum along the row: linear in its length.
class ColourIntegral {
 public:
  /// Over a region's Π: `box` (in the stroke's rect) holds Ω and Ψ, whose u lies in [u_lo, u_hi].
  ColourIntegral(const SynthesizedStroke& s, const Patch& patch, const cv::Mat& omega, cv::Rect box, float u_lo,
                 float u_hi, double eps) {
    const double length = std::max(1.0, s.shape.length());
    const double mw = detail::meanWidth(s.shape);
    nu_ = std::max(16, static_cast<int>(std::lround(length / 1.5)));
    nv_ = std::clamp(static_cast<int>(std::lround(mw / 1.5)), 8, 96);
    // Only the region's stretch of u is binned: work per region is bounded by the region,
    // whatever the stroke's length.
    ub0_ = ubin(u_lo);
    nw_ = ubin(u_hi) - ub0_ + 1;
    const std::size_t cells = static_cast<std::size_t>(nw_) * nv_;
    std::vector<cv::Vec3f> sum(cells, cv::Vec3f(0, 0, 0));
    std::vector<float> weight(cells, 0.f);
    const cv::Vec3f paper(patch.paper[0], patch.paper[1], patch.paper[2]);
    for (int y = box.y; y < box.br().y; ++y) {
      const uchar* m = omega.ptr<uchar>(y);
      const uchar* c = patch.coverage.ptr<uchar>(y);
      const float* a = patch.opacity.ptr<float>(y);
      const cv::Vec2f* q = s.uv.ptr<cv::Vec2f>(y);
      const cv::Vec3f* l = patch.lab.ptr<cv::Vec3f>(y);
      for (int x = box.x; x < box.br().x; ++x) {
        if (!m[x] || !c[x] || !std::isfinite(q[x][0]) || a[x] <= 0.02f) continue;  // unpainted: no contribution
        // The paint's own colour is paper + (l - paper) / a, and it counts with weight a: its
        // share of the sum is a paper + (l - paper), exact however faint the paint. (Clamping a
        // from below, as this did, mixed paper into the colour of a faint edge: a stroke laid
        // along a wet one's edge picked up a light line there.)
        const std::size_t k = static_cast<std::size_t>(vbin(q[x][1])) * nw_ + local(ubin(q[x][0]));
        sum[k] += paper * a[x] + (l[x] - paper);
        weight[k] += a[x];
      }
    }
    // Rates and weights of the exponentials (trapezoid rule in log s), plus a constant for
    // the rates below the first.
    constexpr int kRates = 24;
    const double s_lo = 1e-3, s_hi = 40.0 / std::max(eps, 1e-3);
    const double h = std::log(s_hi / s_lo) / (kRates - 1);
    double decay[kRates + 1], w[kRates + 1];
    for (int k = 0; k < kRates; ++k) {
      const double rate = s_lo * std::exp(h * k);
      w[k] = std::exp(-rate * eps) * rate * h * (k == 0 || k == kRates - 1 ? 0.5 : 1.0);
      decay[k] = std::exp(-rate / nu_);  // one u bin further downstream
    }
    w[kRates] = s_lo;
    decay[kRates] = 1.0;
    // value_[v][i] = (Σ w c, Σ w) over the bins strictly upstream of bin i in row v.
    value_.assign(cells, cv::Vec4f(0, 0, 0, 0));
    for (int vb = 0; vb < nv_; ++vb) {
      const auto row = weight.begin() + static_cast<std::ptrdiff_t>(vb) * nw_;
      if (std::all_of(row, row + nw_, [](float x) { return x <= 0.f; })) continue;
      double st[kRates + 1][4] = {};
      for (int i = 0; i < nw_; ++i) {
        const std::size_t k = static_cast<std::size_t>(vb) * nw_ + i;
        double out[4] = {0, 0, 0, 0};
        for (int r = 0; r <= kRates; ++r) {
          // Advance to bin i (the cells upstream decay by one bin), then read.
          for (int j = 0; j < 4; ++j) {
            st[r][j] *= decay[r];
            out[j] += w[r] * st[r][j];
          }
        }
        if (out[3] > 1e-12)
          value_[k] = cv::Vec4f(std::clamp(float(out[0] / out[3]), 0.f, 100.f), float(out[1] / out[3]),
                                float(out[2] / out[3]), 1.f);
        // This bin's paint enters the sums for the bins downstream of it.
        if (weight[k] > 0)
          for (int r = 0; r <= kRates; ++r) {
            for (int j = 0; j < 3; ++j) st[r][j] += sum[k][j];
            st[r][3] += weight[k];
          }
      }
    }
  }

  /// C_b at (u, v); false when no painted pixel lies upstream at that v.
  bool at(float u, float v, cv::Vec3f& out) const {
    const int vb = vbin(v), i = local(ubin(u));
    // The same v bin, else its neighbours (a thin row may hold no painted pixel).
    for (int r : {vb, vb - 1, vb + 1}) {
      if (r < 0 || r >= nv_) continue;
      const cv::Vec4f& c = value_[static_cast<std::size_t>(r) * nw_ + i];
      if (c[3] > 0) {
        out = cv::Vec3f(c[0], c[1], c[2]);
        return true;
      }
    }
    return false;
  }

 private:
  int ubin(float u) const { return std::clamp(static_cast<int>(u * nu_), 0, nu_ - 1); }
  int local(int ub) const { return std::clamp(ub - ub0_, 0, nw_ - 1); }
  int vbin(float v) const { return std::clamp(static_cast<int>((v + 1.f) * 0.5f * nv_), 0, nv_ - 1); }
  int nu_ = 16, nv_ = 8;
  int ub0_ = 0, nw_ = 1;  // the region's first u bin and its number of bins
  std::vector<cv::Vec4f> value_;
};

/// The warped operator (§6.5, §6.6) at a pixel of Π: its frame coordinates (s, t) on the
/// query looked up in the exemplar's canonical grid; smudges times the attenuation mask.
/// `ramp_u`: the u over which the operator rises at Ω's upstream edge (a few px), so a
/// stroke entering paint does not switch to streaks along a knife-sharp line.
float operatorAt(const RegionWork& w, const InteractionExemplar& x, bool mirrored, bool in_omega, cv::Vec2f uv,
                 float ramp_u) {
  const RegionFrame& f = w.frame;
  const float t = std::clamp((uv[1] - f.v_lo) / (f.v_hi - f.v_lo), 0.f, 1.f);
  const float up = f.upAt(t), down = f.downAt(t);
  float s, fade = 1.f;
  if (in_omega) {
    s = std::clamp((uv[0] - up) / std::max(1e-6f, down - up), 0.f, 1.f);
    fade = std::clamp((uv[0] - up) / ramp_u, 0.f, 1.f);
  } else {
    if (!(f.trail > 0.f)) return 0.f;
    s = 1.f + (uv[0] - down) / f.trail;
    // Ψ's curved end (§6.3) is feathered so the streaks stop softly.
    const float end = detail::trailingEnd(f, t);
    fade = std::clamp((end - uv[0]) / (0.25f * (end - down) + 1e-6f), 0.f, 1.f);
  }
  const float tt = mirrored ? 1.f - t : t;
  float a = detail::sampleGrid(x.op, s, tt) * fade;
  if (x.smudge) a *= detail::sampleGrid(x.attenuation, s, tt);
  return std::clamp(a, 0.f, 1.f);
}

/// u of 3 px along a stroke.
float rampU(const SynthesizedStroke& s) { return static_cast<float>(3.0 / std::max(3.0, s.shape.length())); }

/// Finds, matches and vectorizes the regions; each gets its exemplar's trailing ratio.
std::vector<std::pair<RegionWork, Match>> prepare(const Canvas& canvas, const SynthesizedStroke& s, const Patch& patch,
                                                  const InteractionIndex& index, bool smudge,
                                                  const InteractionSynthesisParams& p, InteractionReport& rep) {
  std::vector<std::pair<RegionWork, Match>> out;
  const detail::URects ur(s.uv, detail::URects::binsFor(s));
  for (RegionWork& w : detail::findRegions(s, patch.coverage, p, ur, rep.discarded)) {
    Match m;
    try {
      m = match(canvas, s, w.region.omega, w.bounds, index.data(), smudge, p.mirror);
    } catch (const GeometryError& e) {
      rep.discarded.push_back("region at u " + std::to_string(w.region.u_first) + ": no feature (" + e.what() + ")");
      continue;
    }
    if (!m.x) continue;
    detail::setTrailing(w, s, m.x->trailing_ratio, ur);
    w.region.exemplar = m.x->name;
    w.region.distance = m.distance;
    w.region.mirrored = m.mirrored;
    out.emplace_back(std::move(w), m);
  }
  return out;
}

/// Runs f(x, y, uv, in_omega) over the pixels of a region's Π.
template <class F>
void forEachPi(const SynthesizedStroke& s, const RegionWork& w, F&& f) {
  const cv::Mat& om = w.region.omega;
  const cv::Mat& tr = w.region.trailing;
  const cv::Rect& bb = w.bounds;
  for (int y = bb.y; y < bb.br().y; ++y) {
    const uchar* a = om.ptr<uchar>(y);
    const uchar* b = tr.ptr<uchar>(y);
    const cv::Vec2f* q = s.uv.ptr<cv::Vec2f>(y);
    for (int x = bb.x; x < bb.br().x; ++x)
      if ((a[x] || b[x]) && std::isfinite(q[x][0])) f(x, y, q[x], a[x] != 0);
  }
}

/// The u range of a region's Π (over its bounds).
std::pair<float, float> uRangeOfPi(const SynthesizedStroke& s, const RegionWork& w) {
  float lo = 2.f, hi = -1.f;
  forEachPi(s, w, [&](int, int, cv::Vec2f uv, bool) {
    lo = std::min(lo, uv[0]);
    hi = std::max(hi, uv[0]);
  });
  return hi < lo ? std::pair{0.f, 0.f} : std::pair{lo, hi};
}

}  // namespace

Composite compositeFor(const InteractionIndex& index, const InteractionSynthesisParams& params) {
  return params.glaze && index.transparent() ? Composite::Glaze : Composite::Cover;
}

InteractionReport paintSmearing(Canvas& canvas, const SynthesizedStroke& stroke, const InteractionIndex& index,
                                const InteractionSynthesisParams& params) {
  InteractionReport rep;
  if (stroke.rect.empty() || stroke.Q.empty()) return rep;
  const Composite mode = compositeFor(index, params);
  if (index.smearCount() == 0) {
    paintStroke(canvas, stroke, mode);
    return rep;
  }
  const Patch patch = readUnder(canvas, stroke.rect);
  auto regions = prepare(canvas, stroke, patch, index, false, params, rep);
  if (regions.empty()) {
    paintStroke(canvas, stroke, mode);
    return rep;
  }
  // C^0 = C_f; C^n = α C_b^n + (1 - α) C^(n-1), regions in order of u (§6.5).
  cv::Mat colour = inkImage(stroke);  // the ink, per pixel where the stroke carries chroma
  cv::Mat mixed = cv::Mat::zeros(stroke.rect.size(), CV_8UC1);  // Π pixels the smear reached
  const float ramp = rampU(stroke);
  for (auto& [w, m] : regions) {
    const auto [u_lo, u_hi] = uRangeOfPi(stroke, w);
    ColourIntegral cb(stroke, patch, w.region.omega, w.bounds, u_lo, u_hi, params.epsilon);
    forEachPi(stroke, w, [&](int x, int y, cv::Vec2f uv, bool in_omega) {
      cv::Vec3f b;
      if (!stroke.Q.at<uchar>(y, x) || !cb.at(uv[0], uv[1], b)) return;
      const float op = operatorAt(w, *m.x, m.mirrored, in_omega, uv, ramp);
      // The operator is the background's share of the pigment at the pixel (§4.2). Old
      // paint showing through the new stroke, (1 - α) A_b, already is background: mix only
      // the rest into the stroke's colour so the share comes out as the exemplar's.
      const float al = stroke.alpha.at<float>(y, x), ab = patch.opacity.at<float>(y, x);
      const float a = al > 1e-3f ? std::clamp((op * (al + (1 - al) * ab) - (1 - al) * ab) / al, 0.f, 1.f) : op;
      cv::Vec3f& c = colour.at<cv::Vec3f>(y, x);
      c = b * a + c * (1.f - a);
      mixed.at<uchar>(y, x) = 255;
    });
    rep.regions.push_back(std::move(w.region));
  }
  if (mode == Composite::Glaze) {
    // Where the stroke mixed with wet paint (Π) the mixture already holds the paint it
    // picked up: it covers there. Elsewhere the transparent stroke glazes over what is under.
    cv::Mat glazed = glazeColour(patch.lab, patch.paper, stroke.alpha, colour);
    colour.copyTo(glazed, mixed);
    colour = glazed;
  }
  canvas.composite(stroke.rect.tl(), stroke.Q, stroke.alpha, colour);
  return rep;
}

InteractionReport smudge(Canvas& canvas, const SynthesizedStroke& footprint, const InteractionIndex& index,
                         const InteractionSynthesisParams& params) {
  if (index.smudgeCount() == 0)
    throw IndexError("medium '" + index.medium() + "' has no smudge exemplars to smudge with");
  InteractionReport rep;
  if (footprint.rect.empty() || footprint.Q.empty()) return rep;
  const Patch patch = readUnder(canvas, footprint.rect);
  auto regions = prepare(canvas, footprint, patch, index, true, params, rep);
  if (regions.empty()) return rep;
  // No pigment of its own: the canvas colour is carried along, C = α C_b + (1 - α) C.
  cv::Mat colour = patch.lab.clone();
  const float ramp = rampU(footprint);
  cv::Mat touched = cv::Mat::zeros(footprint.rect.size(), CV_8UC1);
  for (auto& [w, m] : regions) {
    const auto [u_lo, u_hi] = uRangeOfPi(footprint, w);
    ColourIntegral cb(footprint, patch, w.region.omega, w.bounds, u_lo, u_hi, params.epsilon);
    forEachPi(footprint, w, [&](int x, int y, cv::Vec2f uv, bool in_omega) {
      cv::Vec3f b;
      if (!footprint.Q.at<uchar>(y, x) || !cb.at(uv[0], uv[1], b)) return;
      // A fingertip presses hardest in its middle: the smudge fades out towards its sides.
      const float side = std::clamp((1.f - std::abs(uv[1])) / 0.35f, 0.f, 1.f);
      const float a = operatorAt(w, *m.x, m.mirrored, in_omega, uv, ramp) * side;
      if (a <= 1.f / 255.f) return;
      cv::Vec3f& c = colour.at<cv::Vec3f>(y, x);
      c = b * a + c * (1.f - a);
      touched.at<uchar>(y, x) = 255;
    });
    rep.regions.push_back(std::move(w.region));
  }
  canvas.composite(footprint.rect.tl(), touched, cv::Mat(touched.size(), CV_32FC1, cv::Scalar(1.f)), colour);
  return rep;
}

}  // namespace realbrush::runtime
