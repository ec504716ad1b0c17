// The sample-media maker on its quick subset: determinism, ground truth that agrees with the
// photos, and the promise that a simple extraction recovers the stroke masks.
#include <gtest/gtest.h>

#include <set>

#include "realbrush/samples/maker.hpp"
#include "simple_extraction.hpp"
#include "test_helpers.hpp"

namespace rs = realbrush::samples;
namespace fs = std::filesystem;
using namespace rs::testing;

namespace {

/// The quick set of all three media (made once, see quickSamples).
class QuickSamples : public ::testing::Test {
 protected:
  static const rs::SampleManifest& m() { return quickSamples(); }
};

const rs::SamplePhoto& photoOf(const rs::SampleManifest& m, const std::string& file) {
  for (const auto& p : m.photos)
    if (p.file == file) return p;
  throw std::runtime_error("no photo " + file);
}

}  // namespace

TEST(SampleMaker, SameSeedGivesByteIdenticalFilesAndOtherSeedDiffers) {
  rs::MakeOptions o;
  o.media = {"oil"};
  o.quick = true;
  o.out = freshDir("det-a");
  const auto a = rs::makeSamples(o);
  o.out = freshDir("det-b");
  const auto b = rs::makeSamples(o);
  o.out = freshDir("det-c");
  o.seed = 8;
  const auto c = rs::makeSamples(o);
  ASSERT_EQ(a.photos.size(), b.photos.size());
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a.dir)) {
    if (!entry.is_regular_file()) continue;
    const auto rel = fs::relative(entry.path(), a.dir);
    ASSERT_TRUE(fs::exists(b.dir / rel)) << rel;
    EXPECT_EQ(fileBytes(entry.path()), fileBytes(b.dir / rel)) << rel << " differs between runs";
    ++compared;
  }
  EXPECT_GT(compared, 10);
  EXPECT_NE(fileBytes(a.dir / a.photos[0].file), fileBytes(c.dir / c.photos[0].file))
      << "seed 8 made the same photo as seed 7";
}

