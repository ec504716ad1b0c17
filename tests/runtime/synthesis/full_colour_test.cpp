// Full-colour exemplars (issue 14): the chroma record's codec, and on the glitter and
// two-tone sample media (made, loaded and extracted here, ~5 s) a stroke painted in another
// colour keeps the exemplars' chroma deviations, where the lightness-only model loses them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numeric>

#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/script.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "realbrush/samples/maker.hpp"

using namespace realbrush;
using namespace realbrush::runtime;
namespace fs = std::filesystem;

namespace {

// Chroma per unit paint density relative to the stroke's dominant pigment, at the pixels of
// `mask` with density at least 0.4: density from lightness between the paper's `Lp` and
// the densest paint's (5th percentile), dominant = median over density >= 0.6. Measured the
// same way on an exemplar and on a painted stroke.
std::vector<cv::Vec2f> chromaDeviations(const cv::Mat& lab, const cv::Mat& mask, float Lp) {
  std::vector<float> Ls;
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x)
      if (mask.at<uchar>(y, x)) Ls.push_back(lab.at<cv::Vec3f>(y, x)[0]);
  if (Ls.size() < 20) return {};
  std::sort(Ls.begin(), Ls.end());
  const float Ld = Ls[Ls.size() / 20];
  std::vector<cv::Vec2f> q;
  std::vector<float> dense_a, dense_b;
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x) {
      if (!mask.at<uchar>(y, x)) continue;
      const cv::Vec3f c = lab.at<cv::Vec3f>(y, x);
      const float a = (Lp - c[0]) / std::max(1.f, Lp - Ld);
      if (a < 0.4f) continue;
      q.emplace_back(c[1] / a, c[2] / a);
      if (a >= 0.6f) dense_a.push_back(c[1] / a), dense_b.push_back(c[2] / a);
    }
  const auto med = [](std::vector<float>& v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  if (dense_a.empty()) return {};
  const cv::Vec2f m(med(dense_a), med(dense_b));
  for (auto& d : q) d -= m;
  return q;
}

// Earth mover's distance between the 2D histograms (5-unit a*, b* bins within +-100) of two
// sets of deviations, in a*, b* units.
float emd(const std::vector<cv::Vec2f>& p, const std::vector<cv::Vec2f>& q) {
  const auto signature = [](const std::vector<cv::Vec2f>& v) {
    constexpr int kBins = 40;
    std::vector<float> h(kBins * kBins, 0.f);
    for (const auto& d : v) {
      const int i = std::clamp(static_cast<int>(std::floor((d[0] + 100.f) / 5.f)), 0, kBins - 1);
      const int j = std::clamp(static_cast<int>(std::floor((d[1] + 100.f) / 5.f)), 0, kBins - 1);
      h[i * kBins + j] += 1.f / float(v.size());
    }
    cv::Mat sig(0, 3, CV_32F);
    for (int i = 0; i < kBins; ++i)
      for (int j = 0; j < kBins; ++j)
        if (h[i * kBins + j] > 0) {
          const float row[3] = {h[i * kBins + j], -100.f + 5.f * (i + 0.5f), -100.f + 5.f * (j + 0.5f)};
          sig.push_back(cv::Mat(1, 3, CV_32F, const_cast<float*>(row)));
        }
    return sig;
  };
  return cv::EMD(signature(p), signature(q), cv::DIST_L2);
}

// The share of deviations over `far` (sparkles, the other tone) and their mean direction, deg.
struct Far {
  float share = 0, angle = 0;
};
Far farOnes(const std::vector<cv::Vec2f>& v, float far) {
  cv::Vec2f sum(0, 0);
  int n = 0;
  for (const auto& d : v)
    if (std::hypot(d[0], d[1]) > far) sum += d * (1.f / std::hypot(d[0], d[1])), ++n;
  return {v.empty() ? 0.f : float(n) / float(v.size()), float(std::atan2(sum[1], sum[0]) * 180.0 / CV_PI)};
}
float angleBetween(float a, float b) {
  float d = std::fmod(std::abs(a - b), 360.f);
  return d > 180.f ? 360.f - d : d;
}

