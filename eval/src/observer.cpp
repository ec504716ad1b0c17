#include "realbrush/eval/observer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace realbrush::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  double m = v[h];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + h));
  return m;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

double stddev(const std::vector<double>& v) {
  if (v.size() < 2) return kNaN;
  const double mu = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  double s = 0;
  for (double x : v) s += (x - mu) * (x - mu);
  return std::sqrt(s / (v.size() - 1));
}

// Moving average with a window of 2h+1 (shrunk at the ends).
std::vector<double> boxSmooth(const std::vector<double>& x, int h) {
  std::vector<double> out(x.size());
  std::vector<double> c(x.size() + 1, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) c[i + 1] = c[i] + x[i];
  for (int i = 0; i < static_cast<int>(x.size()); ++i) {
    const int a = std::max(0, i - h), b = std::min<int>(x.size() - 1, i + h);
    out[i] = (c[b + 1] - c[a]) / (b - a + 1);
  }
  return out;
}

// Residual standard deviation of a least-squares line e = a + b r.
double lineResidual(const std::vector<double>& r, const std::vector<double>& e) {
  const int n = static_cast<int>(r.size());
  if (n < 4) return kNaN;
  double sr = 0, se = 0, srr = 0, sre = 0;
  for (int i = 0; i < n; ++i) {
    sr += r[i];
    se += e[i];
    srr += r[i] * r[i];
    sre += r[i] * e[i];
  }
  const double den = n * srr - sr * sr;
  const double b = den > 1e-9 ? (n * sre - sr * se) / den : 0.0;
  const double a = (se - b * sr) / n;
  double s = 0;
  for (int i = 0; i < n; ++i) s += std::pow(e[i] - a - b * r[i], 2);
  return std::sqrt(s / n);
}

struct DenseSpine {
  std::vector<cv::Point2d> p;
  std::vector<double> s;  // arc length
  std::vector<cv::Point2d> t;
};

DenseSpine densify(const runtime::Polyline& spine) {
  const runtime::Polyline d = runtime::resampleBySpacing(spine, 0.5);
  DenseSpine out;
  for (const auto& q : d) out.p.emplace_back(q.x, q.y);
  out.s.assign(out.p.size(), 0.0);
  for (std::size_t i = 1; i < out.p.size(); ++i) out.s[i] = out.s[i - 1] + cv::norm(out.p[i] - out.p[i - 1]);
  const int n = static_cast<int>(out.p.size());
  for (int i = 0; i < n; ++i) {
    cv::Point2d dv = out.p[std::min(n - 1, i + 4)] - out.p[std::max(0, i - 4)];
    const double len = cv::norm(dv);
    out.t.push_back(len > 1e-9 ? dv / len : cv::Point2d(1, 0));
  }
  return out;
}

}  // namespace

FrameGrid presentationGrid(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  FrameGrid g;
  g.offset_u = unit(rng);
  g.offset_v = unit(rng);
  g.scale = 1.0 + (unit(rng) - 0.5) * 0.04;
  g.angle = (unit(rng) - 0.5) * 0.035;
  return g;
}

FrameGrid controlGrid(std::mt19937_64& rng) { return presentationGrid(rng); }

cv::Mat prefilter(const cv::Mat& opacity) {
  cv::Mat pre;
  cv::GaussianBlur(opacity, pre, {0, 0}, 0.6);
  return pre;
}

