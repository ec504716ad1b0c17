// Library: create/open, round trip of every entity and field, constraints, derived records.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "helpers.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;
using rbtest::errorOf;
using rbtest::TempDir;

namespace {

#define EXPECT_ERROR_HAS(stmt, text)                                   \
  do {                                                                 \
    std::string msg_ = errorOf([&] { stmt; });                         \
    EXPECT_NE(msg_.find(text), std::string::npos) << "message: " << msg_; \
  } while (0)

bool sameMat(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || b.empty()) return a.empty() && b.empty();
  return a.type() == b.type() && a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0;
}

cv::Mat mask(int w, int h, std::uint64_t seed) {
  cv::Mat m = rbtest::noiseImage(w, h, CV_8UC1, seed);
  cv::threshold(m, m, 127, 255, cv::THRESH_BINARY);
  return m;
}

}  // namespace

TEST(Library, CreateMakesAnEmptyLibraryAtTheCurrentSchemaVersion) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  EXPECT_EQ(lib.userVersion(), schemaVersion());
  EXPECT_GE(schemaVersion(), 2);
  EXPECT_TRUE(lib.media().empty());
  EXPECT_EQ(lib.file(), dir / "a.rblib");
  EXPECT_TRUE(lib.check().empty());
}

TEST(Library, CreateRefusesAnExistingFile) {
  TempDir dir;
  rbtest::writeFile(dir / "a.rblib", {1, 2, 3});
  EXPECT_ERROR_HAS(Library::create(dir / "a.rblib"), "already exists");
  EXPECT_EQ(rbtest::readFile(dir / "a.rblib").size(), 3u);
}

TEST(Library, OpenOfAMissingFileNamesIt) {
  TempDir dir;
  EXPECT_ERROR_HAS(Library::open(dir / "nope.rblib"), "nope.rblib: no such file");
}

TEST(Library, MediumRoundTripsAndListsByName) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto b = lib.addMedium({0, "watercolour", "wet, granulating", ""});
  auto a = lib.addMedium({0, "charcoal", "", "2020-01-02T03:04:05Z"});
  Medium m = lib.medium(b);
  EXPECT_EQ(m.id, b);
  EXPECT_EQ(m.name, "watercolour");
  EXPECT_EQ(m.description, "wet, granulating");
  EXPECT_EQ(m.created_at.size(), 20u);  // 2026-01-01T00:00:00Z
  EXPECT_EQ(lib.medium(a).created_at, "2020-01-02T03:04:05Z");
  auto all = lib.media();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "charcoal");
  EXPECT_EQ(lib.findMedium("watercolour")->id, b);
  EXPECT_FALSE(lib.findMedium("oil"));
}

TEST(Library, DuplicateMediumNameIsRefusedNamingTheMedium) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  lib.addMedium({0, "oil", "", ""});
  EXPECT_ERROR_HAS(lib.addMedium({0, "oil", "", ""}), "a.rblib: medium 'oil': a medium of that name already exists");
  EXPECT_ERROR_HAS(lib.addMedium({0, "", "", ""}), "name is empty");
  EXPECT_EQ(lib.media().size(), 1u);
}

TEST(Library, RenameAndDeleteMedium) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto s = rbtest::fillSmall(lib, "oil");
  auto other = lib.addMedium({0, "ink", "", ""});
  EXPECT_ERROR_HAS(lib.renameMedium(s.medium, "ink"), "medium 1 'oil': cannot rename to 'ink'");
  lib.renameMedium(s.medium, "oil paint");
  EXPECT_EQ(lib.medium(s.medium).name, "oil paint");
  lib.deleteMedium(s.medium);
  EXPECT_EQ(lib.media().size(), 1u);
  EXPECT_EQ(lib.media()[0].id, other);
  // Cascade: its captures and exemplars are gone.
  EXPECT_ERROR_HAS(lib.capture(s.capture), "no such capture");
  EXPECT_ERROR_HAS(lib.exemplar(s.exemplar), "no such exemplar");
  EXPECT_ERROR_HAS(lib.deleteMedium(999), "medium 999: no such medium");
}

