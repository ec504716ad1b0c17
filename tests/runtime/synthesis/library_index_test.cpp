// MediumIndex loaded from a real library file: broken exemplars skipped and reported (the
// file is untrusted), none usable is an error, unknown media list what exists.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "synthetic_media.hpp"

using namespace realbrush;
using namespace realbrush::runtime;
namespace fs = std::filesystem;

namespace {

struct TempFile {
  fs::path path;
  explicit TempFile(const std::string& name) {
    path = fs::temp_directory_path() / ("rb_index_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" + name);
    for (const char* s : {"", "-wal", "-shm"}) fs::remove(path.string() + s);
  }
  ~TempFile() {
    for (const char* s : {"", "-wal", "-shm"}) fs::remove(path.string() + s);
  }
};

std::vector<db::Derived> derivedOf(const test::SyntheticStroke& s) {
  cv::Mat uv(s.L.size(), CV_32FC2, cv::Scalar(0.5f, 0.f));
  return {{derived::kCrop, {}, R"({"x":0,"y":0,"w":1,"h":1})"},
          {derived::kLightness, derived::encodeLightness(s.L), ""},
          {derived::kMask, s.mask, ""},
          {derived::kUV, derived::encodeUV(uv), ""},
          {derived::kVectorization, {}, derived::toJson(s.vec).dump()}};
}

std::int64_t addShape(db::Library& lib, std::int64_t medium, std::int64_t capture, const std::string& name) {
  db::Exemplar e;
  e.medium_id = medium;
  e.capture_id = capture;
  e.role = db::Role::Shape;
  e.name = name;
  e.annotation.region = cv::Rect(0, 0, 16, 16);
  e.annotation.spine = {{1, 1}, {10, 10}};
  return lib.addExemplar(e);
}

std::int64_t addCapture(db::Library& lib, std::int64_t medium) {
  db::Capture c;
  c.medium_id = medium;
  c.bytes = db::encodePng(cv::Mat(16, 16, CV_8UC3, cv::Scalar(240, 240, 240)));
  c.format = "png";
  c.width = c.height = 16;
  c.source = "file";
  c.original_name = "paper.png";
  return lib.addCapture(c);
}

}  // namespace

