// Extraction on tiny synthetic photos with known answers, and its error cases.
#include <filesystem>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/runtime/interaction.hpp"
#include "synthetic_smudge.hpp"

namespace fs = std::filesystem;
using namespace realbrush;
using annotate::ExtractError;

namespace {

const cv::Scalar kPaper(225, 235, 240);  // warm off-white, BGR

/// A photo with a lighting gradient and a thick dark stroke along a quadratic curve.
cv::Mat photoWithStroke(cv::Mat* truth_mask, runtime::Polyline* spine, cv::Size size = {400, 220}) {
  cv::Mat img(size, CV_8UC3, kPaper);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<cv::Vec3b>(y, x) *= 0.85 + 0.15 * x / img.cols;  // vignette-ish
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  runtime::Polyline sp;
  for (int i = 0; i <= 100; ++i) {
    const float t = i / 100.0f;
    sp.emplace_back(60 + 280 * t, 110 - 50 * std::sin(3.14159f * t));
  }
  for (const auto& p : sp) cv::circle(mask, cv::Point(cvRound(p.x), cvRound(p.y)), 14, cv::Scalar(255), cv::FILLED);
  img.setTo(cv::Scalar(120, 60, 30), mask);
  if (truth_mask) *truth_mask = mask;
  if (spine) *spine = sp;
  return img;
}

db::Annotation annotationFor(const cv::Mat& photo, const runtime::Polyline& true_spine) {
  db::Annotation a;
  a.region = cv::Rect(0, 0, photo.cols, photo.rows) - cv::Point(0, 0);
  a.region = cv::Rect(10, 10, photo.cols - 20, photo.rows - 20);
  for (size_t i = 0; i < true_spine.size(); i += 12) a.spine.push_back(true_spine[i] + cv::Point2f(1.5f, i % 24 ? 2.0f : -2.0f));
  a.spine.push_back(true_spine.back());
  return a;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ExtractError& e) {
    return e.what();
  }
  return {};
}

double iou(const cv::Mat& a, const cv::Mat& b) {
  return double(cv::countNonZero(a & b)) / std::max(1, cv::countNonZero(a | b));
}


}  // namespace

TEST(ExtractShape, SyntheticStrokeGivesItsMaskAFoldFreeUVAndFlatPaper) {
  cv::Mat truth;
  runtime::Polyline sp;
  const cv::Mat photo = photoWithStroke(&truth, &sp);
  const db::Annotation a = annotationFor(photo, sp);
  const annotate::ShapeResult r = annotate::extractShape(photo, a);
  cv::Mat mine = cv::Mat::zeros(photo.size(), CV_8UC1);
  r.stroke.mask.copyTo(mine(r.crop));
  EXPECT_GT(iou(mine, truth), 0.97) << cv::countNonZero(mine) << " vs " << cv::countNonZero(truth) << " common " << cv::countNonZero(mine & truth);
  EXPECT_EQ(runtime::checkFolds(r.stroke.uv).folded_pixels, 0);
  EXPECT_GE(r.stroke.vectorization.samples.size(), 30u);
  EXPECT_LE(r.stroke.vectorization.samples.size(), 100u);
  // Flat-fielded paper is white whatever the lighting gradient: L* near 100 at both sides.
  EXPECT_GT(r.lightness.at<float>(2, 2), 97.0f);
  EXPECT_GT(r.lightness.at<float>(2, r.lightness.cols - 3), 97.0f);
  // The crop holds the stroke with the margin, inside the region.
  EXPECT_EQ(r.crop & a.region, r.crop);
  const auto derived = r.toDerived();
  std::vector<std::string> names;
  for (const auto& d : derived) names.push_back(d.name);
  EXPECT_EQ(names, (std::vector<std::string>{"crop", "lightness", "mask", "uv", "vectorization", "quality"}));
}

