#include "render.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace realbrush::samples::detail {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

float smoothstep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

/// Smooth 1D value noise in 0..1 with unit knot spacing, wrapping after `n` knots.
class Noise1D {
 public:
  Noise1D(std::mt19937& rng, int n = 1024) : v_(n) {
    std::uniform_real_distribution<float> u(0, 1);
    for (auto& x : v_) x = u(rng);
  }
  float at(float x) const {
    const int n = static_cast<int>(v_.size());
    const float fl = std::floor(x);
    const float t = x - fl;
    int i = static_cast<int>(fl) % n;
    if (i < 0) i += n;
    const float a = v_[i], b = v_[(i + 1) % n];
    const float s = t * t * (3 - 2 * t);
    return a + (b - a) * s;
  }
  /// Two octaves, still 0..1.
  float fbm(float x) const { return 0.65f * at(x) + 0.35f * at(2.13f * x + 97.0f); }

 private:
  std::vector<float> v_;
};

/// Smooth 2D noise field (zero mean, unit-ish std) with feature size `cell` px.
cv::Mat noiseField(cv::Size size, float cell, cv::RNG& rng) {
  const int w = std::max(2, static_cast<int>(size.width / cell) + 3);
  const int h = std::max(2, static_cast<int>(size.height / cell) + 3);
  cv::Mat small(h, w, CV_32F);
  rng.fill(small, cv::RNG::NORMAL, 0, 1);
  cv::Mat big;
  cv::resize(small, big, cv::Size(static_cast<int>(w * cell), static_cast<int>(h * cell)), 0, 0,
             cv::INTER_CUBIC);
  return big(cv::Rect(static_cast<int>(cell), static_cast<int>(cell), size.width, size.height)).clone();
}

cv::Vec3f absorbance(cv::Vec3f c) {
  return {-std::log(std::max(c[0], 0.02f)), -std::log(std::max(c[1], 0.02f)),
          -std::log(std::max(c[2], 0.02f))};
}

float bilinear(const cv::Mat& m, float x, float y) {
  if (!(x >= 0 && y >= 0 && x <= m.cols - 1 && y <= m.rows - 1)) return 0;
  const int x0 = std::min(static_cast<int>(x), m.cols - 2 < 0 ? 0 : m.cols - 2);
  const int y0 = std::min(static_cast<int>(y), m.rows - 2 < 0 ? 0 : m.rows - 2);
  const float tx = x - x0, ty = y - y0;
  const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const float a = m.at<float>(y0, x0), b = m.at<float>(y0, x1);
  const float c = m.at<float>(y1, x0), d = m.at<float>(y1, x1);
  const float v = (a * (1 - tx) + b * tx) * (1 - ty) + (c * (1 - tx) + d * tx) * ty;
  return std::isfinite(v) ? v : 0;
}

std::vector<float> arclength(const std::vector<cv::Point2f>& pts) {
  std::vector<float> s(pts.size(), 0);
  for (size_t i = 1; i < pts.size(); ++i) s[i] = s[i - 1] + static_cast<float>(cv::norm(pts[i] - pts[i - 1]));
  return s;
}

}  // namespace

Medium mediumFromName(const std::string& name) {
  if (name == "oil") return Medium::Oil;
  if (name == "watercolor") return Medium::Watercolor;
  if (name == "charcoal") return Medium::Charcoal;
  if (name == "glitter") return Medium::Glitter;
  if (name == "twotone") return Medium::TwoTone;
  throw std::invalid_argument("unknown medium '" + name + "' (known: oil, watercolor, charcoal)");
}

const char* mediumName(Medium m) {
  switch (m) {
    case Medium::Oil: return "oil";
    case Medium::Watercolor: return "watercolor";
    case Medium::Charcoal: return "charcoal";
    case Medium::Glitter: return "glitter";
    case Medium::TwoTone: return "twotone";
  }
  return "?";
}

bool isWet(Medium m) { return m != Medium::Charcoal; }
bool isColourMedium(Medium m) { return m == Medium::Glitter || m == Medium::TwoTone; }

std::uint64_t itemSeed(std::uint64_t seed, const std::string& item) {
  // FNV-1a over the text, mixed with the seed (splitmix64 finaliser).
  std::uint64_t h = 1469598103934665603ull ^ (seed * 0x9E3779B97F4A7C15ull);
  for (unsigned char c : item) h = (h ^ c) * 1099511628211ull;
  h ^= h >> 30; h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 27; h *= 0x94D049BB133111EBull;
  return h ^ (h >> 31);
}

