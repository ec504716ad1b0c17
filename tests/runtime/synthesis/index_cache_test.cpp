// The index cache (src/synthesis/index_cache.hpp, issue 17): a medium loaded from it paints
// exactly what one built from the library's images paints; a damaged, foreign or stale entry
// is rebuilt, never used; no usable cache folder only costs the time to build. And a stroke
// too thin to cover a pixel is not reported as lying outside the canvas.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "index_cache.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "synthetic_media.hpp"

using namespace realbrush;
using namespace realbrush::runtime;
namespace fs = std::filesystem;

namespace {

/// A temp folder with a library of the synthetic strokes and a cache folder beside it,
/// named in REALBRUSH_INDEX_CACHE for the test's length.
struct Fixture {
  fs::path dir, lib, cache;
  std::vector<std::int64_t> ids;
  Fixture() {
    dir = fs::temp_directory_path() / ("rb_index_cache_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    lib = dir / "lib.rblib";
    cache = dir / "cache";
    ::setenv("REALBRUSH_INDEX_CACHE", cache.c_str(), 1);
    auto l = db::Library::create(lib);
    const auto m = l.addMedium({0, "oil", "", ""});
    db::Capture c;
    c.medium_id = m;
    c.bytes = db::encodePng(cv::Mat(16, 16, CV_8UC3, cv::Scalar(240, 240, 240)));
    c.format = "png";
    c.width = c.height = 16;
    c.original_name = "paper.png";
    const auto cap = l.addCapture(c);
    for (const auto& s : test::syntheticSet()) {
      db::Exemplar e;
      e.medium_id = m;
      e.capture_id = cap;
      e.name = s.name;
      e.annotation.region = cv::Rect(0, 0, 16, 16);
      e.annotation.spine = {{1, 1}, {10, 10}};
      ids.push_back(l.addExemplar(e));
      l.replaceDerived(ids.back(), derivedOf(s), db::ExemplarState::Extracted);
    }
  }
  ~Fixture() {
    ::unsetenv("REALBRUSH_INDEX_CACHE");
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  static std::vector<db::Derived> derivedOf(const test::SyntheticStroke& s) {
    cv::Mat uv(s.L.size(), CV_32FC2, cv::Scalar(0.5f, 0.f));
    return {{derived::kLightness, derived::encodeLightness(s.L), ""},
            {derived::kMask, s.mask, ""},
            {derived::kUV, derived::encodeUV(uv), ""},
            {derived::kVectorization, {}, derived::toJson(s.vec).dump()}};
  }
  std::vector<fs::path> entries() const {
    std::vector<fs::path> out;
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(cache, ec)) out.push_back(f.path());
    std::sort(out.begin(), out.end());
    return out;
  }
};

IndexParams noCache() {
  IndexParams p;
  p.use_cache = false;
  return p;
}

/// Three strokes across a 400x300 canvas from the medium, as 8-bit sRGB.
cv::Mat paintWith(const MediumIndex& m) {
  LibraryIndex lib(std::vector<MediumIndex>{m});
  Script script;
  script.width = 400;
  script.height = 300;
  for (int i = 0; i < 3; ++i) {
    ScriptStroke s;
    s.index = i;
    s.medium = "oil";
    s.seed = std::uint64_t(i);
    s.points = test::line({30.f + 10 * i, 50.f + 80 * i}, {360.f, 90.f + 60 * i});
    script.strokes.push_back(s);
  }
  TiledCanvas canvas({400, 300}, script.paper);
  paintScript(script, lib, canvas);
  return canvas.toBgr();
}

std::size_t differing(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a.reshape(1), b.reshape(1), d);
  return static_cast<std::size_t>(cv::countNonZero(d));
}

void expectSameIndex(const MediumIndex& a, const MediumIndex& b) {
  const auto ea = a.exemplars(), eb = b.exemplars();
  ASSERT_EQ(ea.size(), eb.size());
  for (std::size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].id, eb[i].id);
    EXPECT_EQ(ea[i].name, eb[i].name);
    EXPECT_EQ(ea[i].samples, eb[i].samples);
    EXPECT_EQ(ea[i].median_width, eb[i].median_width);
    EXPECT_EQ(ea[i].ink_lightness, eb[i].ink_lightness);
    EXPECT_EQ(ea[i].turning, eb[i].turning);
  }
  EXPECT_EQ(a.typicalWidth(), b.typicalWidth());
  EXPECT_EQ(a.skipped(), b.skipped());
}

}  // namespace

