#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "stroke_shape.hpp"
#include "synthetic_media.hpp"

using namespace realbrush::runtime;
using namespace realbrush::test;

namespace {

const std::vector<SyntheticStroke>& strokes() {
  static const auto s = syntheticSet();
  return s;
}
const MediumIndex& index() {
  static const MediumIndex i = indexOf(strokes());
  return i;
}

double iou(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b);
  const double uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 0.0;
}

// Synthesized stroke's Q placed in a frame of `size`.
cv::Mat placed(const SynthesizedStroke& s, cv::Size size) {
  cv::Mat out = cv::Mat::zeros(size, CV_8UC1);
  const cv::Rect r = s.rect & cv::Rect(0, 0, size.width, size.height);
  s.Q(r - s.rect.tl()).copyTo(out(r));
  return out;
}

StrokeQuery queryOf(const Polyline& p, std::uint64_t seed = 1) {
  StrokeQuery q;
  q.points = p;
  q.seed = seed;
  return q;
}

}  // namespace

TEST(SynthesisIndex, SyntheticExemplarsAreIndexedWithFeatures) {
  const auto ex = index().exemplars();
  ASSERT_EQ(ex.size(), 12u);
  for (const auto& e : ex) {
    EXPECT_GT(e.samples, 30);
    EXPECT_NEAR(e.paper_lightness, 95.f, 1.5f);
    EXPECT_LT(e.ink_lightness, 50.f);
  }
  EXPECT_GT(index().typicalWidth(), 14.f);
  EXPECT_LT(index().typicalWidth(), 30.f);
  // Straight exemplars turn less than tight arcs.
  double line_turn = 0, arc_turn = 0;
  for (const auto& e : ex) {
    if (e.name == "line-a") line_turn = e.turning;
    if (e.name == "arc-left-60") arc_turn = e.turning;
  }
  EXPECT_LT(line_turn, 0.2);
  EXPECT_NEAR(arc_turn, 3.0, 0.6);
}

TEST(Synthesis, StrokeCoversTheQueryShape) {
  const Polyline spine = arc({300, 300}, 150, 0.2f, 1.8f);
  StrokeQuery q = queryOf(spine);
  q.width = 20.f;
  const SynthesizedStroke s = synthesizeStroke(index(), q, Rgb8(200, 30, 30));
  ASSERT_FALSE(s.rect.empty());
  // Expected silhouette: the spine thickened to the width.
  cv::Mat expected = cv::Mat::zeros(700, 700, CV_8UC1);
  std::vector<cv::Point> pts;
  for (const auto& p : spine) pts.emplace_back(cvRound(p.x), cvRound(p.y));
  cv::polylines(expected, pts, false, cv::Scalar(255), 20);
  const double j = iou(placed(s, expected.size()), expected);
  EXPECT_GT(j, 0.7) << j;
  // The output maps are consistent: Q implies positive alpha and finite u,v.
  for (int y = 0; y < s.Q.rows; ++y)
    for (int x = 0; x < s.Q.cols; ++x)
      if (s.Q.at<uchar>(y, x)) {
        ASSERT_GT(s.alpha.at<float>(y, x), 0.f);
        const cv::Vec2f uv = s.uv.at<cv::Vec2f>(y, x);
        ASSERT_TRUE(uv[0] >= 0.f && uv[0] <= 1.f && uv[1] >= -1.f && uv[1] <= 1.f);
      } else {
        ASSERT_EQ(s.alpha.at<float>(y, x), 0.f);
      }
}

