// Multi-stroke sheets: strokes found among grid lines, printed numbers and specks; one exemplar
// per stroke, linked to its capture.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "helpers.hpp"
#include "realbrush/capture/calibration.hpp"
#include "realbrush/capture/import.hpp"
#include "realbrush/capture/split.hpp"
#include "split_truth.hpp"

using namespace capture_test;
namespace rc = realbrush::capture;
namespace db = realbrush::db;

namespace {

struct SyntheticSheet {
  cv::Mat image;
  std::vector<cv::Point> stroke_centres;
};

// Six strokes (one of them broken by dry-brush gaps) on a sheet with thin grid lines, small
// printed numbers and specks of dust.
SyntheticSheet drawSheet() {
  SyntheticSheet s;
  s.image = cv::Mat(900, 1200, CV_8UC3, cv::Scalar(238, 240, 242));
  cv::Mat& img = s.image;
  const cv::Scalar grid(120, 120, 120), ink(35, 40, 60);
  for (int x = 0; x <= 1200; x += 400) cv::line(img, {x, 0}, {x, 899}, grid, 2);
  for (int y = 0; y <= 900; y += 300) cv::line(img, {0, y}, {1199, y}, grid, 2);
  for (int k = 0; k < 9; ++k)
    cv::putText(img, std::to_string(k + 1), cv::Point((k % 3) * 400 + 10, (k / 3) * 300 + 28), cv::FONT_HERSHEY_SIMPLEX,
                0.8, grid, 2, cv::LINE_AA);
  auto stroke = [&](std::vector<cv::Point> pts, int width) {
    cv::polylines(img, pts, false, ink, width, cv::LINE_AA);
    s.stroke_centres.push_back(pts[pts.size() / 2]);
  };
  stroke({{60, 150}, {150, 120}, {250, 140}, {340, 180}}, 30);
  stroke({{480, 100}, {560, 160}, {700, 200}}, 40);
  stroke({{900, 80}, {920, 160}, {960, 240}}, 24);
  stroke({{80, 450}, {200, 500}, {330, 470}}, 36);
  stroke({{500, 700}, {620, 760}, {760, 720}}, 28);
  // Dry brush: one stroke in three pieces separated by 6 px gaps.
  cv::line(img, {850, 700}, {930, 700}, ink, 30);
  cv::line(img, {936, 700}, {1010, 700}, ink, 30);
  cv::line(img, {1016, 700}, {1100, 700}, ink, 30);
  s.stroke_centres.push_back({975, 700});
  cv::RNG rng(5);
  for (int i = 0; i < 60; ++i)
    cv::circle(img, cv::Point(rng.uniform(0, 1200), rng.uniform(0, 900)), rng.uniform(1, 4), ink, cv::FILLED);
  return s;
}

int regionsContaining(const std::vector<cv::Rect>& rs, cv::Point p) {
  return static_cast<int>(std::count_if(rs.begin(), rs.end(), [&](const cv::Rect& r) { return r.contains(p); }));
}

}  // namespace

TEST(Split, SheetOfStrokesGivesOneRegionPerStrokeIgnoringGridNumbersAndSpecks) {
  const SyntheticSheet s = drawSheet();
  const auto regions = rc::findStrokeRegions(s.image);
  ASSERT_EQ(regions.size(), s.stroke_centres.size()) << [&] {
    std::string why;
    for (const auto& o : rc::analyseSheet(s.image).left_out)
      why += "\nleft out " + std::to_string(o.box.x) + "," + std::to_string(o.box.y) + " " + std::to_string(o.box.width) + "x" +
             std::to_string(o.box.height) + ": " + o.reason;
    return why;
  }();
  for (const auto& c : s.stroke_centres) EXPECT_EQ(regionsContaining(regions, c), 1) << c;
  // Reading order: the first row's strokes come first, left to right.
  EXPECT_LT(regions[0].x, regions[1].x);
  EXPECT_LT(regions[0].y + regions[0].height / 2, regions[3].y);
}