TEST(IndexCache, FromTheCacheTheSameIndexPaintsTheSamePixels) {
  Fixture f;
  const MediumIndex built = MediumIndex::load(f.lib, "oil", noCache());
  EXPECT_TRUE(f.entries().empty()) << "use_cache = false writes nothing";
  const MediumIndex first = MediumIndex::load(f.lib, "oil");  // builds and writes the entries
  ASSERT_EQ(f.entries().size(), f.ids.size());
  const auto written = fs::last_write_time(f.entries()[0]);
  const MediumIndex cached = MediumIndex::load(f.lib, "oil");  // reads them
  EXPECT_EQ(fs::last_write_time(f.entries()[0]), written) << "a good entry is read, not rewritten";
  expectSameIndex(built, first);
  expectSameIndex(built, cached);
  const cv::Mat a = paintWith(built), b = paintWith(cached);
  EXPECT_GT(cv::countNonZero(cv::Mat(a.reshape(1) < 200)), 1000) << "the strokes paint";
  EXPECT_EQ(differing(a, b), 0u) << "painted from the cache, every pixel must be the same";
}

TEST(IndexCache, AValidEntryIsWhatLoads) {
  // Proof that the cache is read: an entry rewritten (validly) with another ink lightness
  // shows up in the loaded index.
  Fixture f;
  MediumIndex::load(f.lib, "oil");
  const fs::path e = f.entries()[0];
  const std::string name = e.filename().string();
  std::ifstream in(e, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
  auto c = detail::decodeCachedExemplar(bytes.data(), bytes.size(), name, {});
  ASSERT_TRUE(c && c->usable);
  c->x.summary.ink_lightness = 42.5f;
  const auto out = detail::encodeCachedExemplar(*c, name);
  std::ofstream(e, std::ios::binary).write(reinterpret_cast<const char*>(out.data()), std::streamsize(out.size()));
  int found = 0;
  for (const auto& x : MediumIndex::load(f.lib, "oil").exemplars()) found += x.ink_lightness == 42.5f;
  EXPECT_EQ(found, 1);
}

TEST(IndexCache, DamagedOrForeignEntriesAreRebuiltNeverUsed) {
  Fixture f;
  const MediumIndex built = MediumIndex::load(f.lib, "oil", noCache());
  MediumIndex::load(f.lib, "oil");
  auto files = f.entries();
  ASSERT_GE(files.size(), 4u);
  const auto bytesOf = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), {});
  };
  const auto put = [](const fs::path& p, const std::vector<std::uint8_t>& b) {
    std::ofstream(p, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
  };
  const std::vector<std::uint8_t> good0 = bytesOf(files[0]);
  auto flipped = good0;
  flipped[flipped.size() / 2] ^= 0x10;  // one bit in the middle (the grids)
  put(files[0], flipped);
  auto cut = bytesOf(files[1]);
  cut.resize(cut.size() / 3);
  put(files[1], cut);
  put(files[2], {});
  put(files[3], std::vector<std::uint8_t>(5000, 0xab));
  const MediumIndex again = MediumIndex::load(f.lib, "oil");
  expectSameIndex(built, again);
  EXPECT_EQ(differing(paintWith(built), paintWith(again)), 0u);
  // Each bad entry was replaced by a good one.
  EXPECT_EQ(bytesOf(files[0]), good0);
  for (const auto& p : f.entries())
    EXPECT_TRUE(detail::decodeCachedExemplar(bytesOf(p).data(), bytesOf(p).size(), p.filename().string(), {}))
        << p;

  // An entry whose checksum is right but whose numbers are not (a crafted file) is refused
  // with the reason; so is one filed under another exemplar's name.
  auto c = detail::decodeCachedExemplar(good0.data(), good0.size(), files[0].filename().string(), {});
  ASSERT_TRUE(c && c->usable);
  c->x.opacity.at<float>(0, 0) = 2.f;
  std::string why;
  auto crafted = detail::encodeCachedExemplar(*c, files[0].filename().string());
  EXPECT_FALSE(detail::decodeCachedExemplar(crafted.data(), crafted.size(), files[0].filename().string(), {}, &why));
  EXPECT_NE(why.find("opacity out of range"), std::string::npos) << why;
  c->x.opacity.at<float>(0, 0) = std::nanf("");
  crafted = detail::encodeCachedExemplar(*c, files[0].filename().string());
  EXPECT_FALSE(detail::decodeCachedExemplar(crafted.data(), crafted.size(), files[0].filename().string(), {}, &why));
  c->x.opacity.at<float>(0, 0) = 0.f;
  c->x.rib_left.pop_back();
  crafted = detail::encodeCachedExemplar(*c, files[0].filename().string());
  EXPECT_FALSE(detail::decodeCachedExemplar(crafted.data(), crafted.size(), files[0].filename().string(), {}, &why));
  EXPECT_NE(why.find("rib"), std::string::npos) << why;
  EXPECT_FALSE(detail::decodeCachedExemplar(good0.data(), good0.size(), files[1].filename().string(), {}, &why));
  EXPECT_NE(why.find("another exemplar"), std::string::npos) << why;
}

