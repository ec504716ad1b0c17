// Calibration: known synthetic lighting gradient and colour cast removed (under 2% error), a
// known homography recovered from a rendered marker sheet (corner error under 1 px), storage.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "helpers.hpp"
#include "realbrush/capture/calibration.hpp"
#include "realbrush/capture/import.hpp"

using namespace capture_test;
namespace rc = realbrush::capture;

namespace {

constexpr int kW = 600, kH = 450;
constexpr double kPaper = 0.9;

// Reflectance of a sheet with a few painted patches (BGR, 0..1).
cv::Mat reflectance() {
  cv::Mat r(kH, kW, CV_32FC3, cv::Scalar::all(kPaper));
  cv::rectangle(r, cv::Rect(60, 60, 120, 90), cv::Scalar(0.15, 0.25, 0.55), cv::FILLED);
  cv::circle(r, cv::Point(420, 140), 60, cv::Scalar(0.6, 0.3, 0.1), cv::FILLED);
  cv::line(r, cv::Point(100, 350), cv::Point(520, 300), cv::Scalar(0.2, 0.2, 0.2), 30);
  return r;
}

// Uneven light (a side lamp plus vignetting) tinted by `cast` (BGR).
cv::Mat lighting(cv::Scalar cast, double left, double right) {
  cv::Mat l(kH, kW, CV_32FC3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const double u = double(x) / kW, v = double(y) / kH - 0.5;
      const double s = (left + (right - left) * u) * (1.0 - 0.6 * v * v);
      l.at<cv::Vec3f>(y, x) = cv::Vec3f(float(s * cast[0]), float(s * cast[1]), float(s * cast[2]));
    }
  return l;
}

// Photographed = reflectance x light, with seeded sensor noise, as a 16-bit photo.
cv::Mat photograph(const cv::Mat& refl, const cv::Mat& light, int seed) {
  cv::Mat f = refl.mul(light);
  cv::Mat noise(f.size(), CV_32FC3);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.0005);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_16U, 65535.0);
  return out;
}

// Worst per-pixel error as a fraction of calibrated paper white (0.92 of full scale).
double maxRelativeError(const cv::Mat& got16, const cv::Mat& expected) {
  cv::Mat g;
  got16.convertTo(g, CV_32F, 1.0 / 65535.0);
  cv::Mat diff = cv::abs(g - expected) / 0.92;
  double mx = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &mx);
  return mx;
}

cv::Mat blankWithDust(const cv::Mat& light, int seed) {
  cv::Mat blank = photograph(cv::Mat(kH, kW, CV_32FC3, cv::Scalar::all(kPaper)), light, seed);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  for (int i = 0; i < 25; ++i)  // dust and fibres on the blank sheet must not bend the flat field
    cv::circle(blank, cv::Point(rng.uniform(0, kW), rng.uniform(0, kH)), rng.uniform(1, 4), cv::Scalar::all(8000), cv::FILLED);
  return blank;
}

}  // namespace

TEST(Calibration, LightingGradientAndColourCastAreRemovedWithinTwoPercent) {
  const cv::Mat refl = reflectance();
  const cv::Mat light = lighting(cv::Scalar(0.70, 0.85, 1.0), 0.55, 1.0);  // warm lamp on the right
  const cv::Mat photo = photograph(refl, light, 1);
  rc::CalibrationInputs in;
  in.flat = blankWithDust(light, 2);
  const auto cal = rc::computeCalibration(in);
  EXPECT_EQ(cal.flat_field.type(), CV_16UC3);
  const cv::Mat corrected = rc::applyCalibration(photo, cal);
  ASSERT_EQ(corrected.type(), CV_16UC3);
  const cv::Mat expected = refl * (0.92 / kPaper);
  // Meaningful only if the uncorrected photo was far off.
  EXPECT_GT(maxRelativeError(photo, expected), 0.3);
  EXPECT_LT(maxRelativeError(corrected, expected), 0.02);
  // Each painted patch, averaged, within 2% of its own true colour in every channel.
  cv::Mat got;
  corrected.convertTo(got, CV_32F, 1.0 / 65535.0);
  for (const cv::Rect& r : {cv::Rect(70, 70, 100, 70), cv::Rect(395, 115, 50, 50), cv::Rect(300, 310, 40, 10)}) {
    const cv::Scalar g = cv::mean(got(r)), e = cv::mean(expected(r));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(g[c] / e[c], 1.0, 0.02) << r << " channel " << c;
  }
}