TEST(Library, CalibrationRoundTripsEveryField) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  Calibration c;
  c.name = "sheet A";
  c.white_rgb = {1.25, 1.0, 0.75};
  c.flat_field = rbtest::noiseImage(40, 30, CV_16UC3, 11);
  c.homography = std::array<double, 9>{1.5, 0.1, -3, 0.01, 1.2, 4, 1e-5, 2e-5, 1};
  c.rectified_size = {2100, 2970};
  c.px_per_mm = 10.0;
  c.params_json = R"({"markers":[1,2,3]})";
  auto id = lib.addCalibration(c);
  Calibration r = lib.calibration(id);
  EXPECT_EQ(r.id, id);
  EXPECT_EQ(r.name, c.name);
  EXPECT_EQ(r.white_rgb, c.white_rgb);
  EXPECT_TRUE(sameMat(r.flat_field, c.flat_field));
  EXPECT_EQ(r.homography, c.homography);
  EXPECT_EQ(r.rectified_size, c.rectified_size);
  EXPECT_EQ(r.px_per_mm, c.px_per_mm);
  EXPECT_EQ(r.params_json, c.params_json);
  EXPECT_FALSE(r.created_at.empty());
  Calibration plain;
  auto id2 = lib.addCalibration(plain);
  Calibration r2 = lib.calibration(id2);
  EXPECT_TRUE(r2.flat_field.empty());
  EXPECT_FALSE(r2.homography);
  EXPECT_FALSE(r2.px_per_mm);
  EXPECT_EQ(lib.calibrations().size(), 2u);
  c.white_rgb[1] = -1;
  EXPECT_ERROR_HAS(lib.addCalibration(c), "calibration 'sheet A': white_rgb");
}

TEST(Library, CaptureRoundTripsEveryFieldAndFillsSha256) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto m = lib.addMedium({0, "oil", "", ""});
  auto cal = lib.addCalibration({});
  Capture c;
  c.medium_id = m;
  c.bytes = rbtest::photoBytes(".jpg", 120, 80, 4);
  c.format = "jpeg";
  c.width = 120;
  c.height = 80;
  c.source = "gphoto2";
  c.camera_model = "Canon EOS 80D";
  c.camera_serial = "0123";
  c.port = "usb:001,004";
  c.taken_at = "2026-12-13T10:00:00Z";
  c.original_name = "IMG_0001.JPG";
  c.calibration_id = cal;
  c.metadata_json = R"({"iso":100})";
  auto id = lib.addCapture(c);
  Capture r = lib.capture(id);
  EXPECT_EQ(r.id, id);
  EXPECT_EQ(r.medium_id, m);
  EXPECT_EQ(r.bytes, c.bytes);
  EXPECT_EQ(r.sha256.size(), 64u);
  EXPECT_EQ(r.format, "jpeg");
  EXPECT_EQ(r.width, 120);
  EXPECT_EQ(r.height, 80);
  EXPECT_EQ(r.source, c.source);
  EXPECT_EQ(r.camera_model, c.camera_model);
  EXPECT_EQ(r.camera_serial, c.camera_serial);
  EXPECT_EQ(r.port, c.port);
  EXPECT_EQ(r.taken_at, c.taken_at);
  EXPECT_EQ(r.original_name, c.original_name);
  EXPECT_EQ(r.calibration_id, cal);
  EXPECT_EQ(r.metadata_json, c.metadata_json);
  EXPECT_TRUE(lib.capture(id, false).bytes.empty());
  EXPECT_EQ(lib.captures(m).size(), 1u);
  EXPECT_TRUE(lib.captures(m)[0].bytes.empty());
  EXPECT_EQ(lib.captures(m, true)[0].bytes, c.bytes);
  EXPECT_EQ(lib.findCaptureBySha256(m, r.sha256), id);
  cv::Mat img = lib.decodeCapture(id);
  EXPECT_EQ(img.cols, 120);
  EXPECT_EQ(img.rows, 80);
  EXPECT_EQ(img.type(), CV_8UC3);
  lib.setCaptureCalibration(id, std::nullopt);
  EXPECT_FALSE(lib.capture(id, false).calibration_id);
}

TEST(Library, DuplicateCaptureBytesInOneMediumAreRefusedButAllowedInAnother) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto s = rbtest::fillSmall(lib, "oil", 1);
  Capture c = lib.capture(s.capture);
  c.original_name = "copy.png";
  EXPECT_ERROR_HAS(lib.addCapture(c), "capture 'copy.png': same bytes as capture 1 of medium 1 'oil'");
  c.medium_id = lib.addMedium({0, "ink", "", ""});
  EXPECT_NO_THROW(lib.addCapture(c));
}