TEST(Synthesis, ForegroundColourIsThePapersFormulaAndCompositingReproducesIt) {
  StrokeQuery q = queryOf(line({50, 50}, {300, 80}));
  const Rgb8 colour(40, 90, 200);
  SynthesisParams paper;
  paper.colour_model = SynthesisParams::ColourModel::Paper;
  const SynthesizedStroke s = synthesizeStroke(index(), q, colour, paper);
  const Lab t = srgbToLab(colour);
  TiledCanvas c({400, 200}, Rgb8(255, 255, 255));
  paintStroke(c, s);
  cv::Mat lab, cov;
  const cv::Rect r = s.rect & cv::Rect(0, 0, 400, 200);
  c.read(r, lab, cov);
  int checked = 0;
  const cv::Mat Ls = lightnessOf(s), Cf = foregroundColourOf(s);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      const cv::Point p = cv::Point(x, y) + r.tl() - s.rect.tl();
      if (!s.Q.at<uchar>(p)) continue;
      const float L = Ls.at<float>(p);
      const Lab f = Cf.at<cv::Vec3f>(p);
      const Lab expect = foregroundColor(L, t);
      ASSERT_NEAR(f[1], expect[1], 1e-4);
      // Over white paper the composite is C_f (up to white's L* of 100 vs 99.99...).
      const Lab got = lab.at<cv::Vec3f>(y, x);
      ASSERT_NEAR(got[0], f[0], 0.05);
      ASSERT_NEAR(got[1], f[1], 0.05);
      ASSERT_NEAR(got[2], f[2], 0.05);
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

TEST(Synthesis, UserLightnessModelPaintsALightColourLightWithTheExemplarsTexture) {
  StrokeQuery q = queryOf(line({50, 50}, {300, 80}));
  const Rgb8 yellow(240, 200, 40);
  const SynthesizedStroke user = synthesizeStroke(index(), q, yellow);  // the default model
  SynthesisParams paper;
  paper.colour_model = SynthesisParams::ColourModel::Paper;
  const SynthesizedStroke dark = synthesizeStroke(index(), q, yellow, paper);
  const Lab t = srgbToLab(yellow);
  EXPECT_NEAR(user.ink[0], t[0], 1e-3);
  EXPECT_NEAR(user.ink[1], t[1], 1e-3);
  EXPECT_NEAR(user.ink[2], t[2], 1e-3);
  EXPECT_LT(dark.ink[0], user.ink[0] - 20);  // the paper's model paints yellow as dark ink
  // Same texture: the opacity does not depend on the colour model.
  ASSERT_EQ(user.rect, dark.rect);
  EXPECT_EQ(cv::norm(user.alpha, dark.alpha, cv::NORM_INF), 0.0);
  // Over white paper the composite lies between white and the user's colour, by alpha.
  TiledCanvas c({400, 200}, Rgb8(255, 255, 255));
  paintStroke(c, user);
  cv::Mat lab, cov;
  const cv::Rect r = user.rect & cv::Rect(0, 0, 400, 200);
  c.read(r, lab, cov);
  int checked = 0;
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      const cv::Point p = cv::Point(x, y) + r.tl() - user.rect.tl();
      if (!user.Q.at<uchar>(p)) continue;
      const float a = user.alpha.at<float>(p);
      const Lab got = lab.at<cv::Vec3f>(y, x);
      ASSERT_NEAR(got[0], 100.f + a * (t[0] - 100.f), 0.2);
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

TEST(Synthesis, SameSeedGivesTheSamePixels) {
  const StrokeQuery q = queryOf(sCurve({20, 200}, 400, 40), 77);
  const SynthesizedStroke a = synthesizeStroke(index(), q, Rgb8(0, 0, 0));
  const SynthesizedStroke b = synthesizeStroke(index(), q, Rgb8(0, 0, 0));
  ASSERT_EQ(a.rect, b.rect);
  EXPECT_EQ(cv::norm(a.alpha, b.alpha, cv::NORM_INF), 0.0);
  ASSERT_EQ(a.segments.size(), b.segments.size());
}

TEST(Synthesis, LongCurvyQueryIsBuiltFromSeveralOverlappingPieces) {
  Polyline p = sCurve({20, 300}, 700, 80);
  const SynthesizedStroke s = synthesizeStroke(index(), queryOf(p, 3), Rgb8(0, 0, 0));
  ASSERT_GE(s.segments.size(), 2u);
  // Segments tile the query samples in order, each within its exemplar's samples.
  EXPECT_EQ(s.segments.front().query_first, 0);
  EXPECT_EQ(s.segments.back().query_last, s.query_samples - 1);
  for (std::size_t i = 1; i < s.segments.size(); ++i)
    EXPECT_EQ(s.segments[i].query_first, s.segments[i - 1].query_last + 1);
  for (const auto& seg : s.segments) {
    EXPECT_GE(seg.exemplar_first, 0.f);
    EXPECT_GT(seg.exemplar_last - seg.exemplar_first + 1e-3f, float(seg.query_last - seg.query_first) - 1e-3f);
  }
}

TEST(Synthesis, DifferentQueriesUseDifferentPieces) {
  std::set<std::pair<std::string, int>> pieces;
  std::set<std::string> exemplars;
  for (int i = 0; i < 10; ++i) {
    const Polyline p = i % 2 ? arc({300, 300}, 120.f + 15 * i, 0.1f * i, 0.1f * i + 1.5f)
                             : line({10, 10}, {210.f + 20 * i, 10.f + 8 * i});
    const SynthesizedStroke s = synthesizeStroke(index(), queryOf(p, 100 + i), Rgb8(0, 0, 0));
    for (const auto& seg : s.segments) {
      pieces.insert({seg.exemplar, static_cast<int>(seg.exemplar_first)});
      exemplars.insert(seg.exemplar);
    }
  }
  EXPECT_GE(exemplars.size(), 4u);
  EXPECT_GE(pieces.size(), 8u);
}

TEST(Synthesis, NaiveModeStretchesOneNearlyStraightExemplar) {
  SynthesisParams p;
  p.naive = true;
  std::set<std::string> used;
  for (std::uint64_t seed = 0; seed < 12; ++seed) {
    const SynthesizedStroke s = synthesizeStroke(index(), queryOf(arc({300, 300}, 100, 0.f, 2.f), seed),
                                                 Rgb8(0, 0, 0), p);
    ASSERT_EQ(s.segments.size(), 1u);
    EXPECT_EQ(s.segments[0].query_first, 0);
    EXPECT_EQ(s.segments[0].query_last, s.query_samples - 1);
    EXPECT_FLOAT_EQ(s.segments[0].exemplar_first, 0.f);
    used.insert(s.segments[0].exemplar);
  }
  for (const auto& name : used) EXPECT_EQ(name.find("arc-left-60"), std::string::npos) << name;
  EXPECT_GE(used.size(), 2u);
}

TEST(Synthesis, UnpaintableQueriesAreRefusedWithTheCause) {
  const auto expectCause = [](const StrokeQuery& q, const std::string& cause) {
    try {
      synthesizeStroke(index(), q, Rgb8(0, 0, 0));
      FAIL() << cause;
    } catch (const GeometryError& e) {
      EXPECT_NE(std::string(e.what()).find(cause), std::string::npos) << e.what();
    }
  };
  expectCause(queryOf({}), "empty");
  expectCause(queryOf({{5, 5}, {std::numeric_limits<float>::quiet_NaN(), 5}}), "non-finite");
  expectCause(queryOf({{5, 5}, {std::numeric_limits<float>::infinity(), 5}}), "non-finite");
  StrokeQuery bad_pressure = queryOf({{5, 5}, {50, 5}});
  bad_pressure.pressure = {0.5f};
  expectCause(bad_pressure, "pressure");
}

TEST(Synthesis, ATapOrATinyDragPaintsADabAboutIt) {
  for (const Polyline& p : {Polyline{{200, 150}}, Polyline{{200, 150}, {200, 150}, {200.1f, 150.f}},
                            Polyline{{198, 150}, {201, 150}}}) {
    const auto s = synthesizeStroke(index(), queryOf(p, 3), Rgb8(0, 0, 0));
    ASSERT_FALSE(s.rect.empty());
    const int area = cv::countNonZero(s.Q);
    const float w = index().typicalWidth();
    // About a brush width across, not a line and not a long stroke.
    EXPECT_GT(area, 0.3 * w * w) << p.size();
    EXPECT_LT(area, 3.0 * w * w) << p.size();
    const cv::Point2f c(200, 150);
    EXPECT_TRUE(s.rect.contains(cv::Point(c)));
    EXPECT_LT(std::max(s.rect.width, s.rect.height), 3.0 * w);
    // It is an exemplar from its start.
    ASSERT_FALSE(s.segments.empty());
    EXPECT_EQ(s.segments.front().exemplar_first, 0.f);
  }
}

TEST(Synthesis, PressureNarrowsTheStroke) {
  StrokeQuery light = queryOf(line({20, 100}, {320, 100}), 5);
  light.pressure.assign(light.points.size(), 0.2f);
  StrokeQuery firm = light;
  firm.pressure.assign(firm.points.size(), 1.0f);
  const auto a = synthesizeStroke(index(), light, Rgb8(0, 0, 0));
  const auto b = synthesizeStroke(index(), firm, Rgb8(0, 0, 0));
  EXPECT_LT(cv::countNonZero(a.Q) * 1.5, cv::countNonZero(b.Q));
}

TEST(Painting, ScriptPaintsOnlyWhereStrokesAreAndWarnsForStrokesOffTheCanvas) {
  LibraryIndex lib(std::vector<MediumIndex>{index()});
  Script script;
  script.width = 400;
  script.height = 300;
  ScriptStroke a;
  a.index = 0;
  a.medium = "synthetic";
  a.points = line({30, 50}, {350, 90});
  ScriptStroke off = a;
  off.index = 1;
  off.points = line({1000, 1000}, {1300, 1100});
  ScriptStroke partly = a;
  partly.index = 2;
  partly.points = line({-100, 200}, {150, 220});
  script.strokes = {a, off, partly};
  TiledCanvas canvas({400, 300}, script.paper);
  const PaintReport r = paintScript(script, lib, canvas);
  ASSERT_EQ(r.strokes.size(), 3u);
  EXPECT_FALSE(r.strokes[0].skipped);
  EXPECT_TRUE(r.strokes[1].skipped);
  EXPECT_FALSE(r.strokes[2].skipped);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("stroke 1"), std::string::npos);
  const auto trace = r.traceJson(false);
  EXPECT_EQ(trace["strokes"].size(), 3u);
  EXPECT_FALSE(trace["strokes"][0]["segments"].empty());
  EXPECT_TRUE(trace["strokes"][0]["segments"][0].contains("exemplar"));
  EXPECT_GT(cv::countNonZero(canvas.coverage()), 3000);
}

TEST(Painting, UnknownMediumNamesTheStroke) {
  LibraryIndex lib(std::vector<MediumIndex>{index()});
  Script script;
  script.width = script.height = 100;
  ScriptStroke a;
  a.index = 0;
  a.medium = "synthetic";
  a.points = line({10, 10}, {90, 90});
  ScriptStroke b = a;
  b.index = 1;
  b.medium = "gouache";
  script.strokes = {a, b};
  TiledCanvas canvas({100, 100}, script.paper);
  try {
    paintScript(script, lib, canvas);
    FAIL();
  } catch (const ScriptError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("stroke 1"), std::string::npos) << m;
    EXPECT_NE(m.find("gouache"), std::string::npos) << m;
    EXPECT_NE(m.find("synthetic"), std::string::npos) << m;  // lists what exists
  }
  EXPECT_EQ(canvas.allocatedTiles(), 0u);  // nothing painted before the check
}