std::vector<cv::Point2f> resample(const std::vector<cv::Point2f>& pts, float px) {
  if (pts.size() < 2) return pts;
  const auto s = arclength(pts);
  const float total = s.back();
  const int n = std::max(2, static_cast<int>(std::round(total / px)) + 1);
  std::vector<cv::Point2f> out;
  out.reserve(n);
  size_t j = 0;
  for (int i = 0; i < n; ++i) {
    const float t = total * i / (n - 1);
    while (j + 2 < pts.size() && s[j + 1] < t) ++j;
    const float seg = std::max(1e-6f, s[j + 1] - s[j]);
    const float a = std::clamp((t - s[j]) / seg, 0.0f, 1.0f);
    out.push_back(pts[j] + a * (pts[j + 1] - pts[j]));
  }
  return out;
}

StrokeSpec makeStroke(const SpineParams& p, std::mt19937& rng) {
  const cv::Point2f dir(std::cos(p.angle), std::sin(p.angle));
  const cv::Point2f nrm(-dir.y, dir.x);
  const cv::Point2f p0 = p.start, p3 = p.start + p.length * dir;
  const cv::Point2f p1 = p0 + (p.length / 3) * dir + (p.bend * p.length) * nrm;
  const cv::Point2f p2 = p0 + (2 * p.length / 3) * dir + ((p.bend - p.s_curve) * p.length) * nrm;
  std::vector<cv::Point2f> bez;
  for (int i = 0; i <= 600; ++i) {
    const float t = i / 600.0f, m = 1 - t;
    bez.push_back(m * m * m * p0 + 3 * m * m * t * p1 + 3 * m * t * t * p2 + t * t * t * p3);
  }
  StrokeSpec st;
  st.spine = resample(bez, 1.0f);
  st.seed = rng();
  Noise1D pn(rng, 64);
  const float phase = std::uniform_real_distribution<float>(0, 50)(rng);
  const size_t n = st.spine.size();
  st.width.resize(n);
  st.pressure.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const float u = static_cast<float>(i) / static_cast<float>(n - 1);
    const float taper_in = p.start_taper > 0 ? smoothstep(0, p.start_taper, u) : 1.0f;
    const float taper_out = p.end_taper > 0 ? smoothstep(0, p.end_taper, 1 - u) : 1.0f;
    const float taper = std::min(taper_in, taper_out);
    const float press = std::clamp(1.0f + p.pressure_var * (2 * pn.at(phase + 4 * u) - 1), 0.4f, 1.3f);
    // A tip never shrinks below a few px: real bristles/charcoal leave a blunt end.
    const float w = p.width * (p.tip + (1 - p.tip) * taper) * (0.8f + 0.2f * press);
    st.width[i] = std::max(6.0f, w);
    st.pressure[i] = std::clamp(press * (0.55f + 0.45f * taper), 0.0f, 1.3f);
  }
  return st;
}