TEST(ExtractShape, WithoutAMarkedSpineTheSuggestedOneIsUsed) {
  cv::Mat truth;
  runtime::Polyline sp;
  const cv::Mat photo = photoWithStroke(&truth, &sp);
  db::Annotation a = annotationFor(photo, sp);
  a.spine.clear();  // as after rb-capture split: a region, no spine
  const annotate::ShapeResult r = annotate::extractShape(photo, a);
  cv::Mat mine = cv::Mat::zeros(photo.size(), CV_8UC1);
  r.stroke.mask.copyTo(mine(r.crop));
  EXPECT_GT(iou(mine, truth), 0.97);
  EXPECT_EQ(runtime::checkFolds(r.stroke.uv).folded_pixels, 0);
  // The spine found runs along the true one: its length is the true length within 15%
  // (the vectorized spine stops short of the round caps).
  const runtime::Polyline got = r.stroke.vectorization.spine();
  const double L = runtime::polylineLength(sp);
  EXPECT_NEAR(runtime::polylineLength(got), L, 0.15 * L);
  // Every vectorized spine point lies near the true spine (crop frame -> photo frame); beyond
  // the true ends the spine runs on into the round caps, which is what vectorize does.
  for (const auto& q : got) {
    const cv::Point2f pq = q + cv::Point2f(r.crop.tl());
    if (pq.x < sp.front().x || pq.x > sp.back().x) continue;
    double best = 1e9;
    for (const auto& t : sp) best = std::min(best, double(cv::norm(pq - t)));
    ASSERT_LT(best, 4.0) << pq;
  }
}

TEST(ExtractShape, MaskThresholdOverrideIsHonoured) {
  runtime::Polyline sp;
  const cv::Mat photo = photoWithStroke(nullptr, &sp);
  db::Annotation a = annotationFor(photo, sp);
  a.mask_threshold = 1.0;  // darker than anything in the photo
  EXPECT_NE(errorOf([&] { annotate::extractShape(photo, a); }).find("mask is empty"), std::string::npos);
}

TEST(ExtractShape, MaskOverrideOfARegionRunningOffThePhotoIsUsed) {
  cv::Mat truth;
  runtime::Polyline sp;
  const cv::Mat photo = photoWithStroke(&truth, &sp);
  db::Annotation a = annotationFor(photo, sp);
  a.region = cv::Rect(-20, -10, photo.cols + 30, photo.rows + 20);  // past the top-left corner
  a.mask = cv::Mat::zeros(a.region.size(), CV_8UC1);
  truth.copyTo(a.mask(cv::Rect(20, 10, photo.cols, photo.rows)));
  const annotate::ShapeResult r = annotate::extractShape(photo, a);
  cv::Mat mine = cv::Mat::zeros(photo.size(), CV_8UC1);
  r.stroke.mask.copyTo(mine(r.crop));
  EXPECT_GT(iou(mine, truth), 0.97);
  a.mask = cv::Mat::zeros(photo.size(), CV_8UC1);  // the clipped size is not the region's
  EXPECT_NE(errorOf([&] { annotate::extractShape(photo, a); }).find("size of the region"), std::string::npos);
}

TEST(ExtractShape, BadInputGivesAClearReason) {
  runtime::Polyline sp;
  const cv::Mat photo = photoWithStroke(nullptr, &sp);
  const db::Annotation good = annotationFor(photo, sp);
  {  // empty mask override
    db::Annotation a = good;
    a.mask = cv::Mat::zeros(a.region.size(), CV_8UC1);
    EXPECT_NE(errorOf([&] { annotate::extractShape(photo, a); }).find("mask is empty"), std::string::npos);
  }
  {  // split mask: a gap cut across the stroke
    db::Annotation a = good;
    cv::Mat cut = photo.clone();
    cv::rectangle(cut, cv::Rect(190, 0, 14, cut.rows), kPaper, cv::FILLED);
    EXPECT_NE(errorOf([&] { annotate::extractShape(cut, a); }).find("split"), std::string::npos);
  }
  {  // spine beside the stroke
    db::Annotation a = good;
    for (auto& p : a.spine) p.y += 60;
    const std::string e = errorOf([&] { annotate::extractShape(photo, a); });
    EXPECT_FALSE(e.empty());
  }
  {  // self-intersecting spine
    db::Annotation a = good;
    a.spine = {{80, 100}, {300, 100}, {300, 60}, {200, 60}, {200, 130}};
    cv::Mat blob(photo.size(), CV_8UC3, kPaper);
    cv::rectangle(blob, cv::Rect(60, 40, 270, 110), cv::Scalar(120, 60, 30), cv::FILLED);
    EXPECT_NE(errorOf([&] { annotate::extractShape(blob, a); }).find("intersects itself"), std::string::npos);
  }
  {  // cut by the photo's edge
    cv::Mat edge(photo.size(), CV_8UC3, kPaper);
    cv::line(edge, {-20, 110}, {200, 110}, cv::Scalar(120, 60, 30), 24);
    db::Annotation a;
    a.region = cv::Rect(0, 0, edge.cols, edge.rows);
    a.spine = {{5, 110}, {190, 110}};
    EXPECT_NE(errorOf([&] { annotate::extractShape(edge, a); }).find("photo's edge"), std::string::npos);
  }
  {  // too small
    cv::Mat dot(photo.size(), CV_8UC3, kPaper);
    cv::circle(dot, {200, 110}, 4, cv::Scalar(120, 60, 30), cv::FILLED);
    db::Annotation a;
    a.region = cv::Rect(20, 20, 360, 180);
    a.spine = {{197, 110}, {203, 110}};
    EXPECT_NE(errorOf([&] { annotate::extractShape(dot, a); }).find("too small"), std::string::npos);
  }
}