TEST(SynthesisHoldOneOut, SyntheticMediaSilhouettesMatchAndBeatTheNaiveMode) {
  double iou_sum = 0, err_dp = 0, err_naive = 0;
  int n = 0;
  for (const SyntheticStroke& s : strokes()) {
    const MediumIndex rest = index().without(s.name);
    StrokeQuery q;
    q.points = s.spine;
    q.widths = s.width;
    q.seed = 11;
    SynthesisParams naive;
    naive.naive = true;
    const cv::Rect frame(0, 0, s.L.cols, s.L.rows);
    const SynthesizedStroke dp = synthesizeStroke(rest, q, Rgb8(0, 0, 0), {}, frame);
    const SynthesizedStroke nv = synthesizeStroke(rest, q, Rgb8(0, 0, 0), naive, frame);
    const double j = iou(placed(dp, s.L.size()), s.paint);
    iou_sum += j;
    EXPECT_GT(j, 0.75) << s.name;
    if (j <= 0.75 || std::getenv("REALBRUSH_TEST_OUT")) {
      // Real | synthesized | naive lightness, for looking at.
      const char* env = std::getenv("REALBRUSH_TEST_OUT");
      const std::string dir = env ? env : testing::TempDir();
      cv::Mat a(s.L.size(), CV_32F, cv::Scalar(100)), b = a.clone();
      lightnessOf(dp).copyTo(a(dp.rect));
      lightnessOf(nv).copyTo(b(nv.rect));
      cv::Mat row;
      cv::hconcat(std::vector<cv::Mat>{s.L, a, b}, row);
      row.convertTo(row, CV_8U, 2.55);
      cv::imwrite(dir + "/holdout-" + s.name + ".png", row);
      std::printf("wrote %s/holdout-%s.png\n", dir.c_str(), s.name.c_str());
    }
    // Lightness statistics inside the real stroke: mean and standard deviation.
    // Synthesized strokes composited on the real exemplar's paper, as on a canvas of it.
    float paper = 0;
    for (const auto& e : index().exemplars())
      if (e.name == s.name) paper = e.paper_lightness;
    const float ink = rest.exemplars()[0].ink_lightness;
    const auto stats = [&](const SynthesizedStroke& x) {
      cv::Mat L(s.L.size(), CV_32F, cv::Scalar(paper));
      cv::Mat onPaper = (1.0 - x.alpha) * paper + x.alpha * ink;
      onPaper.copyTo(L(x.rect - frame.tl()));
      cv::Scalar m, sd;
      cv::meanStdDev(L, m, sd, s.paint);
      return std::pair<double, double>(m[0], sd[0]);
    };
    cv::Scalar rm, rsd;
    cv::meanStdDev(s.L, rm, rsd, s.paint);
    const auto [dm, dsd] = stats(dp);
    const auto [nm, nsd] = stats(nv);
    err_dp += std::abs(dm - rm[0]) + std::abs(dsd - rsd[0]);
    err_naive += std::abs(nm - rm[0]) + std::abs(nsd - rsd[0]);
    ++n;
    if (std::getenv("REALBRUSH_TEST_VERBOSE"))
      std::printf("%-14s iou %.3f segs %zu  real %.1f/%.1f  dp %.1f/%.1f  naive %.1f/%.1f\n", s.name.c_str(), j,
                  dp.segments.size(), rm[0], rsd[0], dm, dsd, nm, nsd);
  }
  EXPECT_GE(iou_sum / n, 0.85);
  EXPECT_LT(err_dp, err_naive);
}