StrokeField computeField(const StrokeSpec& st, cv::Size sheet, float pad) {
  StrokeField f;
  const auto s = arclength(st.spine);
  f.length = s.back();
  float maxw = 0;
  for (float w : st.width) maxw = std::max(maxw, w);
  const cv::Rect bounds = cv::boundingRect(st.spine);
  const int grow = static_cast<int>(std::ceil(maxw / 2 + pad)) + 2;
  f.box = cv::Rect(bounds.x - grow, bounds.y - grow, bounds.width + 2 * grow, bounds.height + 2 * grow) &
          cv::Rect(0, 0, sheet.width, sheet.height);
  f.s = cv::Mat(f.box.size(), CV_32F, cv::Scalar(kNaN));
  f.d = cv::Mat(f.box.size(), CV_32F, cv::Scalar(kNaN));
  f.hw = cv::Mat(f.box.size(), CV_32F, cv::Scalar(kNaN));
  cv::Mat best(f.box.size(), CV_32F, cv::Scalar(1e9f));
  // Segments every few px: the closest point on a 4 px polyline is exact enough.
  const size_t step = 4;
  for (size_t i = 0; i + 1 < st.spine.size(); i += step) {
    const size_t j = std::min(i + step, st.spine.size() - 1);
    const cv::Point2f a = st.spine[i], b = st.spine[j];
    const cv::Point2f ab = b - a;
    const float len2 = std::max(1e-6f, ab.dot(ab));
    const float r = std::max(st.width[i], st.width[j]) / 2 + pad + 1;
    const int x0 = std::max(f.box.x, static_cast<int>(std::floor(std::min(a.x, b.x) - r)));
    const int x1 = std::min(f.box.br().x - 1, static_cast<int>(std::ceil(std::max(a.x, b.x) + r)));
    const int y0 = std::max(f.box.y, static_cast<int>(std::floor(std::min(a.y, b.y) - r)));
    const int y1 = std::min(f.box.br().y - 1, static_cast<int>(std::ceil(std::max(a.y, b.y) + r)));
    for (int y = y0; y <= y1; ++y) {
      float* bp = best.ptr<float>(y - f.box.y);
      float* sp = f.s.ptr<float>(y - f.box.y);
      float* dp = f.d.ptr<float>(y - f.box.y);
      float* hp = f.hw.ptr<float>(y - f.box.y);
      for (int x = x0; x <= x1; ++x) {
        const cv::Point2f ap(x - a.x, y - a.y);
        const float t = std::clamp(ap.dot(ab) / len2, 0.0f, 1.0f);
        const cv::Point2f q = ap - t * ab;
        const float dist = std::sqrt(q.dot(q));
        const int bx = x - f.box.x;
        if (dist < bp[bx] && dist <= r) {
          bp[bx] = dist;
          sp[bx] = s[i] + t * (s[j] - s[i]);
          const float cross = ab.x * ap.y - ab.y * ap.x;
          dp[bx] = cross >= 0 ? dist : -dist;
          hp[bx] = 0.5f * (st.width[i] + t * (st.width[j] - st.width[i]));
        }
      }
    }
  }
  return f;
}

Paper makePaper(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  std::mt19937 mt(static_cast<std::uint32_t>(seed ^ (seed >> 32)));
  Paper p;
  // Tooth: fine grain (1-2 px) over a coarser cold-press texture (~6 px).
  cv::Mat fine(size, CV_32F);
  rng.fill(fine, cv::RNG::NORMAL, 0, 1);
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), 0.9);
  cv::Mat coarse = noiseField(size, 5.0f, rng);
  p.tooth = 0.5f + 0.5f * (0.55f * fine * 2.2f + 0.45f * coarse) * 0.45f;
  cv::min(cv::max(p.tooth, 0.0f), 1.0f, p.tooth);

  // Fibres: thin curved hairs, slightly darker or lighter than the sheet.
  cv::Mat fib_dark(size, CV_8U, cv::Scalar(0)), fib_light(size, CV_8U, cv::Scalar(0));
  const int nfib = size.area() / 9000;
  std::uniform_real_distribution<float> ux(0, static_cast<float>(size.width)),
      uy(0, static_cast<float>(size.height)), ua(0, 6.2831853f), ul(15, 110), uc(-0.03f, 0.03f);
  for (int k = 0; k < nfib; ++k) {
    cv::Point2f q(ux(mt), uy(mt));
    float a = ua(mt);
    const float len = ul(mt), curl = uc(mt);
    std::vector<cv::Point> poly;
    for (float t = 0; t < len; t += 4) {
      poly.emplace_back(cvRound(q.x), cvRound(q.y));
      q += 4.0f * cv::Point2f(std::cos(a), std::sin(a));
      a += curl * 4;
    }
    const int v = 60 + static_cast<int>(mt() % 140);
    cv::polylines((k % 3 == 0) ? fib_light : fib_dark, poly, false, cv::Scalar(v), 1, cv::LINE_AA);
  }
  cv::Mat fd, fl;
  fib_dark.convertTo(fd, CV_32F, 1.0 / 255);
  fib_light.convertTo(fl, CV_32F, 1.0 / 255);
  cv::GaussianBlur(fd, fd, cv::Size(0, 0), 0.7);
  cv::GaussianBlur(fl, fl, cv::Size(0, 0), 0.7);
  cv::Mat mottle = noiseField(size, 320.0f, rng);

  cv::Mat shade = 1.0f + 0.06f * (p.tooth - 0.5f) + 0.005f * mottle - 0.05f * fd + 0.025f * fl;
  std::uniform_real_distribution<float> jitter(-0.012f, 0.012f);
  const cv::Vec3f base(0.875f + jitter(mt), 0.915f + jitter(mt), 0.94f + jitter(mt));  // BGR: warm off-white
  cv::Mat ch[3];
  for (int c = 0; c < 3; ++c) ch[c] = shade * base[c];
  // Fibres carry a faint warm/cool tint of their own.
  ch[0] -= 0.01f * fd;
  cv::merge(ch, 3, p.rgb);
  return p;
}