TEST(Library, CaptureWithBadFieldsIsRefusedNamingIt) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto m = lib.addMedium({0, "oil", "", ""});
  Capture c;
  c.medium_id = m;
  c.original_name = "x.jpg";
  c.format = "jpeg";
  EXPECT_ERROR_HAS(lib.addCapture(c), "capture 'x.jpg': no bytes");
  c.bytes = {1, 2, 3};
  c.format = "gif";
  EXPECT_ERROR_HAS(lib.addCapture(c), "unknown format 'gif'");
  c.format = "jpeg";
  c.sha256 = std::string(64, 'a');
  EXPECT_ERROR_HAS(lib.addCapture(c), "does not match its bytes");
  c.sha256.clear();
  c.medium_id = 77;
  EXPECT_ERROR_HAS(lib.addCapture(c), "medium 77 does not exist");
  c.medium_id = m;
  c.calibration_id = 5;
  EXPECT_ERROR_HAS(lib.addCapture(c), "calibration 5: no such calibration");
  c.calibration_id.reset();
  c.metadata_json = "[1,";
  EXPECT_ERROR_HAS(lib.addCapture(c), "metadata_json: not valid JSON");
  EXPECT_TRUE(lib.captures(m).empty());
}

TEST(Library, ExemplarAndAnnotationRoundTripEveryField) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto s = rbtest::fillSmall(lib, "oil");
  Capture before;
  before.medium_id = s.medium;
  before.bytes = rbtest::photoBytes(".png", 64, 48, 99);
  before.format = "png";
  auto before_id = lib.addCapture(before);
  Exemplar e;
  e.medium_id = s.medium;
  e.capture_id = s.capture;
  e.role = Role::Smudge;
  e.name = "smudge-07";
  e.state = ExemplarState::Annotated;
  Annotation& a = e.annotation;
  a.region = {2, 3, 30, 20};
  a.spine = {{2.5f, 3.25f}, {10, 11}, {29.75f, 19}};
  a.background_spine = {{0, 0}, {30, 20}};
  a.mask = mask(30, 20, 1);
  a.foreground_mask = mask(30, 20, 2);
  a.background_mask = mask(30, 20, 3);
  a.attenuation_mask = mask(30, 20, 4);
  a.mask_threshold = 62.5;
  a.footprint_density = 0.065;
  a.before_capture_id = before_id;
  a.before_alignment = std::array<double, 9>{1, 0, 2, 0, 1, -3, 0, 0, 1};
  a.extra_json = R"({"tool":"studio"})";
  auto id = lib.addExemplar(e);
  Exemplar r = lib.exemplar(id);
  EXPECT_EQ(r.id, id);
  EXPECT_EQ(r.medium_id, s.medium);
  EXPECT_EQ(r.capture_id, s.capture);
  EXPECT_EQ(r.role, Role::Smudge);
  EXPECT_EQ(r.name, "smudge-07");
  EXPECT_EQ(r.state, ExemplarState::Annotated);
  EXPECT_FALSE(r.created_at.empty());
  const Annotation& b = r.annotation;
  EXPECT_EQ(b.region, a.region);
  EXPECT_EQ(b.spine, a.spine);
  EXPECT_EQ(b.background_spine, a.background_spine);
  EXPECT_TRUE(sameMat(b.mask, a.mask));
  EXPECT_TRUE(sameMat(b.foreground_mask, a.foreground_mask));
  EXPECT_TRUE(sameMat(b.background_mask, a.background_mask));
  EXPECT_TRUE(sameMat(b.attenuation_mask, a.attenuation_mask));
  EXPECT_EQ(b.mask_threshold, a.mask_threshold);
  EXPECT_EQ(b.footprint_density, a.footprint_density);
  EXPECT_EQ(b.before_capture_id, before_id);
  EXPECT_EQ(b.before_alignment, a.before_alignment);
  EXPECT_EQ(b.extra_json, a.extra_json);

  EXPECT_EQ(lib.findExemplar(s.medium, "smudge-07")->id, id);
  EXPECT_EQ(lib.exemplars(s.medium).size(), 2u);
  EXPECT_EQ(lib.exemplars(s.medium, Role::Smudge).size(), 1u);
  EXPECT_EQ(lib.exemplars(s.medium, Role::Smear).size(), 0u);

  Annotation changed = a;
  changed.spine = {{1, 1}, {2, 2}};
  changed.mask = cv::Mat();
  changed.before_capture_id.reset();
  changed.before_alignment.reset();
  changed.mask_threshold.reset();
  changed.footprint_density.reset();
  lib.updateAnnotation(id, changed);
  Exemplar u = lib.exemplar(id);
  EXPECT_EQ(u.annotation.spine, changed.spine);
  EXPECT_TRUE(u.annotation.mask.empty());
  EXPECT_FALSE(u.annotation.before_capture_id);
  EXPECT_FALSE(u.annotation.before_alignment);
  EXPECT_FALSE(u.annotation.mask_threshold);
  EXPECT_FALSE(u.annotation.footprint_density);

  lib.deleteExemplar(id);
  EXPECT_FALSE(lib.findExemplar(s.medium, "smudge-07"));
  EXPECT_ERROR_HAS(lib.deleteExemplar(id), "no such exemplar");
}