// The exemplars' deviations, from their stored lightness and chroma records.
std::vector<cv::Vec2f> exemplarDeviations(const db::Library& lib, const std::string& medium) {
  std::vector<cv::Vec2f> all;
  for (const db::Exemplar& e : lib.exemplars(lib.findMedium(medium)->id, db::Role::Shape)) {
    const cv::Mat L = derived::decodeLightness(lib.derivedImage(e.id, derived::kLightness));
    const cv::Mat mask = lib.derivedImage(e.id, derived::kMask);
    const auto rec = lib.derived(e.id, derived::kChroma);
    if (!rec) ADD_FAILURE() << e.name << " has no chroma record";
    if (!rec) continue;
    const ChromaOffsets c = derived::decodeChroma(rec->image, rec->json);
    cv::Mat lab(L.size(), CV_32FC3);
    std::vector<float> paper;
    for (int y = 0; y < L.rows; ++y)
      for (int x = 0; x < L.cols; ++x) {
        const cv::Vec2f o = c.offset.at<cv::Vec2f>(y, x);
        const bool in = !std::isnan(o[0]);
        lab.at<cv::Vec3f>(y, x) = in ? cv::Vec3f(L.at<float>(y, x), o[0] + c.pigment[0], o[1] + c.pigment[1])
                                     : cv::Vec3f(L.at<float>(y, x), 0, 0);
        if (!mask.at<uchar>(y, x)) paper.push_back(L.at<float>(y, x));
      }
    std::nth_element(paper.begin(), paper.begin() + static_cast<std::ptrdiff_t>(paper.size() / 2), paper.end());
    const auto d = chromaDeviations(lab, mask, paper.empty() ? 100.f : paper[paper.size() / 2]);
    all.insert(all.end(), d.begin(), d.end());
  }
  return all;
}

// A long S stroke painted on white paper; the deviations of what was painted.
std::vector<cv::Vec2f> paintedDeviations(const MediumIndex& index, Rgb8 colour, SynthesisParams::ColourModel model,
                                         std::uint64_t seed, cv::Mat* bgr = nullptr) {
  TiledCanvas canvas({900, 260}, Rgb8(255, 255, 255));
  SynthesisParams p;
  p.colour_model = model;
  StrokeQuery q;
  for (int i = 0; i <= 40; ++i) {
    const float t = i / 40.f;
    q.points.emplace_back(60.f + 780.f * t, 130.f + 60.f * std::sin(t * 6.2832f));
  }
  q.width = 40.f;
  q.seed = seed;
  const SynthesizedStroke s = synthesizeStroke(index, q, colour, p, cv::Rect(0, 0, 900, 260));
  paintStroke(canvas, s);
  cv::Mat lab, cov;
  canvas.read(s.rect, lab, cov);
  if (bgr) *bgr = canvas.toBgr();
  return chromaDeviations(lab, s.Q, 100.f);
}

struct ColourSamples {
  fs::path dir;
  fs::path library;
  ColourSamples() {
    dir = fs::temp_directory_path() /
          ("rb_colour_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
           std::to_string(static_cast<long>(::getpid())));
    fs::remove_all(dir);
    samples::MakeOptions m;
    m.out = dir / "samples";
    m.media = {"glitter", "twotone"};
    m.quick = true;
    samples::makeSamples(m);
    library = dir / "colour.rblib";
    samples::loadSamples({m.out, library, false});
    db::Library lib = db::Library::open(library);
    const auto report = annotate::extractLibrary(lib);
    EXPECT_EQ(report.failed, 0);
    // The index cache, where there is one, in this test's own folder: the second load below reads it.
    ::setenv("REALBRUSH_INDEX_CACHE", (dir / "cache").string().c_str(), 1);
  }
  ~ColourSamples() { fs::remove_all(dir); }
};

const ColourSamples& colourSamples() {
  static const ColourSamples s;
  return s;
}

void writeOnFailure(const std::string& name, const cv::Mat& full, const cv::Mat& lonly) {
  if (!::testing::Test::HasFailure()) return;
  cv::Mat both;
  cv::vconcat(lonly, full, both);
  const fs::path out = fs::temp_directory_path() / ("rb_colour_" + name + ".png");
  cv::imwrite(out.string(), both);
  std::cerr << "wrote " << out << " (L-only above, full colour below)\n";
}

}  // namespace