cv::Mat strokeDensity(const StrokeSpec& st, const StrokeField& f, Medium m, const Paper& paper,
                      cv::Mat* height) {
  std::mt19937 rng(static_cast<std::uint32_t>(st.seed));
  Noise1D edge_l(rng), edge_r(rng), bristle(rng), wander(rng), body(rng), gaps(rng);
  const int n = static_cast<int>(st.spine.size());
  float maxw = 0;
  for (float w : st.width) maxw = std::max(maxw, w);

  // Medium character (px units; documented so the look can be tuned).
  float edge_amp = 1.2f, edge_freq = 1 / 40.0f, edge_soft = 1.0f, fine_amp = 0.5f;
  switch (m) {
    case Medium::Oil: edge_amp = 1.6f; edge_freq = 1 / 35.0f; fine_amp = 0.8f; edge_soft = 0.9f; break;
    case Medium::Watercolor: edge_amp = 2.5f; edge_freq = 1 / 70.0f; fine_amp = 0.5f; edge_soft = 1.1f; break;
    case Medium::Charcoal: edge_amp = 1.6f; edge_freq = 1 / 20.0f; fine_amp = 1.6f; edge_soft = 0.8f; break;
    case Medium::Glitter: edge_amp = 1.0f; edge_freq = 1 / 50.0f; fine_amp = 0.4f; edge_soft = 1.0f; break;
    case Medium::TwoTone: edge_amp = 1.6f; edge_freq = 1 / 35.0f; fine_amp = 0.8f; edge_soft = 0.9f; break;
  }
  // Bristle (or stick-grain) lanes across the stroke, each a few px wide.
  const float bristles = std::max(4.0f, maxw / (m == Medium::Charcoal ? 5.0f : 9.0f));

  struct Blob { float s, d, rs, rd, h; };
  std::vector<Blob> blobs;
  std::uniform_real_distribution<float> u01(0, 1);
  for (int k = 0; k < st.blobs; ++k) {
    const float s = (0.08f + 0.8f * u01(rng)) * f.length;
    const int i = std::clamp(static_cast<int>(s), 0, n - 1);
    const float hw = st.width[i] / 2;
    blobs.push_back({s, (2 * u01(rng) - 1) * 0.6f * hw, 8 + 25 * u01(rng), 3 + 0.25f * hw * u01(rng),
                     0.6f + 0.6f * u01(rng)});
  }

  cv::Mat dens(f.box.size(), CV_32F, cv::Scalar(0));
  if (height) *height = cv::Mat(f.box.size(), CV_32F, cv::Scalar(0));
  for (int y = 0; y < f.box.height; ++y) {
    const float* sp = f.s.ptr<float>(y);
    const float* dp = f.d.ptr<float>(y);
    const float* hp = f.hw.ptr<float>(y);
    const float* tp = paper.tooth.ptr<float>(y + f.box.y) + f.box.x;
    float* out = dens.ptr<float>(y);
    float* hout = height ? height->ptr<float>(y) : nullptr;
    for (int x = 0; x < f.box.width; ++x) {
      const float s = sp[x];
      if (!std::isfinite(s)) continue;
      const float d = dp[x], hw = hp[x], ad = std::abs(d);
      const int i = std::clamp(static_cast<int>(s), 0, n - 1);
      const float u = s / std::max(1.0f, f.length);
      const float press = st.pressure[i];
      const Noise1D& en = d >= 0 ? edge_l : edge_r;
      const float hw_eff = hw + edge_amp * (2 * en.fbm(s * edge_freq) - 1) +
                           fine_amp * (2 * en.at(s / 3.0f + 300) - 1);
      const float edge = std::clamp((hw_eff - ad) / edge_soft + 0.5f, 0.0f, 1.0f);
      if (edge <= 0) continue;
      const float vn = std::clamp(d / std::max(1.0f, hw), -1.0f, 1.0f);
      const float lane = vn * bristles + 3.0f * (wander.at(s / 180.0f) - 0.5f);
      const float tooth = tp[x];
      float v = 0;
      switch (m) {
        case Medium::TwoTone: {
          // A flat brush: bristle streaks, no impasto.
          v = (0.75f + 0.4f * bristle.fbm(lane)) * (0.9f + 0.1f * press);
          break;
        }
        case Medium::Glitter: {
          // A gloss: an even film, a little thinner where the applicator lifts.
          v = (0.85f + 0.2f * body.fbm(s / 60.0f + vn)) * (0.9f + 0.1f * press);
          break;
        }
        case Medium::Oil: {
          const float streak = bristle.fbm(lane);
          v = (0.7f + 0.45f * streak) * (0.9f + 0.1f * press);
          if (st.dry_end && u > 0.6f) {
            // Paint runs out: the sparsest bristle lanes leave the paper bare.
            const float need = 0.75f * (u - 0.6f) / 0.4f;
            if (gaps.fbm(lane * 0.8f + 50) < need) break;  // bare paper: no paint, no relief
          }
          float h = 0.4f * streak;
          for (const auto& b : blobs) {
            const float ds = (s - b.s) / b.rs, dd = (d - b.d) / b.rd;
            const float q = ds * ds + dd * dd;
            if (q < 9) h += b.h * std::exp(-0.5f * q);
          }
          if (hout) hout[x] = h * edge;
          v += 0.15f * std::min(1.0f, h);
          break;
        }
        case Medium::Watercolor: {
          const float bloom = body.fbm(s / 90.0f + 2.0f * vn);
          const float interior = 0.62f + 0.3f * bloom;
          // Pigment pools at the drying edge (darkened edges), a few px wide.
          const float dark = 0.9f * std::exp(-std::max(0.0f, hw_eff - ad) / 5.0f);
          // Granulation: pigment settles in the valleys of the paper tooth.
          const float gran = 0.7f + 0.6f * (1.0f - tooth);
          v = (interior + dark) * gran * (0.85f + 0.15f * press);
          break;
        }
        case Medium::Charcoal: {
          // The stick touches the tooth's peaks; light pressure leaves the valleys bare.
          const float thr = 0.62f - 0.25f * std::min(1.0f, press);
          const float grab = smoothstep(thr - 0.1f, thr + 0.1f, tooth);
          const float streak = bristle.fbm(lane * 1.5f);
          v = (0.58f + 0.42f * grab) * (0.85f + 0.25f * streak);
          // Dry gaps: lanes of the stick that skip, more of them at low pressure.
          const float need = 0.10f + 0.22f * std::max(0.0f, 1.0f - press);
          if (gaps.fbm(lane * 0.5f + 11) < need) v = 0;
          // Ragged edge: near the boundary only tooth peaks catch pigment.
          if (hw_eff - ad < 2.5f && tooth < 0.42f) v = 0;
          break;
        }
      }
      out[x] = v * edge;
    }
  }
  return dens;
}