TEST(SuggestSpine, FollowsTheStrokeAndStartsNearTheHintOrTopLeft) {
  cv::Mat truth;
  runtime::Polyline sp;
  photoWithStroke(&truth, &sp);
  const runtime::Polyline s = annotate::suggestSpine(truth);
  ASSERT_GE(s.size(), 2u);
  // Rule without hint: start at the end nearer the top-left (x + y smaller): the left end.
  EXPECT_LT(s.front().x, s.back().x);
  // Within 3% of the stroke's length of the true spine everywhere (the issue's bound), but
  // for the round tips (radius 14), which it runs on into, up to where the stroke across it
  // is half as wide as at the end (0.87 of the radius past the tip's centre).
  const double tol = 0.03 * runtime::polylineLength(sp);
  for (const auto& p : runtime::resampleBySpacing(s, 2.0)) {
    double best = 1e9;
    for (const auto& q : sp) best = std::min(best, cv::norm(p - q));
    const bool in_tip = cv::norm(p - sp.front()) < 14 || cv::norm(p - sp.back()) < 14;
    EXPECT_LT(best, in_tip ? 13.0 : tol);
  }
  EXPECT_LT(cv::norm(s.front() - sp.front()), 13.0);
  EXPECT_LT(cv::norm(s.back() - sp.back()), 13.0);
  EXPECT_EQ(annotate::suggestSpineFor(truth).direction, annotate::SpineDirection::Guess)
      << "both ends equally dense: the top-left rule, said to be a guess";
  const runtime::Polyline r = annotate::suggestSpine(truth, sp.back());
  EXPECT_GT(r.front().x, r.back().x);
  EXPECT_THROW(annotate::suggestSpine(cv::Mat::zeros(20, 20, CV_8UC1)), ExtractError);
}

namespace {
/// A red stroke (left to right) painted over a blue one (top to bottom).
cv::Mat crossing(db::Annotation& a, bool overlap = true) {
  cv::Mat img(260, 300, CV_8UC3, kPaper);
  const float bx = overlap ? 150.0f : 40.0f;
  cv::line(img, cv::Point(cvRound(bx), 30), cv::Point(cvRound(bx) + 10, 230), cv::Scalar(160, 40, 20), 26);  // blue
  cv::line(img, {70, 120}, {260, 130}, cv::Scalar(30, 30, 200), 20);      // red on top
  a.region = cv::Rect(10, 10, 280, 240);
  a.spine = {{72, 120}, {160, 125}, {258, 130}};
  a.background_spine = {{bx, 32}, {bx + 5, 130}, {bx + 10, 228}};
  return img;
}
}  // namespace

TEST(ExtractPair, SmearCrossingGivesOverlapTrailingAndEightPolylines) {
  db::Annotation a;
  const cv::Mat img = crossing(a);
  const annotate::PairResult r = annotate::extractPair(img, {}, a, db::Role::Smear);
  EXPECT_EQ(runtime::validateInteraction(r.interaction), "");
  EXPECT_GT(cv::countNonZero(r.overlap), 300);
  EXPECT_GT(cv::countNonZero(r.trailing), 1000);  // everything of F after the crossing
  // Ω lies around the crossing at x ~ 155.
  const cv::Moments m = cv::moments(r.overlap, true);
  EXPECT_NEAR(m.m10 / m.m00 + r.crop.x, 155, 8);
  // p5 upstream of p6 along the red stroke's travel (+x).
  EXPECT_LT(r.interaction.p[5].x, r.interaction.p[6].x);
  EXPECT_GT(r.interaction.overlap_length, 0.03);
  EXPECT_EQ(r.feature.size(), cv::Size(50, 100));
  EXPECT_FALSE(r.smear_operator.empty());
  EXPECT_EQ(runtime::checkFolds(r.foreground.uv).folded_pixels, 0);
  EXPECT_EQ(runtime::checkFolds(r.background.uv).folded_pixels, 0);
}

