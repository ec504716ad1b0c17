// rb-annotate-studio on a copy of the sample library (fixture sample_library): a shape
// exemplar's spine drawn, saved and read back, extracted from the studio; a spine off the
// stroke fails with its reason; a smear pair's background spine; a smudge's footprint density.
// Screenshots in the build tree.
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <QApplication>
#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QGroupBox>
#include <QMouseEvent>
#include <QPushButton>
#include <QSignalSpy>
#include <QTest>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/studio/studio_window.hpp"
#include "studio_test_support.hpp"

namespace fs = std::filesystem;
using namespace realbrush;
using studio::StudioWindow;

namespace {

QString q(const fs::path& p) { return QString::fromStdString(p.string()); }

fs::path samplesLibrary() {
  const char* dir = std::getenv("REALBRUSH_SAMPLES_DIR");
  return dir ? fs::path(dir) / "samples.rblib" : fs::path();
}

/// Selects medium/name and waits for its photo; returns its id.
std::int64_t show(StudioWindow& w, const char* medium, const char* name) {
  const auto id = w.findExemplar(medium, name);
  if (!id) return 0;
  QElapsedTimer t;
  t.start();
  if (!w.selectExemplar(*id) || !test::waitIdle(w)) return 0;
  std::printf("[studio] %s/%s shown in %lld ms (photo decoded, lightness, overlay)\n", medium, name,
              static_cast<long long>(t.elapsed()));
  return w.markView()->hasPhoto() ? *id : 0;
}

bool extract(StudioWindow& w) {
  QSignalSpy done(&w, &StudioWindow::extractionFinished);
  w.extract();
  return done.wait(120000) && done.takeFirst().at(0).toBool();
}

/// Each test works on its own copy of the sample library, open in a shown window.
class StudioOnSampleLibrary : public ::testing::Test {
 protected:
  void openCopy(const std::string& copy_name) {
    const fs::path src = samplesLibrary();
    ASSERT_TRUE(fs::exists(src)) << "REALBRUSH_SAMPLES_DIR/samples.rblib (fixture sample_library) missing: " << src;
    file = test::copyLibrary(src, copy_name);
    win.resize(1500, 950);
    win.show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(&win));
    QElapsedTimer t;
    t.start();
    ASSERT_TRUE(win.openLibrary(q(file))) << win.lastMessage().toStdString();
    std::printf("[studio] opened %s in %lld ms\n", src.filename().c_str(), static_cast<long long>(t.elapsed()));
  }
  StudioWindow win;
  fs::path file;
};

}  // namespace