TEST(Split, WideStrokeBrokenByGapsWiderThanMergePxStaysOneWhileItsNeighbourStaysApart) {
  // Charcoal grain: a 90 px wide stroke falls apart into three pieces 30 px apart (twice
  // merge_px, a third of its width); a second stroke of the same width lies 150 px below.
  cv::Mat img(900, 1400, CV_8UC3, cv::Scalar(238, 240, 242));
  const cv::Scalar ink(35, 40, 60);
  cv::rectangle(img, cv::Rect(100, 200, 350, 90), ink, cv::FILLED);
  cv::rectangle(img, cv::Rect(480, 200, 350, 90), ink, cv::FILLED);
  cv::rectangle(img, cv::Rect(860, 200, 400, 90), ink, cv::FILLED);
  cv::rectangle(img, cv::Rect(100, 440, 1160, 90), ink, cv::FILLED);
  const auto regions = rc::findStrokeRegions(img);
  ASSERT_EQ(regions.size(), 2u);
  for (const cv::Point c : {cv::Point(275, 245), cv::Point(655, 245), cv::Point(1060, 245)})
    EXPECT_EQ(regionsContaining({regions[0]}, c), 1) << c;
  EXPECT_EQ(regionsContaining({regions[1]}, cv::Point(680, 485)), 1);
  EXPECT_EQ(regionsContaining({regions[0]}, cv::Point(680, 485)), 0);
  // With the width rule off only merge_px joins pieces, and the three fall apart again.
  rc::SplitParams p;
  p.gap_width_fraction = 0;
  EXPECT_EQ(rc::findStrokeRegions(img, p).size(), 4u);
}

TEST(Split, CaptureSplitsIntoExemplarsLinkedToItWithRegionsAndNoSpine) {
  TestLibrary t;
  TempDir d("split");
  const SyntheticSheet s = drawSheet();
  writeBytes(d / "sheet.png", encode(".png", s.image));
  const auto o = rc::importFile(t.lib, t.medium, d / "sheet.png");
  ASSERT_EQ(o.status, rc::ImportOutcome::Status::Imported) << o.message;
  const auto res = rc::splitCapture(t.lib, *o.capture_id, db::Role::Shape, "sheet");
  ASSERT_EQ(res.exemplar_ids.size(), 6u);
  const auto all = t.lib.exemplars(t.medium, db::Role::Shape);
  ASSERT_EQ(all.size(), 6u);
  for (std::size_t i = 0; i < res.exemplar_ids.size(); ++i) {
    const auto e = t.lib.exemplar(res.exemplar_ids[i]);
    EXPECT_EQ(e.capture_id, *o.capture_id);
    EXPECT_EQ(e.role, db::Role::Shape);
    EXPECT_EQ(e.annotation.region, res.regions[i]);
    EXPECT_TRUE(e.annotation.spine.empty());
    EXPECT_EQ(e.state, db::ExemplarState::Annotated);
  }
  EXPECT_EQ(t.lib.exemplar(res.exemplar_ids[0]).name, "sheet-01");
  // Splitting again never clashes with the names already taken.
  const auto again = rc::splitCapture(t.lib, *o.capture_id, db::Role::Smear, "sheet");
  EXPECT_EQ(t.lib.exemplar(again.exemplar_ids[0]).name, "sheet-07");
}