TEST(Library, ExemplarConstraintViolationsNameTheRecord) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto s = rbtest::fillSmall(lib, "oil");
  auto ink = rbtest::fillSmall(lib, "ink", 2);
  Exemplar e = lib.exemplar(s.exemplar);
  EXPECT_ERROR_HAS(lib.addExemplar(e), "a.rblib: exemplar 'oil-01': an exemplar of that name already exists in medium 1 'oil'");
  e.name = "oil-02";
  e.capture_id = 999;
  EXPECT_ERROR_HAS(lib.addExemplar(e), "exemplar 'oil-02': capture 999 does not exist");
  e.capture_id = ink.capture;
  EXPECT_ERROR_HAS(lib.addExemplar(e), "capture 2 belongs to medium 2 'ink', not medium 1 'oil'");
  e.capture_id = s.capture;
  e.annotation.before_capture_id = 555;
  EXPECT_ERROR_HAS(lib.addExemplar(e), "before capture 555 does not exist");
  e.annotation.before_capture_id.reset();
  e.annotation.mask = cv::Mat(5, 5, CV_8UC1, cv::Scalar(255));
  EXPECT_ERROR_HAS(lib.addExemplar(e), "exemplar 'oil-02': annotation: mask: is 5x5 but the region is 32x20");
  e.annotation.mask = cv::Mat(20, 32, CV_16UC1, cv::Scalar(255));
  EXPECT_ERROR_HAS(lib.addExemplar(e), "mask: must be CV_8UC1");
  e.annotation.mask = cv::Mat();
  e.annotation.spine = {{std::nanf(""), 1}};
  EXPECT_ERROR_HAS(lib.addExemplar(e), "not finite");
  e.annotation.spine = {};
  e.annotation.footprint_density = 0.9;
  EXPECT_ERROR_HAS(lib.addExemplar(e), "exemplar 'oil-02': annotation: footprint_density must be within 0.01..0.5");
  e.annotation.footprint_density.reset();
  e.role = static_cast<Role>(7);
  EXPECT_ERROR_HAS(lib.addExemplar(e), "invalid Role value 7");
  EXPECT_EQ(lib.exemplars(s.medium).size(), 1u);
}

TEST(Library, RoleAndStateTextsRoundTripAndUnknownTextIsRefused) {
  for (Role r : {Role::Shape, Role::Smear, Role::Smudge}) EXPECT_EQ(roleFromString(toString(r)), r);
  for (ExemplarState s : {ExemplarState::Annotated, ExemplarState::Extracted, ExemplarState::Failed})
    EXPECT_EQ(stateFromString(toString(s)), s);
  EXPECT_ERROR_HAS(roleFromString("blob"), "unknown role 'blob'");
  EXPECT_ERROR_HAS(stateFromString("done"), "unknown exemplar state 'done'");
}

TEST(Library, BadRoleTextInTheFileIsRefusedByTheSchemaAndOnOpen) {
  TempDir dir;
  auto path = dir / "a.rblib";
  {
    auto lib = Library::create(path);
    rbtest::fillSmall(lib);
  }
  // The CHECK constraint refuses it outright...
  EXPECT_THROW(rbtest::rawExec(path, "UPDATE exemplars SET role = 'blob'"), std::runtime_error);
  // ...and a file written with the checks switched off is refused on open (quick_check
  // verifies CHECK constraints), naming the file and the table.
  rbtest::rawExec(path, "PRAGMA ignore_check_constraints = ON; UPDATE exemplars SET role = 'blob'");
  EXPECT_ERROR_HAS(Library::open(path), "a.rblib: damaged file (quick_check: CHECK constraint failed in exemplars)");
}