TEST(IndexCache, AReextractedExemplarGetsANewEntry) {
  Fixture f;
  MediumIndex::load(f.lib, "oil");
  const std::size_t before = f.entries().size();
  // Exemplar 0 re-extracted with exemplar 1's records: the stale entry is not used.
  {
    auto l = db::Library::open(f.lib);
    l.replaceDerived(f.ids[0], Fixture::derivedOf(test::syntheticSet()[1]), db::ExemplarState::Extracted);
  }
  const MediumIndex fresh = MediumIndex::load(f.lib, "oil");
  expectSameIndex(MediumIndex::load(f.lib, "oil", noCache()), fresh);
  EXPECT_EQ(fresh.exemplars()[0].samples, fresh.exemplars()[1].samples);
  // Its content is exemplar 1's, whose entry already existed: nothing new to write.
  EXPECT_EQ(f.entries().size(), before);
}

TEST(IndexCache, BrokenExemplarsAreCachedAsBrokenAndStillNamed) {
  Fixture f;
  {
    auto l = db::Library::open(f.lib);
    auto bad = Fixture::derivedOf(test::syntheticSet()[2]);
    bad[1].image = cv::Mat::zeros(5, 5, CV_8UC1);  // mask of the wrong size
    l.replaceDerived(f.ids[2], bad, db::ExemplarState::Extracted);
  }
  const MediumIndex built = MediumIndex::load(f.lib, "oil", noCache());
  ASSERT_EQ(built.skipped().size(), 1u);
  EXPECT_NE(built.skipped()[0].find("mask"), std::string::npos) << built.skipped()[0];
  MediumIndex::load(f.lib, "oil");
  EXPECT_EQ(f.entries().size(), f.ids.size());
  expectSameIndex(built, MediumIndex::load(f.lib, "oil"));
}

TEST(IndexCache, WithoutAUsableFolderTheMediumStillLoads) {
  Fixture f;
  const MediumIndex built = MediumIndex::load(f.lib, "oil", noCache());
  std::ofstream(f.dir / "file") << "x";
  ::setenv("REALBRUSH_INDEX_CACHE", (f.dir / "file" / "cache").c_str(), 1);  // under a file
  expectSameIndex(built, MediumIndex::load(f.lib, "oil"));
  ::setenv("REALBRUSH_INDEX_CACHE", "off", 1);
  expectSameIndex(built, MediumIndex::load(f.lib, "oil"));
  EXPECT_FALSE(detail::indexCacheDir());
  EXPECT_TRUE(f.entries().empty());
}

TEST(PaintScript, AStrokeTooThinToCoverAPixelIsNotSaidToBeOffTheCanvas) {
  const MediumIndex m = test::indexOf(test::syntheticSet(), "oil");
  LibraryIndex lib(std::vector<MediumIndex>{m});
  Script script;
  script.width = script.height = 1000;
  int i = 0;
  for (float w : {0.3f, 1.f, 2.f, 40.f}) {
    ScriptStroke s;
    s.index = i++;
    s.medium = "oil";
    s.width = w;
    s.points = {{5, 5}, {6, 6}};  // the 2 px stroke near the corner
    script.strokes.push_back(s);
  }
  ScriptStroke off;
  off.index = i;
  off.medium = "oil";
  off.points = {{-900, -900}, {-800, -850}};
  script.strokes.push_back(off);
  TiledCanvas canvas({1000, 1000}, script.paper);
  const PaintReport r = paintScript(script, lib, canvas);
  ASSERT_EQ(r.strokes.size(), 5u);
  for (int k = 0; k < 4; ++k)
    for (const auto& w : r.warnings)
      if (w.rfind("stroke " + std::to_string(k) + " ", 0) == 0) {
        EXPECT_TRUE(r.strokes[std::size_t(k)].skipped);
        EXPECT_EQ(w.find("outside"), std::string::npos) << w;
        EXPECT_NE(w.find("too thin"), std::string::npos) << w;
      }
  EXPECT_FALSE(r.strokes[3].skipped) << "a 40 px dab at (5,5) paints";
  EXPECT_TRUE(r.strokes[4].skipped);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.back().find("stroke 4 lies wholly outside the 1000x1000 canvas"), std::string::npos)
      << r.warnings.back();
}

