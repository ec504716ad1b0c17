// The sidecar format: round trip and clear errors on bad files.
#include <gtest/gtest.h>

#include <fstream>

#include "realbrush/samples/ground_truth.hpp"
#include "test_helpers.hpp"

namespace rs = realbrush::samples;
namespace fs = std::filesystem;

namespace {

rs::SampleManifest smallManifest(const fs::path& dir) {
  rs::SampleManifest m;
  m.dir = dir;
  m.seed = 42;
  m.media = {"oil"};
  m.photos.push_back({"oil/smear-00.jpg", "oil", "pair", 2000, 1333});
  m.photos.push_back({"oil/smear-00-before.jpg", "oil", "before", 2000, 1333});
  rs::SampleExemplar e;
  e.name = "oil-smear-00";
  e.medium = "oil";
  e.role = "smear";
  e.photo_file = "oil/smear-00.jpg";
  e.before_photo_file = "oil/smear-00-before.jpg";
  e.before_shift = {-3, 2};
  e.region = {100, 120, 800, 600};
  e.crossing_angle_deg = 73.5;
  e.rough_spine = {{110.5f, 130.25f}, {300, 340}};
  e.rough_background_spine = {{500, 130}, {520, 700}};
  e.foreground.spine = {{110, 130}, {111, 131}, {112, 132}};
  e.foreground.width = {30, 31, 32};
  e.foreground.mask_file = "oil/gt/oil-smear-00-F.png";
  e.background.spine = {{500, 130}, {500, 131}};
  e.background.width = {50, 50};
  e.background.mask_file = "oil/gt/oil-smear-00-B.png";
  e.smear_operator_file = "oil/gt/oil-smear-00-smear.png";
  m.exemplars.push_back(e);
  return m;
}

void writeText(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

}  // namespace

TEST(SampleManifestFile, RoundTripKeepsEveryField) {
  const auto dir = rs::testing::freshDir("manifest-rt");
  const auto m = smallManifest(dir);
  rs::writeManifest(m, dir / "manifest.json");
  const auto r = rs::readManifest(dir);
  EXPECT_EQ(r.seed, 42u);
  EXPECT_EQ(r.media, m.media);
  ASSERT_EQ(r.photos.size(), 2u);
  EXPECT_EQ(r.photos[1].kind, "before");
  EXPECT_EQ(r.photos[0].height, 1333);
  ASSERT_EQ(r.exemplars.size(), 1u);
  const auto& a = m.exemplars[0];
  const auto& b = r.exemplars[0];
  EXPECT_EQ(b.name, a.name);
  EXPECT_EQ(b.role, a.role);
  EXPECT_EQ(b.before_photo_file, a.before_photo_file);
  EXPECT_EQ(b.before_shift, a.before_shift);
  EXPECT_EQ(b.region, a.region);
  EXPECT_DOUBLE_EQ(b.crossing_angle_deg, a.crossing_angle_deg);
  EXPECT_EQ(b.rough_spine, a.rough_spine);
  EXPECT_EQ(b.rough_background_spine, a.rough_background_spine);
  EXPECT_EQ(b.foreground.spine, a.foreground.spine);
  EXPECT_EQ(b.foreground.width, a.foreground.width);
  EXPECT_EQ(b.background.mask_file, a.background.mask_file);
  EXPECT_EQ(b.smear_operator_file, a.smear_operator_file);
  EXPECT_TRUE(b.smudge_operator_file.empty());
}

TEST(SampleManifestFile, MissingManifestSaysWhereAndWhatToRun) {
  const auto dir = rs::testing::freshDir("manifest-missing");
  try {
    rs::readManifest(dir);
    FAIL();
  } catch (const rs::Error& e) {
    EXPECT_NE(std::string(e.what()).find("manifest.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rb-samples make"), std::string::npos) << e.what();
  }
}

TEST(SampleManifestFile, BadRecordIsRefusedNamingFileAndExemplar) {
  const auto dir = rs::testing::freshDir("manifest-bad");
  auto m = smallManifest(dir);
  m.exemplars[0].foreground.width.pop_back();  // widths no longer match the spine
  rs::writeManifest(m, dir / "manifest.json");
  try {
    rs::readManifest(dir);
    FAIL();
  } catch (const rs::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("manifest.json"), std::string::npos) << what;
    EXPECT_NE(what.find("oil-smear-00"), std::string::npos) << what;
    EXPECT_NE(what.find("width"), std::string::npos) << what;
  }
}

TEST(SampleManifestFile, NewerFormatAndGarbageAreRefused) {
  const auto dir = rs::testing::freshDir("manifest-version");
  writeText(dir / "manifest.json", R"({"format_version": 99, "seed": 1, "media": [], "photos": [], "exemplars": []})");
  EXPECT_THROW(rs::readManifest(dir), rs::Error);
  writeText(dir / "manifest.json", "{not json");
  EXPECT_THROW(rs::readManifest(dir), rs::Error);
  writeText(dir / "manifest.json", R"({"format_version": 1, "seed": 1, "media": [], "photos": [],
    "exemplars": [{"name": "x", "medium": "oil", "role": "glaze"}]})");
  EXPECT_THROW(rs::readManifest(dir), rs::Error);
}

TEST(SampleManifestFile, MaskOfTheWrongSizeIsRefused) {
  const auto dir = rs::testing::freshDir("manifest-mask");
  const auto m = smallManifest(dir);
  fs::create_directories(dir / "oil/gt");
  cv::imwrite((dir / m.exemplars[0].foreground.mask_file).string(), cv::Mat(10, 10, CV_8U, cv::Scalar(255)));
  EXPECT_THROW(rs::readMask(m, m.exemplars[0], m.exemplars[0].foreground.mask_file), rs::Error);
  EXPECT_THROW(rs::readMask(m, m.exemplars[0], m.exemplars[0].background.mask_file), rs::Error);
}