TEST(Library, ForeignKeyViolationInTheFileIsReportedByCheck) {
  TempDir dir;
  auto path = dir / "a.rblib";
  {
    auto lib = Library::create(path);
    rbtest::fillSmall(lib);
  }
  EXPECT_THROW(rbtest::rawExec(path, "PRAGMA foreign_keys = ON; UPDATE exemplars SET capture_id = 42"),
               std::runtime_error);
  rbtest::rawExec(path, "PRAGMA foreign_keys = OFF; UPDATE exemplars SET capture_id = 42");
  auto lib = Library::open(path);
  auto problems = lib.check();
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems[0].find("exemplars row 1: broken reference to captures"), std::string::npos) << problems[0];
}

TEST(Library, DerivedRecordsReplaceWholesaleAndSetState) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto s = rbtest::fillSmall(lib);
  cv::Mat uv = rbtest::noiseImage(30, 20, CV_16UC3, 8);
  cv::Mat m = mask(30, 20, 9);
  lib.replaceDerived(s.exemplar, {{"uv", uv, ""}, {"mask", m, ""}, {"crop", {}, R"({"x":1,"y":2,"w":30,"h":20})"}},
                     ExemplarState::Extracted);
  EXPECT_EQ(lib.exemplar(s.exemplar).state, ExemplarState::Extracted);
  auto all = lib.derived(s.exemplar);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].name, "crop");  // by name
  EXPECT_TRUE(all[0].image.empty());
  EXPECT_EQ(all[0].json, R"({"x":1,"y":2,"w":30,"h":20})");
  EXPECT_TRUE(sameMat(lib.derivedImage(s.exemplar, "uv"), uv));
  EXPECT_TRUE(sameMat(lib.derived(s.exemplar, "mask")->image, m));
  EXPECT_FALSE(lib.derived(s.exemplar, "nothing"));
  EXPECT_ERROR_HAS(lib.derivedImage(s.exemplar, "crop"), "exemplar 1 'oil-01': derived 'crop': has no image");
  EXPECT_ERROR_HAS(lib.derivedImage(s.exemplar, "zz"), "derived 'zz': no such derived record");

  lib.replaceDerived(s.exemplar, {{"lightness", rbtest::noiseImage(30, 20, CV_16UC1, 3), ""}},
                     ExemplarState::Extracted);
  ASSERT_EQ(lib.derived(s.exemplar).size(), 1u);
  EXPECT_EQ(lib.derived(s.exemplar)[0].name, "lightness");

  lib.markFailed(s.exemplar, "spine leaves the mask");
  Exemplar f = lib.exemplar(s.exemplar);
  EXPECT_EQ(f.state, ExemplarState::Failed);
  EXPECT_EQ(f.failure_reason, "spine leaves the mask");
  EXPECT_TRUE(lib.derived(s.exemplar).empty());
  auto st = lib.stats(s.medium);
  EXPECT_EQ(st.shape.failed, 1);
  EXPECT_EQ(st.shape.total(), 1);

  // New marks make what was derived from the old ones stale: back to annotated, nothing derived.
  lib.replaceDerived(s.exemplar, {{"lightness", rbtest::noiseImage(30, 20, CV_16UC1, 3), ""}},
                     ExemplarState::Extracted);
  Annotation a = lib.exemplar(s.exemplar).annotation;
  a.spine = {{2, 2}, {20, 12}};
  lib.updateAnnotation(s.exemplar, a);
  Exemplar n = lib.exemplar(s.exemplar);
  EXPECT_EQ(n.state, ExemplarState::Annotated);
  EXPECT_TRUE(n.failure_reason.empty());
  EXPECT_TRUE(lib.derived(s.exemplar).empty());
  EXPECT_EQ(n.annotation.spine, a.spine);
}

