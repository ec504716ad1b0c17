// Fold detection and local harmonic repair of a u,v field (§4.1: u,v must not fold).
#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace realbrush::runtime {

namespace {
/// Where the output is clamped (u at 0 or 1, v at -1 or 1) the field is flat: no orientation.
bool clampedOrInvalid(const cv::Vec2f& q) {
  return !std::isfinite(q[0]) || !std::isfinite(q[1]) || q[0] <= 0 || q[0] >= 1 || q[1] <= -1 || q[1] >= 1;
}
}  // namespace

cv::Mat foldedPixels(const cv::Mat& uv, FoldReport* report) {
  cv::Mat det(uv.size(), CV_32FC1, cv::Scalar(0));
  cv::Mat checked = cv::Mat::zeros(uv.size(), CV_8UC1);
  std::vector<float> absd;
  absd.reserve(uv.total());
  float min_det = 0;
  for (int y = 0; y + 1 < uv.rows; ++y) {
    const cv::Vec2f* r0 = uv.ptr<cv::Vec2f>(y);
    const cv::Vec2f* r1 = uv.ptr<cv::Vec2f>(y + 1);
    float* d = det.ptr<float>(y);
    uchar* c = checked.ptr<uchar>(y);
    for (int x = 0; x + 1 < uv.cols; ++x) {
      const cv::Vec2f q = r0[x], px = r0[x + 1], py = r1[x];
      if (!std::isfinite(q[0]) || !std::isfinite(px[0]) || !std::isfinite(py[0])) continue;
      if (clampedOrInvalid(q) || clampedOrInvalid(px) || clampedOrInvalid(py)) continue;
      const float ux = px[0] - q[0], vx = px[1] - q[1], uy = py[0] - q[0], vy = py[1] - q[1];
      d[x] = ux * vy - uy * vx;
      c[x] = 255;
      absd.push_back(std::abs(d[x]));
      min_det = absd.size() == 1 ? d[x] : std::min(min_det, d[x]);
    }
  }
  cv::Mat folded = cv::Mat::zeros(uv.size(), CV_8UC1);
  FoldReport rep;
  rep.checked_pixels = static_cast<int>(absd.size());
  if (!absd.empty()) {
    std::nth_element(absd.begin(), absd.begin() + static_cast<long>(absd.size() / 2), absd.end());
    const float tol = 0.01f * absd[absd.size() / 2];
    rep.min_jacobian = min_det;
    folded = checked & (det < -tol);
    rep.folded_pixels = cv::countNonZero(folded);
  }
  if (report) *report = rep;
  return folded;
}

int repairFolds(cv::Mat& raw_uv, const cv::Mat& domain, const cv::Mat& region_in, const std::vector<UVPin>& pins) {
  // Pinned pixels keep their exact values and bound the patch from inside.
  cv::Mat region = region_in.clone();
  for (const UVPin& p : pins) {
    const int x = static_cast<int>(std::lround(p.p.x)), y = static_cast<int>(std::lround(p.p.y));
    if (x < 0 || y < 0 || x >= region.cols || y >= region.rows || !region.at<uchar>(y, x)) continue;
    if (!domain.at<uchar>(y, x)) continue;
    raw_uv.at<cv::Vec2f>(y, x) = cv::Vec2f(p.u, p.v);
    region.at<uchar>(y, x) = 0;
  }
  const int w = raw_uv.cols, h = raw_uv.rows;
  auto valid = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= w || y >= h) return false;
    const cv::Vec2f q = raw_uv.at<cv::Vec2f>(y, x);
    return std::isfinite(q[0]) && std::isfinite(q[1]);
  };
  // Unknowns: region pixels in components that touch a known pixel (a component without one
  // has nothing to be harmonic with and is left alone).
  cv::Mat labels;
  const int ncomp = cv::connectedComponents(region, labels, 4, CV_32S);
  std::vector<char> anchored(static_cast<size_t>(ncomp), 0);
  const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int l = labels.at<int>(y, x);
      if (l == 0 || anchored[static_cast<size_t>(l)] || !valid(x, y)) continue;
      for (int k = 0; k < 4; ++k) {
        const int xx = x + dx[k], yy = y + dy[k];
        if (valid(xx, yy) && labels.at<int>(yy, xx) == 0) anchored[static_cast<size_t>(l)] = 1;
      }
    }
  cv::Mat index(raw_uv.size(), CV_32SC1, cv::Scalar(-1));
  std::vector<cv::Point> unknown;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int l = labels.at<int>(y, x);
      if (l != 0 && anchored[static_cast<size_t>(l)] && valid(x, y) && domain.at<uchar>(y, x)) {
        index.at<int>(y, x) = static_cast<int>(unknown.size());
        unknown.emplace_back(x, y);
      }
    }
  if (unknown.empty()) return 0;
  // Discrete Laplace equation, Dirichlet from the known pixels around, Neumann at the
  // domain's edge: harmonic u and v have no interior extrema and, for a boundary that is
  // not itself folded, no folds (Radó-Kneser-Choquet).
  const int n = static_cast<int>(unknown.size());
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(n) * 5);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, 2);
  for (int i = 0; i < n; ++i) {
    const cv::Point p = unknown[static_cast<size_t>(i)];
    double diag = 0;
    for (int k = 0; k < 4; ++k) {
      const int xx = p.x + dx[k], yy = p.y + dy[k];
      if (!valid(xx, yy)) continue;
      diag += 1;
      const int j = index.at<int>(yy, xx);
      if (j >= 0) {
        trip.emplace_back(i, j, -1.0);
      } else {
        const cv::Vec2f q = raw_uv.at<cv::Vec2f>(yy, xx);
        b(i, 0) += q[0];
        b(i, 1) += q[1];
      }
    }
    trip.emplace_back(i, i, diag > 0 ? diag : 1.0);
    if (diag == 0) {
      const cv::Vec2f q = raw_uv.at<cv::Vec2f>(p.y, p.x);
      b(i, 0) = q[0];
      b(i, 1) = q[1];
    }
  }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  if (solver.info() != Eigen::Success) return 0;
  const Eigen::MatrixXd x = solver.solve(b);
  if (solver.info() != Eigen::Success) return 0;
  for (int i = 0; i < n; ++i) {
    const cv::Point p = unknown[static_cast<size_t>(i)];
    raw_uv.at<cv::Vec2f>(p.y, p.x) = cv::Vec2f(static_cast<float>(x(i, 0)), static_cast<float>(x(i, 1)));
  }
  return n;
}

}  // namespace realbrush::runtime