TEST(ChromaRecord, RoundTripsWithinAQuarterUnitAndKeepsTheDomain) {
  ChromaOffsets c;
  c.pigment = {41.5f, -12.25f};
  c.noise = 0.8f;
  c.offset.create(3, 4, CV_32FC2);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) c.offset.at<cv::Vec2f>(y, x) = cv::Vec2f(-100.f + 17.3f * x, 55.1f - 31.f * y);
  c.offset.at<cv::Vec2f>(1, 2) = cv::Vec2f(std::numeric_limits<float>::quiet_NaN(), 0.f);
  const ChromaOffsets d = derived::decodeChroma(derived::encodeChroma(c.offset), derived::chromaJson(c));
  EXPECT_FLOAT_EQ(d.pigment[0], 41.5f);
  EXPECT_FLOAT_EQ(d.pigment[1], -12.25f);
  EXPECT_FLOAT_EQ(d.noise, 0.8f);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) {
      const cv::Vec2f a = c.offset.at<cv::Vec2f>(y, x), b = d.offset.at<cv::Vec2f>(y, x);
      if (y == 1 && x == 2) {
        EXPECT_TRUE(std::isnan(b[0]) && std::isnan(b[1]));
        continue;
      }
      EXPECT_NEAR(a[0], b[0], 1.f / 256.f);
      EXPECT_NEAR(a[1], b[1], 1.f / 256.f);
    }
}