TEST(Library, BadDerivedItemsAreRefusedAndLeaveThePreviousRecords) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto s = rbtest::fillSmall(lib);
  lib.replaceDerived(s.exemplar, {{"crop", {}, "{}"}}, ExemplarState::Extracted);
  EXPECT_ERROR_HAS(lib.replaceDerived(s.exemplar, {{"uv", cv::Mat(3, 3, CV_32FC2), ""}}, ExemplarState::Extracted),
                   "a.rblib: exemplar 1 'oil-01': derived 'uv': encodePng");
  EXPECT_ERROR_HAS(lib.replaceDerived(s.exemplar, {{"a", {}, "{"}}, ExemplarState::Extracted), "derived 'a': json is not valid JSON");
  EXPECT_ERROR_HAS(lib.replaceDerived(s.exemplar, {{"a", {}, "1"}, {"a", {}, "2"}}, ExemplarState::Extracted),
                   "derived 'a': name given twice");
  EXPECT_ERROR_HAS(lib.replaceDerived(s.exemplar, {{"", {}, "1"}}, ExemplarState::Extracted), "name must be");
  EXPECT_ERROR_HAS(lib.replaceDerived(99, {}, ExemplarState::Extracted), "exemplar 99: no such exemplar");
  ASSERT_EQ(lib.derived(s.exemplar).size(), 1u);
  EXPECT_EQ(lib.derived(s.exemplar)[0].name, "crop");
}

TEST(Library, StatsCountCapturesAndExemplarsByRoleAndState) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto s = rbtest::fillSmall(lib);
  Exemplar e = lib.exemplar(s.exemplar);
  for (int i = 0; i < 5; ++i) {
    e.name = "smear-" + std::to_string(i);
    e.role = Role::Smear;
    auto id = lib.addExemplar(e);
    if (i < 3) lib.replaceDerived(id, {{"crop", {}, "{}"}}, ExemplarState::Extracted);
    if (i == 3) lib.markFailed(id, "no overlap");
  }
  e.name = "smudge-0";
  e.role = Role::Smudge;
  lib.addExemplar(e);
  auto st = lib.stats(s.medium);
  EXPECT_EQ(st.captures, 1);
  EXPECT_EQ(st.shape.annotated, 1);
  EXPECT_EQ(st.smear.extracted, 3);
  EXPECT_EQ(st.smear.failed, 1);
  EXPECT_EQ(st.smear.annotated, 1);
  EXPECT_EQ(st.smear.total(), 5);
  EXPECT_EQ(st.smudge.total(), 1);
  EXPECT_ERROR_HAS(lib.stats(42), "no such medium");
}

TEST(Library, TransactionCommitsAllOrNothing) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  EXPECT_THROW(lib.transaction([&] {
    lib.addMedium({0, "a", "", ""});
    lib.addMedium({0, "b", "", ""});
    throw std::runtime_error("stop");
  }), std::runtime_error);
  EXPECT_TRUE(lib.media().empty());
  lib.transaction([&] {
    lib.addMedium({0, "a", "", ""});
    // A failing inner call rolls back only itself (savepoint); the outer one goes on.
    EXPECT_THROW(lib.addMedium({0, "a", "", ""}), Error);
    lib.addMedium({0, "b", "", ""});
  });
  EXPECT_EQ(lib.media().size(), 2u);
}

TEST(Library, ReadOnlyLibraryRefusesWrites) {
  TempDir dir;
  auto path = dir / "a.rblib";
  { auto lib = Library::create(path); rbtest::fillSmall(lib); }
  auto ro = Library::open(path, OpenMode::ReadOnly);
  EXPECT_EQ(ro.media().size(), 1u);
  EXPECT_ERROR_HAS(ro.addMedium({0, "x", "", ""}), "library is open read-only");
}

TEST(Library, BlobLimitsApplyWhenReading) {
  TempDir dir;
  auto path = dir / "a.rblib";
  {
    auto lib = Library::create(path);
    auto s = rbtest::fillSmall(lib);
    lib.replaceDerived(s.exemplar, {{"uv", rbtest::noiseImage(300, 200, CV_16UC3, 1), ""}}, ExemplarState::Extracted);
  }
  BlobLimits small;
  small.max_image_side = 100;
  auto lib = Library::open(path, OpenMode::ReadWrite, small);
  EXPECT_ERROR_HAS(lib.derivedImage(1, "uv"), "a.rblib: exemplar 1 'oil-01': derived 'uv': png is 300x200, over the 100 px limit");
  BlobLimits tiny;
  tiny.max_blob_bytes = 5000;
  auto lib2 = Library::open(path, OpenMode::ReadWrite, tiny);
  EXPECT_ERROR_HAS(lib2.derivedImage(1, "uv"), "derived 'uv'");
}