cv::Vec3f shapeColour(Medium m, std::mt19937& rng) {
  std::uniform_int_distribution<int> pick(0, 2);
  const int k = pick(rng);
  switch (m) {
    case Medium::Oil: {  // BGR: umber, ultramarine-black, sap green
      const cv::Vec3f c[3] = {{0.1f, 0.2f, 0.34f}, {0.38f, 0.15f, 0.08f}, {0.12f, 0.3f, 0.14f}};
      return c[k];
    }
    case Medium::Watercolor: {  // transparent: colour at full density over white
      const cv::Vec3f c[3] = {{0.5f, 0.33f, 0.22f}, {0.55f, 0.35f, 0.2f}, {0.28f, 0.42f, 0.3f}};
      return c[k];
    }
    case Medium::Charcoal: return {0.16f, 0.16f, 0.17f};
    case Medium::Glitter: {  // BGR: berry, coral, plum lip gloss
      const cv::Vec3f c[3] = {{0.42f, 0.16f, 0.62f}, {0.3f, 0.32f, 0.82f}, {0.42f, 0.2f, 0.42f}};
      return c[k];
    }
    case Medium::TwoTone: return {0.18f, 0.1f, 0.66f};  // BGR: crimson, the left-hand load
  }
  return {0.1f, 0.1f, 0.1f};
}

cv::Vec3f secondColour(Medium m, std::mt19937& rng) {
  (void)rng;  // fixed colours: one medium is one loading of the brush
  switch (m) {
    case Medium::Glitter: return {0.12f, 0.6f, 0.86f};  // gold flakes
    case Medium::TwoTone: return {0.1f, 0.62f, 0.86f};  // yellow ochre, the right-hand load
    default: return {0, 0, 0};
  }
}