TEST(Calibration, TheSameSheetOnTwoDaysMatchesAfterCalibration) {
  const cv::Mat refl = reflectance();
  const cv::Mat day1 = lighting(cv::Scalar(0.70, 0.85, 1.0), 0.55, 1.0);
  const cv::Mat day2 = lighting(cv::Scalar(1.0, 0.95, 0.8), 0.9, 0.6);  // cool window light from the left
  rc::CalibrationInputs a, b;
  a.flat = blankWithDust(day1, 3);
  b.flat = blankWithDust(day2, 4);
  const cv::Mat c1 = rc::applyCalibration(photograph(refl, day1, 5), rc::computeCalibration(a));
  const cv::Mat c2 = rc::applyCalibration(photograph(refl, day2, 6), rc::computeCalibration(b));
  cv::Mat f2;
  c2.convertTo(f2, CV_32F, 1.0 / 65535.0);
  EXPECT_LT(maxRelativeError(c1, f2), 0.02);
}

TEST(Calibration, GreyCardGainsMakeTheCardNeutral) {
  cv::Mat card(200, 300, CV_32FC3, cv::Scalar::all(0.9));
  card(cv::Rect(100, 60, 100, 80)).setTo(cv::Scalar::all(0.5));
  const cv::Mat photo = photograph(card.colRange(0, 300).rowRange(0, 200),
                                   cv::Mat(200, 300, CV_32FC3, cv::Scalar(0.6, 0.8, 1.0)), 7);
  const auto g = rc::whiteGains(photo, cv::Rect(110, 70, 80, 60), 0.5);
  const cv::Mat fixed = rc::applyWhite(photo, g);
  const cv::Scalar m = cv::mean(fixed(cv::Rect(110, 70, 80, 60))) / 65535.0;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(m[c], 0.5, 0.005) << c;
  EXPECT_GT(g[2], g[0]);  // blue was weakest: it gets the largest gain (R, G, B order)
}

// --- rectification ------------------------------------------------------------------------------

namespace {

constexpr double kPpm = 4.0;

// A photo of the rendered sheet, taken from above at an angle: sheet px -> photo px.
cv::Matx33d trueHomography() {
  const double a = 8.0 * CV_PI / 180.0, s = 0.92;
  cv::Matx33d rot(s * std::cos(a), -s * std::sin(a), 180.0, s * std::sin(a), s * std::cos(a), 60.0, 0, 0, 1);
  cv::Matx33d persp(1, 0, 0, 0, 1, 0, 6e-5, -4e-5, 1);
  return persp * rot;
}

cv::Mat photographSheet(const cv::Mat& sheet, const cv::Matx33d& H, cv::Size size) {
  cv::Mat photo;
  cv::warpPerspective(sheet, photo, cv::Mat(H), size, cv::INTER_AREA, cv::BORDER_CONSTANT, cv::Scalar(40, 45, 50));
  cv::GaussianBlur(photo, photo, cv::Size(3, 3), 0.7);
  cv::Mat noise(photo.size(), CV_8UC3);
  cv::RNG rng(11);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 6);
  photo -= noise;
  return photo;
}

double worstSheetCornerError(const cv::Matx33d& H_true, const cv::Matx33d& H_found, cv::Size sheet_px) {
  const std::vector<cv::Point2f> corners = {{0, 0}, {float(sheet_px.width), 0},
                                            {float(sheet_px.width), float(sheet_px.height)}, {0, float(sheet_px.height)}};
  std::vector<cv::Point2f> in_photo, back;
  cv::perspectiveTransform(corners, in_photo, H_true);
  cv::perspectiveTransform(in_photo, back, H_found);
  double worst = 0;
  for (std::size_t i = 0; i < 4; ++i) worst = std::max(worst, double(cv::norm(back[i] - corners[i])));
  return worst;
}

}  // namespace

TEST(Rectification, MarkerSheetHomographyRecoveredWithinOnePixel) {
  const rc::SheetLayout layout;
  const cv::Mat sheet = rc::renderMarkerSheet(layout, kPpm);
  const cv::Matx33d H = trueHomography();
  const cv::Mat photo = photographSheet(sheet, H, cv::Size(1100, 1300));
  const auto d = rc::detectMarkerSheet(photo, layout, kPpm);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->marker_ids.size(), 4u);
  EXPECT_EQ(d->rectified_size, sheet.size());
  const double err = worstSheetCornerError(H, d->homography, sheet.size());
  EXPECT_LT(err, 1.0) << "worst sheet-corner error " << err << " px";
  // Scale from marker size: the photo shows the sheet at about 0.92 x 4 px/mm.
  EXPECT_NEAR(d->photo_px_per_mm, 0.92 * kPpm, 0.2);
  // Rectified, the photo lines up with the rendered sheet.
  const cv::Mat rect = rc::rectify(photo, d->homography, d->rectified_size);
  cv::Mat a, b;
  cv::cvtColor(rect, a, cv::COLOR_BGR2GRAY);
  cv::cvtColor(sheet, b, cv::COLOR_BGR2GRAY);
  EXPECT_LT(cv::norm(a, b, cv::NORM_L1) / double(a.total()), 12.0);
}