cv::Mat straighten(const cv::Mat& opacity, const runtime::Polyline& spine, double half_height, double margin,
                   const FrameGrid& grid, bool prefiltered) {
  if (opacity.empty() || opacity.type() != CV_32FC1) throw std::invalid_argument("straighten: opacity must be CV_32FC1");
  if (spine.size() < 2 || runtime::polylineLength(spine) < 2.0)
    throw runtime::GeometryError("straighten: the spine is shorter than 2 px");
  if (!(grid.scale > 0.2 && grid.scale < 5)) throw std::invalid_argument("straighten: grid scale out of range");
  const DenseSpine d = densify(spine);
  const double L = d.s.back();
  const int cols = static_cast<int>(std::floor((L + 2 * margin) / grid.scale)) + 1;
  const int half_rows = static_cast<int>(std::floor(half_height / grid.scale));
  const int rows = 2 * half_rows + 1;
  cv::Mat mx(rows, cols, CV_32F), my(rows, cols, CV_32F);
  const double ca = std::cos(grid.angle), sa = std::sin(grid.angle);
  std::size_t seg = 0;
  for (int k = 0; k < cols; ++k) {
    const double a = -margin + (k + grid.offset_u) * grid.scale;
    cv::Point2d p, t;
    if (a <= 0) {
      t = d.t.front();
      p = d.p.front() + t * a;
    } else if (a >= L) {
      t = d.t.back();
      p = d.p.back() + t * (a - L);
    } else {
      while (seg + 1 < d.s.size() && d.s[seg + 1] < a) ++seg;
      while (seg > 0 && d.s[seg] > a) --seg;
      const double span = d.s[seg + 1] - d.s[seg];
      const double f = span > 1e-12 ? (a - d.s[seg]) / span : 0.0;
      p = d.p[seg] * (1 - f) + d.p[seg + 1] * f;
      t = d.t[seg] * (1 - f) + d.t[seg + 1] * f;
      const double n = cv::norm(t);
      t = n > 1e-9 ? t / n : d.t[seg];
    }
    const cv::Point2d nrm0(t.y, -t.x);
    const cv::Point2d nrm(nrm0.x * ca - nrm0.y * sa, nrm0.x * sa + nrm0.y * ca);
    for (int j = 0; j < rows; ++j) {
      const double off = (j - half_rows + grid.offset_v) * grid.scale;
      mx.at<float>(j, k) = static_cast<float>(p.x + nrm.x * off);
      my.at<float>(j, k) = static_cast<float>(p.y + nrm.y * off);
    }
  }
  // A light prefilter makes the bilinear resampling's smoothing nearly the same whatever the
  // grid's sub-pixel phase (unfiltered, a pixel-aligned grid keeps the top octave and a
  // half-pixel one halves it: the observer would see the grid, not the stroke).
  cv::Mat out;
  const cv::Mat pre = prefiltered ? opacity : prefilter(opacity);
  cv::remap(pre, out, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

const std::vector<std::string>& featureNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"outline_roughness", "outline_fine_roughness", "end_straightness_min",
                                  "end_straightness_max", "end_taper", "dry_gap_share", "fine_contrast",
                                  "mid_contrast", "along_variation"};
    const char* radial[] = {"0.02", "0.05", "0.10", "0.20", "0.35"};
    for (const char* o : {"along", "across"})
      for (const char* r : radial) n.push_back(std::string("spectrum_") + o + "_" + r);
    for (const char* s : {"texture_power", "stretch_anisotropy", "periodicity", "contrast_dip_spread",
                          "contrast_dip_low", "opacity_q10", "opacity_q50", "opacity_q90", "edge_softness",
                          "gap_depth", "worst_edge_softness", "worst_outline_step"})
      n.push_back(s);
    return n;
  }();
  return names;
}