cv::Mat colourMix(const StrokeSpec& st, const StrokeField& f, Medium m) {
  cv::Mat mix(f.box.size(), CV_32F, cv::Scalar(0));
  std::mt19937 rng(static_cast<std::uint32_t>(st.seed ^ 0x5eedc0107ULL));
  std::uniform_real_distribution<float> u01(0, 1);
  if (m == Medium::Glitter) {
    // Flakes scattered over the film, 1.6..3 px in radius: big enough that a camera's
    // halved chroma resolution (JPEG 4:2:0) keeps their colour.
    const int flakes = static_cast<int>(f.box.area() / 140);
    for (int i = 0; i < flakes; ++i) {
      const cv::Point2f c(u01(rng) * f.box.width, u01(rng) * f.box.height);
      const float r = 1.6f + 1.4f * u01(rng);
      const int x0 = std::max(0, static_cast<int>(c.x - r - 1)), x1 = std::min(f.box.width - 1, static_cast<int>(c.x + r + 1));
      const int y0 = std::max(0, static_cast<int>(c.y - r - 1)), y1 = std::min(f.box.height - 1, static_cast<int>(c.y + r + 1));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const float d = std::hypot(x - c.x, y - c.y);
          float& v = mix.at<float>(y, x);
          v = std::max(v, smoothstep(r + 0.6f, r - 0.6f, d));
        }
    }
  } else if (m == Medium::TwoTone) {
    // The two loads meet along a wandering line off the middle (the crimson load is the
    // larger, about 60%: the stroke's dominant pigment), blended over about a fifth of the
    // width, with the bristles dragging each into the other.
    std::mt19937 nrng(static_cast<std::uint32_t>(st.seed ^ 0x7a0ULL));
    Noise1D wander(nrng), lanes(nrng);
    for (int y = 0; y < f.box.height; ++y)
      for (int x = 0; x < f.box.width; ++x) {
        const float s = f.s.at<float>(y, x), d = f.d.at<float>(y, x), hw = f.hw.at<float>(y, x);
        if (!std::isfinite(s)) continue;
        const float vn = std::clamp(d / std::max(1.0f, hw), -1.5f, 1.5f);
        const float line = 0.2f + 0.3f * (wander.fbm(s / 150.0f) - 0.5f) + 0.2f * (lanes.fbm(vn * 12.0f) - 0.5f);
        mix.at<float>(y, x) = smoothstep(line - 0.2f, line + 0.2f, -vn);
      }
  }
  return mix;
}

cv::Vec3f blueColour(Medium m) {
  switch (m) {
    case Medium::Oil: return {0.55f, 0.2f, 0.06f};
    case Medium::Watercolor: return {0.6f, 0.28f, 0.1f};
    case Medium::Charcoal: return {0.5f, 0.22f, 0.1f};  // blue pastel/charcoal stick
    default: break;  // colour media make no pairs
  }
  return {0.5f, 0.2f, 0.1f};
}

cv::Vec3f redColour(Medium m) {
  switch (m) {
    case Medium::Oil: return {0.06f, 0.08f, 0.72f};
    case Medium::Watercolor: return {0.12f, 0.1f, 0.75f};
    case Medium::Charcoal: return {0.1f, 0.1f, 0.7f};
    default: break;  // colour media make no pairs
  }
  return {0.1f, 0.1f, 0.7f};
}