TEST(ExtractPair, SmearForegroundSpansTheOverlapWhereTheBluePigmentHidesIt) {
  db::Annotation a;
  cv::Mat img = crossing(a);
  // Blue over the red in the crossing: unmixing sees no red there, yet F runs under it.
  cv::Mat band = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::line(band, {70, 120}, {260, 130}, cv::Scalar(255), 20);
  cv::Mat blue = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::line(blue, {150, 30}, {160, 230}, cv::Scalar(255), 26);
  img.setTo(cv::Scalar(160, 40, 20), band & blue);
  const annotate::PairResult r = annotate::extractPair(img, {}, a, db::Role::Smear);
  const cv::Point in_crossing = cv::Point(155, 125) - r.crop.tl();
  EXPECT_NE(r.foreground.mask.at<uchar>(in_crossing), 0) << "F is cut at the crossing";
  EXPECT_EQ(runtime::validateInteraction(r.interaction), "");
  EXPECT_EQ(runtime::checkFolds(r.foreground.uv).folded_pixels, 0);
}

TEST(ExtractPair, NoOverlapIsRefused) {
  db::Annotation a;
  const cv::Mat img = crossing(a, false);
  EXPECT_NE(errorOf([&] { annotate::extractPair(img, {}, a, db::Role::Smear); }).find("no overlap"), std::string::npos);
}

TEST(ExtractPair, SmudgeFootprintIsTheFingersBandInsidePaintAndItsTrailBelow) {
  for (const bool filter : {false, true}) {
    SCOPED_TRACE(filter ? "transparent medium" : "opaque medium");
    db::Annotation a;
    cv::Mat before, truth;
    const cv::Mat after = test::smudgePair(filter, &before, &truth, a);
    const annotate::PairResult r = annotate::extractPair(after, before, a, db::Role::Smudge);
    cv::Mat mine = cv::Mat::zeros(after.size(), CV_8UC1);
    r.foreground.mask.copyTo(mine(r.crop));
    EXPECT_GT(iou(mine, truth), 0.9);
    // Inside the blue stroke the finger's full width, though the photo barely changes there.
    const int row = 160;
    const int width = cv::countNonZero(mine.row(row)), true_width = cv::countNonZero(truth.row(row));
    EXPECT_NEAR(width, true_width, 0.06 * true_width) << "band width inside the background stroke";
    // The trail ends where its density falls below the footprint's threshold.
    int last = 0, true_last = 0;
    for (int y = 0; y < after.rows; ++y) {
      if (mine.at<uchar>(y, 300)) last = y;
      if (truth.at<uchar>(y, 300)) true_last = y;
    }
    EXPECT_NEAR(last, true_last, 12);
    EXPECT_EQ(runtime::validateInteraction(r.interaction), "");
  }
}

TEST(ExtractPair, TheAnnotationsFootprintDensityMovesTheTrailsEndAndNothingElse) {
  db::Annotation a;
  cv::Mat before, truth;
  const cv::Mat after = test::smudgePair(false, &before, &truth, a);
  auto footprint = [&](std::optional<double> density) {
    a.footprint_density = density;
    const annotate::PairResult r = annotate::extractPair(after, before, a, db::Role::Smudge);
    cv::Mat mine = cv::Mat::zeros(after.size(), CV_8UC1);
    r.foreground.mask.copyTo(mine(r.crop));
    return mine;
  };
  auto trailEnd = [](const cv::Mat& m) {
    int last = 0;
    for (int y = 0; y < m.rows; ++y)
      if (m.at<uchar>(y, 300)) last = y;
    return last;
  };
  const cv::Mat standard = footprint(std::nullopt), shorter = footprint(0.2), longer = footprint(0.04);
  EXPECT_EQ(cv::countNonZero(standard != footprint(annotate::ExtractParams{}.footprint_density)), 0)
      << "unset means the extraction default";
  EXPECT_LT(trailEnd(shorter), trailEnd(standard) - 15) << "a higher density ends the trail sooner";
  EXPECT_GT(trailEnd(longer), trailEnd(standard) + 15) << "a lower density runs it on";
  // Inside the blue stroke the band is the finger's width whatever the trail's end.
  const int row = 160;
  EXPECT_NEAR(cv::countNonZero(shorter.row(row)), cv::countNonZero(standard.row(row)), 2);
  EXPECT_NEAR(cv::countNonZero(longer.row(row)), cv::countNonZero(standard.row(row)), 2);
}