std::vector<double> strokeFeatures(const cv::Mat& S) {
  const std::size_t nf = featureNames().size();
  std::vector<double> f(nf, kNaN);
  if (S.empty() || S.type() != CV_32FC1) return f;
  std::vector<double> vals;
  for (int y = 0; y < S.rows; ++y)
    for (int x = 0; x < S.cols; ++x)
      if (S.at<float>(y, x) > 0.1f) vals.push_back(S.at<float>(y, x));
  if (vals.size() < 30) return f;
  const double med = median(vals);
  const float thr = static_cast<float>(0.4 * med);
  const cv::Mat M = S > thr;

  // Outline per column.
  std::vector<int> top(S.cols, -1), bot(S.cols, -1);
  for (int x = 0; x < S.cols; ++x)
    for (int y = 0; y < S.rows; ++y)
      if (M.at<uchar>(y, x)) {
        if (top[x] < 0) top[x] = y;
        bot[x] = y;
      }
  int c0 = -1, c1 = -1;
  for (int x = 0; x < S.cols; ++x)
    if (top[x] >= 0) {
      if (c0 < 0) c0 = x;
      c1 = x;
    }
  if (c0 < 0 || c1 - c0 + 1 < 12) return f;
  const int Ls = c1 - c0 + 1;
  const int a = c0 + static_cast<int>(0.1 * Ls), b = c1 - static_cast<int>(0.1 * Ls);
  std::vector<double> tc, bc, wc, midc;
  for (int x = a; x <= b; ++x) {
    if (top[x] < 0) {  // a gap across the whole stroke: carry the last outline on
      if (tc.empty()) continue;
      tc.push_back(tc.back());
      bc.push_back(bc.back());
      wc.push_back(0);
      midc.push_back(midc.back());
      continue;
    }
    tc.push_back(top[x]);
    bc.push_back(bot[x]);
    wc.push_back(bot[x] - top[x] + 1);
    midc.push_back(0.5 * (top[x] + bot[x]));
  }
  if (tc.size() < 8) return f;
  const double medW = std::max(2.0, median(wc));
  const double midRow = median(midc);

  // Outline roughness: deviation from a 21-px moving average, and the second difference.
  {
    const auto st = boxSmooth(tc, 10), sb = boxSmooth(bc, 10);
    std::vector<double> dt, db;
    double fine = 0;
    for (std::size_t i = 0; i < tc.size(); ++i) {
      dt.push_back(tc[i] - st[i]);
      db.push_back(bc[i] - sb[i]);
      if (i > 0 && i + 1 < tc.size())
        fine += std::abs(tc[i + 1] - 2 * tc[i] + tc[i - 1]) + std::abs(bc[i + 1] - 2 * bc[i] + bc[i - 1]);
    }
    f[0] = 0.5 * (stddev(dt) + stddev(db)) / medW;
    f[1] = fine / (2.0 * std::max<std::size_t>(1, tc.size() - 2));
  }
  // End shape: the end's outline over the middle 60% of the width; a line fits a square cut.
  {
    std::vector<double> res;
    const int r0 = std::max(0, static_cast<int>(std::round(midRow - 0.3 * medW)));
    const int r1 = std::min(S.rows - 1, static_cast<int>(std::round(midRow + 0.3 * medW)));
    for (int end = 0; end < 2; ++end) {
      std::vector<double> rr, ee;
      for (int y = r0; y <= r1; ++y) {
        const int lim = c0 + Ls / 2;
        int e = -1;
        if (end == 0) {
          for (int x = c0; x <= lim && e < 0; ++x)
            if (M.at<uchar>(y, x)) e = x;
        } else {
          for (int x = c1; x >= lim && e < 0; --x)
            if (M.at<uchar>(y, x)) e = x;
        }
        if (e >= 0) {
          rr.push_back(y);
          ee.push_back(e);
        }
      }
      res.push_back(lineResidual(rr, ee) / medW);
    }
    if (std::isfinite(res[0]) && std::isfinite(res[1])) {
      f[2] = std::min(res[0], res[1]);
      f[3] = std::max(res[0], res[1]);
    }
    const auto widthAt = [&](int x) { return top[x] < 0 ? 0.0 : double(bot[x] - top[x] + 1); };
    const int e = std::max(1, static_cast<int>(0.05 * Ls));
    f[4] = 0.5 * (widthAt(c0 + e) + widthAt(c1 - e)) / medW;
  }
  // Dry gaps: pixels inside the outline without paint, central part.
  {
    long inside = 0, gaps = 0;
    for (int x = a; x <= b; ++x) {
      if (top[x] < 0) continue;
      for (int y = top[x]; y <= bot[x]; ++y) {
        ++inside;
        if (!M.at<uchar>(y, x)) ++gaps;
      }
    }
    f[5] = inside > 0 ? double(gaps) / inside : kNaN;
  }
  // Interior (eroded paint, central part) and the band for spectra.
  cv::Mat interior;
  cv::erode(M, interior, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
  interior.colRange(0, a).setTo(0);
  interior.colRange(b + 1, S.cols).setTo(0);
  cv::Mat g1, g4, hp, bp;
  cv::GaussianBlur(S, g1, {0, 0}, 1.2);
  cv::GaussianBlur(S, g4, {0, 0}, 4.0);
  hp = S - g1;
  bp = g1 - g4;
  if (cv::countNonZero(interior) >= 30) {
    cv::Scalar mu, sd;
    cv::meanStdDev(hp, mu, sd, interior);
    f[6] = sd[0] / med;
    cv::meanStdDev(bp, mu, sd, interior);
    f[7] = sd[0] / med;
  }
  const int br0 = std::max(0, static_cast<int>(std::round(midRow - 0.35 * medW)));
  const int br1 = std::min(S.rows - 1, static_cast<int>(std::round(midRow + 0.35 * medW)));
  // Along variation and periodicity from the column means of the band.
  {
    std::vector<double> cm;
    for (int x = a; x <= b; ++x) cm.push_back(cv::mean(S(cv::Range(br0, br1 + 1), cv::Range(x, x + 1)))[0]);
    const auto sm = boxSmooth(cm, 30);
    std::vector<double> d(cm.size());
    for (std::size_t i = 0; i < cm.size(); ++i) d[i] = cm[i] - sm[i];
    f[8] = stddev(d) / med;
    const auto ds = boxSmooth(d, 1);
    double r0 = 0;
    for (double x : ds) r0 += x * x;
    const int maxLag = std::min<int>(150, static_cast<int>(ds.size()) / 3);
    double best = kNaN;
    if (r0 > 1e-12 && maxLag > 8) {
      best = -1;
      for (int lag = 8; lag <= maxLag; ++lag) {
        double r = 0;
        for (std::size_t i = 0; i + lag < ds.size(); ++i) r += ds[i] * ds[i + lag];
        best = std::max(best, r / r0 * ds.size() / (ds.size() - lag));
      }
    }
    f[21] = best;
  }
  // Spectra of the band, orientation-binned (variation along u vs across it).
  if (br1 - br0 + 1 >= 6 && b - a + 1 >= 16) {
    cv::Mat P = S(cv::Range(br0, br1 + 1), cv::Range(a, b + 1)).clone();
    P -= cv::mean(P)[0];
    cv::Mat win;
    cv::createHanningWindow(win, P.size(), CV_32F);
    P = P.mul(win);
    cv::Mat F;
    cv::dft(P, F, cv::DFT_COMPLEX_OUTPUT);
    const double edges[] = {0.02, 0.05, 0.10, 0.20, 0.35, 0.71};
    double sum[2][5] = {}, cnt[2][5] = {};
    double total = 0;
    int total_n = 0;
    for (int y = 0; y < F.rows; ++y) {
      const double fy = (y <= F.rows / 2 ? y : y - F.rows) / double(F.rows);
      for (int x = 0; x < F.cols; ++x) {
        const double fx = (x <= F.cols / 2 ? x : x - F.cols) / double(F.cols);
        const cv::Vec2f c = F.at<cv::Vec2f>(y, x);
        const double pw = double(c[0]) * c[0] + double(c[1]) * c[1];
        const double r = std::hypot(fx, fy);
        if (r < edges[0]) continue;
        total += pw;
        ++total_n;
        const int o = std::abs(fx) >= std::abs(fy) ? 0 : 1;
        for (int k = 0; k < 5; ++k)
          if (r >= edges[k] && r < edges[k + 1]) {
            sum[o][k] += pw;
            cnt[o][k] += 1;
          }
      }
    }
    const double mean_total = total / std::max(1, total_n);
    if (mean_total > 1e-15) {
      for (int o = 0; o < 2; ++o)
        for (int k = 0; k < 5; ++k)
          if (cnt[o][k] > 0) f[9 + o * 5 + k] = std::log10(sum[o][k] / cnt[o][k] / mean_total + 1e-6);
      const double wsum = cv::sum(win.mul(win))[0];
      f[19] = std::log10(total / (double(F.rows) * F.cols) / std::max(1e-9, wsum / (F.rows * F.cols)) /
                             (med * med) + 1e-9);
      double al = 0, ac = 0;
      for (int k = 1; k < 4; ++k) {
        al += sum[0][k];
        ac += sum[1][k];
      }
      if (al > 0 && ac > 0) f[20] = std::log10(ac / al);
    }
  }
  // Seams: fine contrast in 8-px windows along the stroke dips where pieces cross-fade.
  {
    std::vector<double> fc;
    for (int x = a; x + 8 <= b + 1; x += 8) {
      const cv::Mat m = interior(cv::Range::all(), cv::Range(x, x + 8));
      if (cv::countNonZero(m) < 12) continue;
      cv::Scalar mu, sd;
      cv::meanStdDev(hp(cv::Range::all(), cv::Range(x, x + 8)), mu, sd, m);
      fc.push_back(sd[0]);
    }
    if (fc.size() >= 4) {
      const double mf = median(fc);
      if (mf > 1e-9) {
        f[22] = stddev(fc) / mf;
        f[23] = quantile(fc, 0.1) / mf;
      }
    }
  }
  // Opacity distribution of the paint.
  {
    std::vector<double> op;
    for (int y = 0; y < S.rows; ++y)
      for (int x = a; x <= b; ++x)
        if (M.at<uchar>(y, x)) op.push_back(S.at<float>(y, x));
    f[24] = quantile(op, 0.1);
    f[25] = quantile(op, 0.5);
    f[26] = quantile(op, 0.9);
  }
  // Edge softness: px per side of partial paint (0.1..0.6 of the median) within 4 px of
  // the outline, where a cross-fade of two outlines or a blur leaves a wide soft band.
  // Gap depth: how little paint the gaps hold (a cross-fade half fills them).
  {
    long soft = 0, sides = 0, gap_n = 0;
    double gap_sum = 0;
    std::vector<double> soft_col;
    const float lo = static_cast<float>(0.1 * med), hi = static_cast<float>(0.6 * med);
    for (int x = a; x <= b; ++x) {
      if (top[x] < 0) continue;
      sides += 2;
      soft_col.push_back(0);
      for (int y = std::max(0, top[x] - 4); y <= std::min(S.rows - 1, bot[x] + 4); ++y) {
        const float v = S.at<float>(y, x);
        const bool near_edge = y <= top[x] + 4 || y >= bot[x] - 4;
        if (near_edge && v > lo && v < hi) {
          ++soft;
          soft_col.back() += 1;
        }
        if (y > top[x] + 4 && y < bot[x] - 4 && v < thr) {
          gap_sum += v;
          ++gap_n;
        }
      }
    }
    f[27] = sides > 0 ? double(soft) / sides : kNaN;
    f[28] = gap_n >= 10 ? gap_sum / gap_n / med : 0.0;
    // The worst spot along the stroke (a person scans for it): 16-px windows.
    if (soft_col.size() >= 32) {
      const auto sm = boxSmooth(soft_col, 8);
      f[29] = *std::max_element(sm.begin(), sm.end()) / (median(sm) + 1.0);
    }
  }
  // Outline steps: the largest jump of either side over 4 px, against the typical one.
  if (tc.size() >= 16) {
    std::vector<double> st;
    for (std::size_t i = 4; i < tc.size(); ++i)
      st.push_back(std::max(std::abs(tc[i] - tc[i - 4]), std::abs(bc[i] - bc[i - 4])));
    f[30] = *std::max_element(st.begin(), st.end()) / (median(st) + 1.0);
  }
  return f;
}

Observer::Observer(const std::vector<std::vector<double>>& guide, const ObserverParams& p) : params_(p) {
  const std::size_t nf = featureNames().size();
  centre_.assign(nf, 0.0);
  spread_.assign(nf, 1.0);
  used_.assign(nf, false);
  for (std::size_t k = 0; k < nf; ++k) {
    std::vector<double> v;
    for (const auto& g : guide)
      if (k < g.size() && std::isfinite(g[k])) v.push_back(g[k]);
    if (v.size() < 3) continue;
    const double c = median(v);
    std::vector<double> dev;
    for (double x : v) dev.push_back(std::abs(x - c));
    const double mad = 1.4826 * median(dev);
    centre_[k] = c;
    spread_[k] = std::max({mad, 0.5 * stddev(v), p.min_spread * std::abs(c) + 1e-4});
    used_[k] = true;
  }
}

std::vector<double> Observer::zScores(const std::vector<double>& x) const {
  std::vector<double> z(centre_.size(), kNaN);
  for (std::size_t k = 0; k < centre_.size() && k < x.size(); ++k)
    if (used_[k] && std::isfinite(x[k])) z[k] = (x[k] - centre_[k]) / spread_[k];
  return z;
}

double Observer::distance(const std::vector<double>& x) const {
  const double cap = std::pow(params_.clip_z, params_.power);
  double s = 0;
  int n = 0;
  const auto z = zScores(x);
  for (std::size_t k = 0; k < z.size(); ++k) {
    if (!used_[k]) continue;
    s += std::isfinite(z[k]) ? std::min(cap, std::pow(std::abs(z[k]), params_.power)) : cap;  // x lacks it
    ++n;
  }
  return n > 0 ? std::pow(s / n, 1.0 / params_.power) : 0.0;
}

int Observer::choose(const std::vector<double>& a, const std::vector<double>& b, std::mt19937_64& rng) const {
  const double da = distance(a), db = distance(b);
  if (da < db) return 0;
  if (db < da) return 1;
  return static_cast<int>(rng() & 1u);
}

Accuracy bootstrapAccuracy(const std::vector<std::vector<int>>& correct, int resamples, std::uint64_t seed) {
  Accuracy acc;
  long hits = 0;
  for (const auto& t : correct) {
    if (t.empty()) continue;
    ++acc.targets;
    acc.trials += static_cast<int>(t.size());
    hits += std::accumulate(t.begin(), t.end(), 0L);
  }
  if (acc.trials == 0) return acc;
  acc.mean = double(hits) / acc.trials;
  std::vector<const std::vector<int>*> ts;
  for (const auto& t : correct)
    if (!t.empty()) ts.push_back(&t);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, ts.size() - 1);
  std::vector<double> means;
  for (int r = 0; r < resamples; ++r) {
    long h = 0, n = 0;
    for (std::size_t i = 0; i < ts.size(); ++i) {
      const auto& t = *ts[pick(rng)];
      h += std::accumulate(t.begin(), t.end(), 0L);
      n += static_cast<long>(t.size());
    }
    means.push_back(double(h) / n);
  }
  acc.low = quantile(means, 0.025);
  acc.high = quantile(means, 0.975);
  return acc;
}

}  // namespace realbrush::eval
