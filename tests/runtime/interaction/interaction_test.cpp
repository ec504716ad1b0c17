// Overlap regions, their cases and vectorization (§6.1, §6.3) and the smearing / smudging
// invariants (§6.5, §6.6) on synthetic media: no library file needed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "../synthesis/synthetic_media.hpp"
#include "interaction_data.hpp"
#include "realbrush/runtime/interaction.hpp"
#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"
#include "region_checks.hpp"
#include "synthetic_interaction.hpp"

namespace {

using namespace realbrush;
using namespace realbrush::runtime;
using test::checkRegion;
using test::labOf;

const MediumIndex& media() {
  static const MediumIndex i = test::indexOf(test::syntheticSet());
  return i;
}
const InteractionIndex& interactions() {
  static const InteractionIndex i = test::syntheticInteractions();
  return i;
}

SynthesizedStroke strokeAlong(cv::Point2f a, cv::Point2f b, float width, Rgb8 colour, cv::Size canvas,
                              std::uint64_t seed = 1) {
  StrokeQuery q;
  q.points = test::line(a, b);
  q.width = width;
  q.seed = seed;
  return synthesizeStroke(media(), q, colour, {}, cv::Rect({0, 0}, canvas));
}

/// A finger's footprint along a line (no paint, §6.6).
SynthesizedStroke fingerAlong(cv::Point2f a, cv::Point2f b, std::optional<float> width, cv::Size canvas) {
  StrokeQuery q;
  q.points = test::line(a, b);
  q.width = width;
  return strokeFootprint(media(), q, {}, cv::Rect({0, 0}, canvas));
}

/// Coverage over the stroke's rect from a canvas-sized mask.
cv::Mat coverageFor(const SynthesizedStroke& s, const cv::Mat& canvas_mask) { return canvas_mask(s.rect).clone(); }

const cv::Size kCanvas(600, 400);
const Rgb8 kPaper{245, 240, 230};

// A horizontal query stroke from x 100 to 500 at y 200, 40 px wide.
const SynthesizedStroke& query() {
  static const SynthesizedStroke s = strokeAlong({100, 200}, {500, 200}, 40, {200, 40, 30}, kCanvas);
  return s;
}

InteractionReport regionsWith(const std::function<void(cv::Mat&)>& draw, double ratio = 1.0) {
  cv::Mat m = cv::Mat::zeros(kCanvas, CV_8UC1);
  draw(m);
  return findOverlapRegions(query(), coverageFor(query(), m), {}, ratio);
}

TEST(OverlapRegions, EmptyCoverageGivesNoRegion) {
  const InteractionReport r = regionsWith([](cv::Mat&) {});
  EXPECT_TRUE(r.regions.empty());
  EXPECT_TRUE(r.discarded.empty());
}

TEST(OverlapRegions, ClassifiesTheCasesOfFigure11) {
  struct Case {
    const char* what;
    std::function<void(cv::Mat&)> draw;
    OverlapCase want;
  };
  const std::vector<Case> cases = {
      {"band across the middle", [](cv::Mat& m) { cv::rectangle(m, cv::Rect(280, 0, 40, 400), 255, cv::FILLED); },
       OverlapCase::Across},
      {"paint under the start", [](cv::Mat& m) { cv::rectangle(m, cv::Rect(0, 0, 150, 400), 255, cv::FILLED); },
       OverlapCase::AtStart},
      {"paint under the end", [](cv::Mat& m) { cv::rectangle(m, cv::Rect(450, 0, 150, 400), 255, cv::FILLED); },
       OverlapCase::AtEnd},
      {"paint on the left side only", [](cv::Mat& m) { cv::rectangle(m, cv::Rect(250, 0, 100, 198), 255, cv::FILLED); },
       OverlapCase::Side},
      {"a blot inside", [](cv::Mat& m) { cv::circle(m, {300, 200}, 12, 255, cv::FILLED); }, OverlapCase::Inside},
      {"paint everywhere", [](cv::Mat& m) { m.setTo(255); }, OverlapCase::Whole},
  };
  for (const Case& c : cases) {
    const InteractionReport r = regionsWith(c.draw);
    ASSERT_EQ(r.regions.size(), 1u) << c.what;
    EXPECT_EQ(toString(r.regions[0].kind), std::string(toString(c.want))) << c.what;
    EXPECT_EQ(validateInteraction(r.regions[0].geometry), "") << c.what;
  }
}

TEST(OverlapRegions, KeyPointsFollowTheCase) {
  // Across: p5 and p6 on the spine (y = 200) at the band's edges, p1/p3 on the left (top).
  const InteractionReport a = regionsWith([](cv::Mat& m) { cv::rectangle(m, cv::Rect(280, 0, 40, 400), 255, cv::FILLED); });
  ASSERT_EQ(a.regions.size(), 1u);
  const auto& g = a.regions[0].geometry;
  EXPECT_NEAR(g.p[5].y, 200, 2);
  EXPECT_NEAR(g.p[6].y, 200, 2);
  EXPECT_NEAR(g.p[5].x, 280, 3);
  EXPECT_NEAR(g.p[6].x, 320, 3);
  EXPECT_LT(g.p[1].y, 190);  // left of travel +x is up
  EXPECT_GT(g.p[2].y, 210);
  // At the start: the upstream edge is the stroke's first rib (its tip is the exemplar's,
  // so the paint, and Q, may begin a few px after the first sample: 0.15 width).
  const InteractionReport s = regionsWith([](cv::Mat& m) { cv::rectangle(m, cv::Rect(0, 0, 150, 400), 255, cv::FILLED); });
  ASSERT_EQ(s.regions.size(), 1u);
  EXPECT_NEAR(s.regions[0].geometry.p[5].x, query().shape.samples.front().x.x, 6);
}

TEST(OverlapRegions, ARegionIsCutAtItsCusp) {
  // Two bands joined by a thin bridge along the spine: one component, two regions.
  const InteractionReport r = regionsWith([](cv::Mat& m) {
    cv::rectangle(m, cv::Rect(230, 0, 40, 400), 255, cv::FILLED);
    cv::rectangle(m, cv::Rect(330, 0, 40, 400), 255, cv::FILLED);
    cv::rectangle(m, cv::Rect(270, 197, 60, 6), 255, cv::FILLED);
  });
  ASSERT_GE(r.regions.size(), 2u);
  int big = 0;
  for (const auto& reg : r.regions) big += reg.area > 1000 ? 1 : 0;
  EXPECT_EQ(big, 2);
  for (std::size_t i = 1; i < r.regions.size(); ++i) EXPECT_LE(r.regions[i - 1].u_first, r.regions[i].u_first);
}

TEST(OverlapRegions, SmallRegionsAreDiscardedWithTheReason) {
  const InteractionReport r = regionsWith([](cv::Mat& m) { cv::circle(m, {300, 200}, 4, 255, cv::FILLED); });
  EXPECT_TRUE(r.regions.empty());
  ASSERT_EQ(r.discarded.size(), 1u);
  EXPECT_NE(r.discarded[0].find("px threshold"), std::string::npos) << r.discarded[0];
}

TEST(OverlapRegions, TrailingRegionFollowsTheRatioInsideTheStroke) {
  auto band = [](cv::Mat& m) { cv::rectangle(m, cv::Rect(200, 0, 40, 400), 255, cv::FILLED); };
  const InteractionReport one = regionsWith(band, 1.0), three = regionsWith(band, 3.0);
  ASSERT_EQ(one.regions.size(), 1u);
  ASSERT_EQ(three.regions.size(), 1u);
  const auto& r = three.regions[0];
  EXPECT_EQ(cv::countNonZero(r.trailing & ~query().Q), 0) << "Ψ must lie inside the query stroke";
  EXPECT_GT(cv::countNonZero(r.trailing), cv::countNonZero(one.regions[0].trailing) * 2);
  EXPECT_NEAR(r.geometry.trailing_length / r.geometry.overlap_length, 3.0, 0.9);
  EXPECT_GT(r.geometry.p[7].x, r.geometry.p[6].x + 60);
  // At the end there is nothing to trail into.
  const InteractionReport end = regionsWith([](cv::Mat& m) { cv::rectangle(m, cv::Rect(450, 0, 150, 400), 255, cv::FILLED); }, 3.0);
  ASSERT_EQ(end.regions.size(), 1u);
  EXPECT_EQ(cv::countNonZero(end.regions[0].trailing), 0);
  EXPECT_TRUE(end.regions[0].geometry.polylines[6].empty());
}

TEST(Smearing, OnAnEmptyCanvasEqualsPaintingWithoutIt) {
  TiledCanvas a(kCanvas, kPaper), b(kCanvas, kPaper);
  paintStroke(a, query());
  const InteractionReport r = paintSmearing(b, query(), interactions());
  EXPECT_TRUE(r.regions.empty());
  EXPECT_EQ(cv::norm(a.toBgr(), b.toBgr(), cv::NORM_INF), 0.0);
}

TEST(Smearing, BlueGoesOnlyIntoTheRedStrokesInteractionRegionAndFades) {
  TiledCanvas base(kCanvas, kPaper);
  paintStroke(base, strokeAlong({260, 20}, {260, 380}, 40, {30, 60, 200}, kCanvas, 7));
  TiledCanvas plain(base), smeared(base);
  paintStroke(plain, query());
  const InteractionReport r = paintSmearing(smeared, query(), interactions());
  ASSERT_EQ(r.regions.size(), 1u);
  const InteractionRegion& reg = r.regions[0];
  EXPECT_EQ(reg.kind, OverlapCase::Across);
  EXPECT_FALSE(reg.exemplar.empty());
  // Blueness: how much more negative b* got than without smearing.
  const cv::Mat lp = labOf(plain), ls = labOf(smeared);
  cv::Mat pi = cv::Mat::zeros(kCanvas, CV_8UC1);
  pi(query().rect).setTo(255, reg.omega | reg.trailing);
  cv::dilate(pi, pi, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  int outside = 0;
  std::vector<double> along(6, 0.0);
  std::vector<int> n(6, 0);
  const float x_end = reg.geometry.p[7].x, x_start = reg.geometry.p[6].x;
  for (int y = 0; y < kCanvas.height; ++y)
    for (int x = 0; x < kCanvas.width; ++x) {
      const float db = lp.at<cv::Vec3f>(y, x)[2] - ls.at<cv::Vec3f>(y, x)[2];
      if (db > 1.0f && !pi.at<uchar>(y, x)) ++outside;
      if (pi.at<uchar>(y, x) && x > x_start && x < x_end && std::abs(y - 200) < 12) {
        const int k = std::clamp(int(6 * (x - x_start) / (x_end - x_start)), 0, 5);
        along[k] += db;
        ++n[k];
      }
    }
  EXPECT_EQ(outside, 0) << "smearing put blue outside Π";
  for (int k = 0; k < 6; ++k) along[k] /= std::max(1, n[k]);
  EXPECT_GT(along[0], 5.0) << "blue carried into the start of Ψ";
  EXPECT_GT(along[0], along[5] + 3.0) << "and fading along it";
  // Streaks run along the red stroke: along x (u) the blueness changes less than across (v).
  double dx = 0, dy = 0;
  for (int y = 185; y < 215; ++y)
    for (int x = int(x_start) + 2; x < int(x_start) + 40; ++x) {
      auto blue = [&](int yy, int xx) { return lp.at<cv::Vec3f>(yy, xx)[2] - ls.at<cv::Vec3f>(yy, xx)[2]; };
      dx += std::abs(blue(y, x + 1) - blue(y, x));
      dy += std::abs(blue(y + 1, x) - blue(y, x));
    }
  EXPECT_LT(dx, dy) << "smear streaks should run along the stroke";
}

// Issue 11: a wet stroke laid along a wet one leaves no light line where they overlap: no
// column painted by both is lighter than the lightest tenth of either stroke's own columns
// (1 L* tolerance), for overlaps of a tenth to a third of the width.
TEST(Smearing, AdjacentWetStrokesLeaveNoLightLineAlongTheirOverlap) {
  const cv::Size size(400, 400);
  const float w = 40;
  for (float overlap : {0.1f, 0.2f, 0.35f}) {
    const float xa = 150, xb = xa + (1 - overlap) * w;
    const SynthesizedStroke A = strokeAlong({xa, 40}, {xa, 360}, w, {40, 60, 200}, size, 1);
    const SynthesizedStroke B = strokeAlong({xb, 40}, {xb, 360}, w, {50, 70, 190}, size, 2);
    TiledCanvas wet(size, kPaper), a_only(size, kPaper), b_only(size, kPaper);
    paintStroke(wet, A);
    paintStroke(a_only, A);
    paintStroke(b_only, B);
    ASSERT_FALSE(paintSmearing(wet, B, interactions()).regions.empty());
    auto column = [](const TiledCanvas& c, int x) {
      cv::Mat lab, cov;
      c.read(cv::Rect(x, 100, 1, 200), lab, cov);
      return cv::mean(lab)[0];
    };
    auto light = [&](const TiledCanvas& c, float centre) {
      std::vector<double> v;
      for (int x = int(centre - 0.35f * w); x <= int(centre + 0.35f * w); ++x) v.push_back(column(c, x));
      std::sort(v.begin(), v.end());
      return v[std::size_t(0.9 * double(v.size() - 1))];
    };
    const double bound = std::max(light(a_only, xa), light(b_only, xb)), paper = column(a_only, 5);
    double worst = -1e9;
    int both = 0;
    for (int x = int(xa - w); x <= int(xb + w); ++x) {
      if (column(a_only, x) > paper - 1 || column(b_only, x) > paper - 1) continue;
      ++both;
      worst = std::max(worst, column(wet, x) - bound);
    }
    std::printf("synthetic overlap %.2f: %d columns in both, lightest %.2f L* from the bound %.1f\n", overlap, both,
                worst, bound);
    EXPECT_GT(both, 2) << overlap;
    EXPECT_LE(worst, 1.0) << "overlap " << overlap;
  }
}

TEST(Smudging, ChangesNothingOutsideItsFootprintAndDragsPaintAlong) {
  TiledCanvas canvas(kCanvas, kPaper);
  paintStroke(canvas, strokeAlong({260, 20}, {260, 380}, 40, {40, 40, 40}, kCanvas, 3));
  const cv::Mat before = labOf(canvas);
  const SynthesizedStroke f = fingerAlong({150, 200}, {450, 200}, 30.f, kCanvas);
  const InteractionReport r = smudge(canvas, f, interactions());
  ASSERT_EQ(r.regions.size(), 1u);
  const cv::Mat after = labOf(canvas);
  cv::Mat fp = cv::Mat::zeros(kCanvas, CV_8UC1);
  f.Q.copyTo(fp(f.rect));
  cv::Mat diff;
  cv::absdiff(before, after, diff);
  std::vector<cv::Mat> ch;
  cv::split(diff, ch);
  const cv::Mat changed = (ch[0] + ch[1] + ch[2]) > 0;
  EXPECT_EQ(cv::countNonZero(changed & ~fp), 0);
  // Paper just past the dark band got darker (paint dragged along +x).
  double drag = 0;
  for (int x = 290; x < 320; ++x) drag += before.at<cv::Vec3f>(200, x)[0] - after.at<cv::Vec3f>(200, x)[0];
  EXPECT_GT(drag / 30, 3.0);
  // Upstream of the band nothing was picked up yet.
  EXPECT_EQ(cv::countNonZero(changed(cv::Rect(150, 185, 80, 30))), 0);
}

TEST(Smudging, WithoutSmudgeExemplarsIsAnError) {
  TiledCanvas canvas(kCanvas, kPaper);
  const SynthesizedStroke f = fingerAlong({150, 200}, {450, 200}, std::nullopt, kCanvas);
  EXPECT_THROW(smudge(canvas, f, InteractionIndex::empty("synthetic")), IndexError);
}

TEST(Smudging, APhotographCountsAsPaint) {
  cv::Mat photo(kCanvas, CV_8UC3);
  for (int y = 0; y < photo.rows; ++y)
    for (int x = 0; x < photo.cols; ++x) photo.at<cv::Vec3b>(y, x) = x < 300 ? cv::Vec3b(200, 60, 20) : cv::Vec3b(40, 200, 230);
  TiledCanvas canvas(kCanvas, photo);
  const SynthesizedStroke f = fingerAlong({200, 200}, {450, 200}, 30.f, kCanvas);
  const InteractionReport r = smudge(canvas, f, interactions());
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_EQ(r.regions[0].kind, OverlapCase::Whole);
  const cv::Mat out = canvas.toBgr();
  // The blue half is dragged over the yellow edge along the smudge; outside it nothing moves.
  EXPECT_GT(cv::norm(out(cv::Rect(300, 195, 30, 10)), photo(cv::Rect(300, 195, 30, 10)), cv::NORM_L1), 1000.0);
  EXPECT_EQ(cv::norm(out(cv::Rect(0, 0, 600, 150)), photo(cv::Rect(0, 0, 600, 150)), cv::NORM_INF), 0.0);
}

TEST(Drying, DryPaintNeitherSmearsNorSmudgesButWetPaintOverItDoes) {
  TiledCanvas base(kCanvas, kPaper);
  paintStroke(base, strokeAlong({260, 20}, {260, 380}, 40, {30, 60, 200}, kCanvas, 7));
  base.dry();
  cv::Mat wet;
  base.readWet(cv::Rect({0, 0}, kCanvas), wet);
  EXPECT_EQ(cv::countNonZero(wet), 0) << "dry() left wet paint";
  // A stroke over dry paint paints over it, exactly as with smearing off.
  TiledCanvas plain(base), smeared(base);
  paintStroke(plain, query());
  const InteractionReport r = paintSmearing(smeared, query(), interactions());
  EXPECT_TRUE(r.regions.empty());
  EXPECT_EQ(cv::norm(plain.toBgr(), smeared.toBgr(), cv::NORM_INF), 0.0);
  // The new stroke is wet where it was laid, and only there.
  smeared.readWet(cv::Rect({0, 0}, kCanvas), wet);
  cv::Mat q = cv::Mat::zeros(kCanvas, CV_8UC1);
  query().Q.copyTo(q(query().rect));
  EXPECT_EQ(cv::countNonZero(wet != q), 0);
  // A finger over the dry stroke moves nothing; over the wet one it does.
  TiledCanvas fingered(smeared);
  const SynthesizedStroke across_dry = fingerAlong({200, 100}, {450, 100}, 30.f, kCanvas);
  EXPECT_TRUE(smudge(fingered, across_dry, interactions()).regions.empty());
  EXPECT_EQ(cv::norm(fingered.toBgr(), smeared.toBgr(), cv::NORM_INF), 0.0);
  const SynthesizedStroke along_wet = fingerAlong({300, 150}, {300, 330}, 30.f, kCanvas);
  EXPECT_FALSE(smudge(fingered, along_wet, interactions()).regions.empty());
  EXPECT_GT(cv::norm(fingered.toBgr(), smeared.toBgr(), cv::NORM_L1), 1000.0);
}

TEST(Drying, ADriedPhotographNoLongerSmudges) {
  cv::Mat photo(kCanvas, CV_8UC3, cv::Scalar(200, 60, 20));
  photo(cv::Rect(300, 0, 300, 400)).setTo(cv::Scalar(40, 200, 230));
  TiledCanvas canvas(kCanvas, photo);
  TiledCanvas copy(canvas);  // the copy keeps the photo wet
  canvas.dry();
  const SynthesizedStroke f = fingerAlong({200, 200}, {450, 200}, 30.f, kCanvas);
  EXPECT_TRUE(smudge(canvas, f, interactions()).regions.empty());
  EXPECT_EQ(cv::norm(canvas.toBgr(), photo, cv::NORM_INF), 0.0);
  EXPECT_EQ(smudge(copy, f, interactions()).regions.size(), 1u);
}

TEST(Composite, GlazeOverPaperIsCoverAndOverPaintFiltersIt) {
  const SynthesizedStroke yellow = strokeAlong({260, 20}, {260, 380}, 60, {230, 200, 40}, kCanvas, 5);
  const SynthesizedStroke& blue = query();  // horizontal, red-brown here: any colour filters
  // Over bare paper the two modes lay the same colour.
  TiledCanvas cover(kCanvas, kPaper), glaze(kCanvas, kPaper);
  paintStroke(cover, blue, Composite::Cover);
  paintStroke(glaze, blue, Composite::Glaze);
  EXPECT_LE(cv::norm(cover.toBgr(), glaze.toBgr(), cv::NORM_INF), 1.0);
  // Over paint: under x the stroke's transmittance (its colour over paper / paper), linear RGB.
  TiledCanvas c2(kCanvas, kPaper), g2(kCanvas, kPaper), alone(kCanvas, kPaper);
  paintStroke(c2, yellow);
  paintStroke(g2, yellow);
  paintStroke(alone, blue);
  const cv::Mat under = labOf(g2);
  paintStroke(c2, blue, Composite::Cover);
  paintStroke(g2, blue, Composite::Glaze);
  const cv::Mat lc = labOf(c2), lg = labOf(g2), la = labOf(alone);
  auto lin = [](const cv::Vec3f& lab) {
    cv::Mat m(1, 1, CV_32FC3, cv::Scalar(lab[0], lab[1], lab[2])), out;
    cv::cvtColor(m, out, cv::COLOR_Lab2LBGR);
    return out.at<cv::Vec3f>(0, 0);
  };
  const cv::Vec3f paper = lin(labOf(alone).at<cv::Vec3f>(5, 5));
  int checked = 0, darker = 0;
  for (int y = 190; y <= 210; y += 2)
    for (int x = 240; x <= 280; x += 2) {
      const cv::Vec3f u = lin(under.at<cv::Vec3f>(y, x)), o = lin(la.at<cv::Vec3f>(y, x)), g = lin(lg.at<cv::Vec3f>(y, x));
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(g[k], u[k] * std::min(1.f, o[k] / paper[k]), 2e-3) << x << "," << y;
      ++checked;
      // Two filters pass less light than either: darker than the paint under and the stroke alone.
      if (lg.at<cv::Vec3f>(y, x)[0] < std::min(under.at<cv::Vec3f>(y, x)[0], la.at<cv::Vec3f>(y, x)[0]) - 1.f) ++darker;
    }
  EXPECT_GT(darker, checked * 9 / 10);
  // Cover keeps little of the yellow where the stroke is dense; the glaze keeps its hue in it.
  EXPECT_GT(lg.at<cv::Vec3f>(200, 260)[2], lc.at<cv::Vec3f>(200, 260)[2] - 1.f);
}

// --- Property test over many random crossings ---------------------------------------------

TEST(InteractionProperty, RandomCrossingsVectorizeOrAreDiscardedWithoutHolesOrNaN) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const cv::Size size(520, 520);
  std::map<std::string, int> cases;
  int regions = 0, discarded = 0;
  const char* kinds[] = {"middle", "start", "end", "inside", "whole"};
  for (int it = 0; it < 120; ++it) {
    const std::string kind = kinds[it % 5];
    const float angle = U(rng) * float(CV_PI);  // 0..180 degrees between the strokes
    const float wq = 16 + 24 * U(rng);
    const float ratio = kind == "whole" ? 5.f : kind == "inside" ? 0.2f + 0.3f * U(rng) : 0.2f + 4.8f * U(rng);
    const float len = kind == "whole" ? 60.f : 160.f + 140.f * U(rng);
    const cv::Point2f c(260, 260);
    const float qa = U(rng) * 2 * float(CV_PI);
    const cv::Point2f d(std::cos(qa), std::sin(qa));
    const cv::Point2f qs = c - d * (len / 2), qe = c + d * (len / 2);
    cv::Point2f at = kind == "start" ? qs : kind == "end" ? qe : c;
    const cv::Point2f bd(std::cos(qa + angle), std::sin(qa + angle));
    float blen = kind == "inside" ? 0.6f * wq : 400.f;
    const float wb = wq * ratio;
    const std::string what = "case " + std::to_string(it) + " (" + kind + ", angle " +
                             std::to_string(int(angle * 180 / CV_PI)) + ", ratio " + std::to_string(ratio) + ")";
    TiledCanvas canvas(size, kPaper);
    try {
      paintStroke(canvas, strokeAlong(at - bd * (blen / 2), at + bd * (blen / 2), wb, {30, 60, 200}, size, it));
    } catch (const GeometryError&) {
      continue;  // a background too short to paint: nothing to cross
    }
    const SynthesizedStroke q = strokeAlong(qs, qe, wq, {200, 40, 30}, size, 1000 + it);
    cv::Mat lab, cov;
    canvas.read(q.rect, lab, cov);
    const cv::Mat dist_ribbon = test::distanceToRibbon(q);
    const InteractionReport rep = findOverlapRegions(q, cov, {}, 3.0 * U(rng));
    for (const InteractionRegion& r : rep.regions) {
      const std::string why = checkRegion(r, q, dist_ribbon);
      EXPECT_EQ(why, "") << what;
      ++cases[toString(r.kind)];
    }
    regions += static_cast<int>(rep.regions.size());
    discarded += static_cast<int>(rep.discarded.size());
    for (const std::string& reason : rep.discarded) EXPECT_FALSE(reason.empty()) << what;

    // Painting with smearing: finite, no hole in Q, nothing outside Q touched.
    TiledCanvas before(canvas);
    paintSmearing(canvas, q, interactions());
    cv::Mat l0, c0, l1, c1;
    canvas.read(cv::Rect({0, 0}, size), l1, c1);
    before.read(cv::Rect({0, 0}, size), l0, c0);
    ASSERT_TRUE(cv::checkRange(l1)) << what << ": NaN or infinity on the canvas";
    cv::Mat qmask = cv::Mat::zeros(size, CV_8UC1);
    q.Q.copyTo(qmask(q.rect));
    EXPECT_EQ(cv::countNonZero(qmask & ~c1), 0) << what << ": hole in the painted stroke";
    cv::Mat diff;
    cv::absdiff(l0, l1, diff);
    std::vector<cv::Mat> ch;
    cv::split(diff, ch);
    EXPECT_EQ(cv::countNonZero(((ch[0] + ch[1] + ch[2]) > 0) & ~qmask), 0) << what << ": changed pixels outside Q";
  }
  std::string tally;
  for (const auto& [k, n] : cases) tally += k + " " + std::to_string(n) + "  ";
  std::printf("random crossings: %d regions (%s), %d discarded\n", regions, tally.c_str(), discarded);
  EXPECT_GT(regions, 80);
  for (const char* k : {"across", "start", "end", "whole"}) EXPECT_GT(cases[k], 0) << k;
  EXPECT_GT(cases["inside"] + cases["side"], 0);
}

}  // namespace

TEST(InteractionIndexWithout, DropsOnePairAndKeepsTheRest) {
  const InteractionIndex ix = test::syntheticInteractions();
  ASSERT_EQ(ix.pairs().size(), 3u);
  EXPECT_EQ(ix.smearCount(), 2);
  const InteractionIndex rest = ix.without("synthetic-smear-wide");
  EXPECT_EQ(rest.smearCount(), 1);
  EXPECT_EQ(rest.smudgeCount(), 1);
  ASSERT_EQ(rest.pairs().size(), 2u);
  for (const auto& p : rest.pairs()) EXPECT_NE(p.name, "synthetic-smear-wide");
  EXPECT_EQ(ix.pairs().size(), 3u) << "the original index is unchanged";
  EXPECT_THROW(ix.without("no-such-pair"), IndexError);
}