TEST(Painting, SynthesizedStrokeChangesNoPixelOutsideItsQueryMask) {
  TiledCanvas canvas({600, 400}, Rgb8(0xf4, 0xef, 0xe4));
  const SynthesizedStroke first = synthesizeStroke(index(), queryOf(arc({300, 380}, 250, 3.6f, 5.8f), 4),
                                                   Rgb8(30, 60, 160), {}, cv::Rect(0, 0, 600, 400));
  paintStroke(canvas, first);
  const cv::Mat before = canvas.toBgr();
  const SynthesizedStroke s = synthesizeStroke(index(), queryOf(sCurve({40, 200}, 500, 50), 9), Rgb8(160, 40, 30), {},
                                               cv::Rect(0, 0, 600, 400));
  paintStroke(canvas, s);
  const cv::Mat after = canvas.toBgr();
  cv::Mat q = placed(s, before.size());
  cv::Mat diff, changed;
  cv::absdiff(before, after, diff);
  cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(changed), 5000);
  EXPECT_EQ(cv::countNonZero((changed > 0) & ~q), 0);
  // Tiles the stroke touched: about its footprint, far fewer than the canvas's 70.
  EXPECT_LT(canvas.lastTouchedTiles(), 40u);
}

TEST(Painting, SameScriptAndLibraryGiveTheSamePixels) {
  LibraryIndex lib(std::vector<MediumIndex>{index()});
  Script script;
  script.width = 500;
  script.height = 300;
  for (int i = 0; i < 6; ++i) {
    ScriptStroke st;
    st.index = i;
    st.seed = 100 + i;
    st.medium = "synthetic";
    st.color = Rgb8(40 * i, 100, 200 - 30 * i);
    st.points = sCurve({20.f + 10 * i, 60.f + 40 * i}, 400, 20.f + 5 * i);
    script.strokes.push_back(st);
  }
  TiledCanvas a({500, 300}, script.paper), b({500, 300}, script.paper);
  paintScript(script, lib, a);
  paintScript(script, lib, b);
  EXPECT_EQ(cv::norm(a.toBgr(), b.toBgr(), cv::NORM_INF), 0.0);
  // Another seed for one stroke changes its pixels (near-ties broken differently).
  script.strokes[2].seed = 7777;
  TiledCanvas c({500, 300}, script.paper);
  paintScript(script, lib, c);
  EXPECT_GT(cv::norm(a.toBgr(), c.toBgr(), cv::NORM_INF), 0.0);
}