TEST_F(StudioOnSampleLibrary, ShapeSpineDrawnSavedExtractedAndAPairsBackgroundSpine) {
  ASSERT_NO_FATAL_FAILURE(openCopy("samples_copy"));

  // A shape: redraw its spine through the sample's own rough spine, 12 px apart.
  const std::int64_t shape = show(win, "oil", "oil-shape-00");
  ASSERT_NE(shape, 0) << win.lastMessage().toStdString();
  const runtime::Polyline rough = runtime::resampleBySpacing(win.marks().spine, 12.0);
  ASSERT_GE(rough.size(), 5u);
  win.setTool(studio::MarkTool::DrawSpine);
  const auto drawn = test::toWidget(win, rough);
  test::mouseDrag(win.markView(), drawn);
  ASSERT_TRUE(win.save());
  {
    const runtime::Polyline got = db::Library::open(file, db::OpenMode::ReadOnly).exemplar(shape).annotation.spine;
    ASSERT_EQ(got.size(), drawn.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      const cv::Point2f want = win.markView()->toCapture(QPointF(drawn[i]));
      EXPECT_NEAR(got[i].x, want.x, 0.5) << "point " << i;
      EXPECT_NEAR(got[i].y, want.y, 0.5) << "point " << i;
    }
  }
  ASSERT_TRUE(extract(win)) << win.resultText().toStdString();
  std::printf("[studio] oil-shape-00 extracted from the studio in %.3f s (save + extract + overlay)\n",
              win.lastExtractSeconds());
  EXPECT_EQ(db::Library::open(file, db::OpenMode::ReadOnly).exemplar(shape).state, db::ExemplarState::Extracted);
  EXPECT_FALSE(win.overlay().isNull());
  test::saveShot(&win, "sample_shape_extracted");

  // A spine along the paper beside the stroke: extraction fails, the reason is stored and shown.
  const std::int64_t other = show(win, "oil", "oil-shape-01");
  ASSERT_NE(other, 0);
  const cv::Rect r = win.marks().region;
  runtime::Polyline off{{r.x + 3.0f, r.y + 3.0f}, {r.x + r.width * 0.5f, r.y + 4.0f}, {r.x + r.width - 4.0f, r.y + 3.0f}};
  test::mouseDrag(win.markView(), test::toWidget(win, off));
  ASSERT_FALSE(extract(win));
  const db::Exemplar failed = db::Library::open(file, db::OpenMode::ReadOnly).exemplar(other);
  EXPECT_EQ(failed.state, db::ExemplarState::Failed);
  ASSERT_FALSE(failed.failure_reason.empty());
  std::printf("[studio] oil-shape-01 with the spine off the stroke: %s\n", failed.failure_reason.c_str());
  EXPECT_TRUE(win.resultText().contains(QString::fromStdString(failed.failure_reason)));
  test::saveShot(&win, "sample_shape_failed");

  // A smear pair: the background spine is drawn with the toggle, the foreground one stays.
  const std::int64_t smear = show(win, "oil", "oil-smear-00");
  ASSERT_NE(smear, 0);
  const runtime::Polyline fg = win.marks().spine;
  const runtime::Polyline bg = runtime::resampleBySpacing(win.marks().background_spine, 12.0);
  ASSERT_GE(bg.size(), 3u);
  win.setTarget(studio::SpineTarget::Background);
  test::mouseDrag(win.markView(), test::toWidget(win, bg));
  EXPECT_EQ(win.marks().spine, fg);
  // The drag goes through whole widget px: half a pixel's diagonal at this zoom (the views'
  // tab bar and the tree's filter box leave the photo less room than before).
  EXPECT_LT(test::maxDistanceTo(win.marks().background_spine, bg), std::max(1.0, 0.75 / win.markView()->zoom()));
  EXPECT_NE(win.marks().background_spine, db::Library::open(file, db::OpenMode::ReadOnly).exemplar(smear).annotation.background_spine);
  ASSERT_TRUE(extract(win)) << win.resultText().toStdString();
  std::printf("[studio] oil-smear-00 extracted from the studio in %.3f s\n", win.lastExtractSeconds());
  EXPECT_EQ(db::Library::open(file, db::OpenMode::ReadOnly).exemplar(smear).state, db::ExemplarState::Extracted);
  test::saveShot(&win, "sample_smear_extracted");
}