TEST(IndexCache, AnotherBuildsEntriesForTheSameContentAreRemoved) {
  Fixture f;
  MediumIndex::load(f.lib, "oil");
  const auto files = f.entries();
  ASSERT_EQ(files.size(), f.ids.size());
  // What an older build (another code hash) left for the first exemplar, and a foreign file.
  const std::string name = files[0].filename().string();
  const fs::path older = f.cache / (name.substr(0, name.find('-')) + "-0000000000000000.rbx");
  std::ofstream(older) << "old";
  std::ofstream(f.cache / "notes.txt") << "kept";
  fs::remove(files[1]);  // a miss, so the load writes and prunes
  MediumIndex::load(f.lib, "oil");
  EXPECT_FALSE(fs::exists(older));
  EXPECT_TRUE(fs::exists(f.cache / "notes.txt"));
  EXPECT_TRUE(fs::exists(files[0]));
  EXPECT_TRUE(fs::exists(files[1]));
}

TEST(IndexCache, SmearAndSmudgePairEntriesRoundTripAndDamageIsRefused) {
  detail::InteractionExemplar x;
  x.smudge = true;
  x.has_before = true;
  cv::RNG rng(5);
  x.feature.create(16, 8, CV_32FC1);
  rng.fill(x.feature, cv::RNG::UNIFORM, 0.f, 1.f);
  cv::flip(x.feature, x.feature_mirror, 1);
  x.op.create(detail::kGridT, detail::kGridS, CV_32FC1);
  rng.fill(x.op, cv::RNG::UNIFORM, 0.f, 1.f);
  x.attenuation = cv::Mat(detail::kGridT, detail::kGridS, CV_32FC1, cv::Scalar(0.5));
  x.trailing_ratio = 1.75f;
  const std::string name = std::string(64, 'a') + "-0123456789abcdef.rbx";
  const auto bytes = detail::encodeCachedInteraction(x, name);
  const auto y = detail::decodeCachedInteraction(bytes.data(), bytes.size(), name);
  ASSERT_TRUE(y);
  EXPECT_TRUE(y->smudge && y->has_before);
  EXPECT_EQ(y->trailing_ratio, 1.75f);
  for (const auto& [a, b] : {std::pair{&x.feature, &y->feature}, {&x.feature_mirror, &y->feature_mirror},
                             {&x.op, &y->op}, {&x.attenuation, &y->attenuation}})
    EXPECT_EQ(cv::norm(*a, *b, cv::NORM_INF), 0.0);
  std::string why;
  for (std::size_t at : {std::size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    auto bad = bytes;
    bad[at] ^= 0x04;
    EXPECT_FALSE(detail::decodeCachedInteraction(bad.data(), bad.size(), name, &why)) << at;
  }
  auto cut = bytes;
  cut.resize(cut.size() - 9);
  EXPECT_FALSE(detail::decodeCachedInteraction(cut.data(), cut.size(), name, &why));
  // Well framed but not what prepareInteraction makes: refused with the reason.
  detail::InteractionExemplar smear = x;
  smear.smudge = false;  // a smear pair has no attenuation
  auto odd = detail::encodeCachedInteraction(smear, name);
  EXPECT_FALSE(detail::decodeCachedInteraction(odd.data(), odd.size(), name, &why));
  EXPECT_NE(why.find("attenuation"), std::string::npos) << why;
  detail::InteractionExemplar big = x;
  big.feature.at<float>(0, 0) = 3.f;
  odd = detail::encodeCachedInteraction(big, name);
  EXPECT_FALSE(detail::decodeCachedInteraction(odd.data(), odd.size(), name, &why));
  EXPECT_NE(why.find("feature out of range"), std::string::npos) << why;
}