TEST(MediumIndexLoad, BrokenExemplarsAreSkippedAndNamedTheRestIndexed) {
  TempFile f("mixed.rblib");
  const auto strokes = test::syntheticSet();
  {
    auto lib = db::Library::create(f.path);
    const auto m = lib.addMedium({0, "oil", "", ""});
    const auto cap = addCapture(lib, m);
    lib.replaceDerived(addShape(lib, m, cap, "good-1"), derivedOf(strokes[0]), db::ExemplarState::Extracted);
    lib.replaceDerived(addShape(lib, m, cap, "good-2"), derivedOf(strokes[3]), db::ExemplarState::Extracted);
    auto bad_json = derivedOf(strokes[1]);
    bad_json[4].json = R"({"version":1,"samples":[[1,2,3]],"u":[0]})";  // valid JSON, bad record
    lib.replaceDerived(addShape(lib, m, cap, "bad-json"), bad_json, db::ExemplarState::Extracted);
    auto bad_mask = derivedOf(strokes[2]);
    bad_mask[2].image = cv::Mat::zeros(5, 5, CV_8UC1);
    lib.replaceDerived(addShape(lib, m, cap, "bad-mask"), bad_mask, db::ExemplarState::Extracted);
    auto off_crop = derivedOf(strokes[4]);
    auto vec = strokes[4].vec;
    vec.samples[3].x += cv::Point2f(5000, 0);
    off_crop[4].json = derived::toJson(vec).dump();
    lib.replaceDerived(addShape(lib, m, cap, "off-crop"), off_crop, db::ExemplarState::Extracted);
    auto blank = derivedOf(strokes[5]);
    blank[1].image = derived::encodeLightness(cv::Mat(strokes[5].L.size(), CV_32F, cv::Scalar(95)));
    lib.replaceDerived(addShape(lib, m, cap, "blank"), blank, db::ExemplarState::Extracted);
    addShape(lib, m, cap, "not-extracted");
  }
  const MediumIndex idx = MediumIndex::load(f.path, "oil");
  const auto ex = idx.exemplars();
  ASSERT_EQ(ex.size(), 2u);
  EXPECT_EQ(ex[0].name, "good-1");
  EXPECT_EQ(ex[1].name, "good-2");
  const auto& skipped = idx.skipped();
  ASSERT_EQ(skipped.size(), 5u);
  const auto has = [&](const std::string& name, const std::string& cause) {
    for (const auto& s : skipped)
      if (s.find("'" + name + "'") != std::string::npos && s.find(cause) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has("bad-json", "")) << ::testing::PrintToString(skipped);
  EXPECT_TRUE(has("bad-mask", "mask")) << ::testing::PrintToString(skipped);
  EXPECT_TRUE(has("off-crop", "outside")) << ::testing::PrintToString(skipped);
  EXPECT_TRUE(has("blank", "paper")) << ::testing::PrintToString(skipped);
  EXPECT_TRUE(has("not-extracted", "not extracted")) << ::testing::PrintToString(skipped);
  // Painting with the medium works, and names each broken exemplar once (not the one that
  // was never extracted: extraction said so), however many strokes use it.
  LibraryIndex lib(f.path);
  Script script;
  script.width = 400;
  script.height = 300;
  ScriptStroke a;
  a.medium = "oil";
  a.points = test::line({30, 50}, {350, 90});
  ScriptStroke b = a;
  b.index = 1;
  b.points = test::line({30, 150}, {350, 190});
  script.strokes = {a, b};
  TiledCanvas canvas({400, 300}, script.paper);
  const PaintReport r = paintScript(script, lib, canvas);
  ASSERT_EQ(r.strokes.size(), 2u);
  EXPECT_FALSE(r.strokes[0].segments.empty());
  ASSERT_EQ(r.warnings.size(), 4u) << ::testing::PrintToString(r.warnings);
  for (const std::string name : {"bad-json", "bad-mask", "off-crop", "blank"}) {
    int n = 0;
    for (const auto& w : r.warnings) n += w.find("'" + name + "'") != std::string::npos;
    EXPECT_EQ(n, 1) << name;
  }
}

TEST(MediumIndexLoad, MediumWithoutUsableExemplarsIsAnErrorNamingIt) {
  TempFile f("empty.rblib");
  {
    auto lib = db::Library::create(f.path);
    const auto m = lib.addMedium({0, "charcoal", "", ""});
    addShape(lib, m, addCapture(lib, m), "only-annotated");
    lib.addMedium({0, "oil", "", ""});
  }
  try {
    MediumIndex::load(f.path, "charcoal");
    FAIL();
  } catch (const IndexError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'charcoal'"), std::string::npos) << m;
    EXPECT_NE(m.find("no usable extracted"), std::string::npos) << m;
    EXPECT_NE(m.find("only-annotated"), std::string::npos) << m;
  }
  try {
    MediumIndex::load(f.path, "gouache");
    FAIL();
  } catch (const IndexError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("unknown medium 'gouache'"), std::string::npos) << m;
    EXPECT_NE(m.find("charcoal, oil"), std::string::npos) << m;
  }
}

TEST(MediumIndexLoad, LoadedIndexMatchesTheInMemoryOne) {
  TempFile f("same.rblib");
  const auto strokes = test::syntheticSet();
  {
    auto lib = db::Library::create(f.path);
    const auto m = lib.addMedium({0, "oil", "", ""});
    const auto cap = addCapture(lib, m);
    for (const auto& s : strokes) lib.replaceDerived(addShape(lib, m, cap, s.name), derivedOf(s), db::ExemplarState::Extracted);
  }
  const MediumIndex loaded = MediumIndex::load(f.path, "oil");
  const MediumIndex memory = test::indexOf(strokes, "oil");
  ASSERT_EQ(loaded.exemplars().size(), memory.exemplars().size());
  // Lightness goes through 16-bit encoding: statistics agree to a fraction of an L* unit.
  EXPECT_NEAR(loaded.typicalWidth(), memory.typicalWidth(), 0.05);
  for (std::size_t i = 0; i < strokes.size(); ++i) {
    EXPECT_EQ(loaded.exemplars()[i].samples, memory.exemplars()[i].samples);
    EXPECT_NEAR(loaded.exemplars()[i].ink_lightness, memory.exemplars()[i].ink_lightness, 0.2);
  }
}