void compositeLayer(Paper& paper, const cv::Rect& box, const cv::Mat& density, Medium m,
                    cv::Vec3f colour_a, cv::Vec3f colour_b, const cv::Mat& mix,
                    const cv::Mat& height) {
  const cv::Vec3f Aa = absorbance(colour_a), Ab = absorbance(colour_b);
  for (int y = 0; y < box.height; ++y) {
    const float* dp = density.ptr<float>(y);
    const float* mp = mix.empty() ? nullptr : mix.ptr<float>(y);
    cv::Vec3f* px = paper.rgb.ptr<cv::Vec3f>(y + box.y) + box.x;
    for (int x = 0; x < box.width; ++x) {
      const float d = dp[x];
      if (d <= 0) continue;
      const float a = mp ? std::clamp(mp[x], 0.0f, 1.0f) : 0.0f;
      const cv::Vec3f A = (1 - a) * Aa + a * Ab;
      cv::Vec3f& P = px[x];
      switch (m) {
        case Medium::Watercolor:
          for (int c = 0; c < 3; ++c) P[c] *= std::exp(-A[c] * d);
          break;
        case Medium::Oil: {
          const float cov = std::min(1.0f, d * 1.25f) * 0.97f;
          float shade = 1, spec = 0;
          if (!height.empty() && x > 0 && y > 0 && x + 1 < box.width && y + 1 < box.height) {
            // Light from the upper left: slopes facing it shine, the others fall in shadow.
            const float gx = height.at<float>(y, x + 1) - height.at<float>(y, x - 1);
            const float gy = height.at<float>(y + 1, x) - height.at<float>(y - 1, x);
            const float lit = -(gx + gy) * 0.7071f;
            shade = 1 + 1.3f * lit;
            spec = std::max(0.0f, lit - 0.15f) * 0.9f;
          }
          // Thicker paint ridges are a little darker, thin valleys let the ground through.
          const float load = 0.8f + 0.25f * std::min(1.2f, d);
          for (int c = 0; c < 3; ++c) {
            const float K = std::pow(std::exp(-A[c]), load) * shade + spec;
            P[c] = P[c] * (1 - cov) + std::clamp(K, 0.0f, 1.0f) * cov;
          }
          break;
        }
        case Medium::Glitter:
        case Medium::TwoTone: {
          // Opaque films; a flake catches the lamp a little.
          const float cov = std::min(1.0f, d * 1.25f) * 0.96f;
          const float spark = m == Medium::Glitter ? 1 + 0.12f * a : 1.0f;
          for (int c = 0; c < 3; ++c)
            P[c] = P[c] * (1 - cov) + std::clamp(std::exp(-A[c]) * spark, 0.0f, 1.0f) * cov;
          break;
        }
        case Medium::Charcoal: {
          const float cov = std::min(1.0f, d) * 0.93f;
          for (int c = 0; c < 3; ++c) P[c] = P[c] * (1 - cov) + std::exp(-A[c]) * cov;
          break;
        }
      }
    }
  }
}

Drag dragBackground(const StrokeSpec& tool, const StrokeField& tf, const cv::Mat& bg_density,
                    const cv::Rect& bg_box, const DragParams& p, std::uint64_t seed) {
  std::mt19937 rng(static_cast<std::uint32_t>(seed));
  Noise1D lanes_noise(rng);
  const int n = static_cast<int>(tool.spine.size());
  float maxw = 0;
  for (float w : tool.width) maxw = std::max(maxw, w);
  const int D = static_cast<int>(std::ceil(maxw / 2)) + 3;
  const int rows = 2 * D + 1;
  cv::Mat carried(rows, n, CV_32F, cv::Scalar(0)), remaining(rows, n, CV_32F, cv::Scalar(0));
  const float e = std::exp(-1.0f / std::max(1.0f, p.decay_px));
  const float rise = 1.0f / 12.0f;
  for (int j = 0; j < rows; ++j) {
    const float d = static_cast<float>(j - D);
    const float lane_f = std::max(0.15f, 1 + p.lane_var * (2 * lanes_noise.fbm(j / 2.5f) - 1));
    float c = 0;     // smear: fraction of background paint in the brush
    float mass = 0;  // smudge: background pigment held by the tool (density x px)
    for (int k = 0; k < n; ++k) {
      const int k0 = std::max(0, k - 1), k1 = std::min(n - 1, k + 1);
      cv::Point2f t = tool.spine[k1] - tool.spine[k0];
      t *= 1.0f / std::max(1e-6f, static_cast<float>(cv::norm(t)));
      const cv::Point2f nrm(-t.y, t.x);
      const cv::Point2f q = tool.spine[k] + d * nrm;
      const float bg = bilinear(bg_density, q.x - bg_box.x, q.y - bg_box.y);
      const float hw = tool.width[k] / 2;
      float w = std::abs(d) <= hw ? 1.0f : 0.0f;
      if (p.soft_edge > 0 && w > 0) {
        // A finger lands softly: contact fades in across its width and over its first px.
        w = std::clamp((1 - std::abs(d) / hw) / p.soft_edge, 0.0f, 1.0f) *
            smoothstep(0.0f, 1.0f, static_cast<float>(k) / std::max(8.0f, hw));
      }
      const float pick = std::min(1.0f, p.pickup * lane_f) * w;
      // Smear: the brush loads with background paint over the overlap, then lays it down.
      if (bg * w > 0.05f) c += (std::min(0.9f, pick * bg) - c) * rise;
      else c *= e;
      carried.at<float>(j, k) = std::clamp(p.keep * bg * w * lane_f + c * (1 - p.keep * bg * w), 0.0f, 0.95f);
      // Smudge: mass conservation along the lane.
      const float dep = mass * (1 - e) * w;
      remaining.at<float>(j, k) = bg * (1 - pick) + dep;
      mass += bg * pick - dep;
    }
  }
  if (p.smooth) {
    cv::GaussianBlur(remaining, remaining, cv::Size(0, 0), 2.5, 1.5);
    cv::GaussianBlur(carried, carried, cv::Size(0, 0), 2.5, 1.5);
  }
  Drag out;
  out.carried = cv::Mat(tf.box.size(), CV_32F, cv::Scalar(0));
  out.remaining = cv::Mat(tf.box.size(), CV_32F, cv::Scalar(kNaN));
  for (int y = 0; y < tf.box.height; ++y) {
    const float* sp = tf.s.ptr<float>(y);
    const float* dp = tf.d.ptr<float>(y);
    for (int x = 0; x < tf.box.width; ++x) {
      if (!std::isfinite(sp[x])) continue;
      const float gx = sp[x], gy = dp[x] + D;
      out.carried.at<float>(y, x) = bilinear(carried, gx, gy);
      out.remaining.at<float>(y, x) = bilinear(remaining, gx, gy);
    }
  }
  return out;
}

