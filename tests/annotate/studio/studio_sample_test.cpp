// rb-annotate-studio on a copy of the sample library (fixture sample_library): a shape
// exemplar's spine drawn, saved and read back, extracted from the studio; a spine off the
// stroke fails with its reason; a smear pair's background spine. Screenshots in the build tree.
#include <cstdlib>

#include <QApplication>
#include <QElapsedTimer>
#include <QSignalSpy>
#include <QTest>

#include <gtest/gtest.h>

#include "realbrush/db/library.hpp"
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

}  // namespace

TEST(StudioOnSampleLibrary, ShapeSpineDrawnSavedExtractedAndAPairsBackgroundSpine) {
  const fs::path src = samplesLibrary();
  ASSERT_TRUE(fs::exists(src)) << "REALBRUSH_SAMPLES_DIR/samples.rblib (fixture sample_library) missing: " << src;
  const fs::path file = test::copyLibrary(src, "samples_copy");

  StudioWindow win;
  win.resize(1500, 950);
  win.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&win));
  QElapsedTimer t;
  t.start();
  ASSERT_TRUE(win.openLibrary(q(file))) << win.lastMessage().toStdString();
  std::printf("[studio] opened %s in %lld ms\n", src.filename().c_str(), static_cast<long long>(t.elapsed()));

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
  EXPECT_LT(test::maxDistanceTo(win.marks().background_spine, bg), 1.0);
  EXPECT_NE(win.marks().background_spine, db::Library::open(file, db::OpenMode::ReadOnly).exemplar(smear).annotation.background_spine);
  ASSERT_TRUE(extract(win)) << win.resultText().toStdString();
  std::printf("[studio] oil-smear-00 extracted from the studio in %.3f s\n", win.lastExtractSeconds());
  EXPECT_EQ(db::Library::open(file, db::OpenMode::ReadOnly).exemplar(smear).state, db::ExemplarState::Extracted);
  test::saveShot(&win, "sample_smear_extracted");
}
