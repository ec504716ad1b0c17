// The generated sample media (tests/samples fixture sample_photos): every "shapes" sheet splits
// into exactly its painted strokes, each found region holding one true stroke region's centre.
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>

#include "helpers.hpp"
#include "realbrush/capture/import.hpp"
#include "realbrush/capture/split.hpp"
#include "realbrush/samples/ground_truth.hpp"

using namespace capture_test;
namespace rc = realbrush::capture;
namespace db = realbrush::db;
namespace samples = realbrush::samples;

TEST(SampleSheets, EveryShapesSheetSplitsIntoItsStrokes) {
  const char* dir = std::getenv("REALBRUSH_SAMPLES_DIR");
  ASSERT_NE(dir, nullptr) << "REALBRUSH_SAMPLES_DIR must point at the generated samples";
  const samples::SampleManifest m = samples::readManifest(dir);
  std::map<std::string, std::vector<cv::Rect>> truth;
  for (const auto& e : m.exemplars)
    if (e.role == "shape") truth[e.photo_file].push_back(e.region);
  int sheets = 0;
  for (const auto& p : m.photos) {
    if (p.kind != "shapes") continue;
    ++sheets;
    TestLibrary t;
    const auto o = rc::importFile(t.lib, t.medium, m.dir / p.file);
    ASSERT_EQ(o.status, rc::ImportOutcome::Status::Imported) << o.message;
    const auto res = rc::splitCapture(t.lib, *o.capture_id, db::Role::Shape, "s");
    const auto& want = truth[p.file];
    EXPECT_EQ(res.regions.size(), want.size()) << p.file;
    for (const cv::Rect& r : want) {
      const cv::Point c(r.x + r.width / 2, r.y + r.height / 2);
      const auto n = std::count_if(res.regions.begin(), res.regions.end(), [&](const cv::Rect& f) { return f.contains(c); });
      EXPECT_EQ(n, 1) << p.file << ": true region " << r;
    }
  }
  EXPECT_GT(sheets, 0) << "the manifest lists no shapes sheets";
}