TEST(Synthesis, SeamMergeTakesEachOverlapPixelMostlyFromOneSegment) {
  const StrokeQuery q = queryOf(sCurve({20, 300}, 700, 80), 3);
  SynthesisParams seam;
  seam.merge = MergeMode::Seam;
  const SynthesizedStroke a = synthesizeStroke(index(), q, Rgb8(0, 0, 0));
  const SynthesizedStroke b = synthesizeStroke(index(), q, Rgb8(0, 0, 0), seam);
  ASSERT_GE(b.segments.size(), 2u);
  ASSERT_EQ(a.rect, b.rect);
  // Same silhouette, different pixels in the overlaps: cross-dissolve averages, seams pick.
  const double inter = cv::countNonZero(a.Q & b.Q), uni = cv::countNonZero(a.Q | b.Q);
  EXPECT_GT(inter / uni, 0.9);
  EXPECT_GT(cv::norm(a.alpha, b.alpha, cv::NORM_INF), 0.05);
  // Averaging lowers texture contrast; seams keep more of it.
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a.alpha, ma, sa, a.Q);
  cv::meanStdDev(b.alpha, mb, sb, b.Q);
  EXPECT_GE(sb[0], sa[0] * 0.99);
  const SynthesizedStroke again = synthesizeStroke(index(), q, Rgb8(0, 0, 0), seam);
  EXPECT_EQ(cv::norm(b.alpha, again.alpha, cv::NORM_INF), 0.0);
}