TEST(Split, GridModeFindsTheFilledCellsOfAPhotographedMarkerSheet) {
  TestLibrary t;
  TempDir d("grid");
  const rc::SheetLayout layout;
  const double ppm = 4.0;
  cv::Mat sheet = rc::renderMarkerSheet(layout, ppm);
  std::vector<cv::Point2f> centres;
  for (int k : {0, 4, 7, 11}) {  // cells 1, 5, 8 and 12
    const cv::Rect2d c = layout.cell(k);
    const cv::Point2f mid(float((c.x + c.width / 2) * ppm), float((c.y + c.height / 2) * ppm));
    cv::line(sheet, mid - cv::Point2f(60, 20), mid + cv::Point2f(60, 20), cv::Scalar(30, 30, 80), 22);
    centres.push_back(mid);
  }
  cv::RNG rng(9);
  for (int i = 0; i < 40; ++i)
    cv::circle(sheet, cv::Point(rng.uniform(0, sheet.cols), rng.uniform(0, sheet.rows)), 1, cv::Scalar::all(30), cv::FILLED);
  const cv::Matx33d H(0.95, -0.08, 120, 0.07, 0.95, 50, 3e-5, 2e-5, 1);
  cv::Mat photo;
  cv::warpPerspective(sheet, photo, cv::Mat(H), cv::Size(1000, 1250), cv::INTER_AREA, cv::BORDER_CONSTANT, cv::Scalar(50, 50, 50));
  writeBytes(d / "grid.png", encode(".png", photo));
  const auto o = rc::importFile(t.lib, t.medium, d / "grid.png");
  ASSERT_EQ(o.status, rc::ImportOutcome::Status::Imported) << o.message;

  rc::CalibrationInputs in;
  in.markers = photo;
  in.params.px_per_mm = ppm;
  const auto cal_id = t.lib.addCalibration(rc::computeCalibration(in));
  t.lib.setCaptureCalibration(*o.capture_id, cal_id);

  rc::SplitParams p;
  p.mode = rc::SplitParams::Mode::Grid;
  const auto res = rc::splitCapture(t.lib, *o.capture_id, db::Role::Smudge, "grid", p, layout);
  ASSERT_EQ(res.regions.size(), centres.size());
  std::vector<cv::Point2f> in_photo;
  cv::perspectiveTransform(centres, in_photo, H);
  for (std::size_t i = 0; i < centres.size(); ++i)
    EXPECT_TRUE(res.regions[i].contains(cv::Point(in_photo[i]))) << i << " " << res.regions[i];

  // Components mode on the same photo: markers, the table around the sheet, grid lines,
  // numbers and specks are all ignored; the four strokes remain.
  const auto comp = rc::splitCapture(t.lib, *o.capture_id, db::Role::Shape, "comp");
  ASSERT_EQ(comp.regions.size(), centres.size());
  for (std::size_t i = 0; i < centres.size(); ++i)
    EXPECT_EQ(regionsContaining(comp.regions, cv::Point(in_photo[i])), 1) << i;
  // Without the calibration's sheet outline the generic rules still find exactly the strokes.
  const auto plain = rc::analyseSheet(photo);
  EXPECT_EQ(plain.strokes.size(), centres.size()) << [&] {
    std::string why = plain.grid ? "grid of " + std::to_string(plain.grid->cells.size()) + " cells" : "no grid";
    for (const auto& f : plain.strokes)
      why += "\ntaken " + std::to_string(f.region.x) + "," + std::to_string(f.region.y) + " " + std::to_string(f.region.width) +
             "x" + std::to_string(f.region.height);
    for (const auto& o : plain.left_out)
      why += "\nleft out " + std::to_string(o.box.x) + "," + std::to_string(o.box.y) + " " + std::to_string(o.box.width) + "x" +
             std::to_string(o.box.height) + ": " + o.reason;
    return why;
  }();
}