// A smear pair: F painted out in a spot after extraction (the brush starts from the
// extracted F), the before photo dragged and nudged into a manual alignment, which the next
// extraction uses; Reset goes back to automatic.
TEST_F(StudioOnSampleLibrary, PairForegroundPaintedOutAndBeforePhotoAlignedByHand) {
  ASSERT_NO_FATAL_FAILURE(openCopy("samples_copy_pair"));
  const std::int64_t id = show(win, "oil", "oil-smear-00");
  ASSERT_NE(id, 0) << win.lastMessage().toStdString();
  ASSERT_TRUE(extract(win)) << win.resultText().toStdString();
  const cv::Mat auto_before_aligned =
      db::Library::open(file, db::OpenMode::ReadOnly).derivedImage(id, runtime::derived::kBeforeAligned);

  // The brush's start for F is the extracted F, in the region's frame.
  win.setTool(studio::MarkTool::Brush);
  win.setMaskLayer(studio::MaskLayer::Foreground);
  const cv::Rect region = win.marks().region;
  const cv::Mat start = win.layerMask(studio::MaskLayer::Foreground).clone();
  ASSERT_EQ(start.size(), region.size());
  const cv::Mat derived_f = db::Library::open(file, db::OpenMode::ReadOnly).derivedImage(id, runtime::derived::kForegroundMask);
  ASSERT_EQ(cv::countNonZero(start), cv::countNonZero(derived_f)) << "the start is the extracted F";
  ASSERT_EQ(win.markView()->tints().size(), 2u) << "F and B tinted";
  test::saveShot(&win, "sample_pair_f_and_b");

  // A notch in F's edge a quarter along its spine (a hole across the spine would cut F
  // and extraction would rightly refuse it): walk from the spine sideways to F's edge.
  const runtime::Polyline fsp = runtime::resampleBySpacing(win.marks().spine, 4.0);
  const cv::Point2f on = fsp[fsp.size() / 4], along = fsp[fsp.size() / 4 + 1] - on;
  const cv::Point2f normal = cv::Point2f(-along.y, along.x) / std::hypot(along.x, along.y);
  const auto inF = [&](cv::Point2f c) {
    const cv::Point l(cvFloor(c.x) - region.x, cvFloor(c.y) - region.y);
    return cv::Rect(0, 0, start.cols, start.rows).contains(l) && start.at<uchar>(l) != 0;
  };
  ASSERT_TRUE(inF(on)) << "the spine runs on F";
  float half = 0;
  while (half < 200 && inF(on + (half + 1) * normal)) ++half;
  ASSERT_GE(half, 10.0f) << "F is wide enough for a notch";
  const cv::Point2f spot = on + (half - 2) * normal;
  const cv::Point local(cvFloor(spot.x) - region.x, cvFloor(spot.y) - region.y);
  win.setBrushErase(true);
  win.setBrushRadius(5);
  const std::vector<QPoint> w = test::toWidget(win, {spot});
  test::mouseDrag(win.markView(), {w[0], w[0]});
  cv::Mat band;
  const cv::Mat want = test::expectedBrush(start, region, test::toCapture(win, w), 5.0, 0, 0.02, band);
  ASSERT_GT(cv::countNonZero(want != start), 30) << "the spot had F in it";
  test::saveShot(&win, "sample_pair_f_erased");
  {
    // The README's picture: the marks view and the controls, 256 colours keep it small.
    // Zoomed to the notch, the brush outline beside it.
    studio::MarkView* v = win.markView();
    v->zoomBy(3.0, v->toWidget(spot));
    const QPointF hover = v->toWidget(spot + 14.0f * normal);
    QMouseEvent move(QEvent::MouseMove, hover, v->mapToGlobal(hover), Qt::NoButton, Qt::NoButton, Qt::NoModifier);
    QApplication::sendEvent(v, &move);
    const QPoint at = v->mapTo(&win, QPoint(0, 0));
    const QRect part(at.x(), at.y(), win.width() - at.x(), v->height());
    const QImage img = win.grab(part).toImage().convertToFormat(QImage::Format_Indexed8, Qt::DiffuseDither);
    img.save(QString::fromStdString(test::shotsDir() + "/annotate-studio-masks.png"));
    v->fit();
  }
  ASSERT_TRUE(win.save());
  const cv::Mat fm = db::Library::open(file, db::OpenMode::ReadOnly).exemplar(id).annotation.foreground_mask;
  ASSERT_EQ(fm.size(), region.size());
  cv::Mat diff = (fm != want) & (band == 0);
  EXPECT_EQ(cv::countNonZero(diff), 0) << "F erased in the spot, the rest as extracted";
  EXPECT_EQ(fm.at<uchar>(local), 0);
  EXPECT_TRUE(db::Library::open(file, db::OpenMode::ReadOnly).exemplar(id).annotation.background_mask.empty())
      << "B was not painted: still automatic";

  // Alignment: drag the before photo by (40, -25) widget px, then nudge it.
  win.setTool(studio::MarkTool::AlignBefore);
  studio::MarkView* v = win.markView();
  ASSERT_TRUE(v->hasBefore());
  const double z = v->zoom();
  // The before photo starts where extraction's own registration puts it (the sample camera
  // moved by a few px between the shots).
  const cv::Point2f auto_offset = win.beforeOffset();
  EXPECT_GT(cv::norm(auto_offset), 0.5) << "the automatic registration is shown";
  const QPoint a = v->toWidget(cv::Point2f(region.x + region.width / 2.0f, region.y + region.height / 2.0f)).toPoint();
  test::mouseDrag(v, {a, a + QPoint(20, -12), a + QPoint(40, -25)});
  QTest::keyClick(v, Qt::Key_Left, Qt::ShiftModifier);
  QTest::keyClick(v, Qt::Key_Down);
  const cv::Point2f want_offset = auto_offset + cv::Point2f(float(40 / z - 10), float(-25 / z + 1));
  test::saveShot(&win, "sample_pair_before_aligned");
  for (auto* c : win.findChildren<QCheckBox*>())
    if (c->text().startsWith("Difference")) c->setChecked(true);
  for (auto* c : win.findChildren<QCheckBox*>())
    if (c->text() == "Show mask") c->setChecked(false);
  test::saveShot(&win, "sample_pair_before_difference");
  ASSERT_TRUE(win.save());
  const auto h = db::Library::open(file, db::OpenMode::ReadOnly).exemplar(id).annotation.before_alignment;
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR((*h)[2], want_offset.x, 0.5);
  EXPECT_NEAR((*h)[5], want_offset.y, 0.5);
  EXPECT_EQ((*h)[0], 1.0);
  EXPECT_EQ((*h)[1], 0.0);

  // Extraction uses both: F has the hole, the before photo is warped by the manual offset.
  ASSERT_TRUE(extract(win)) << win.resultText().toStdString();
  db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
  const cv::Mat f_after = lib.derivedImage(id, runtime::derived::kForegroundMask);
  EXPECT_EQ(f_after.at<uchar>(local), 0) << "the erased spot is out of the extracted F";
  const cv::Mat manual_before_aligned = lib.derivedImage(id, runtime::derived::kBeforeAligned);
  ASSERT_EQ(manual_before_aligned.size(), auto_before_aligned.size());
  EXPECT_GT(cv::norm(manual_before_aligned, auto_before_aligned, cv::NORM_L1) / manual_before_aligned.total(), 100.0)
      << "the manual alignment replaced the automatic one";

  QPushButton* reset = nullptr;
  for (auto* b : win.findChildren<QPushButton*>())
    if (b->text() == "Reset alignment") reset = b;
  ASSERT_NE(reset, nullptr);
  QTest::mouseClick(reset, Qt::LeftButton);
  ASSERT_TRUE(win.save());
  EXPECT_FALSE(db::Library::open(file, db::OpenMode::ReadOnly).exemplar(id).annotation.before_alignment.has_value());
}