TEST(ChromaRecord, BrokenRecordsFailNamingWhatIsWrong) {
  const cv::Mat img = derived::encodeChroma(cv::Mat(2, 2, CV_32FC2, cv::Scalar(1, 2)));
  const auto fails = [&](const cv::Mat& image, const std::string& json, const std::string& says) {
    try {
      derived::decodeChroma(image, json);
      ADD_FAILURE() << json << " was accepted";
    } catch (const GeometryError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  fails(cv::Mat(2, 2, CV_16UC1, cv::Scalar(0)), R"({"version":1,"pigment":[0,0],"noise":1})", "16-bit 3-channel");
  fails(img, "not json", "chroma record");
  fails(img, R"({"version":2,"pigment":[0,0],"noise":1})", "version 1");
  fails(img, R"({"version":1,"pigment":[0],"noise":1})", "pigment");
  fails(img, R"({"version":1,"pigment":[0,"a"],"noise":1})", "pigment");
  fails(img, R"({"version":1,"pigment":[1e9,0],"noise":1})", "+-200");
  fails(img, R"({"version":1,"pigment":[0,0],"noise":-1})", "noise");
  fails(img, R"({"version":1,"pigment":[0,0]})", "chroma record");
}

TEST(ChromaRecord, MeasuredOffsetsAreRelativeToTheDensestHalfsMedian) {
  // A berry body (dense) with light gold flecks, on paper with a little chroma noise.
  cv::Mat lab(40, 60, CV_32FC3, cv::Scalar(100, 0, 0));
  cv::Mat domain = cv::Mat::zeros(lab.size(), CV_8UC1);
  cv::RNG rng(3);
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x) {
      cv::Vec3f& c = lab.at<cv::Vec3f>(y, x);
      if (y >= 10 && y < 30 && x >= 5 && x < 55) {
        domain.at<uchar>(y, x) = 255;
        c = (x % 7 == 0) ? cv::Vec3f(70, 10, 60) : cv::Vec3f(40, 50, -10);
      } else {
        c = cv::Vec3f(100, float(rng.gaussian(1.0)), float(rng.gaussian(1.0)));
      }
    }
  const ChromaOffsets m = measureChroma(lab, domain);
  EXPECT_NEAR(m.pigment[0], 50.f, 1e-3);
  EXPECT_NEAR(m.pigment[1], -10.f, 1e-3);
  EXPECT_NEAR(m.noise, 1.f, 0.2f);
  EXPECT_NEAR(m.offset.at<cv::Vec2f>(20, 7)[0], -40.f, 1e-3);  // a gold fleck: its deviation
  EXPECT_NEAR(m.offset.at<cv::Vec2f>(20, 7)[1], 70.f, 1e-3);
  EXPECT_NEAR(m.offset.at<cv::Vec2f>(20, 8)[0], 0.f, 1e-3);    // the body
  EXPECT_TRUE(std::isnan(m.offset.at<cv::Vec2f>(2, 2)[0]));     // paper: outside the domain
  EXPECT_THROW(measureChroma(lab, cv::Mat::zeros(lab.size(), CV_8UC1)), std::invalid_argument);
}

// Done-when of issue 14: the glitter medium's sparkles keep their hue in another colour.
TEST(FullColour, GlitterSparklesKeepTheirHueWhenPaintedInAnotherColour) {
  const ColourSamples& s = colourSamples();
  const db::Library lib = db::Library::open(s.library, db::OpenMode::ReadOnly);
  const auto exemplar = exemplarDeviations(lib, "glitter");
  ASSERT_GT(exemplar.size(), 5000u);
  const MediumIndex index = MediumIndex::load(lib, "glitter");
  ASSERT_TRUE(index.skipped().empty()) << index.skipped()[0];
  cv::Mat full_png, l_png;
  const Rgb8 blue(0x20, 0x60, 0xc0);  // far from the berry, coral and plum glosses
  const auto full = paintedDeviations(index, blue, SynthesisParams::ColourModel::Full, 5, &full_png);
  const auto lonly = paintedDeviations(index, blue, SynthesisParams::ColourModel::UserLightness, 5, &l_png);
  const float d_full = emd(full, exemplar), d_l = emd(lonly, exemplar);
  const Far fe = farOnes(exemplar, 25.f), ff = farOnes(full, 25.f), fl = farOnes(lonly, 25.f);
  std::cout << "glitter: EMD to the exemplars' deviations: full " << d_full << ", L-only " << d_l
            << "; sparkles (deviation > 25): exemplars " << 100 * fe.share << "% at " << fe.angle << " deg, full "
            << 100 * ff.share << "% at " << ff.angle << " deg, L-only " << 100 * fl.share << "%\n";
  EXPECT_LT(d_full, 4.f);
  EXPECT_GT(d_l, 3.f * d_full);
  // The gold flakes: as many, pointing the same way from the body colour.
  EXPECT_GT(fe.share, 0.03f);
  EXPECT_GT(ff.share, 0.5f * fe.share);
  EXPECT_LT(ff.share, 2.f * fe.share);
  EXPECT_LT(angleBetween(ff.angle, fe.angle), 15.f);
  EXPECT_LT(fl.share, 0.2f * fe.share);
  // The same index loaded again (from the index cache where there is one) paints the same.
  const MediumIndex again = MediumIndex::load(lib, "glitter");
  cv::Mat again_png;
  paintedDeviations(again, blue, SynthesisParams::ColourModel::Full, 5, &again_png);
  EXPECT_EQ(cv::norm(again_png, full_png, cv::NORM_INF), 0.0);
  writeOnFailure("glitter", full_png, l_png);
}

TEST(FullColour, TwoToneStrokesKeepBothTonesInAnotherColour) {
  const ColourSamples& s = colourSamples();
  const db::Library lib = db::Library::open(s.library, db::OpenMode::ReadOnly);
  const auto exemplar = exemplarDeviations(lib, "twotone");
  const MediumIndex index = MediumIndex::load(lib, "twotone");
  cv::Mat full_png, l_png;
  const Rgb8 green(0x20, 0x80, 0x40);
  const auto full = paintedDeviations(index, green, SynthesisParams::ColourModel::Full, 2, &full_png);
  const auto lonly = paintedDeviations(index, green, SynthesisParams::ColourModel::UserLightness, 2, &l_png);
  const float d_full = emd(full, exemplar), d_l = emd(lonly, exemplar);
  const Far fe = farOnes(exemplar, 25.f), ff = farOnes(full, 25.f), fl = farOnes(lonly, 25.f);
  std::cout << "twotone: EMD full " << d_full << ", L-only " << d_l << "; second tone (deviation > 25): exemplars "
            << 100 * fe.share << "% at " << fe.angle << " deg, full " << 100 * ff.share << "% at " << ff.angle
            << " deg, L-only " << 100 * fl.share << "%\n";
  EXPECT_LT(d_full, 0.35f * d_l);
  EXPECT_GT(fe.share, 0.15f);
  EXPECT_GT(ff.share, 0.5f * fe.share);
  EXPECT_LT(angleBetween(ff.angle, fe.angle), 15.f);
  EXPECT_LT(fl.share, 0.2f * fe.share);
  writeOnFailure("twotone", full_png, l_png);
}

TEST(FullColour, ABrokenChromaRecordSkipsItsExemplarNamingIt) {
  const ColourSamples& s = colourSamples();
  const fs::path copy = s.dir / "broken.rblib";
  fs::copy_file(s.library, copy, fs::copy_options::overwrite_existing);
  std::string victim;
  {
    db::Library lib = db::Library::open(copy);
    const db::Exemplar e = lib.exemplars(lib.findMedium("glitter")->id, db::Role::Shape).front();
    victim = e.name;
    std::vector<db::Derived> items = lib.derived(e.id);
    for (auto& d : items)
      if (d.name == derived::kChroma) d.json = R"({"version":1,"pigment":[0,0],"noise":"loud"})";
    lib.replaceDerived(e.id, items, db::ExemplarState::Extracted);
  }
  const MediumIndex index = MediumIndex::load(copy, "glitter");
  ASSERT_EQ(index.skipped().size(), 1u);
  EXPECT_NE(index.skipped()[0].find(victim), std::string::npos) << index.skipped()[0];
  EXPECT_NE(index.skipped()[0].find("chroma"), std::string::npos) << index.skipped()[0];
  EXPECT_EQ(index.exemplars().size(), 5u);
}

TEST(FullColour, PaintScriptPaintsTheChromaThroughTheLibraryIndexAndLOnlyDoesNot) {
  const ColourSamples& s = colourSamples();
  Script script;
  script.width = 600;
  script.height = 200;
  script.paper = Rgb8(255, 255, 255);
  ScriptStroke st;
  st.medium = "glitter";
  st.color = Rgb8(0x20, 0x60, 0xc0);
  st.points = {{50, 100}, {300, 80}, {550, 110}};
  st.width = 40.f;
  script.strokes.push_back(st);
  cv::Mat out[3];
  for (int i = 0; i < 3; ++i) {
    LibraryIndex library(s.library);
    TiledCanvas canvas({600, 200}, script.paper);
    SynthesisParams p;
    p.colour_model = i == 1 ? SynthesisParams::ColourModel::Full : SynthesisParams::ColourModel::UserLightness;
    // The third: the run is L, the stroke names its own model.
    script.strokes[0].colour_model = i == 2 ? "full" : "";
    paintScript(script, library, canvas, p);
    out[i] = canvas.toBgr();
  }
  EXPECT_EQ(cv::norm(out[1], out[2], cv::NORM_INF), 0.0);
  cv::Mat diff;
  cv::absdiff(out[0], out[1], diff);
  std::vector<cv::Mat> ch;
  cv::split(diff, ch);
  const cv::Mat most = cv::max(cv::max(ch[0], ch[1]), ch[2]);
  // The flakes (about 15% of the paint) change colour; the body stays the user's.
  const int changed = cv::countNonZero(most > 30), painted = cv::countNonZero(out[0].reshape(1) < 250) / 3;
  EXPECT_GT(changed, painted / 20) << changed << " of about " << painted << " painted px";
  EXPECT_LT(changed, painted / 2) << changed << " of about " << painted << " painted px";
}

TEST(FullColour, ScriptsNameAStrokesColourModelAndABadOneIsRefused) {
  const auto stroke = [](const std::string& model) {
    return nlohmann::json{{"version", 1},
                          {"canvas", {{"width", 100}, {"height", 100}}},
                          {"strokes", {{{"medium", "glitter"}, {"colour_model", model}, {"points", {{10, 10}, {90, 90}}}}}}};
  };
  EXPECT_EQ(parseScript(stroke("full")).strokes[0].colour_model, "full");
  EXPECT_EQ(parseScript(stroke("L")).strokes[0].colour_model, "L");
  try {
    parseScript(stroke("rgb"));
    ADD_FAILURE() << "colour_model rgb was accepted";
  } catch (const ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("stroke 0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("colour_model \"rgb\""), std::string::npos) << e.what();
  }
}