TEST(Library, CheckReportsACorruptCaptureAndAFormatMismatchNamingThem) {
  TempDir dir;
  auto path = dir / "a.rblib";
  {
    auto lib = Library::create(path);
    auto s = rbtest::fillSmall(lib);
    Capture c;
    c.medium_id = s.medium;
    auto jpg = rbtest::photoBytes(".jpg", 64, 64, 3);
    c.bytes.assign(jpg.begin(), jpg.begin() + static_cast<long>(jpg.size() / 3));  // cut short
    c.format = "jpeg";
    c.original_name = "cut.jpg";
    lib.addCapture(c);
    c.bytes = rbtest::photoBytes(".png", 16, 16, 4);
    c.format = "jpeg";  // says JPEG, holds a PNG
    c.original_name = "liar.jpg";
    lib.addCapture(c);
    c.bytes = {1, 2, 3, 4, 5};
    c.format = "raw";
    c.original_name = "IMG_1.CR2";
    auto raw = lib.addCapture(c);
    EXPECT_ERROR_HAS(lib.decodeCapture(raw), "capture 4 'IMG_1.CR2': RAW captures are decoded by capture/");
    EXPECT_EQ(lib.sizes(s.medium).raw_captures, 1);
  }
  auto lib = Library::open(path, OpenMode::ReadOnly);
  std::vector<std::pair<int, int>> progress;
  auto problems = lib.check([&](int done, int total) { progress.emplace_back(done, total); });
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("a.rblib: capture 2 'cut.jpg'"), std::string::npos) << problems[0];
  EXPECT_NE(problems[1].find("capture 3 'liar.jpg': stored as jpeg but the bytes are png"), std::string::npos)
      << problems[1];
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back().first, progress.back().second);
  EXPECT_EQ(progress.back().second, 5);  // four captures (RAW counted, not decoded) + one exemplar
}

TEST(Library, CaptureOverTheBlobLimitIsRefusedOnWriteAndRead) {
  TempDir dir;
  auto path = dir / "a.rblib";
  std::vector<std::uint8_t> big(3u << 20, 7);  // 3 MiB
  {
    auto lib = Library::create(path);
    auto m = lib.addMedium({0, "oil", "", ""});
    Capture c;
    c.medium_id = m;
    c.bytes = big;
    c.format = "raw";
    c.original_name = "big.raw";
    lib.addCapture(c);
  }
  BlobLimits lim;
  lim.max_blob_bytes = 1000;
  auto lib = Library::open(path, OpenMode::ReadWrite, lim);
  // SQLite itself refuses to load it (its length limit is set just above ours)...
  EXPECT_ERROR_HAS(lib.capture(1), "a.rblib: capture 1");
  EXPECT_NO_THROW(lib.capture(1, false));
  Capture c;
  c.medium_id = 1;
  c.bytes = std::vector<std::uint8_t>(2000, 1);
  c.format = "raw";
  c.original_name = "also-big.raw";
  // ...and the write path checks our limit with a clear message.
  EXPECT_ERROR_HAS(lib.addCapture(c), "capture 'also-big.raw': 2000 bytes, over the 1000 byte limit");
}

TEST(Library, MovedLibraryKeepsWorking) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  rbtest::fillSmall(lib);
  Library moved = std::move(lib);
  EXPECT_EQ(moved.media().size(), 1u);
  Library other = Library::create(dir / "b.rblib");
  other = std::move(moved);
  EXPECT_EQ(other.file(), dir / "a.rblib");
  EXPECT_EQ(other.stats(1).shape.annotated, 1);
}

TEST(Library, CheckReportsBadSpineJsonAndBadDerivedJsonNamingTheExemplar) {
  TempDir dir;
  auto path = dir / "a.rblib";
  {
    auto lib = Library::create(path);
    auto s = rbtest::fillSmall(lib);
    lib.replaceDerived(s.exemplar, {{"vectorization", {}, "{\"version\":1}"}}, ExemplarState::Extracted);
  }
  rbtest::rawExec(path, "UPDATE annotations SET spine = '[[1,2],[3]]'; UPDATE derived SET json = '{oops'");
  auto lib = Library::open(path);
  EXPECT_ERROR_HAS(lib.exemplar(1), "a.rblib: exemplar 1 'oil-01': spine: point 1: expected [x, y]");
  auto problems = lib.check();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("exemplar 1 'oil-01': spine: point 1"), std::string::npos) << problems[0];
  EXPECT_NE(problems[1].find("exemplar 1 'oil-01': derived 'vectorization': json is not valid JSON"),
            std::string::npos) << problems[1];
}

