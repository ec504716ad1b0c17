// The full sample set made by the samples.generate fixture (REALBRUSH_SAMPLES_DIR) and the
// library samples.load made from it: counts, geometry and the simple-extraction promise.
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>

#include "realbrush/db/library.hpp"
#include "realbrush/samples/maker.hpp"
#include "simple_extraction.hpp"
#include "test_helpers.hpp"

namespace rs = realbrush::samples;
namespace db = realbrush::db;
namespace fs = std::filesystem;

namespace {

fs::path samplesDir() {
  const char* dir = std::getenv("REALBRUSH_SAMPLES_DIR");
  if (!dir) throw std::runtime_error("REALBRUSH_SAMPLES_DIR is not set (run through ctest)");
  return dir;
}

struct Counts { int shape = 0, smear = 0, smudge = 0; };

std::map<std::string, Counts> countByMedium(const rs::SampleManifest& m) {
  std::map<std::string, Counts> c;
  for (const auto& e : m.exemplars) {
    auto& k = c[e.medium];
    k.shape += e.role == "shape";
    k.smear += e.role == "smear";
    k.smudge += e.role == "smudge";
  }
  return c;
}

}  // namespace

TEST(FullSampleSet, MeetsTheMinimumCountsPerMediumAndRole) {
  const auto m = rs::readManifest(samplesDir());
  const auto c = countByMedium(m);
  ASSERT_EQ(c.size(), 3u);
  for (const auto& [medium, k] : c) {
    EXPECT_GE(k.shape, 24) << medium;
    EXPECT_GE(k.smudge, 10) << medium;
    if (medium != "charcoal") {
      EXPECT_GE(k.smear, 10) << medium;
    }
  }
  int single = 0, sheets = 0;
  for (const auto& p : m.photos) {
    if (p.kind != "shapes") continue;
    int n = 0;
    for (const auto& e : m.exemplars) n += e.photo_file == p.file;
    (n == 1 ? single : sheets)++;
    EXPECT_EQ(p.width, 3000);
    EXPECT_EQ(p.height, 2000);
  }
  EXPECT_GE(single, 3 * 3);
  EXPECT_GE(sheets, 3 * 3);
}

TEST(FullSampleSet, CrossingAnglesSpanThirtyToOneHundredFiftyDegrees) {
  const auto m = rs::readManifest(samplesDir());
  double lo = 180, hi = 0;
  for (const auto& e : m.exemplars) {
    if (e.role != "smear") continue;
    lo = std::min(lo, e.crossing_angle_deg);
    hi = std::max(hi, e.crossing_angle_deg);
  }
  EXPECT_LT(lo, 45);
  EXPECT_GT(hi, 135);
  EXPECT_GE(lo, 30);
  EXPECT_LE(hi, 150);
}

TEST(FullSampleSet, SimpleExtractionRecoversEveryShapeMask) {
  const auto m = rs::readManifest(samplesDir());
  double worst = 1;
  std::string worst_name;
  for (const auto& e : m.exemplars) {
    if (e.role != "shape") continue;
    const double v = rs::testing::iou(rs::testing::simpleStrokeMask(rs::testing::photoRegion(m, e)),
                                      rs::readMask(m, e, e.foreground.mask_file));
    if (v < worst) { worst = v; worst_name = e.name; }
  }
  EXPECT_GE(worst, 0.95) << worst_name;
}

TEST(FullSampleLibrary, HoldsTheManifestsCountsPerMediumAndRole) {
  const auto m = rs::readManifest(samplesDir());
  const auto c = countByMedium(m);
  auto lib = db::Library::open(samplesDir() / "samples.rblib", db::OpenMode::ReadOnly);
  ASSERT_EQ(lib.media().size(), 3u);
  for (const auto& [medium, k] : c) {
    const auto med = lib.findMedium(medium);
    ASSERT_TRUE(med) << medium;
    const auto st = lib.stats(med->id);
    EXPECT_EQ(st.shape.total(), k.shape) << medium;
    EXPECT_EQ(st.smear.total(), k.smear) << medium;
    EXPECT_EQ(st.smudge.total(), k.smudge) << medium;
    int photos = 0;
    for (const auto& p : m.photos) photos += p.medium == medium;
    EXPECT_EQ(st.captures, photos) << medium;
  }
}
