// Issue 18: one exemplar row that fails db's read checks (a reason past its limit, a mask
// blob that is not an image) is skipped and named; its medium still indexes and paints with
// the rest (before, Library::exemplars threw for the whole medium).
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <sqlite3.h>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "synthetic_media.hpp"

namespace db = realbrush::db;
namespace rt = realbrush::runtime;
namespace fs = std::filesystem;

namespace {
std::vector<db::Derived> derivedOf(const realbrush::test::SyntheticStroke& s) {
  cv::Mat uv(s.L.size(), CV_32FC2, cv::Scalar(0.5f, 0.f));
  return {{rt::derived::kCrop, {}, R"({"x":0,"y":0,"w":1,"h":1})"},
          {rt::derived::kLightness, rt::derived::encodeLightness(s.L), ""},
          {rt::derived::kMask, s.mask, ""},
          {rt::derived::kUV, rt::derived::encodeUV(uv), ""},
          {rt::derived::kVectorization, {}, rt::derived::toJson(s.vec).dump()}};
}
}  // namespace

TEST(HardeningListing, AnUnreadableExemplarRowIsSkippedAndNamedTheMediumStillPaints) {
  const fs::path dir = fs::temp_directory_path() / ("rb-listing-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "lib.rblib";
  const auto strokes = realbrush::test::syntheticSet();
  {
    auto lib = db::Library::create(file);
    const auto m = lib.addMedium({0, "oil", "", ""});
    db::Capture c;
    c.medium_id = m;
    c.bytes = db::encodePng(cv::Mat(16, 16, CV_8UC3, cv::Scalar(240, 240, 240)));
    c.format = "png";
    c.width = c.height = 16;
    c.original_name = "paper.png";
    const auto cap = lib.addCapture(c);
    int k = 0;
    for (const char* name : {"good-1", "long-reason", "good-2", "garbage-mask"}) {
      db::Exemplar e;
      e.medium_id = m;
      e.capture_id = cap;
      e.name = name;
      e.annotation.region = cv::Rect(0, 0, 16, 16);
      e.annotation.spine = {{1, 1}, {10, 10}};
      lib.replaceDerived(lib.addExemplar(e), derivedOf(strokes[static_cast<std::size_t>(k++)]), db::ExemplarState::Extracted);
    }
  }
  // An accepted suspect exemplar is painted with; its reason is past the 16 KiB read limit.
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw,
                         "UPDATE exemplars SET suspect_reason = replace(hex(zeroblob(20000)), '0', 'x'), accepted = 1 "
                         "WHERE name = 'long-reason';"
                         "UPDATE annotations SET mask = x'89504e470d0a1a0a0000' "
                         "WHERE exemplar_id = (SELECT id FROM exemplars WHERE name = 'garbage-mask');",
                         nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(raw);

  rt::IndexParams params;
  params.use_cache = false;
  const rt::MediumIndex idx = rt::MediumIndex::load(file, "oil", params);
  const auto ex = idx.exemplars();
  ASSERT_EQ(ex.size(), 2u);
  EXPECT_EQ(ex[0].name, "good-1");
  EXPECT_EQ(ex[1].name, "good-2");
  const auto named = [&](const std::string& name, const std::string& cause) {
    for (const auto& s : idx.skipped())
      if (s.find("'" + name + "'") != std::string::npos && s.find(cause) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(named("long-reason", "suspect_reason: stored text is 40000 bytes")) << ::testing::PrintToString(idx.skipped());
  EXPECT_TRUE(named("garbage-mask", "mask")) << ::testing::PrintToString(idx.skipped());
  EXPECT_EQ(idx.skipped().size(), 2u) << ::testing::PrintToString(idx.skipped());

  // Painting with the medium works and warns about each skipped row.
  rt::LibraryIndex lib(file, params);
  rt::Script script;
  script.width = 300;
  script.height = 200;
  rt::ScriptStroke a;
  a.medium = "oil";
  a.points = realbrush::test::line({30, 60}, {270, 120});
  script.strokes = {a};
  rt::TiledCanvas canvas({300, 200}, script.paper);
  const rt::PaintReport r = rt::paintScript(script, lib, canvas);
  ASSERT_EQ(r.strokes.size(), 1u);
  EXPECT_FALSE(r.strokes[0].segments.empty());
  int warned = 0;
  for (const auto& w : r.warnings) warned += w.find("'long-reason'") != std::string::npos || w.find("'garbage-mask'") != std::string::npos;
  EXPECT_EQ(warned, 2) << ::testing::PrintToString(r.warnings);
  std::error_code ec;
  fs::remove_all(dir, ec);
}
