#include "mba.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace realbrush::runtime::mba {

namespace {
inline void basis(float t, float b[4]) {
  const float it = 1.0f - t;
  b[0] = it * it * it / 6.0f;
  b[1] = (3 * t * t * t - 6 * t * t + 4) / 6.0f;
  b[2] = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6.0f;
  b[3] = t * t * t / 6.0f;
}
}  // namespace

Surface::Tap Surface::tap(float x, float y) const {
  const float gx = std::clamp((x - origin_.x) / cell_, 0.0f, m_ - 1e-4f);
  const float gy = std::clamp((y - origin_.y) / cell_, 0.0f, n_ - 1e-4f);
  Tap t;
  t.i = static_cast<int>(gx);
  t.j = static_cast<int>(gy);
  basis(gx - t.i, t.bs);
  basis(gy - t.j, t.bt);
  return t;
}

float Surface::at(const Tap& t) const {
  float f = 0;
  for (int l = 0; l < 4; ++l) {
    const float* row = &phi_[static_cast<size_t>(t.j + l) * (m_ + 3) + t.i];
    f += t.bt[l] * (t.bs[0] * row[0] + t.bs[1] * row[1] + t.bs[2] * row[2] + t.bs[3] * row[3]);
  }
  return f;
}

Surface::Surface(cv::Point2f origin, float cell, int m, int n)
    : origin_(origin), cell_(cell), m_(m), n_(n),
      phi_(static_cast<size_t>(m + 3) * (n + 3), 0.0f) {
  if (m < 1 || n < 1 || !(cell > 0)) throw std::invalid_argument("mba::Surface: bad lattice");
}

float Surface::operator()(float x, float y) const { return at(tap(x, y)); }

void fitChannels(const std::vector<Surface*>& s, const std::vector<cv::Point2f>& at,
                 const std::vector<const std::vector<float>*>& z) {
  const Surface& lattice = *s.front();
  const size_t size = lattice.phi_.size(), channels = s.size();
  std::vector<std::vector<float>> num(channels, std::vector<float>(size, 0.0f));
  std::vector<float> den(size, 0.0f);
  for (size_t k = 0; k < at.size(); ++k) {
    const Surface::Tap t = lattice.tap(at[k].x, at[k].y);
    float w[16], sum2 = 0;
    for (int l = 0; l < 4; ++l)
      for (int c = 0; c < 4; ++c) {
        w[l * 4 + c] = t.bs[c] * t.bt[l];
        sum2 += w[l * 4 + c] * w[l * 4 + c];
      }
    for (int l = 0; l < 4; ++l)
      for (int c = 0; c < 4; ++c) {
        const float wk = w[l * 4 + c];
        const size_t idx = static_cast<size_t>(t.j + l) * (lattice.m_ + 3) + (t.i + c);
        for (size_t ch = 0; ch < channels; ++ch) {
          const float phic = wk * (*z[ch])[k] / sum2;
          num[ch][idx] += wk * wk * phic;
        }
        den[idx] += wk * wk;
      }
  }
  for (size_t ch = 0; ch < channels; ++ch)
    for (size_t idx = 0; idx < size; ++idx) s[ch]->phi_[idx] = den[idx] > 0 ? num[ch][idx] / den[idx] : 0.0f;
}

Surface Surface::refined() const {
  Surface f(origin_, cell_ / 2, 2 * m_, 2 * n_);
  auto c = [&](int i, int j) {
    i = std::clamp(i, -1, m_ + 1);
    j = std::clamp(j, -1, n_ + 1);
    return phi(i, j);
  };
  for (int fj = -1; fj <= 2 * n_ + 1; ++fj)
    for (int fi = -1; fi <= 2 * m_ + 1; ++fi) {
      // Cubic B-spline subdivision: even fine index 2i -> (1 6 1)/8 of coarse i-1,i,i+1;
      // odd 2i+1 -> (1 1)/2 of coarse i, i+1. Separable in x and y.
      auto weights = [](int f, int& base, float w[3]) {
        if (f % 2 == 0) {
          base = f / 2 - 1;
          w[0] = 1 / 8.f; w[1] = 6 / 8.f; w[2] = 1 / 8.f;
        } else {
          base = (f - 1) / 2;
          w[0] = 0.5f; w[1] = 0.5f; w[2] = 0;
        }
      };
      int bi, bj;
      float wi[3], wj[3];
      weights(fi, bi, wi);
      weights(fj, bj, wj);
      float v = 0;
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a)
          if (wi[a] != 0 && wj[b] != 0) v += wi[a] * wj[b] * c(bi + a, bj + b);
      f.phi(fi, fj) = v;
    }
  return f;
}

