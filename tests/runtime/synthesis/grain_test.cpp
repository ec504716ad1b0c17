// A stroke painted along its own exemplar's spine at its own width keeps the exemplar's
// finest grain: the renderer reads the photo's crop frame once (cubic), not the (sample, v)
// grid resampled from it (two bilinear resamplings lose about half the top octave); painted
// smaller, it reads a coarser level of the photo's pyramid instead of aliasing.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "index_data.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "synthetic_media.hpp"

using namespace realbrush::runtime;
using namespace realbrush::test;

namespace {

// Variance of the high-pass (image minus its sigma-1.5 blur) over `where`.
double fineEnergy(const cv::Mat& img, const cv::Mat& where) {
  cv::Mat blur, hp;
  cv::GaussianBlur(img, blur, cv::Size(0, 0), 1.5);
  hp = img - blur;
  cv::Scalar mean, sd;
  cv::meanStdDev(hp, mean, sd, where);
  return sd[0] * sd[0];
}

struct Grain {
  SyntheticStroke stroke;
  cv::Mat interior;  // crop frame: well inside the paint, middle 60% along
  cv::Mat opacity;   // the exemplar's opacity in its crop frame
};

Grain grainyStroke() {
  Grain g;
  const float w = 40.f;
  const Polyline spine = line({0, 0}, {400, 0});
  g.stroke = paintSynthetic("grain", spine, std::vector<float>(spine.size(), w), 7);
  // Pixel-scale grain (paper tooth) over the paint.
  std::mt19937_64 rng(11);
  std::normal_distribution<float> nd(0.f, 9.f);
  cv::Mat& L = g.stroke.L;
  for (int y = 0; y < L.rows; ++y)
    for (int x = 0; x < L.cols; ++x)
      if (g.stroke.paint.at<uchar>(y, x)) L.at<float>(y, x) = std::clamp(L.at<float>(y, x) + nd(rng), 0.f, 100.f);
  g.opacity = (95.f - L) / 70.f;
  cv::Mat inner;
  cv::erode(g.stroke.paint, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(17, 17)));
  const cv::Rect box = cv::boundingRect(g.stroke.spine);
  g.interior = cv::Mat::zeros(L.size(), CV_8U);
  inner(cv::Rect(box.x + box.width / 5, 0, box.width * 3 / 5, L.rows)).copyTo(
      g.interior(cv::Rect(box.x + box.width / 5, 0, box.width * 3 / 5, L.rows)));
  return g;
}

// Paints the stroke's own spine at its width with `d` and returns the fine energy ratio
// painted / exemplar over the interior.
double energyRatio(const Grain& g, std::shared_ptr<detail::IndexData> d) {
  const MediumIndex index = MediumIndex::fromData(d);
  StrokeQuery q;
  q.points = g.stroke.spine;
  q.width = 40.f;
  const SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(0, 0, 0));
  cv::Mat painted(g.stroke.L.size(), CV_32F, cv::Scalar(0));
  const cv::Rect r = s.rect & cv::Rect(0, 0, painted.cols, painted.rows);
  s.alpha(cv::Rect(r.x - s.rect.x, r.y - s.rect.y, r.width, r.height)).copyTo(painted(r));
  return fineEnergy(painted, g.interior) / fineEnergy(g.opacity, g.interior);
}

std::shared_ptr<detail::IndexData> indexed(const Grain& g) {
  auto d = std::make_shared<detail::IndexData>();
  d->medium = "grain";
  d->exemplars.push_back(detail::prepareFromImages(1, "grain", g.stroke.vec, g.stroke.L, g.stroke.mask, d->params));
  return d;
}

}  // namespace

TEST(Grain, PaintedAtItsOwnWidthKeepsTheFinestGrain) {
  const Grain g = grainyStroke();
  ASSERT_GT(cv::countNonZero(g.interior), 5000);
  const double photo = energyRatio(g, indexed(g));
  auto grid_only = indexed(g);
  grid_only->exemplars[0].photo_opacity.clear();  // the old path: the (sample, v) grid
  const double grid = energyRatio(g, grid_only);
  std::printf("fine-grain energy painted / exemplar: photo frame %.2f, grid %.2f\n", photo, grid);
  // Pixel-scale white grain is the worst case for any resampling at sub-pixel offsets
  // (cubic keeps about 0.55 of its energy, two bilinear ones about 0.27).
  EXPECT_GT(photo, 0.45);
  EXPECT_LT(photo, 1.1);  // and no ringing that adds grain
  EXPECT_GT(photo, 1.6 * grid);
}

TEST(Grain, PaintedSmallerIsPrefilteredNotAliased) {
  // At a quarter of the width the pyramid's level 2 is read: the painted opacity's fine
  // energy stays below that of sampling the full-size photo point by point.
  const Grain g = grainyStroke();
  auto d = indexed(g);
  const MediumIndex index = MediumIndex::fromData(d);
  StrokeQuery q;
  for (const cv::Point2f& p : g.stroke.spine) q.points.push_back(p * 0.25f);
  q.width = 10.f;
  const SynthesizedStroke s = synthesizeStroke(index, q, Rgb8(0, 0, 0));
  auto full = indexed(g);
  full->exemplars[0].photo_opacity.resize(1);  // no coarser levels: point sampling
  const SynthesizedStroke a = synthesizeStroke(MediumIndex::fromData(full), q, Rgb8(0, 0, 0));
  ASSERT_EQ(s.alpha.size(), a.alpha.size());
  cv::Mat inner;
  cv::erode(s.Q, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  const double filtered = fineEnergy(s.alpha, inner), aliased = fineEnergy(a.alpha, inner);
  std::printf("fine energy at 0.25x: pyramid %.5f, point-sampled %.5f\n", filtered, aliased);
  EXPECT_LT(filtered, 0.6 * aliased);
}
