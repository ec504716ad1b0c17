// Smearing and smudging with the extracted sample media (fixture sample_extracted): the
// invariants of issue 5 on real exemplars.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"
#include "region_checks.hpp"

namespace {

using namespace realbrush;
using namespace realbrush::runtime;
using test::checkRegion;
using test::labOf;

std::filesystem::path libraryFile() {
  const char* dir = std::getenv("REALBRUSH_SAMPLES_DIR");
  return std::filesystem::path(dir ? dir : REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
}

LibraryIndex& library() {
  static LibraryIndex lib(libraryFile());
  return lib;
}

const cv::Size kCanvas(700, 500);
const Rgb8 kPaper{245, 240, 230};

Polyline line(cv::Point2f a, cv::Point2f b) {
  Polyline p;
  const int n = std::max(2, static_cast<int>(cv::norm(b - a) / 2));
  for (int i = 0; i <= n; ++i) p.push_back(a + (b - a) * (float(i) / n));
  return p;
}

SynthesizedStroke paint(const std::string& medium, cv::Point2f a, cv::Point2f b, float width, Rgb8 colour,
                        std::uint64_t seed, cv::Size canvas = kCanvas) {
  StrokeQuery q;
  q.points = line(a, b);
  q.width = width;
  q.seed = seed;
  return synthesizeStroke(library().medium(medium), q, colour, {}, cv::Rect({0, 0}, canvas));
}

cv::Mat changedMask(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  std::vector<cv::Mat> ch;
  cv::split(d, ch);
  return (ch[0] + ch[1] + ch[2]) > 0;
}

cv::Mat onCanvas(const cv::Mat& m, cv::Rect rect, cv::Size size) {
  cv::Mat out = cv::Mat::zeros(size, CV_8UC1);
  m.copyTo(out(rect));
  return out;
}

TEST(SampleInteractions, EveryPairExemplarLoads) {
  for (const char* medium : {"oil", "watercolor", "charcoal"}) {
    const InteractionIndex& ix = library().interactions(medium);
    for (const std::string& s : ix.skipped()) ADD_FAILURE() << medium << ": " << s;
    EXPECT_EQ(ix.smudgeCount(), 10) << medium;
    EXPECT_EQ(ix.smearCount(), std::string(medium) == "charcoal" ? 0 : 10) << medium;
  }
}

TEST(SampleInteractions, SmearingRedOverBlueOilStaysInPiStreaksAlongAndFades) {
  for (float angle_deg : {90.f, 45.f}) {
    const float a = angle_deg * float(CV_PI) / 180.f;
    const cv::Point2f c(330, 250), d(std::cos(a), std::sin(a));
    TiledCanvas base(kCanvas, kPaper);
    paintStroke(base, paint("oil", c - d * 200.f, c + d * 200.f, 50, {30, 60, 200}, 11));
    // Red travels +x; the blue stroke crosses it at angle_deg.
    const SynthesizedStroke red = paint("oil", {80, 250}, {620, 250}, 44, {200, 40, 30}, 12);
    TiledCanvas plain(base), smeared(base);
    paintStroke(plain, red);
    const InteractionReport r = paintSmearing(smeared, red, library().interactions("oil"));
    ASSERT_EQ(r.regions.size(), 1u) << angle_deg;
    const InteractionRegion& reg = r.regions[0];
    EXPECT_EQ(reg.kind, OverlapCase::Across);
    const cv::Mat lp = labOf(plain), ls = labOf(smeared);
    cv::Mat pi = onCanvas(reg.omega | reg.trailing, red.rect, kCanvas);
    cv::dilate(pi, pi, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
    const cv::Mat changed = changedMask(lp, ls);
    EXPECT_EQ(cv::countNonZero(changed & ~pi), 0) << angle_deg << ": smearing changed pixels outside Π";
    // Blueness gained (b* lower than without smearing) along Ψ, near the spine.
    const float x0 = reg.geometry.p[6].x, x1 = reg.geometry.p[7].x;
    ASSERT_GT(x1, x0 + 40) << angle_deg << ": no trailing region";
    std::vector<double> along(4, 0.0);
    std::vector<int> n(4, 0);
    double dx = 0, dy = 0;
    auto blue = [&](int y, int x) { return double(lp.at<cv::Vec3f>(y, x)[2] - ls.at<cv::Vec3f>(y, x)[2]); };
    for (int y = 240; y <= 260; ++y)
      for (int x = int(x0) + 1; x < int(x1) - 1; ++x) {
        if (!pi.at<uchar>(y, x)) continue;
        const int k = std::clamp(int(4 * (x - x0) / (x1 - x0)), 0, 3);
        along[k] += blue(y, x);
        ++n[k];
        dx += std::abs(blue(y, x + 1) - blue(y, x));
        dy += std::abs(blue(y + 1, x) - blue(y, x));
      }
    for (int k = 0; k < 4; ++k) along[k] /= std::max(1, n[k]);
    std::printf("angle %.0f: exemplar %s, blue gained along Psi %.1f %.1f %.1f %.1f, |d/du| %.0f |d/dv| %.0f\n",
                angle_deg, reg.exemplar.c_str(), along[0], along[1], along[2], along[3], dx, dy);
    EXPECT_GT(along[0], 3.0) << angle_deg << ": blue carried into Ψ";
    EXPECT_GT(along[0], along[3]) << angle_deg << ": and decaying along it";
    EXPECT_LT(dx, dy) << angle_deg << ": streaks run along the red stroke";
  }
}

/// An oil stroke of a script, numbered `index`.
ScriptStroke oilStroke(int index, Rgb8 colour, cv::Point2f a, cv::Point2f b) {
  ScriptStroke s;
  s.index = index;
  s.medium = "oil";
  s.color = colour;
  s.points = line(a, b);
  return s;
}

Script scriptOf(std::vector<ScriptStroke> strokes) {
  Script script;
  script.width = kCanvas.width;
  script.height = kCanvas.height;
  script.strokes = std::move(strokes);
  return script;
}

TEST(SampleInteractions, AnEmptyCanvasPaintsTheSameWithAndWithoutSmearing) {
  const Script script = scriptOf({oilStroke(0, {200, 40, 30}, {80, 250}, {620, 260})});
  TiledCanvas a(kCanvas, script.paper), b(kCanvas, script.paper);
  PaintOptions off;
  off.smear = false;
  paintScript(script, library(), a, {}, off);
  const PaintReport rb = paintScript(script, library(), b, {}, PaintOptions{});
  EXPECT_TRUE(rb.strokes[0].interactions.regions.empty());
  EXPECT_EQ(cv::norm(a.toBgr(), b.toBgr(), cv::NORM_INF), 0.0);
}

TEST(SampleInteractions, ADryEntryInAScriptStopsTheNextStrokeSmearing) {
  const ScriptStroke blue = oilStroke(0, {40, 60, 200}, {350, 60}, {360, 440});
  const ScriptStroke red = oilStroke(2, {200, 40, 30}, {80, 250}, {620, 260});
  ScriptStroke dry;
  dry.index = 1;
  dry.tool = "dry";
  Script script = scriptOf({blue, red});
  TiledCanvas wet(kCanvas, script.paper);
  const PaintReport rw = paintScript(script, library(), wet);
  ASSERT_EQ(rw.strokes.size(), 2u);
  EXPECT_FALSE(rw.strokes[1].interactions.regions.empty()) << "red over wet blue should smear";
  script.strokes = {blue, dry, red};
  TiledCanvas dried(kCanvas, script.paper), unsmeared(kCanvas, script.paper);
  const PaintReport rd = paintScript(script, library(), dried);
  ASSERT_EQ(rd.strokes.size(), 3u);
  EXPECT_EQ(rd.strokes[1].tool, "dry");
  EXPECT_TRUE(rd.strokes[2].interactions.regions.empty());
  PaintOptions off;
  off.smear = false;
  paintScript(script, library(), unsmeared, {}, off);
  EXPECT_EQ(cv::norm(dried.toBgr(), unsmeared.toBgr(), cv::NORM_INF), 0.0) << "over dry paint = smearing off";
  EXPECT_GT(cv::norm(dried.toBgr(), wet.toBgr(), cv::NORM_L1), 1000.0);
}

TEST(SampleInteractions, WatercolorGlazesOilAndCharcoalCover) {
  // The mixing law extraction judged on each medium's smudge pairs (annotate, footprint.cpp).
  EXPECT_TRUE(library().interactions("watercolor").transparent());
  EXPECT_FALSE(library().interactions("oil").transparent());
  EXPECT_FALSE(library().interactions("charcoal").transparent());
  // A blue watercolor wash across a yellow one, painted by a script: darker where they cross
  // than either alone (two filters), and traced as a glaze; with glazing off it is not.
  const ScriptStroke yellow = oilStroke(0, {235, 200, 60}, {350, 60}, {360, 440});
  ScriptStroke blue = oilStroke(1, {60, 110, 200}, {80, 250}, {620, 260});
  Script script = scriptOf({yellow, blue});
  for (auto& st : script.strokes) {
    st.medium = "watercolor";
    st.smear = false;
  }
  TiledCanvas glazed(kCanvas, script.paper), covered(kCanvas, script.paper), alone(kCanvas, script.paper);
  const PaintReport rg = paintScript(script, library(), glazed);
  EXPECT_EQ(rg.strokes[1].composite, "glaze");
  PaintOptions no_glaze;
  no_glaze.interaction.glaze = false;
  const PaintReport rc = paintScript(script, library(), covered, {}, no_glaze);
  EXPECT_EQ(rc.strokes[1].composite, "cover");
  paintScript(scriptOf({script.strokes[1]}), library(), alone);
  const cv::Mat lg = labOf(glazed), lc = labOf(covered), la = labOf(alone);
  TiledCanvas yellow_only(kCanvas, script.paper);
  paintScript(scriptOf({script.strokes[0]}), library(), yellow_only);
  const cv::Mat ly = labOf(yellow_only);
  double g = 0, c = 0, y = 0, b = 0;
  for (int yy = 245; yy <= 265; ++yy)
    for (int xx = 345; xx <= 365; ++xx) {
      g += lg.at<cv::Vec3f>(yy, xx)[0];
      c += lc.at<cv::Vec3f>(yy, xx)[0];
      y += ly.at<cv::Vec3f>(yy, xx)[0];
      b += la.at<cv::Vec3f>(yy, xx)[0];
    }
  EXPECT_LT(g, std::min(y, b) - 441 * 3.0) << "the glaze is darker than either wash alone";
  EXPECT_LT(g, c - 441 * 2.0) << "and darker than laying the blue over the yellow";
  // Away from the crossing the blue wash is the same either way.
  EXPECT_LE(cv::norm(glazed.toBgr()(cv::Rect(80, 240, 150, 20)), covered.toBgr()(cv::Rect(80, 240, 150, 20)), cv::NORM_INF), 1.0);
}

TEST(SampleInteractions, StrokesAndSmudgesChangeNothingOutsideTheirFootprint) {
  for (const char* medium : {"oil", "watercolor", "charcoal"}) {
    TiledCanvas canvas(kCanvas, kPaper);
    paintStroke(canvas, paint(medium, {150, 100}, {200, 420}, 50, {40, 40, 60}, 1));
    paintStroke(canvas, paint(medium, {450, 80}, {420, 430}, 40, {60, 90, 40}, 2));
    const cv::Mat before = labOf(canvas);
    const SynthesizedStroke s = paint(medium, {60, 260}, {640, 240}, 36, {200, 40, 30}, 3);
    const InteractionReport rp = paintSmearing(canvas, s, library().interactions(medium));
    const cv::Mat after = labOf(canvas);
    EXPECT_EQ(cv::countNonZero(changedMask(before, after) & ~onCanvas(s.Q, s.rect, kCanvas)), 0) << medium;
    if (std::string(medium) != "charcoal") {
      EXPECT_EQ(rp.regions.size(), 2u) << medium;
    }

    StrokeQuery q;
    q.points = line({120, 200}, {520, 330});
    q.width = 30;
    const SynthesizedStroke f = strokeFootprint(library().medium(medium), q, {}, cv::Rect({0, 0}, kCanvas));
    const InteractionReport rs = smudge(canvas, f, library().interactions(medium));
    EXPECT_GE(rs.regions.size(), 2u) << medium;
    const cv::Mat smudged = labOf(canvas);
    const cv::Mat changed = changedMask(after, smudged);
    EXPECT_EQ(cv::countNonZero(changed & ~onCanvas(f.Q, f.rect, kCanvas)), 0) << medium;
    EXPECT_GT(cv::countNonZero(changed), 500) << medium << ": the smudge did nothing";
  }
}

TEST(SampleInteractions, SmudgingAPhotographMovesItsColours) {
  cv::Mat photo(kCanvas, CV_8UC3);
  for (int y = 0; y < photo.rows; ++y)
    for (int x = 0; x < photo.cols; ++x)
      photo.at<cv::Vec3b>(y, x) = (x / 60 + y / 60) % 2 ? cv::Vec3b(30, 40, 160) : cv::Vec3b(220, 230, 240);
  TiledCanvas canvas(kCanvas, photo);
  StrokeQuery q;
  q.points = line({100, 100}, {500, 380});
  q.width = 34;
  const SynthesizedStroke f = strokeFootprint(library().medium("charcoal"), q, {}, cv::Rect({0, 0}, kCanvas));
  const InteractionReport r = smudge(canvas, f, library().interactions("charcoal"));
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_EQ(r.regions[0].kind, OverlapCase::Whole);
  const cv::Mat out = canvas.toBgr();
  const cv::Mat fp = onCanvas(f.Q, f.rect, kCanvas);
  cv::Mat diff;
  cv::absdiff(out, photo, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero((diff > 0) & ~fp), 0);
  EXPECT_GT(cv::countNonZero((diff > 20) & fp), cv::countNonZero(fp) / 20) << "the photo's squares were not smudged";
}

/// Mean lightness of each canvas column x0..x1 over rows y0..y1.
std::vector<double> columnLightness(const TiledCanvas& c, int x0, int x1, int y0, int y1) {
  cv::Mat lab, cov;
  c.read(cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1), lab, cov);
  std::vector<double> out(static_cast<std::size_t>(x1 - x0 + 1), 0.0);
  for (int x = 0; x < lab.cols; ++x) {
    for (int y = 0; y < lab.rows; ++y) out[x] += lab.at<cv::Vec3f>(y, x)[0];
    out[x] /= lab.rows;
  }
  return out;
}

/// The lightness that only the lightest 10% of a stroke's own columns reach (its interior:
/// the middle 70% of its width).
double lightColumns(const std::vector<double>& col, int x0, float centre, float width) {
  std::vector<double> v;
  for (int x = static_cast<int>(centre - 0.35f * width); x <= static_cast<int>(centre + 0.35f * width); ++x)
    v.push_back(col[std::size_t(x - x0)]);
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(0.9 * double(v.size() - 1))];
}

// Issue 11: two wet strokes side by side left a 2 px light line along their overlap (the
// smear un-composited the first stroke's faint edge as paint mixed with paper). Stroke B is
// laid over the right edge of wet stroke A; every column where both are painted must be no
// lighter than the lightest tenth of either stroke's own columns, nor than the same two
// strokes laid without smearing (1 L* tolerance; the line was 6-13 L* above both).
TEST(SampleInteractions, AdjacentWetStrokesLeaveNoLightLineAlongTheirOverlap) {
  const cv::Size size(600, 600);
  for (const char* medium : {"oil", "watercolor"}) {
    const MediumIndex& m = library().medium(medium);
    const float w = m.typicalWidth();
    for (float overlap : {0.1f, 0.2f, 0.35f}) {
      const float xa = 250, xb = xa + (1 - overlap) * w;
      const SynthesizedStroke A = paint(medium, {xa, 60}, {xa, 540}, w, {200, 60, 40}, 1, size);
      const SynthesizedStroke B = paint(medium, {xb, 60}, {xb, 540}, w, {190, 70, 50}, 2, size);
      TiledCanvas wet(size, kPaper), off(size, kPaper), a_only(size, kPaper), b_only(size, kPaper);
      paintStroke(wet, A);
      paintStroke(off, A);
      paintStroke(off, B);
      paintStroke(a_only, A);
      paintStroke(b_only, B);
      const InteractionReport r = paintSmearing(wet, B, library().interactions(medium));
      ASSERT_FALSE(r.regions.empty()) << medium << ": B should smear into wet A";
      const int x0 = static_cast<int>(xa - w), x1 = static_cast<int>(xb + w);
      const auto cw = columnLightness(wet, x0, x1, 150, 450), ca = columnLightness(a_only, x0, x1, 150, 450),
                 cb = columnLightness(b_only, x0, x1, 150, 450), co = columnLightness(off, x0, x1, 150, 450);
      const double paper = columnLightness(a_only, 5, 5, 150, 450)[0];
      const double bound = std::max(lightColumns(ca, x0, xa, w), lightColumns(cb, x0, xb, w));
      double worst = -1e9, worst_off = -1e9;
      int worst_x = 0, both = 0;
      for (int x = x0; x <= x1; ++x) {
        const std::size_t i = std::size_t(x - x0);
        if (ca[i] > paper - 1 || cb[i] > paper - 1) continue;  // not painted by both
        ++both;
        // Against the bound, or against the same strokes without smearing where those are
        // already lighter (a seam of synthesis, not of the smear).
        const double over = cw[i] - std::max(bound, co[i]);
        if (over > worst) worst = over, worst_x = x;
        worst_off = std::max(worst_off, co[i] - bound);
      }
      std::printf("%s overlap %.2f: %d columns in both, lightest %.2f L* over the bound %.1f (x %d); without "
                  "smearing %.2f\n", medium, overlap, both, worst, bound, worst_x, worst_off);
      EXPECT_GT(both, 3) << medium << " " << overlap;
      EXPECT_LE(worst, 1.0) << medium << " overlap " << overlap << ": light line at x " << worst_x;
    }
  }
}

/// A zig-zag from `origin`: legs `leg` px long across, `step` px apart, a point every 2 px.
Polyline zigZag(cv::Point2f origin, float leg, float step, int points) {
  Polyline p{origin};
  cv::Point2f a = origin;
  for (int k = 0; static_cast<int>(p.size()) < points; ++k) {
    const cv::Point2f b(k % 2 ? origin.x : origin.x + leg, a.y + step);
    const int n = static_cast<int>(std::ceil(cv::norm(b - a) / 2));
    for (int i = 1; i <= n && static_cast<int>(p.size()) < points; ++i) p.push_back(a + (b - a) * (float(i) / n));
    a = b;
  }
  return p;
}

// Issue 11, scribbles: a 600-point zig-zag whose legs overlap (the stroke lies over itself
// all along) painted over a wet wash smears as a straight stroke of the same length does
// over the same wash: one region (its turns and its passes over itself do not cut the
// overlap and restart the smear at every corner: the teeth), no more of it left unsmeared,
// an outline as smooth, and no redder (it does not pick up its own colour).
TEST(SampleInteractions, AZigZagOverWetPaintSmearsLikeAStraightStroke) {
  const cv::Size size(1400, 900);
  const MediumIndex& m = library().medium("oil");
  const InteractionIndex& ix = library().interactions("oil");
  TiledCanvas wash(size, kPaper);
  for (int i = 0; i < 34; ++i) {
    StrokeQuery q;
    q.points = line({20.f, 20.f + 26.f * i}, {1380.f, 28.f + 26.f * i});
    q.seed = 100 + i;
    paintStroke(wash, synthesizeStroke(m, q, {30, 60, 150}, {}, cv::Rect({0, 0}, size)));
  }
  const Polyline zig = zigZag({200, 120}, 300, 30, 600);
  double len = 0;
  for (std::size_t i = 1; i < zig.size(); ++i) len += cv::norm(zig[i] - zig[i - 1]);
  ASSERT_LT(len, 1300);
  constexpr int kBins = 10;
  struct Result {
    std::size_t regions;
    double unsmeared;
    std::vector<double> redness;  // mean a* by tenth of the stroke's length (u)
    double roughness;             // px off the smoothed visible outline per px of it
  };
  auto paintOver = [&](const Polyline& path) {
    StrokeQuery q;
    q.points = path;
    q.seed = 5;
    const SynthesizedStroke s = synthesizeStroke(m, q, {200, 40, 30}, {}, cv::Rect({0, 0}, size));
    TiledCanvas smeared(wash), plain(wash);
    const InteractionReport r = paintSmearing(smeared, s, ix);
    paintStroke(plain, s);
    cv::Mat ls, lp, cov;
    smeared.read(s.rect, ls, cov);
    plain.read(s.rect, lp, cov);
    int n = 0, same = 0;
    std::vector<double> red(kBins, 0.0), count(kBins, 0.0);
    for (int y = 0; y < s.Q.rows; ++y)
      for (int x = 0; x < s.Q.cols; ++x) {
        const float u = s.uv.at<cv::Vec2f>(y, x)[0];
        if (!s.Q.at<uchar>(y, x) || s.alpha.at<float>(y, x) < 0.5f || !std::isfinite(u)) continue;
        ++n;
        same += cv::norm(ls.at<cv::Vec3f>(y, x) - lp.at<cv::Vec3f>(y, x)) < 3.0;
        const int b = std::clamp(static_cast<int>(u * kBins), 0, kBins - 1);
        red[b] += ls.at<cv::Vec3f>(y, x)[1];
        ++count[b];
      }
    for (int b = 0; b < kBins; ++b) red[b] /= std::max(1.0, count[b]);
    // Teeth: the outline of what the stroke visibly changed (ΔE > 8 from the wash) against
    // that outline smoothed (Gaussian, σ 3 px): the pixels between them per px of outline.
    cv::Mat l0;
    wash.read(s.rect, l0, cov);
    cv::Mat visible(s.Q.size(), CV_8UC1);
    for (int y = 0; y < s.Q.rows; ++y)
      for (int x = 0; x < s.Q.cols; ++x)
        visible.at<uchar>(y, x) = cv::norm(ls.at<cv::Vec3f>(y, x) - l0.at<cv::Vec3f>(y, x)) > 8.0 ? 255 : 0;
    cv::Mat smooth, teeth;
    cv::GaussianBlur(visible, smooth, {0, 0}, 3.0);
    smooth = smooth > 127;
    cv::bitwise_xor(visible, smooth, teeth);
    std::vector<std::vector<cv::Point>> outline;
    cv::findContours(smooth.clone(), outline, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    double perimeter = 0;
    for (const auto& c : outline) perimeter += double(c.size());
    return Result{r.regions.size(), double(same) / std::max(1, n), red,
                  cv::countNonZero(teeth) / std::max(1.0, perimeter)};
  };
  const Result z = paintOver(zig);
  const cv::Point2f a(60, 450);
  const Result st = paintOver(line(a, a + cv::Point2f(float(len), 0)));
  std::printf("zig-zag %.0f px: %zu regions, %.3f of it unsmeared, outline roughness %.2f px; straight: %zu, %.3f, "
              "%.2f px\nmean a* by tenth (zig-zag / straight):",
              len, z.regions, z.unsmeared, z.roughness, st.regions, st.unsmeared, st.roughness);
  for (int b = 0; b < kBins; ++b) std::printf(" %.1f/%.1f", z.redness[b], st.redness[b]);
  std::printf("\n");
  EXPECT_EQ(z.regions, st.regions);
  EXPECT_LE(z.unsmeared, st.unsmeared + 0.03);
  // (Here 2.3 before the fix as well; with 300 px legs over a denser wash the zig-zag's was
  // 7.0 px against the straight stroke's 3.1, every leg outlined, and 3.2 after.)
  EXPECT_LE(z.roughness, 1.3 * st.roughness);
  // Where the zig-zag lies over its own earlier legs (after its first leg, a quarter of its
  // length) it is no redder than the straight stroke at the same point of its length. (Its
  // first leg is redder, 46 vs 36 a*: the operator's start, seen over a leg's full width
  // where the straight stroke shows it evenly; not paint it laid itself.)
  for (int b = 3; b < kBins; ++b) EXPECT_LE(z.redness[b], st.redness[b] + 5.0) << "tenth " << b;
}

TEST(SampleInteractionProperty, RandomCrossingsOnSampleMedia) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const cv::Size size(560, 560);
  const char* media[] = {"oil", "watercolor", "charcoal"};
  std::map<std::string, int> cases;
  int regions = 0;
  for (int it = 0; it < 45; ++it) {
    const std::string medium = media[it % 3];
    const bool smudging = medium == "charcoal" || it % 4 == 0;
    const float wq = 20 + 30 * U(rng), ratio = 0.2f + 4.8f * U(rng);
    const float qa = U(rng) * 2 * float(CV_PI), angle = U(rng) * float(CV_PI);
    const cv::Point2f c(280, 280), d(std::cos(qa), std::sin(qa)), bd(std::cos(qa + angle), std::sin(qa + angle));
    const float len = 150 + 200 * U(rng);
    const cv::Point2f at = c + d * (len * (U(rng) - 0.5f));
    const std::string what = medium + " case " + std::to_string(it);
    TiledCanvas canvas(size, kPaper);
    paintStroke(canvas, paint(medium, at - bd * 220.f, at + bd * 220.f, wq * ratio, {30, 60, 200}, it, size));
    StrokeQuery q;
    q.points = line(c - d * (len / 2), c + d * (len / 2));
    q.width = wq;
    q.seed = 100 + it;
    const SynthesizedStroke s = smudging ? strokeFootprint(library().medium(medium), q, {}, cv::Rect({0, 0}, size))
                                         : synthesizeStroke(library().medium(medium), q, {200, 40, 30}, {},
                                                            cv::Rect({0, 0}, size));
    TiledCanvas before(canvas);
    const InteractionReport rep = smudging ? smudge(canvas, s, library().interactions(medium))
                                           : paintSmearing(canvas, s, library().interactions(medium));
    const cv::Mat dist_ribbon = test::distanceToRibbon(s);
    for (const InteractionRegion& r : rep.regions) {
      EXPECT_EQ(checkRegion(r, s, dist_ribbon), "") << what;
      EXPECT_FALSE(r.exemplar.empty()) << what;
      ++cases[toString(r.kind)];
    }
    regions += static_cast<int>(rep.regions.size());
    const cv::Mat l1 = labOf(canvas);
    ASSERT_TRUE(cv::checkRange(l1)) << what;
    EXPECT_EQ(cv::countNonZero(changedMask(labOf(before), l1) & ~onCanvas(s.Q, s.rect, size)), 0) << what;
  }
  std::string tally;
  for (const auto& [k, n] : cases) tally += k + " " + std::to_string(n) + "  ";
  std::printf("sample media random crossings: %d regions (%s)\n", regions, tally.c_str());
  EXPECT_GT(regions, 30);
}

}  // namespace