// A sample smudge: the footprint control's value moves where the extracted F's trail ends
// (a higher density, a shorter trail: fewer F pixels, none outside the default's F grown).
TEST_F(StudioOnSampleLibrary, SmudgeFootprintDensityShortensTheExtractedTrail) {
  ASSERT_NO_FATAL_FAILURE(openCopy("samples_copy_smudge"));
  const std::int64_t id = show(win, "oil", "oil-smudge-00");
  ASSERT_NE(id, 0) << win.lastMessage().toStdString();
  ASSERT_TRUE(win.footprintGroup()->isVisible());
  ASSERT_TRUE(win.footprintGroup()->isEnabled());
  ASSERT_FALSE(win.marks().footprint_density.has_value()) << "the sample leaves it to extraction";
  const auto derivedF = [&] {
    return db::Library::open(file, db::OpenMode::ReadOnly).derivedImage(id, runtime::derived::kForegroundMask);
  };
  ASSERT_TRUE(extract(win)) << win.resultText().toStdString();
  const cv::Mat standard = derivedF();

  const double high = 2 * StudioWindow::defaultFootprintDensity();
  win.footprintSpinBox()->setValue(high);
  ASSERT_TRUE(extract(win)) << win.resultText().toStdString();
  EXPECT_DOUBLE_EQ(*db::Library::open(file, db::OpenMode::ReadOnly).exemplar(id).annotation.footprint_density, high);
  const cv::Mat shorter = derivedF();
  ASSERT_EQ(shorter.size(), standard.size());
  const int n_standard = cv::countNonZero(standard), n_shorter = cv::countNonZero(shorter);
  std::printf("[studio] oil-smudge-00 F: %d px at the default %.2f, %d px at %.2f (%.1f%%)\n", n_standard,
              StudioWindow::defaultFootprintDensity(), n_shorter, high, 100.0 * n_shorter / n_standard);
  EXPECT_LT(n_shorter, 0.97 * n_standard) << "a higher density ends the trail sooner";
  EXPECT_GT(n_shorter, 0.5 * n_standard) << "the band inside B stays";
  // Shorter, not elsewhere: the new F lies within the default's (grown by the 3 px closing).
  cv::Mat grown;
  cv::dilate(standard, grown, cv::Mat::ones(7, 7, CV_8U));
  EXPECT_LT(cv::countNonZero(shorter & ~grown), 0.01 * n_shorter);
  test::saveShot(&win, "sample_smudge_footprint");
  {
    // The README's picture: the marks view (F red, B blue) and the controls, 256 colours.
    studio::MarkView* v = win.markView();
    const QPoint at = v->mapTo(&win, QPoint(0, 0));
    const QRect part(at.x(), at.y(), win.width() - at.x(), v->height());
    const QImage img = win.grab(part).toImage().convertToFormat(QImage::Format_Indexed8, Qt::DiffuseDither);
    img.save(QString::fromStdString(test::shotsDir() + "/annotate-studio-footprint.png"));
  }
}
