// rb-samples load: what lands in the media library.
#include <gtest/gtest.h>

#include "realbrush/db/library.hpp"
#include "realbrush/samples/maker.hpp"
#include "test_helpers.hpp"

namespace rs = realbrush::samples;
namespace db = realbrush::db;
namespace fs = std::filesystem;

namespace {

class SampleLoader : public ::testing::Test {
 protected:
  static const rs::SampleManifest& m() { return rs::testing::quickSamples(); }
};

}  // namespace

TEST_F(SampleLoader, PutsEveryPhotoAndExemplarWithItsAnnotationInTheLibrary) {
  const auto lib_file = rs::testing::freshDir("loader-lib") / "s.rblib";
  const auto report = rs::loadSamples({m().dir, lib_file, false});
  EXPECT_EQ(report.media, 3);
  EXPECT_EQ(report.captures, static_cast<int>(m().photos.size()));
  auto lib = db::Library::open(lib_file, db::OpenMode::ReadOnly);
  for (const std::string medium : {"oil", "watercolor", "charcoal"}) {
    const auto med = lib.findMedium(medium);
    ASSERT_TRUE(med) << medium;
    const auto st = lib.stats(med->id);
    int photos = 0;
    for (const auto& p : m().photos) photos += p.medium == medium;
    EXPECT_EQ(st.captures, photos) << medium;
    EXPECT_EQ(st.shape.annotated, 6) << medium;
    EXPECT_EQ(st.smudge.annotated, 2) << medium;
    EXPECT_EQ(st.smear.annotated, medium == "charcoal" ? 0 : 2) << medium;
  }
  for (const auto& e : m().exemplars) {
    const auto med = lib.findMedium(e.medium);
    const auto x = lib.findExemplar(med->id, e.name);
    ASSERT_TRUE(x) << e.name;
    EXPECT_EQ(x->annotation.region, e.region) << e.name;
    EXPECT_EQ(x->annotation.spine, e.rough_spine) << e.name;
    EXPECT_TRUE(x->annotation.mask.empty()) << e.name << ": masks are left to extraction";
    const auto cap = lib.capture(x->capture_id);
    EXPECT_EQ(cap.source, "samples");
    EXPECT_EQ(cap.original_name, e.photo_file);
    EXPECT_EQ(cap.bytes, rs::testing::fileBytes(m().dir / e.photo_file)) << e.name;
    if (e.role == "shape") {
      EXPECT_FALSE(x->annotation.before_capture_id) << e.name;
    } else {
      EXPECT_EQ(x->annotation.background_spine, e.rough_background_spine) << e.name;
      ASSERT_TRUE(x->annotation.before_capture_id) << e.name;
      EXPECT_EQ(lib.capture(*x->annotation.before_capture_id, false).original_name, e.before_photo_file);
    }
  }
}

TEST_F(SampleLoader, SecondLoadIsRefusedAndLeavesTheLibraryAsItWasUnlessReplace) {
  const auto lib_file = rs::testing::freshDir("loader-twice") / "s.rblib";
  rs::loadSamples({m().dir, lib_file, false});
  try {
    rs::loadSamples({m().dir, lib_file, false});
    FAIL() << "expected a refusal";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("--replace"), std::string::npos) << e.what();
  }
  {
    auto lib = db::Library::open(lib_file, db::OpenMode::ReadOnly);
    EXPECT_EQ(lib.media().size(), 3u);
    EXPECT_EQ(lib.stats(lib.findMedium("oil")->id).shape.total(), 6);
  }
  rs::loadSamples({m().dir, lib_file, true});
  auto lib = db::Library::open(lib_file, db::OpenMode::ReadOnly);
  EXPECT_EQ(lib.media().size(), 3u);
  EXPECT_EQ(lib.stats(lib.findMedium("oil")->id).shape.total(), 6) << "replace duplicated exemplars";
}

TEST_F(SampleLoader, MissingPhotoFailsNamingItAndCreatesNoLibrary) {
  const auto dir = rs::testing::freshDir("loader-missing");
  fs::copy(m().dir, dir / "s", fs::copy_options::recursive);
  fs::remove(dir / "s" / m().photos[1].file);
  const auto lib_file = dir / "s.rblib";
  try {
    rs::loadSamples({dir / "s", lib_file, false});
    FAIL() << "expected an error";
  } catch (const rs::Error& e) {
    EXPECT_NE(std::string(e.what()).find(m().photos[1].file), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(lib_file));
}
