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

Surface::Surface(cv::Point2f origin, float cell, int m, int n)
    : origin_(origin), cell_(cell), m_(m), n_(n),
      phi_(static_cast<size_t>(m + 3) * (n + 3), 0.0f) {
  if (m < 1 || n < 1 || !(cell > 0)) throw std::invalid_argument("mba::Surface: bad lattice");
}

float Surface::operator()(float x, float y) const {
  float gx = std::clamp((x - origin_.x) / cell_, 0.0f, m_ - 1e-4f);
  float gy = std::clamp((y - origin_.y) / cell_, 0.0f, n_ - 1e-4f);
  const int i = static_cast<int>(gx), j = static_cast<int>(gy);
  float bs[4], bt[4];
  basis(gx - i, bs);
  basis(gy - j, bt);
  float f = 0;
  for (int l = 0; l < 4; ++l) {
    const float* row = &phi_[static_cast<size_t>(j + l) * (m_ + 3) + i];
    f += bt[l] * (bs[0] * row[0] + bs[1] * row[1] + bs[2] * row[2] + bs[3] * row[3]);
  }
  return f;
}

void Surface::fit(const std::vector<ScatteredPoint>& pts) {
  std::vector<float> num(phi_.size(), 0.0f), den(phi_.size(), 0.0f);
  for (const auto& p : pts) {
    float gx = std::clamp((p.x - origin_.x) / cell_, 0.0f, m_ - 1e-4f);
    float gy = std::clamp((p.y - origin_.y) / cell_, 0.0f, n_ - 1e-4f);
    const int i = static_cast<int>(gx), j = static_cast<int>(gy);
    float bs[4], bt[4];
    basis(gx - i, bs);
    basis(gy - j, bt);
    float w[16], sum2 = 0;
    for (int l = 0; l < 4; ++l)
      for (int k = 0; k < 4; ++k) {
        w[l * 4 + k] = bs[k] * bt[l];
        sum2 += w[l * 4 + k] * w[l * 4 + k];
      }
    for (int l = 0; l < 4; ++l)
      for (int k = 0; k < 4; ++k) {
        const float wk = w[l * 4 + k];
        const float phic = wk * p.z / sum2;
        const size_t idx = static_cast<size_t>(j + l) * (m_ + 3) + (i + k);
        num[idx] += wk * wk * phic;
        den[idx] += wk * wk;
      }
  }
  for (size_t idx = 0; idx < phi_.size(); ++idx) phi_[idx] = den[idx] > 0 ? num[idx] / den[idx] : 0.0f;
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
  std::vector<ScatteredPoint> residual = pts;
  Surface total(domain.tl(), coarse, m0, n0);
  for (int level = 0; level < levels; ++level) {
    if (level > 0) total = overDomain(total.refined());
    Surface s(domain.tl(), total.cell(), total.m(), total.n());
    s.fit(residual);
    for (auto& q : residual) q.z -= s(q.x, q.y);
    total.add(s);
  }
  return total;
}

}  // namespace realbrush::runtime::mba