CameraLook randomCamera(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1, 1);
  CameraLook c;
  // Indoor light: mostly warm (tungsten) casts, sometimes a cool one.
  const float warm = 0.5f + 0.5f * u(rng);
  c.cast = {0.93f - 0.06f * warm + 0.02f * u(rng), 0.98f + 0.015f * u(rng), 1.0f + 0.02f * u(rng)};
  c.vignette = 0.18f + 0.08f * u(rng);
  c.gradient = {0.1f * u(rng), 0.1f * u(rng)};
  c.exposure = 0.97f + 0.04f * u(rng);
  c.noise = 0.009f + 0.003f * u(rng);
  return c;
}

cv::Mat photograph(const Paper& sheet, const cv::Rect& crop, const CameraLook& cam,
                   std::uint64_t noise_seed) {
  cv::Mat img;
  // The lens is not perfectly sharp.
  cv::GaussianBlur(sheet.rgb(crop), img, cv::Size(0, 0), 0.6);
  // Lighting: vignetting plus a gradient across the frame, computed small and scaled up.
  const int gw = 64, gh = std::max(2, 64 * crop.height / crop.width);
  cv::Mat gain(gh, gw, CV_32F);
  for (int y = 0; y < gh; ++y)
    for (int x = 0; x < gw; ++x) {
      const float nx = (x + 0.5f) / gw - 0.5f, ny = (y + 0.5f) / gh - 0.5f;
      const float r2 = (nx * nx + ny * ny) * 2;
      gain.at<float>(y, x) = cam.exposure * (1 - cam.vignette * r2) *
                             (1 + cam.gradient.x * nx * 2 + cam.gradient.y * ny * 2);
    }
  cv::resize(gain, gain, crop.size(), 0, 0, cv::INTER_LINEAR);
  cv::Mat ch[3];
  cv::split(img, ch);
  cv::RNG rng(noise_seed);
  cv::Mat noise(crop.size(), CV_32F), mag;
  for (int c = 0; c < 3; ++c) {
    ch[c] = ch[c].mul(gain) * cam.cast[c];
    // Shot noise grows with the signal, read noise does not.
    cv::sqrt(cv::max(ch[c], 0.0f), mag);
    rng.fill(noise, cv::RNG::NORMAL, 0, 1);
    ch[c] += noise.mul(cam.noise * (0.35f + 0.65f * mag));
  }
  cv::merge(ch, 3, img);
  cv::Mat out;
  img.convertTo(out, CV_8UC3, 255.0);
  return out;
}

std::vector<std::uint8_t> encodeJpeg(const cv::Mat& bgr8) {
  std::vector<std::uint8_t> buf;
  if (!cv::imencode(".jpg", bgr8, buf, {cv::IMWRITE_JPEG_QUALITY, 90}))
    throw std::runtime_error("JPEG encoding failed");
  return buf;
}

}  // namespace realbrush::samples::detail