TEST(Rectification, ThreeMarkersAreEnoughAndTwoAreNot) {
  const rc::SheetLayout layout;
  cv::Mat sheet = rc::renderMarkerSheet(layout, kPpm);
  const cv::Matx33d H = trueHomography();
  const auto hide = [&](cv::Mat s, int i) {
    const cv::Point2d o = layout.markerOrigin(i);
    cv::rectangle(s, cv::Rect(int(o.x * kPpm), int(o.y * kPpm), int(layout.marker_mm * kPpm), int(layout.marker_mm * kPpm)),
                  cv::Scalar::all(255), cv::FILLED);
  };
  hide(sheet, 2);  // a thumb over the bottom-right marker
  const auto three = rc::detectMarkerSheet(photographSheet(sheet, H, cv::Size(1100, 1300)), layout, kPpm);
  ASSERT_TRUE(three.has_value());
  EXPECT_EQ(three->marker_ids.size(), 3u);
  EXPECT_LT(worstSheetCornerError(H, three->homography, sheet.size()), 1.5);
  hide(sheet, 0);
  EXPECT_FALSE(rc::detectMarkerSheet(photographSheet(sheet, H, cv::Size(1100, 1300)), layout, kPpm).has_value());
}

TEST(Rectification, PlainSheetOutlineGivesTheHomographyWithoutMarkers) {
  const rc::SheetLayout layout;
  const cv::Mat blank(int(layout.height_mm * kPpm), int(layout.width_mm * kPpm), CV_8UC3, cv::Scalar::all(245));
  const cv::Matx33d H = trueHomography();
  const cv::Mat photo = photographSheet(blank, H, cv::Size(1100, 1300));
  const auto corners = rc::findSheetCorners(photo);
  ASSERT_TRUE(corners.has_value());
  const auto d = rc::sheetFromCorners(*corners, layout, kPpm);
  EXPECT_LT(worstSheetCornerError(H, d.homography, blank.size()), 1.5);
}

TEST(Rectification, MarkerSheetPngAndPdfAreWritten) {
  TempDir d("sheet");
  const rc::SheetLayout layout;
  rc::writeMarkerSheet(layout, (d / "sheet.png").string());
  rc::writeMarkerSheet(layout, (d / "sheet.pdf").string());
  const cv::Mat png = cv::imread((d / "sheet.png").string());
  EXPECT_EQ(png.size(), cv::Size(2480, 3508));  // A4 at 300 dpi
  ASSERT_TRUE(rc::detectMarkerSheet(png, layout, 300 / 25.4).has_value());
  const auto pdf = readBytes(d / "sheet.pdf");
  ASSERT_GT(pdf.size(), 1000u);
  EXPECT_EQ(std::string(pdf.begin(), pdf.begin() + 8), "%PDF-1.4");
  const std::string tail(pdf.end() - 6, pdf.end());
  EXPECT_EQ(tail, "%%EOF\n");
  EXPECT_THROW(rc::writeMarkerSheet(layout, (d / "sheet.bmp").string()), std::runtime_error);
  EXPECT_FALSE(fs::exists(d / "sheet.bmp"));
}

// --- stored once, referenced, derived on demand ---------------------------------------------------

TEST(Calibration, StoredOnceReferencedByCapturesOriginalBytesUntouched) {
  TestLibrary t;
  TempDir d("calstore");
  const cv::Mat refl = reflectance();
  const cv::Mat light = lighting(cv::Scalar(0.7, 0.85, 1.0), 0.55, 1.0);
  writeBytes(d / "a.png", encode(".png", photograph(refl, light, 21)));
  writeBytes(d / "b.png", encode(".png", photograph(refl, light, 22)));
  const auto oa = rc::importFile(t.lib, t.medium, d / "a.png");
  const auto ob = rc::importFile(t.lib, t.medium, d / "b.png");
  ASSERT_EQ(oa.status, rc::ImportOutcome::Status::Imported) << oa.message;
  ASSERT_EQ(ob.status, rc::ImportOutcome::Status::Imported) << ob.message;

  rc::CalibrationInputs in;
  in.name = "session-1";
  in.flat = blankWithDust(light, 23);
  const auto id = t.lib.addCalibration(rc::computeCalibration(in));
  t.lib.setCaptureCalibration(*oa.capture_id, id);
  t.lib.setCaptureCalibration(*ob.capture_id, id);
  ASSERT_EQ(t.lib.calibrations().size(), 1u);
  EXPECT_EQ(t.lib.capture(*oa.capture_id, false).calibration_id, id);
  EXPECT_EQ(t.lib.capture(*ob.capture_id, false).calibration_id, id);
  const auto stored = t.lib.calibration(id);
  EXPECT_EQ(nlohmann::json::parse(stored.params_json).at("version"), 1);

  const cv::Mat corrected = rc::calibratedCapture(t.lib, *oa.capture_id);
  EXPECT_LT(maxRelativeError(corrected, refl * (0.92 / kPaper)), 0.02);
  // The original bytes are still the file's bytes.
  EXPECT_EQ(t.lib.capture(*oa.capture_id).bytes, readBytes(d / "a.png"));
}
