// Export one medium into a new file, import media from another file: ids remapped, every
// record carried, name clashes refused unless renaming is allowed, nothing half done.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "helpers.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;
using rbtest::errorOf;
using rbtest::TempDir;

namespace {

/// Two media; "oil" has a calibrated capture, a before photo, a pair with masks, derived data.
struct Source {
  std::int64_t oil = 0, ink = 0, cal = 0, photo = 0, before = 0, pair = 0;
};

Source fill(Library& lib) {
  Source s;
  auto ink = rbtest::fillSmall(lib, "ink", 50);  // ids 1: make "oil" ids differ from 1
  s.ink = ink.medium;
  s.oil = lib.addMedium({0, "oil", "thick", ""});
  Calibration cal;
  cal.name = "sheet";
  cal.white_rgb = {1.1, 1.0, 0.9};
  cal.homography = std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1};
  s.cal = lib.addCalibration(cal);
  Capture c;
  c.medium_id = s.oil;
  c.bytes = rbtest::photoBytes(".jpg", 80, 60, 7);
  c.format = "jpeg";
  c.width = 80;
  c.height = 60;
  c.calibration_id = s.cal;
  c.original_name = "after.jpg";
  s.photo = lib.addCapture(c);
  c.bytes = rbtest::photoBytes(".jpg", 80, 60, 8);
  c.original_name = "before.jpg";
  s.before = lib.addCapture(c);
  Exemplar e;
  e.medium_id = s.oil;
  e.capture_id = s.photo;
  e.role = Role::Smear;
  e.name = "smear-1";
  e.annotation.region = {0, 0, 40, 30};
  e.annotation.spine = {{1, 1}, {39, 29}};
  e.annotation.foreground_mask = cv::Mat(30, 40, CV_8UC1, cv::Scalar(255));
  e.annotation.before_capture_id = s.before;
  s.pair = lib.addExemplar(e);
  lib.replaceDerived(s.pair, {{"uv", rbtest::noiseImage(40, 30, CV_16UC3, 2), ""}, {"crop", {}, "{\"x\":0}"}},
                     ExemplarState::Extracted);
  return s;
}

void expectSameMedium(const Library& a, std::int64_t ma, const Library& b, std::int64_t mb) {
  EXPECT_EQ(a.medium(ma).description, b.medium(mb).description);
  auto ca = a.captures(ma, true), cb = b.captures(mb, true);
  ASSERT_EQ(ca.size(), cb.size());
  for (std::size_t i = 0; i < ca.size(); ++i) {
    EXPECT_EQ(ca[i].bytes, cb[i].bytes);
    EXPECT_EQ(ca[i].sha256, cb[i].sha256);
    EXPECT_EQ(ca[i].original_name, cb[i].original_name);
    EXPECT_EQ(ca[i].calibration_id.has_value(), cb[i].calibration_id.has_value());
    if (cb[i].calibration_id) {  // same calibration values behind the new id
      EXPECT_EQ(b.calibration(*cb[i].calibration_id).white_rgb, a.calibration(*ca[i].calibration_id).white_rgb);
      EXPECT_EQ(b.calibration(*cb[i].calibration_id).homography, a.calibration(*ca[i].calibration_id).homography);
    }
  }
  auto ea = a.exemplars(ma), eb = b.exemplars(mb);
  ASSERT_EQ(ea.size(), eb.size());
  for (std::size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].name, eb[i].name);
    EXPECT_EQ(ea[i].role, eb[i].role);
    EXPECT_EQ(ea[i].state, eb[i].state);
    EXPECT_EQ(ea[i].annotation.spine, eb[i].annotation.spine);
    EXPECT_EQ(ea[i].annotation.foreground_mask.size(), eb[i].annotation.foreground_mask.size());
    // The capture and "before" references point at the copies of the same photos.
    EXPECT_EQ(a.capture(ea[i].capture_id).sha256, b.capture(eb[i].capture_id).sha256);
    ASSERT_EQ(ea[i].annotation.before_capture_id.has_value(), eb[i].annotation.before_capture_id.has_value());
    if (ea[i].annotation.before_capture_id) {
      EXPECT_EQ(a.capture(*ea[i].annotation.before_capture_id).sha256,
                b.capture(*eb[i].annotation.before_capture_id).sha256);
    }
    auto da = a.derived(ea[i].id), db = b.derived(eb[i].id);
    ASSERT_EQ(da.size(), db.size());
    for (std::size_t k = 0; k < da.size(); ++k) {
      EXPECT_EQ(da[k].name, db[k].name);
      EXPECT_EQ(da[k].json, db[k].json);
      if (!da[k].image.empty()) {
        EXPECT_EQ(cv::norm(da[k].image, db[k].image, cv::NORM_INF), 0.0);
      }
    }
  }
}

}  // namespace

TEST(Transfer, ExportWritesOneMediumIntoANewStandaloneFile) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  Source s = fill(lib);
  lib.exportMedium(s.oil, dir / "oil.rblib");
  // Self-contained: the WAL was folded into the file before it was moved in place.
  EXPECT_FALSE(std::filesystem::exists(dir / "oil.rblib-wal"));
  auto out = Library::open(dir / "oil.rblib", OpenMode::ReadOnly);
  ASSERT_EQ(out.media().size(), 1u);
  EXPECT_EQ(out.media()[0].name, "oil");
  EXPECT_EQ(out.calibrations().size(), 1u);  // only the referenced one
  expectSameMedium(lib, s.oil, out, out.media()[0].id);
  EXPECT_TRUE(out.check().empty());
}