// The opacity step across each join: mean over the sample after the join minus the sample
// before, absolute, summed over the joins.
double stepsAtJoins(const SynthesizedStroke& s) {
  double sum = 0;
  const int N = s.query_samples;
  for (std::size_t j = 0; j + 1 < s.segments.size(); ++j) {
    const float p = s.segments[j].query_last + 0.5f;
    double before = 0, after = 0;
    int nb = 0, na = 0;
    for (int y = 0; y < s.alpha.rows; ++y)
      for (int x = 0; x < s.alpha.cols; ++x) {
        const cv::Vec2f uv = s.uv.at<cv::Vec2f>(y, x);
        if (std::isnan(uv[0]) || std::abs(uv[1]) > 0.6f) continue;
        const float k = uv[0] * (N - 1);
        if (k > p - 1.5f && k < p - 0.5f) before += s.alpha.at<float>(y, x), ++nb;
        if (k > p + 0.5f && k < p + 1.5f) after += s.alpha.at<float>(y, x), ++na;
      }
    if (nb && na) sum += std::abs(after / na - before / nb);
  }
  return sum;
}

TEST(Synthesis, GradientDomainCompositingSoftensTheStepAtSeams) {
  SynthesisParams plain;
  plain.merge = MergeMode::Seam;
  plain.gradient_domain = false;
  SynthesisParams poisson = plain;
  poisson.gradient_domain = true;
  double s_plain = 0, s_poisson = 0;
  int joins = 0;
  for (int seed = 1; seed <= 6; ++seed) {
    const StrokeQuery q = queryOf(sCurve({20, 300}, 900, 80), seed);
    const SynthesizedStroke a = synthesizeStroke(index(), q, Rgb8(0, 0, 0), plain);
    const SynthesizedStroke b = synthesizeStroke(index(), q, Rgb8(0, 0, 0), poisson);
    ASSERT_EQ(a.segments.size(), b.segments.size());
    joins += static_cast<int>(a.segments.size()) - 1;
    s_plain += stepsAtJoins(a);
    s_poisson += stepsAtJoins(b);
    // Outside the overlaps nothing changes.
    EXPECT_GT(cv::countNonZero(a.Q & b.Q), 0.97 * cv::countNonZero(a.Q | b.Q));
  }
  ASSERT_GT(joins, 0);
  std::printf("mean opacity step at a join: seam %.4f, seam + gradient domain %.4f (%d joins)\n", s_plain / joins,
              s_poisson / joins, joins);
  EXPECT_LT(s_poisson, s_plain);
}

namespace {
// Share of a stroke's samples that repeat an exemplar range it already used; `same_way`
// counts only ranges used again in the same orientation (mirrored or not).
double repeatedShare(const SynthesizedStroke& s, bool same_way) {
  std::vector<std::tuple<std::string, bool, float, float>> used;
  long n = 0, again = 0;
  for (const SegmentTrace& g : s.segments) {
    const int len = g.query_last - g.query_first + 1;
    for (int k = 0; k < len; ++k) {
      const float e = g.exemplar_first + (len > 1 ? k * (g.exemplar_last - g.exemplar_first) / (len - 1) : 0.f);
      bool hit = false;
      for (const auto& [name, m, lo, hi] : used)
        hit |= name == g.exemplar && (!same_way || m == g.mirrored) && e >= lo && e <= hi;
      again += hit;
      ++n;
    }
    used.emplace_back(g.exemplar, g.mirrored, g.exemplar_first, g.exemplar_last);
  }
  return n ? double(again) / n : 0.0;
}
}  // namespace