// Suspect (issue 12): extracted but over a quality limit; not Extracted until accepted.
TEST(Library, SuspectExemplarKeepsItsReasonUntilAcceptedAndReextractionClearsIt) {
  TempDir dir;
  auto lib = Library::create(dir / "s.rblib");
  const auto s = rbtest::fillSmall(lib, "ink");
  const std::vector<Derived> items{{"quality", {}, R"({"stroke":{"spine_offset":0.4}})"}};
  EXPECT_NE(errorOf([&] { lib.replaceDerived(s.exemplar, items, ExemplarState::Suspect); }).find("needs a reason"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { lib.acceptExemplar(s.exemplar); }).find("is not suspect"), std::string::npos)
      << "an annotated exemplar is not accepted";
  lib.replaceDerived(s.exemplar, items, ExemplarState::Suspect, "spine runs 40% of the stroke's width off");
  Exemplar e = lib.exemplar(s.exemplar);
  EXPECT_EQ(e.state, ExemplarState::Suspect);
  EXPECT_EQ(e.suspect_reason, "spine runs 40% of the stroke's width off");
  EXPECT_EQ(e.failure_reason, "");
  EXPECT_FALSE(e.accepted);
  EXPECT_EQ(lib.stats(s.medium).shape.suspect, 1);
  EXPECT_EQ(lib.stats(s.medium).shape.extracted, 0);
  EXPECT_EQ(lib.exemplars(s.medium).at(0).state, ExemplarState::Suspect);
  ASSERT_TRUE(lib.derived(s.exemplar, "quality"));

  lib.acceptExemplar(s.exemplar);
  e = lib.exemplar(s.exemplar);
  EXPECT_EQ(e.state, ExemplarState::Extracted) << "accepted: painted with";
  EXPECT_TRUE(e.accepted);
  EXPECT_EQ(e.suspect_reason, "spine runs 40% of the stroke's width off") << "the reason is kept";
  EXPECT_EQ(lib.stats(s.medium).shape.extracted, 1);
  EXPECT_NE(errorOf([&] { lib.acceptExemplar(s.exemplar); }).find("is not suspect"), std::string::npos);

  lib.replaceDerived(s.exemplar, items, ExemplarState::Extracted);
  e = lib.exemplar(s.exemplar);
  EXPECT_EQ(e.state, ExemplarState::Extracted);
  EXPECT_EQ(e.suspect_reason, "") << "a clean extraction clears the reason";
  EXPECT_FALSE(e.accepted);
  lib.replaceDerived(s.exemplar, items, ExemplarState::Suspect, "3 pairs of ribs cross");
  Annotation a = lib.exemplar(s.exemplar).annotation;
  lib.updateAnnotation(s.exemplar, a);
  e = lib.exemplar(s.exemplar);
  EXPECT_EQ(e.state, ExemplarState::Annotated) << "new marks: judged again at the next extraction";
  EXPECT_EQ(e.suspect_reason, "");
}

TEST(Library, SuspectStateAndAcceptanceTravelWithExportAndDeleteExemplarRemovesOne) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  const auto s = rbtest::fillSmall(lib, "ink");
  lib.replaceDerived(s.exemplar, {{"quality", {}, "{}"}}, ExemplarState::Suspect, "ribs reach only 60% of the mask");
  lib.exportMedium(s.medium, dir / "b.rblib");
  {
    auto b = Library::open(dir / "b.rblib");
    const auto m = b.findMedium("ink");
    ASSERT_TRUE(m);
    const auto e = b.findExemplar(m->id, "ink-01");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->state, ExemplarState::Suspect);
    EXPECT_EQ(e->suspect_reason, "ribs reach only 60% of the mask");
    b.acceptExemplar(e->id);
  }
  {
    auto c = Library::create(dir / "c.rblib");
    c.importFrom(dir / "b.rblib");
    const auto e = c.findExemplar(c.findMedium("ink")->id, "ink-01");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->state, ExemplarState::Extracted);
    EXPECT_TRUE(e->accepted);
    c.deleteExemplar(e->id);
    EXPECT_FALSE(c.findExemplar(c.findMedium("ink")->id, "ink-01"));
    EXPECT_TRUE(c.derived(e->id).empty()) << "its derived records go with it";
  }
}