TEST(ExtractPair, SmudgeWithoutATrailIsRefusedNamingWhy) {
  db::Annotation a;
  cv::Mat before, truth;
  test::smudgePair(false, &before, &truth, a);
  // The finger lifted pigment but never left the stroke: nothing shows its width.
  const cv::Mat after = before.clone();
  cv::rectangle(after, cv::Rect(270, 120, 60, 80), cv::Scalar(200, 190, 180), cv::FILLED);
  const std::string why = errorOf([&] { annotate::extractPair(after, before, a, db::Role::Smudge); });
  EXPECT_NE(why.find("trail"), std::string::npos) << why;
}

TEST(ExtractLibrary, FailuresAreRecordedAndTheOthersGoOn) {
  const fs::path dir = fs::temp_directory_path() / ("rb-annotate-lib-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "t.rblib";
  fs::remove(file);
  {
    db::Library lib = db::Library::create(file);
    db::Medium m;
    m.name = "ink";
    const auto mid = lib.addMedium(m);
    runtime::Polyline sp;
    const cv::Mat photo = photoWithStroke(nullptr, &sp);
    db::Capture c;
    c.medium_id = mid;
    cv::imencode(".png", photo, c.bytes);
    c.format = "png";
    c.width = photo.cols;
    c.height = photo.rows;
    c.source = "file";
    c.original_name = "synthetic.png";
    const auto cid = lib.addCapture(c);
    db::Exemplar good;
    good.medium_id = mid;
    good.capture_id = cid;
    good.name = "good";
    good.annotation = annotationFor(photo, sp);
    lib.addExemplar(good);
    db::Exemplar bad = good;
    bad.name = "beside";
    for (auto& p : bad.annotation.spine) p.y += 70;
    lib.addExemplar(bad);
  }
  db::Library lib = db::Library::open(file);
  std::vector<std::string> seen;
  const auto rep = annotate::extractLibrary(lib, {}, [&](int, int, const annotate::ExemplarOutcome& o) { seen.push_back(o.name); });
  EXPECT_EQ(rep.extracted, 1);
  EXPECT_EQ(rep.failed, 1);
  EXPECT_EQ(seen.size(), 2u);
  const auto mid = lib.findMedium("ink")->id;
  const auto g = lib.findExemplar(mid, "good"), b = lib.findExemplar(mid, "beside");
  EXPECT_EQ(g->state, db::ExemplarState::Extracted);
  EXPECT_EQ(b->state, db::ExemplarState::Failed);
  EXPECT_FALSE(b->failure_reason.empty());
  EXPECT_TRUE(lib.derived(b->id).empty());
  EXPECT_TRUE(lib.derived(g->id, "uv"));
  // An unknown exemplar in the filter is an error, not a silent no-op.
  annotate::ExemplarFilter f;
  f.exemplar = "nope";
  EXPECT_THROW(annotate::extractLibrary(lib, f), ExtractError);
  fs::remove_all(dir);
}

// --- knowing when extraction is wrong (issue 12) ---------------------------------------------

namespace {
/// A wide, short flat-brush-like stroke: a 260 x 110 px band on paper (BGR photo, its mask).
cv::Mat wideStroke(cv::Mat* mask_out) {
  cv::Mat img(240, 400, CV_8UC3, kPaper);
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::rectangle(mask, cv::Rect(70, 65, 260, 110), cv::Scalar(255), cv::FILLED);
  img.setTo(cv::Scalar(40, 40, 45), mask);
  if (mask_out) *mask_out = mask;
  return img;
}
}  // namespace

TEST(Quality, AGoodSpineIsNotSuspectAndTheFiguresAreStored) {
  const cv::Mat photo = wideStroke(nullptr);
  db::Annotation a;
  a.region = cv::Rect(10, 10, 380, 220);
  a.spine = {{75, 120}, {200, 121}, {325, 120}};
  const annotate::ShapeResult r = annotate::extractShape(photo, a);
  const annotate::StrokeQuality& q = r.stroke.quality;
  EXPECT_EQ(q.suspect, "");
  EXPECT_LT(q.spine_offset, 0.1);
  EXPECT_EQ(q.rib_crossings, 0);
  EXPECT_GT(q.rib_coverage, 0.9);
  EXPECT_LT(q.folded_before_repair, 0.01);
  bool stored = false;
  for (const auto& d : r.toDerived()) stored |= d.name == annotate::kQualityRecord && d.json.find("rib_coverage") != std::string::npos;
  EXPECT_TRUE(stored);
}

TEST(Quality, ASpineAlongTheEdgeIsSuspectForRunningOffTheMiddle) {
  // A wide arc (a flat brush swept round), marked along its outer edge: vectorize's one
  // recentring pass cannot bring such a spine to the middle of a bent band.
  cv::Mat img(300, 420, CV_8UC3, kPaper);
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::ellipse(mask, {210, 260}, {150, 150}, 0, 200, 340, cv::Scalar(255), 80);
  img.setTo(cv::Scalar(40, 40, 45), mask);
  db::Annotation a;
  a.region = cv::Rect(5, 5, 410, 290);
  for (int deg = 203; deg <= 337; deg += 6) {
    const double t = deg * CV_PI / 180;
    a.spine.emplace_back(static_cast<float>(210 + 186 * std::cos(t)), static_cast<float>(260 + 186 * std::sin(t)));
  }
  const annotate::ShapeResult r = annotate::extractShape(img, a);
  const annotate::StrokeQuality& q = r.stroke.quality;
  std::printf("edge spine: offset %.2f crossings %d coverage %.2f folds %.3f shift %.2f: %s\n", q.spine_offset,
              q.rib_crossings, q.rib_coverage, q.folded_before_repair, q.repair_shift, q.suspect.c_str());
  EXPECT_GT(q.spine_offset, 0.25);
  EXPECT_NE(q.suspect.find("off the mask's middle"), std::string::npos) << q.suspect;
}

TEST(Quality, ASpineThroughTwoStrokesIsSuspect) {
  // Two strokes that cross (one mask) and a spine marked through both along the first: the
  // second stroke's arms are out of its ribs' reach.
  cv::Mat img(320, 420, CV_8UC3, kPaper);
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::line(mask, {60, 160}, {360, 160}, cv::Scalar(255), 44);
  cv::line(mask, {150, 40}, {270, 280}, cv::Scalar(255), 44);
  img.setTo(cv::Scalar(40, 40, 45), mask);
  db::Annotation a;
  a.region = cv::Rect(5, 5, 410, 310);
  a.spine = {{62, 160}, {210, 160}, {358, 160}};
  const annotate::ShapeResult r = annotate::extractShape(img, a);
  const annotate::StrokeQuality& q = r.stroke.quality;
  std::printf("two strokes: offset %.2f crossings %d coverage %.2f folds %.3f shift %.2f: %s\n", q.spine_offset,
              q.rib_crossings, q.rib_coverage, q.folded_before_repair, q.repair_shift, q.suspect.c_str());
  EXPECT_LT(q.rib_coverage, 0.8);
  EXPECT_NE(q.suspect.find("ribs reach only"), std::string::npos) << q.suspect;
}

TEST(Quality, ExtractLibraryMarksASuspectOneAndSaysSoApartFromExtracted) {
  const fs::path dir = fs::temp_directory_path() / ("rb-quality-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    db::Library lib = db::Library::create(dir / "q.rblib");
    const auto m = lib.addMedium({0, "ink", "", ""});
    std::vector<uchar> png;
    cv::imencode(".png", wideStroke(nullptr), png);
    db::Capture c;
    c.medium_id = m;
    c.bytes.assign(png.begin(), png.end());
    c.format = "png";
    c.width = 400;
    c.height = 240;
    const auto cap = lib.addCapture(c);
    db::Exemplar e;
    e.medium_id = m;
    e.capture_id = cap;
    e.annotation.region = cv::Rect(10, 10, 380, 220);
    e.name = "01-01";
    e.annotation.spine = {{75, 120}, {325, 120}};
    lib.addExemplar(e);
    e.name = "01-02";
    e.annotation.spine = {{75, 70}, {325, 70}};  // along the top edge
    lib.addExemplar(e);
    const annotate::ExtractionReport rep = annotate::extractLibrary(lib);
    EXPECT_EQ(rep.extracted, 2);
    EXPECT_EQ(rep.suspect, 1);
    EXPECT_EQ(rep.failed, 0);
    EXPECT_EQ(lib.findExemplar(m, "01-01")->state, db::ExemplarState::Extracted);
    const auto s = lib.findExemplar(m, "01-02");
    EXPECT_EQ(s->state, db::ExemplarState::Suspect);
    EXPECT_NE(s->suspect_reason.find("off the mask's middle"), std::string::npos) << s->suspect_reason;
    EXPECT_TRUE(lib.derived(s->id, annotate::kQualityRecord));
    EXPECT_TRUE(lib.derived(s->id, runtime::derived::kUV)) << "a suspect exemplar keeps what was derived";
  }
  fs::remove_all(dir);
}

TEST(ExtractLibrary, ALightOnDarkCaptureIsExtractedAsDarkPaintOnPaper) {
  // The same stroke photographed light on black, its polarity recorded at import
  // (rb-capture import --polarity light-on-dark): the lightness stored is that of dark paint
  // on light paper, as for the usual capture, not inverted.
  const fs::path dir = fs::temp_directory_path() / ("rb-polarity-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    db::Library lib = db::Library::create(dir / "p.rblib");
    const auto m = lib.addMedium({0, "ink", "", ""});
    cv::Mat inverted;
    cv::bitwise_not(wideStroke(nullptr), inverted);
    std::vector<uchar> png;
    cv::imencode(".png", inverted, png);
    db::Capture c;
    c.medium_id = m;
    c.bytes.assign(png.begin(), png.end());
    c.format = "png";
    c.width = 400;
    c.height = 240;
    c.metadata_json = R"({"polarity": "light-on-dark", "polarity_from": "declared"})";
    const auto cap = lib.addCapture(c);
    db::Exemplar e;
    e.medium_id = m;
    e.capture_id = cap;
    e.name = "white-01";
    e.annotation.region = cv::Rect(10, 10, 380, 220);
    e.annotation.spine = {{75, 120}, {325, 120}};
    const auto id = lib.addExemplar(e);
    const annotate::ExtractionReport rep = annotate::extractLibrary(lib);
    ASSERT_EQ(rep.failed, 0) << rep.outcomes.at(0).reason;
    const cv::Mat L = runtime::derived::decodeLightness(lib.derivedImage(id, runtime::derived::kLightness));
    const cv::Mat vis = lib.derivedImage(id, runtime::derived::kMask);
    cv::Mat inside, outside;
    cv::erode(vis, inside, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    cv::dilate(vis, outside, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    const double paint = cv::mean(L, inside)[0], paper = cv::mean(L, ~outside)[0];
    std::printf("light-on-dark capture: paint L %.1f, paper L %.1f\n", paint, paper);
    EXPECT_LT(paint, 40) << "the paint is dark after extraction";
    EXPECT_GT(paper, 90) << "the ground is paper white";
  }
  fs::remove_all(dir);
}

TEST(SuggestSpine, AWideStrokeWithADryEndStartsAtItsDenseEndDownTheMiddle) {
  // A flat-brush band 300 x 120 whose left third breaks into bristle lanes (paper between):
  // the brush touched down on the right. The skeleton of such a mask runs corner to corner.
  cv::Mat mask = cv::Mat::zeros(220, 420, CV_8UC1);
  cv::rectangle(mask, cv::Rect(60, 50, 300, 120), cv::Scalar(255), cv::FILLED);
  for (int y = 54; y < 170; y += 12) cv::rectangle(mask, cv::Rect(60, y, 100 - (y % 5) * 8, 5), cv::Scalar(0), cv::FILLED);
  const annotate::SpineSuggestion s = annotate::suggestSpineFor(mask);
  ASSERT_GE(s.spine.size(), 2u);
  EXPECT_EQ(s.direction, annotate::SpineDirection::DenseEnd);
  EXPECT_GT(s.spine.front().x, s.spine.back().x) << "starts at the dense (right) end";
  EXPECT_GT(s.front_coverage, s.back_coverage);
  for (const auto& p : s.spine) EXPECT_NEAR(p.y, 110, 0.05 * 300) << "down the middle, not along an edge";
  EXPECT_GT(runtime::polylineLength(s.spine), 0.8 * 300);
}

namespace {
/// A flat-brush band (x 60..260) whose dry end (paper between its lanes) runs on as faint bristle lanes (grey,
/// lighter than the mask threshold) to x = 380, a dark grid line at x = 430 and one faint lane
/// running from the band all the way to it. `lanes`: the faint lanes but that one.
cv::Mat bandWithFaintTrails(cv::Mat* lanes) {
  cv::Mat img(240, 470, CV_8UC3, kPaper);
  const cv::Vec3b paper(225, 235, 240), faint(135, 141, 144);  // 0.6 of the paper
  cv::rectangle(img, cv::Rect(60, 70, 200, 100), cv::Scalar(40, 30, 25), cv::FILLED);
  // Its dry end: paper between the bristle lanes over the last 110 px.
  for (int y = 76; y < 166; y += 12) cv::rectangle(img, cv::Rect(150 + (y % 5) * 6, y, 110, 6), kPaper, cv::FILLED);
  cv::Mat m = cv::Mat::zeros(img.size(), CV_8UC1);
  for (int y = 74; y < 166; y += 9) cv::rectangle(m, cv::Rect(260, y, 120 - (y % 4) * 6, 3), cv::Scalar(255), cv::FILLED);
  img.setTo(cv::Scalar(faint[0], faint[1], faint[2]), m);
  cv::rectangle(img, cv::Rect(428, 0, 3, img.rows), cv::Scalar(60, 60, 60), cv::FILLED);  // grid line
  cv::rectangle(img, cv::Rect(260, 168, 168, 3), cv::Scalar(faint[0], faint[1], faint[2]), cv::FILLED);  // bridge
  (void)paper;
  if (lanes) *lanes = m;
  return img;
}
}  // namespace

TEST(ExtractShape, FaintDryTrailsJoinTheMaskAndUVCoversThemButNotAGridLine) {
  cv::Mat lanes;
  const cv::Mat photo = bandWithFaintTrails(&lanes);
  db::Annotation a;
  a.region = cv::Rect(0, 0, photo.cols, photo.rows);
  const annotate::ShapeResult r = annotate::extractShape(photo, a);
  cv::Mat mask = cv::Mat::zeros(photo.size(), CV_8UC1), u = cv::Mat(photo.size(), CV_32FC1, cv::Scalar(-1));
  r.stroke.mask.copyTo(mask(r.crop));
  std::vector<cv::Mat> uv;
  cv::split(r.stroke.uv, uv);
  uv[0].copyTo(u(r.crop));
  int in_mask = 0, in_uv = 0;
  const int n = cv::countNonZero(lanes);
  for (int y = 0; y < photo.rows; ++y)
    for (int x = 0; x < photo.cols; ++x) {
      if (!lanes.at<uchar>(y, x)) continue;
      in_mask += mask.at<uchar>(y, x) != 0;
      const float q = u.at<float>(y, x);
      in_uv += std::isfinite(q) && q > 0.001f && q < 0.999f;  // not clamped at the end rib
    }
  std::printf("faint lanes: %d px, in the mask %d, with u inside (0,1) %d; vectorization %zu samples\n", n, in_mask, in_uv,
              r.stroke.vectorization.samples.size());
  EXPECT_GE(in_mask, 0.85 * n) << "the dry end's faint lanes are in the mask";
  EXPECT_GE(in_uv, 0.85 * n) << "u,v runs on over them (not clamped to the end rib)";
  EXPECT_EQ(cv::countNonZero(mask(cv::Rect(400, 0, 70, photo.rows))), 0) << "neither the grid line nor the lane bridging to it";
  EXPECT_EQ(r.stroke.quality.rib_crossings, 0);

  // Without faint trails the same photo's mask stops at the dense band (the lanes are lighter
  // than the mask threshold): what the trails add is what this test checks.
  annotate::ExtractParams off;
  off.trail_contrast_fraction = 0;
  const annotate::ShapeResult r0 = annotate::extractShape(photo, a, off);
  cv::Mat mask0 = cv::Mat::zeros(photo.size(), CV_8UC1);
  r0.stroke.mask.copyTo(mask0(r0.crop));
  EXPECT_LT(cv::countNonZero(mask0 & lanes), 0.3 * n);
}