Surface Surface::cropped(int m, int n) const {
  Surface c(origin_, cell_, std::clamp(m, 1, m_), std::clamp(n, 1, n_));
  for (int j = -1; j <= c.n_ + 1; ++j)
    for (int i = -1; i <= c.m_ + 1; ++i) c.phi(i, j) = phi(i, j);
  return c;
}

void Surface::add(const Surface& o) {
  if (o.m_ != m_ || o.n_ != n_) throw std::invalid_argument("mba::Surface::add: lattice mismatch");
  for (size_t i = 0; i < phi_.size(); ++i) phi_[i] += o.phi_[i];
}

cv::Mat Surface::evaluateGrid(cv::Point2f tl, cv::Size size) const {
  cv::Mat out(size, CV_32FC1);
  for (int r = 0; r < size.height; ++r) {
    float* o = out.ptr<float>(r);
    for (int c = 0; c < size.width; ++c) o[c] = (*this)(tl.x + c, tl.y + r);
  }
  return out;
}

Surface approximate(const std::vector<ScatteredPoint>& pts, cv::Rect2f domain, const Params& p) {
  std::vector<cv::Point2f> at(pts.size());
  std::vector<float> z(pts.size());
  for (size_t k = 0; k < pts.size(); ++k) {
    at[k] = {pts[k].x, pts[k].y};
    z[k] = pts[k].z;
  }
  return approximate(at, {z}, domain, p).front();
}

std::vector<Surface> approximate(const std::vector<cv::Point2f>& at, const std::vector<std::vector<float>>& values,
                                 cv::Rect2f domain, const Params& p) {
  for (const auto& v : values)
    if (v.size() != at.size()) throw std::invalid_argument("mba::approximate: a channel's size differs from the points'");
  float side = std::max({domain.width, domain.height, 1.0f});
  if (p.max_coarse_cell > 0) side = std::min(side, p.max_coarse_cell);
  int levels = std::max(1, p.levels);
  while (side / float(1 << (levels - 1)) > p.max_fine_cell && levels < 16) ++levels;
  const float fine = side / float(1 << (levels - 1));
  const float coarse = fine * float(1 << (levels - 1));
  const int m0 = std::max(1, static_cast<int>(std::ceil(domain.width / coarse - 1e-4f)));
  const int n0 = std::max(1, static_cast<int>(std::ceil(domain.height / coarse - 1e-4f)));

  // Each refinement doubles the lattice both ways; a long thin domain needs only the cells
  // over it (plus a few px: the caller reads a ring just outside), not the square the
  // coarsest cell spans. Inside, the surface is the same: control points beyond touch only
  // the cells beyond.
  auto overDomain = [&](const Surface& s) {
    const int m = static_cast<int>(std::ceil((domain.width + 4) / s.cell())) + 1;
    const int n = static_cast<int>(std::ceil((domain.height + 4) / s.cell())) + 1;
    return m < s.m() || n < s.n() ? s.cropped(m, n) : s;
  };
  const size_t channels = values.size();
  std::vector<std::vector<float>> residual = values;
  std::vector<Surface> total(channels, Surface(domain.tl(), coarse, m0, n0));
  for (int level = 0; level < levels; ++level) {
    if (level > 0)
      for (auto& t : total) t = overDomain(t.refined());
    // Every channel's lattice at this level, fitted at once: the points' weights are shared.
    std::vector<Surface> s(channels, Surface(domain.tl(), total.front().cell(), total.front().m(), total.front().n()));
    std::vector<Surface*> sp;
    std::vector<const std::vector<float>*> zp;
    for (size_t ch = 0; ch < channels; ++ch) {
      sp.push_back(&s[ch]);
      zp.push_back(&residual[ch]);
    }
    fitChannels(sp, at, zp);
    for (size_t k = 0; k < at.size(); ++k) {
      const Surface::Tap t = s.front().tap(at[k].x, at[k].y);
      for (size_t ch = 0; ch < channels; ++ch) residual[ch][k] -= s[ch].at(t);
    }
    for (size_t ch = 0; ch < channels; ++ch) total[ch].add(s[ch]);
  }
  return total;
}

}  // namespace realbrush::runtime::mba