TEST(Synthesis, AMirroredPieceIsItsExemplarFlippedAcrossTheSpine) {
  // One straight exemplar painted on the left of its travel only (the right half is paper).
  SyntheticStroke s = paintSynthetic("half", line({0, 0}, {300, 0}), taper(301, 30.f), 7);
  float spine_y = 0;
  for (const auto& p : s.spine) spine_y += p.y / float(s.spine.size());
  // Travel is +x, so left of travel (geometry.hpp) is -y in image rows.
  for (int y = 0; y < s.L.rows; ++y)
    if (y > spine_y + 1) s.L.row(y).setTo(cv::Scalar(95.f));
  const MediumIndex half = indexOf({s}, "half");
  // As photographed when both fit equally (the default), mirrored when that is made cheaper.
  SynthesisParams prefer_mirrored;
  prefer_mirrored.mirror_cost = -2.f;
  int mirrored = 0, plain = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    StrokeQuery q = queryOf(line({40, 200}, {340, 200}), seed);
    q.width = 30.f;
    const SynthesizedStroke out =
        synthesizeStroke(half, q, Rgb8(0, 0, 0), seed % 2 ? SynthesisParams{} : prefer_mirrored);
    // The piece over the middle sample decides the orientation there.
    const int mid_k = out.query_samples / 2;
    const SegmentTrace* at_mid = nullptr;
    for (const auto& g : out.segments)
      if (g.query_first <= mid_k && mid_k <= g.query_last) at_mid = &g;
    ASSERT_NE(at_mid, nullptr);
    // Paint above (left of travel) vs below the query line, about the middle.
    double above = 0, below = 0;
    for (int y = 0; y < out.alpha.rows; ++y)
      for (int x = 0; x < out.alpha.cols; ++x)
        if (std::abs(x + out.rect.x - 190) < 30) (y + out.rect.y < 200 ? above : below) += out.alpha.at<float>(y, x);
    EXPECT_EQ(at_mid->mirrored, seed % 2 == 0) << "seed " << seed;
    if (at_mid->mirrored) {
      ++mirrored;
      EXPECT_GT(below, 4 * above) << "seed " << seed;
    } else {
      ++plain;
      EXPECT_GT(above, 4 * below) << "seed " << seed;
    }
  }
  EXPECT_GT(mirrored, 0);
  EXPECT_GT(plain, 0);
  // Off, pieces are only used as photographed.
  SynthesisParams off;
  off.mirror_pieces = false;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    StrokeQuery q = queryOf(line({40, 200}, {340, 200}), seed);
    q.width = 30.f;
    for (const auto& g : synthesizeStroke(half, q, Rgb8(0, 0, 0), off).segments) EXPECT_FALSE(g.mirrored);
  }
}

TEST(Synthesis, ALongStrokeUsesMirroredPiecesBeforeRepeatingOne) {
  // Far longer than the twelve exemplars' middles: without mirroring it must repeat.
  const Polyline p = sCurve({20, 400}, 1500, 60);
  SynthesisParams off;
  off.mirror_pieces = false;
  double with = 0, without = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    with += repeatedShare(synthesizeStroke(index(), queryOf(p, seed), Rgb8(0, 0, 0)), true);
    without += repeatedShare(synthesizeStroke(index(), queryOf(p, seed), Rgb8(0, 0, 0), off), true);
  }
  std::printf("repeated the same way round: %.1f%% with mirrored pieces, %.1f%% without\n", 100 * with / 3,
              100 * without / 3);
  EXPECT_GT(without, 0.05 * 3) << "the test stroke is not long enough to need repeats";
  EXPECT_LT(with, 0.5 * without) << with / 3 << " vs " << without / 3;
}

TEST(Synthesis, EveryPieceIsAtLeastMinPieceSamplesLong) {
  SynthesisParams p;
  for (int i = 0; i < 8; ++i) {
    const Polyline q = i % 2 ? arc({300, 300}, 100.f + 20 * i, 0.2f * i, 0.2f * i + 2.f)
                             : sCurve({20, 300}, 400.f + 60 * i, 40.f + 5 * i);
    const SynthesizedStroke s = synthesizeStroke(index(), queryOf(q, 40 + i), Rgb8(0, 0, 0), p);
    ASSERT_GE(s.query_samples, 2 * p.min_piece + 2);
    for (const SegmentTrace& g : s.segments)
      EXPECT_GE(g.query_last - g.query_first + 1, p.min_piece) << "stroke " << i << " piece at " << g.query_first;
  }
}

TEST(SynthesisIndex, FoldedRibsAreFound) {
  std::vector<SyntheticStroke> set = strokes();
  // Cross two neighbouring ribs of one straight exemplar's middle, as a spine along an edge
  // or a hook does: the index must see the fold there and nowhere else.
  SyntheticStroke& s = set[0];
  const std::size_t mid = s.vec.samples.size() / 2;
  ASSERT_GE(s.vec.samples.size(), 12u);
  for (std::size_t i = mid - 3; i <= mid + 3; i += 2) std::swap(s.vec.samples[i].l, s.vec.samples[i + 1].l);
  const MediumIndex folded = indexOf(set, "folded");
  int with_fold = 0;
  for (const auto& e : folded.exemplars()) {
    if (e.name == s.name) {
      EXPECT_GT(e.folded_samples, 0);
    }
    with_fold += e.folded_samples > 0;
  }
  EXPECT_EQ(with_fold, 1) << "only the damaged exemplar folds";
  for (const auto& e : index().exemplars()) EXPECT_EQ(e.folded_samples, 0) << e.name;
}