TEST(Transfer, ExportRefusesAnExistingDestinationAndLeavesIt) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  Source s = fill(lib);
  rbtest::writeFile(dir / "taken.rblib", {'x'});
  std::string msg = errorOf([&] { lib.exportMedium(s.oil, dir / "taken.rblib"); });
  EXPECT_NE(msg.find("taken.rblib: already exists"), std::string::npos) << msg;
  EXPECT_EQ(rbtest::readFile(dir / "taken.rblib").size(), 1u);
  msg = errorOf([&] { lib.exportMedium(999, dir / "x.rblib"); });
  EXPECT_NE(msg.find("medium 999: no such medium"), std::string::npos) << msg;
  // No temp files left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 2 + (std::filesystem::exists(dir / "a.rblib-wal") ? 1 : 0) +
                       (std::filesystem::exists(dir / "a.rblib-shm") ? 1 : 0));
}

TEST(Transfer, ImportMergesAllMediaWithRemappedIds) {
  TempDir dir;
  auto src = Library::create(dir / "src.rblib");
  Source s = fill(src);
  auto dst = Library::create(dir / "dst.rblib");
  rbtest::fillSmall(dst, "charcoal", 77);  // occupies ids, so remapping must happen
  dst.addCalibration({});
  auto ids = dst.importFrom(dir / "src.rblib");
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_EQ(dst.media().size(), 3u);
  auto oil = dst.findMedium("oil");
  ASSERT_TRUE(oil);
  expectSameMedium(src, s.oil, dst, oil->id);
  expectSameMedium(src, s.ink, dst, dst.findMedium("ink")->id);
  EXPECT_EQ(dst.calibrations().size(), 2u);
  EXPECT_TRUE(dst.check().empty());
}

TEST(Transfer, ImportNameClashIsRefusedWholeUnlessRenamingIsAllowed) {
  TempDir dir;
  auto src = Library::create(dir / "src.rblib");
  fill(src);
  auto dst = Library::create(dir / "dst.rblib");
  rbtest::fillSmall(dst, "oil", 77);
  std::string msg = errorOf([&] { dst.importFrom(dir / "src.rblib"); });
  EXPECT_NE(msg.find("dst.rblib: import of"), std::string::npos) << msg;
  EXPECT_NE(msg.find("medium 'oil' already exists here"), std::string::npos) << msg;
  // One transaction: "ink" (listed before "oil") was not half-imported.
  EXPECT_EQ(dst.media().size(), 1u);
  auto ids = dst.importFrom(dir / "src.rblib", {.allow_rename = true});
  EXPECT_EQ(ids.size(), 2u);
  ASSERT_TRUE(dst.findMedium("oil (2)"));
  EXPECT_EQ(dst.stats(dst.findMedium("oil (2)")->id).smear.extracted, 1);
  dst.importFrom(dir / "src.rblib", {.allow_rename = true});
  EXPECT_TRUE(dst.findMedium("oil (3)"));
  EXPECT_TRUE(dst.findMedium("ink (2)"));
}

TEST(Transfer, ImportOfABadFileOrItselfIsRefused) {
  TempDir dir;
  auto dst = Library::create(dir / "dst.rblib");
  rbtest::writeFile(dir / "junk.rblib", {'n', 'o', 'p', 'e'});
  std::string msg = errorOf([&] { dst.importFrom(dir / "junk.rblib"); });
  EXPECT_NE(msg.find("junk.rblib is not a RealBrush library"), std::string::npos) << msg;
  msg = errorOf([&] { dst.importFrom(dir / "dst.rblib"); });
  EXPECT_NE(msg.find("cannot import a library into itself"), std::string::npos) << msg;
}

TEST(Transfer, ImportRefusesOversizedImageBlobsBeforeCopying) {
  TempDir dir;
  {
    auto src = Library::create(dir / "src.rblib");
    fill(src);
  }
  // Plant a derived image whose PNG header claims 100000x100000.
  auto png = encodePng(cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)));
  png[16] = 0; png[17] = 1; png[18] = 0x86; png[19] = 0xa0;
  png[20] = 0; png[21] = 1; png[22] = 0x86; png[23] = 0xa0;
  std::string hex;
  for (auto b : png) { char h[3]; std::snprintf(h, 3, "%02x", b); hex += h; }
  rbtest::rawExec(dir / "src.rblib", "UPDATE derived SET image = x'" + hex + "' WHERE name = 'uv'");
  auto dst = Library::create(dir / "dst.rblib");
  std::string msg = errorOf([&] { dst.importFrom(dir / "src.rblib"); });
  EXPECT_NE(msg.find("src.rblib: exemplar"), std::string::npos) << msg;
  EXPECT_NE(msg.find("100000x100000"), std::string::npos) << msg;
  EXPECT_TRUE(dst.media().empty());
}