TEST(Split, GridModeWithoutMarkersCalibrationSaysWhatIsMissing) {
  TestLibrary t;
  TempDir d("nogrid");
  writeBytes(d / "x.png", encode(".png", drawSheet().image));
  const auto o = rc::importFile(t.lib, t.medium, d / "x.png");
  rc::SplitParams p;
  p.mode = rc::SplitParams::Mode::Grid;
  try {
    rc::splitCapture(t.lib, *o.capture_id, db::Role::Shape, "x", p);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("markers"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(t.lib.exemplars(t.medium).empty());
}

// ---- Real sheets (crops of the MIT scans, tests/data/real) and masks ----

namespace {
const std::filesystem::path kReal = REALBRUSH_SPLIT_FIXTURES;
}

TEST(SplitReal, SheetCropsGiveOneExemplarPerHandMarkedStrokeWithItsWholeInkAndNothingElse) {
  // A 200-dpi crop of the 400-dpi sheet (grid, dry-brush strokes, a dry tip over a grid line,
  // cell numbers, a scale bar cut by the crop) and a 100-dpi crop of the curves sheet (a cell
  // with two strokes, a stroke reaching the photo's edge, the label, a scale bar).
  const auto truth = split_truth::readTruth(kReal / "split-truth.json");
  ASSERT_EQ(truth.images.size(), 2u);
  for (const auto& im : truth.images) {
    const cv::Mat img = cv::imread((kReal / im.file).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << im.file;
    const auto a = rc::analyseSheet(img);
    ASSERT_TRUE(a.grid) << im.file << ": the printed grid was not found";
    const auto sc = split_truth::score(img, im, a, truth.ink_fraction);
    EXPECT_TRUE(sc.ok()) << im.file << ": " << sc.summary();
    EXPECT_EQ(sc.exemplars, sc.strokes) << im.file;
    // What was left out is said, with a reason.
    EXPECT_FALSE(a.left_out.empty()) << im.file;
    for (const auto& o : a.left_out) EXPECT_FALSE(o.reason.empty());
  }
}

TEST(SplitReal, DryBrushLightOnBlackIsOneExemplarWhoseMaskSpansItsSpeckledEdges) {
  // A real dry-brush stroke photographed inverted (CC0): detected light-on-dark at import, one
  // exemplar, its mask holding the paint's pixels (the speckled edges included).
  TestLibrary t;
  const auto o = rc::importFile(t.lib, t.medium, kReal / "drybrush-white-on-black.png");
  ASSERT_EQ(o.status, rc::ImportOutcome::Status::Imported) << o.message;
  const auto meta = nlohmann::json::parse(t.lib.capture(*o.capture_id, false).metadata_json);
  EXPECT_EQ(meta.value("polarity", ""), "light-on-dark");
  EXPECT_EQ(meta.value("polarity_from", ""), "detected");
  const auto res = rc::splitCapture(t.lib, *o.capture_id, db::Role::Shape, "dry");
  ASSERT_EQ(res.regions.size(), 1u);
  const cv::Mat g = cv::imread((kReal / "drybrush-white-on-black.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat paint = g > 0.3 * 255;
  cv::Mat mask(g.size(), CV_8UC1, cv::Scalar(0));
  const auto e = t.lib.exemplar(res.exemplar_ids[0]);
  ASSERT_EQ(e.annotation.mask.size(), e.annotation.region.size());
  e.annotation.mask.copyTo(mask(e.annotation.region));
  EXPECT_GE(cv::countNonZero(paint & mask), 0.98 * cv::countNonZero(paint));
  // Declared the other way round, the black ground is the ink: the photo's edge is all it finds.
  rc::SplitParams p;
  p.polarity = rc::Polarity::DarkOnLight;
  EXPECT_TRUE(rc::analyseSheet(cv::imread((kReal / "drybrush-white-on-black.png").string()), p).strokes.empty());
}

TEST(Split, MaskKeepsANeighboursTipOutOfTheRegionBox) {
  // A long stroke and, inside its bounding box, the tip of another: the box holds the tip, the
  // stored mask does not.
  TestLibrary t;
  TempDir d("tip");
  cv::Mat img(800, 1200, CV_8UC3, cv::Scalar(235, 238, 240));
  const cv::Scalar ink(30, 30, 40);
  cv::line(img, {150, 150}, {900, 550}, ink, 60);
  cv::line(img, {700, 200}, {1050, 120}, ink, 50);  // its left end lies in the first one's box
  writeBytes(d / "tip.png", encode(".png", img));
  const auto o = rc::importFile(t.lib, t.medium, d / "tip.png");
  const auto res = rc::splitCapture(t.lib, *o.capture_id, db::Role::Shape, "tip");
  ASSERT_EQ(res.regions.size(), 2u);
  const cv::Point tip(720, 196);
  int boxes_holding_tip = 0;
  for (auto id : res.exemplar_ids) {
    const auto e = t.lib.exemplar(id);
    ASSERT_EQ(e.annotation.mask.size(), e.annotation.region.size()) << e.name;
    ASSERT_EQ(e.annotation.mask.type(), CV_8UC1);
    if (!e.annotation.region.contains(tip)) continue;
    ++boxes_holding_tip;
    const bool own = e.annotation.mask.at<std::uint8_t>(tip - e.annotation.region.tl()) != 0;
    // The tip is in the mask of the stroke it belongs to (the one starting at x 700) only.
    EXPECT_EQ(own, e.annotation.region.x > 600) << e.name << " " << e.annotation.region;
  }
  EXPECT_EQ(boxes_holding_tip, 2);
}

TEST(Split, InvertedSheetIsRecognisedAndSplitsLikeItsPositive) {
  TestLibrary t;
  TempDir d("inv");
  const SyntheticSheet s = drawSheet();
  cv::Mat neg;
  cv::bitwise_not(s.image, neg);
  writeBytes(d / "neg.png", encode(".png", neg));
  const auto o = rc::importFile(t.lib, t.medium, d / "neg.png");
  ASSERT_EQ(o.status, rc::ImportOutcome::Status::Imported);
  EXPECT_NE(o.message.find("light on dark"), std::string::npos) << o.message;
  const auto res = rc::splitCapture(t.lib, *o.capture_id, db::Role::Shape, "neg");
  ASSERT_EQ(res.regions.size(), s.stroke_centres.size());
  for (const auto& c : s.stroke_centres) EXPECT_EQ(regionsContaining(res.regions, c), 1) << c;
  // Declared at import, the polarity is kept as declared.
  rc::ImportOptions opt;
  opt.polarity = rc::Polarity::DarkOnLight;
  writeBytes(d / "pos.png", encode(".png", s.image));
  const auto p = rc::importFile(t.lib, t.medium, d / "pos.png", opt);
  const auto meta = nlohmann::json::parse(t.lib.capture(*p.capture_id, false).metadata_json);
  EXPECT_EQ(meta.value("polarity", ""), "dark-on-light");
  EXPECT_EQ(meta.value("polarity_from", ""), "declared");
}

TEST(Split, CutOutsAlphaIsTheMask) {
  // A cut-out stroke: colour everywhere (the paint continues under the transparent part), the
  // stroke only where alpha is opaque.
  TestLibrary t;
  TempDir d("alpha");
  cv::Mat bgra(600, 800, CV_8UC4, cv::Scalar(60, 80, 120, 0));
  std::vector<cv::Mat> ch;
  cv::split(bgra, ch);
  cv::ellipse(ch[3], cv::Point(400, 300), cv::Size(250, 90), 20, 0, 360, cv::Scalar(255), cv::FILLED);
  cv::merge(ch, bgra);
  writeBytes(d / "cut.png", encode(".png", bgra));
  const auto o = rc::importFile(t.lib, t.medium, d / "cut.png");
  ASSERT_EQ(o.status, rc::ImportOutcome::Status::Imported) << o.message;
  EXPECT_EQ(nlohmann::json::parse(t.lib.capture(*o.capture_id, false).metadata_json).value("alpha", ""), "cut-out");
  const auto res = rc::splitCapture(t.lib, *o.capture_id, db::Role::Shape, "cut");
  ASSERT_EQ(res.regions.size(), 1u);
  EXPECT_TRUE(res.analysis.alpha_mask);
  const auto e = t.lib.exemplar(res.exemplar_ids[0]);
  cv::Mat mask(bgra.size(), CV_8UC1, cv::Scalar(0));
  e.annotation.mask.copyTo(mask(e.annotation.region));
  const cv::Mat alpha = ch[3] > 127;
  cv::Mat diff = mask != alpha;
  EXPECT_LT(cv::countNonZero(diff), 0.01 * cv::countNonZero(alpha));
}

TEST(Split, OverviewDrawsTakenOutlinesAndLeftOutMarks) {
  const SyntheticSheet s = drawSheet();
  const auto a = rc::analyseSheet(s.image);
  ASSERT_FALSE(a.strokes.empty());
  const cv::Mat v = rc::drawSplitOverview(s.image, a, {"one"}, 600);
  EXPECT_LE(std::max(v.cols, v.rows), 600 + 28);
  // Green outlines (taken) are drawn.
  cv::Mat green;
  cv::inRange(v, cv::Scalar(20, 130, 0), cv::Scalar(60, 170, 20), green);
  EXPECT_GT(cv::countNonZero(green), 100);
}