// Issue 11: where two pieces cross-dissolve and one paints where the other shows paper, the
// dissolve no longer lays a half-opaque ghost of each: the pixel goes to the piece that weighs
// more. Away from the joins nothing changes.
TEST(Synthesis, ACrossDissolveCutsWherePiecesDisagreeInsteadOfLayingAGhost) {
  // Ragged strokes: each one's width jumps by up to +-35% every 6 px, so two pieces' outlines
  // disagree wherever they overlap.
  std::vector<SyntheticStroke> ragged;
  std::uint64_t seed = 7;
  for (int i = 0; i < 8; ++i) {
    const Polyline p = i % 2 ? sCurve({0, 0}, 260.f + 20 * i, 20.f + 3 * i) : line({0, 0}, {240.f + 15 * i, 10.f * i});
    std::vector<float> w = taper(p.size(), 20);
    std::uint64_t r = 0x9E3779B97F4A7C15ull * (i + 1);
    float f = 1;
    for (std::size_t j = 0; j < w.size(); ++j) {
      if (j % 6 == 0) {
        r = r * 6364136223846793005ull + 1442695040888963407ull;
        f = 0.65f + 0.7f * float(r >> 40) / float(1ull << 24);
      }
      w[j] *= f;
    }
    SyntheticStroke st = paintSynthetic("ragged-" + std::to_string(i), p, w, seed++);
    // Ribs of the even width that holds the ragged paint, as a hand-marked spine's would be:
    // the raggedness is then in the photo, not in the ribs, so overlapping pieces disagree.
    for (Sample& sm : st.vec.samples) {
      const float H = 0.5f * 1.35f * 20.f + 2.f;
      const cv::Point2f dl = sm.l - sm.x, dr = sm.r - sm.x;
      sm.l = sm.x + dl * (H / std::max(1e-3f, std::hypot(dl.x, dl.y)));
      sm.r = sm.x + dr * (H / std::max(1e-3f, std::hypot(dr.x, dr.y)));
    }
    ragged.push_back(std::move(st));
  }
  const MediumIndex rindex = indexOf(ragged, "ragged");
  const StrokeQuery q = queryOf(sCurve({20, 300}, 700, 80), 3);
  SynthesisParams ghost;
  ghost.cut_disagreements = false;
  const SynthesizedStroke a = synthesizeStroke(rindex, q, Rgb8(0, 0, 0), ghost);
  const SynthesizedStroke b = synthesizeStroke(rindex, q, Rgb8(0, 0, 0));
  ASSERT_GE(b.segments.size(), 2u);
  ASSERT_EQ(a.rect, b.rect);
  const float h = static_cast<float>(SynthesisParams{}.overlap_samples);
  const auto [ghost_at, ghost_away] = realbrush::test::halfOpaqueAtJoins(a, h);
  const auto [cut_at, cut_away] = realbrush::test::halfOpaqueAtJoins(b, h);
  // The pixels the cut changed: all within a dissolve of a join, and each moved away from
  // half-opaque (towards the paint or the paper of the piece that weighs more).
  int changed = 0, away = 0;
  double before = 0, after = 0;
  const int N = b.query_samples;
  for (int y = 0; y < b.alpha.rows; ++y)
    for (int x = 0; x < b.alpha.cols; ++x) {
      const float pa = a.alpha.at<float>(y, x), pb = b.alpha.at<float>(y, x);
      if (std::abs(pa - pb) < 0.02f) continue;
      ++changed;
      const float k = b.uv.at<cv::Vec2f>(y, x)[0] * (N - 1);
      bool near = false;
      for (std::size_t j = 0; j + 1 < b.segments.size(); ++j)
        near |= std::abs(k - (b.segments[j].query_last + 0.5f)) < h + 1;
      away += !near;
      before += std::abs(pa - 0.5f);
      after += std::abs(pb - 0.5f);
    }
  std::printf("half-opaque pixels at joins: %d dissolved, %d cut (away from joins %d, %d); %d pixels changed, "
              "mean distance from half-opaque %.3f -> %.3f\n",
              ghost_at, cut_at, ghost_away, cut_away, changed, changed ? before / changed : 0.0,
              changed ? after / changed : 0.0);
  EXPECT_GT(changed, 100);
  EXPECT_EQ(away, 0);
  EXPECT_GT(after, before + 0.03 * changed);
  EXPECT_LT(cut_at, ghost_at);
  EXPECT_EQ(ghost_away, cut_away);
}