TEST(SampleMaker, UnknownMediumIsRefusedNamingIt) {
  rs::MakeOptions o;
  o.out = freshDir("bad-medium");
  o.media = {"oil", "gouache"};
  try {
    rs::makeSamples(o);
    FAIL() << "expected an error";
  } catch (const rs::Error& e) {
    EXPECT_NE(std::string(e.what()).find("gouache"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(o.out / "manifest.json"));
}

TEST_F(QuickSamples, EveryMediumHasShapesSmudgesAndWetMediaHaveSmears) {
  for (const std::string medium : {"oil", "watercolor", "charcoal"}) {
    int shape = 0, smear = 0, smudge = 0;
    for (const auto& e : m().exemplars) {
      if (e.medium != medium) continue;
      shape += e.role == "shape";
      smear += e.role == "smear";
      smudge += e.role == "smudge";
    }
    EXPECT_EQ(shape, 6) << medium;
    EXPECT_EQ(smudge, 2) << medium;
    EXPECT_EQ(smear, medium == "charcoal" ? 0 : 2) << medium;
  }
}

TEST_F(QuickSamples, MasksAreNonEmptyInsideTheRegionAndClearOfThePhotoEdge) {
  for (const auto& e : m().exemplars) {
    const auto& photo = photoOf(m(), e.photo_file);
    EXPECT_TRUE((e.region & cv::Rect(0, 0, photo.width, photo.height)) == e.region) << e.name;
    std::vector<std::string> masks = {e.foreground.mask_file};
    if (e.role != "shape") masks.push_back(e.background.mask_file);
    for (const auto& file : masks) {
      const cv::Mat mask = rs::readMask(m(), e, file);
      EXPECT_GT(cv::countNonZero(mask), 500) << e.name << " " << file;
      const cv::Rect box = cv::boundingRect(mask) + e.region.tl();
      EXPECT_GE(box.x, 20) << e.name;
      EXPECT_GE(box.y, 20) << e.name;
      EXPECT_LE(box.br().x, photo.width - 20) << e.name;
      EXPECT_LE(box.br().y, photo.height - 20) << e.name;
      // The mask does not touch the region's border: the region holds the whole stroke.
      EXPECT_GT(box.x, e.region.x) << e.name;
      EXPECT_LT(box.br().x, e.region.br().x) << e.name;
    }
  }
}

namespace {
/// Fraction of every 10th spine point that falls inside the mask.
double fractionInside(const std::vector<cv::Point2f>& spine, const cv::Mat& mask, cv::Point origin) {
  int inside = 0, total = 0;
  for (size_t i = 0; i < spine.size(); i += 10) {
    const cv::Point p = cv::Point(cvRound(spine[i].x), cvRound(spine[i].y)) - origin;
    ++total;
    if (p.inside(cv::Rect(0, 0, mask.cols, mask.rows)) && mask.at<std::uint8_t>(p) != 0) ++inside;
  }
  return total ? static_cast<double>(inside) / total : 0;
}
}  // namespace

TEST_F(QuickSamples, SpinesRunInsideTheirStrokes) {
  for (const auto& e : m().exemplars) {
    const cv::Mat F = rs::readMask(m(), e, e.foreground.mask_file);
    // Dry-brush gaps leave a few spine points bare; a smudge path runs on past its fading
    // trail and starts just before the pigment.
    EXPECT_GT(fractionInside(e.foreground.spine, F, e.region.tl()), e.role == "smudge" ? 0.3 : 0.7)
        << e.name;
    if (e.role != "shape") {
      const cv::Mat B = rs::readMask(m(), e, e.background.mask_file);
      EXPECT_GT(fractionInside(e.background.spine, B, e.region.tl()), 0.9) << e.name;
    }
    EXPECT_GE(e.rough_spine.size(), 8u) << e.name;
  }
}

TEST_F(QuickSamples, SimpleExtractionRecoversShapeAndSmearMasks) {
  for (const auto& e : m().exemplars) {
    if (e.role == "smudge") continue;  // a smudge trail fades out: no sharp edge to promise
    cv::Mat truth = rs::readMask(m(), e, e.foreground.mask_file);
    if (e.role == "smear") truth |= rs::readMask(m(), e, e.background.mask_file);
    const double v = iou(simpleStrokeMask(photoRegion(m(), e)), truth);
    EXPECT_GE(v, 0.95) << e.name;
  }
}

TEST_F(QuickSamples, SmearDragsBluePastTheOverlapInsideTheRedStrokeOnly) {
  int checked = 0;
  for (const auto& e : m().exemplars) {
    if (e.role != "smear") continue;
    ++checked;
    const cv::Mat F = rs::readMask(m(), e, e.foreground.mask_file);
    const cv::Mat B = rs::readMask(m(), e, e.background.mask_file);
    const cv::Mat op = rs::readOperator(m(), e, e.smear_operator_file);
    cv::Mat outside_f = F == 0;
    double max_outside = 0;
    cv::minMaxLoc(op, nullptr, &max_outside, nullptr, nullptr, outside_f);
    EXPECT_EQ(max_outside, 0) << e.name << ": smear operator outside F";

    // Trailing: red-stroke spine points past the last overlap point, still inside F \ B.
    const auto& spine = e.foreground.spine;
    size_t last_overlap = 0;
    for (size_t i = 0; i < spine.size(); ++i) {
      const cv::Point p = cv::Point(cvRound(spine[i].x), cvRound(spine[i].y)) - e.region.tl();
      if (p.inside(cv::Rect(0, 0, B.cols, B.rows)) && B.at<std::uint8_t>(p) && F.at<std::uint8_t>(p))
        last_overlap = i;
    }
    ASSERT_GT(last_overlap, 0u) << e.name << ": the red spine never crosses the blue stroke";
    int trailing_blue = 0;
    for (size_t i = last_overlap + 5; i < std::min(spine.size(), last_overlap + 60); ++i) {
      const cv::Point p = cv::Point(cvRound(spine[i].x), cvRound(spine[i].y)) - e.region.tl();
      if (!B.at<std::uint8_t>(p) && F.at<std::uint8_t>(p) && op.at<float>(p) > 0.1f) ++trailing_blue;
    }
    EXPECT_GT(trailing_blue, 20) << e.name << ": no blue dragged beyond the overlap";

    // In the photo: no blue outside F and B (a few px of blur and JPEG allowed).
    const cv::Mat b = blueness(photoRegion(m(), e));
    cv::Mat fb = F | B, near;
    cv::dilate(fb, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    const cv::Mat blue_outside = (b < -12.0f) & (near == 0);
    EXPECT_LT(cv::countNonZero(blue_outside), 0.001 * b.total()) << e.name;
    // ...and the trailing part of the red stroke is bluer than its clean start.
    cv::Mat trailing = (op > 0.3f) & (B == 0);
    cv::Mat clean = F & (op < 0.02f) & (B == 0);
    ASSERT_GT(cv::countNonZero(trailing), 100) << e.name;
    ASSERT_GT(cv::countNonZero(clean), 100) << e.name;
    EXPECT_LT(cv::mean(b, trailing)[0], cv::mean(b, clean)[0] - 5) << e.name;
  }
  EXPECT_EQ(checked, 4);
}

TEST_F(QuickSamples, SmudgeChangesTheBeforePhotoOnlyWhereTheToolPassed) {
  int checked = 0;
  for (const auto& e : m().exemplars) {
    if (e.role != "smudge") continue;
    ++checked;
    ASSERT_FALSE(e.before_photo_file.empty()) << e.name;
    cv::Mat after = cv::imread((m().dir / e.photo_file).string());
    cv::Mat before = cv::imread((m().dir / e.before_photo_file).string());
    ASSERT_EQ(after.size(), before.size());
    // before px + shift = after px.
    const cv::Point sh(cvRound(e.before_shift.x), cvRound(e.before_shift.y));
    const cv::Rect a_rect = e.region;
    const cv::Rect b_rect = e.region - sh;
    ASSERT_TRUE((b_rect & cv::Rect(0, 0, before.cols, before.rows)) == b_rect) << e.name;
    cv::Mat ga, gb, diff;
    cv::cvtColor(after(a_rect), ga, cv::COLOR_BGR2GRAY);
    cv::cvtColor(before(b_rect), gb, cv::COLOR_BGR2GRAY);
    cv::GaussianBlur(ga, ga, {0, 0}, 2);
    cv::GaussianBlur(gb, gb, {0, 0}, 2);
    cv::absdiff(ga, gb, diff);
    const cv::Mat F = rs::readMask(m(), e, e.foreground.mask_file);
    const cv::Mat B = rs::readMask(m(), e, e.background.mask_file);
    cv::Mat near_f;
    cv::dilate(F, near_f, cv::getStructuringElement(cv::MORPH_ELLIPSE, {15, 15}));
    const cv::Mat trail = F & (B == 0);
    ASSERT_GT(cv::countNonZero(trail), 100) << e.name << ": the smudge moved no pigment off the stroke";
    const double changed = cv::mean(diff, trail)[0];
    const double unchanged = cv::mean(diff, near_f == 0)[0];
    EXPECT_GT(changed, 8) << e.name;
    EXPECT_LT(unchanged, 3) << e.name << ": photos differ away from the smudge (shift wrong?)";
    const cv::Mat op = rs::readOperator(m(), e, e.smudge_operator_file);
    double max_outside = 0;
    cv::minMaxLoc(op, nullptr, &max_outside, nullptr, nullptr, F == 0);
    EXPECT_EQ(max_outside, 0) << e.name;
  }
  EXPECT_EQ(checked, 6);
}

TEST_F(QuickSamples, SidecarsHoldTheSameRecordsAsTheManifest) {
  std::set<std::string> seen;
  for (const auto& p : m().photos) {
    if (p.kind == "before") continue;
    const auto side = rs::readSidecar((m().dir / p.file).replace_extension(".json"), m().dir);
    for (const auto& e : side.exemplars) {
      EXPECT_EQ(e.photo_file, p.file);
      seen.insert(e.name);
    }
  }
  EXPECT_EQ(seen.size(), m().exemplars.size());
}
