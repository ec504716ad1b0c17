// Multilevel B-spline approximation (Lee, Wolberg & Shin 1997): a hierarchy of uniform
// cubic B-spline lattices, each fitting the residual of the coarser ones, folded into one
// lattice by B-spline refinement so evaluation costs 16 taps per point.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace realbrush::runtime::mba {

struct ScatteredPoint {
  float x, y, z;
};

class Surface;
/// One B-spline approximation pass for several value channels at the same points: each
/// surface (all on one lattice) is fitted to its channel; the points' weights are computed once.
void fitChannels(const std::vector<Surface*>& surfaces, const std::vector<cv::Point2f>& at,
                 const std::vector<const std::vector<float>*>& values);

/// A bicubic B-spline surface over the rectangle [origin, origin + (m, n) * cell].
class Surface {
 public:
  Surface() = default;
  Surface(cv::Point2f origin, float cell, int m, int n);
  float operator()(float x, float y) const;
  int m() const { return m_; }
  int n() const { return n_; }
  float cell() const { return cell_; }
  /// Control point (i, j), i in -1..m+1, j in -1..n+1.
  float& phi(int i, int j) { return phi_[static_cast<size_t>(j + 1) * (m_ + 3) + (i + 1)]; }
  float phi(int i, int j) const { return phi_[static_cast<size_t>(j + 1) * (m_ + 3) + (i + 1)]; }
  /// Same surface on a lattice of half the cell size (exact: B-spline subdivision).
  Surface refined() const;
  /// The same surface over its first m x n cells only (fewer control points; identical values there).
  Surface cropped(int m, int n) const;
  /// Adds another surface's control points (same lattice).
  void add(const Surface& o);
  /// Evaluates at every pixel centre (x0 + c, y0 + r) of a size, CV_32FC1.
  cv::Mat evaluateGrid(cv::Point2f tl, cv::Size size) const;

  /// A point's lattice cell and B-spline weights: shared by surfaces on the same lattice.
  struct Tap {
    int i = 0, j = 0;
    float bs[4], bt[4];
  };
  Tap tap(float x, float y) const;
  float at(const Tap& t) const;

 private:
  friend void fitChannels(const std::vector<Surface*>&, const std::vector<cv::Point2f>&,
                          const std::vector<const std::vector<float>*>&);
  cv::Point2f origin_{0, 0};
  float cell_ = 1;
  int m_ = 0, n_ = 0;
  std::vector<float> phi_;
};

struct Params {
  int levels = 7;          ///< number of lattices; each halves the cell
  float max_fine_cell = 2.0f;  ///< extra levels are added until the finest cell is this small
  float max_coarse_cell = 0;   ///< when > 0, the coarsest lattice starts no coarser than this
};

/// Fits the points over the rectangle `domain` (in the points' coordinates).
Surface approximate(const std::vector<ScatteredPoint>& pts, cv::Rect2f domain, const Params& p);
/// The same for several value channels at the same points (e.g. u and v): one surface per
/// channel, each equal to approximating that channel alone, for about the cost of one.
std::vector<Surface> approximate(const std::vector<cv::Point2f>& at, const std::vector<std::vector<float>>& values,
                                 cv::Rect2f domain, const Params& p);

}  // namespace realbrush::runtime::mba
