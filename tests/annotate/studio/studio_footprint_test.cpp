// The "Footprint (trail end)" control: a smudge pair's Annotation::footprint_density, set in
// the studio, saved, undone, and used by Extract. On the synthetic library plus a synthetic
// smudge pair whose trail fades with distance (test::smudgePair), so its end moves with it.
#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QGroupBox>
#include <QSignalSpy>
#include <QSlider>
#include <QTest>
#include <QUndoStack>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/studio/studio_window.hpp"
#include "studio_test_support.hpp"

using namespace realbrush;
using studio::StudioWindow;

namespace {

class StudioFootprint : public ::testing::Test {
 protected:
  void SetUp() override {
    lib_ = test::makeSyntheticLibrary(::testing::UnitTest::GetInstance()->current_test_info()->name());
    smudge_ = test::addSmudgePair(lib_);
    win_ = std::make_unique<StudioWindow>();
    win_->resize(1200, 800);
    win_->show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(win_.get()));
    ASSERT_TRUE(win_->openLibrary(QString::fromStdString(lib_.file.string()))) << win_->lastMessage().toStdString();
  }
  void TearDown() override { test::stopAnswering(); }
  void show(std::int64_t id) {
    ASSERT_TRUE(win_->selectExemplar(id));
    ASSERT_TRUE(test::waitIdle(*win_));
    ASSERT_TRUE(win_->markView()->hasPhoto()) << win_->lastMessage().toStdString();
  }
  db::Exemplar stored(std::int64_t id) const {
    return db::Library::open(lib_.file, db::OpenMode::ReadOnly).exemplar(id);
  }
  /// Extracts through the Extract path; the derived F (region frame) as the library holds it.
  cv::Mat extractF() {
    QSignalSpy done(win_.get(), &StudioWindow::extractionFinished);
    win_->extract();
    EXPECT_TRUE(done.wait(60000));
    if (done.isEmpty()) return {};
    EXPECT_TRUE(done.takeFirst().at(0).toBool()) << win_->lastMessage().toStdString();
    cv::Mat f;
    try {
      f = db::Library::open(lib_.file, db::OpenMode::ReadOnly).derivedImage(smudge_, runtime::derived::kForegroundMask);
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
      return {};
    }
    // What the person sees as F (the red tint) is that mask.
    const cv::Mat shown = win_->layerMask(studio::MaskLayer::Foreground);
    EXPECT_EQ(shown.size(), f.size());
    if (shown.size() == f.size()) {
      EXPECT_EQ(cv::countNonZero(shown != f), 0) << "the F shown is the derived one";
    }
    return f;
  }
  /// The last row of `f` (region frame) in the finger's column that is in F: the trail's end.
  int trailEnd(const cv::Mat& f) const {
    const int x = 300 - stored(smudge_).annotation.region.x;
    int last = -1;
    for (int y = 0; y < f.rows; ++y)
      if (f.at<uchar>(y, x)) last = y;
    return last;
  }

  test::SyntheticLibrary lib_;
  std::int64_t smudge_ = 0;
  std::unique_ptr<StudioWindow> win_;
};

}  // namespace

TEST_F(StudioFootprint, ControlIsHiddenForAShapeAndShownWithTheDefaultForASmudgePair) {
  show(lib_.first);
  QGroupBox* g = win_->footprintGroup();
  EXPECT_FALSE(g->isVisible()) << "a shape has no footprint";
  EXPECT_FALSE(g->isEnabled());
  win_->setFootprintDensity(0.2);
  EXPECT_FALSE(win_->marks().footprint_density.has_value()) << "a shape's marks take no footprint density";
  EXPECT_FALSE(win_->dirty());

  show(smudge_);
  EXPECT_TRUE(g->isVisible());
  EXPECT_TRUE(g->isEnabled());
  EXPECT_TRUE(win_->footprintAutoBox()->isChecked());
  const double def = annotate::ExtractParams{}.footprint_density;
  EXPECT_DOUBLE_EQ(StudioWindow::defaultFootprintDensity(), def);
  EXPECT_DOUBLE_EQ(win_->footprintDensity(), def);
  EXPECT_NEAR(win_->footprintSpinBox()->value(), def, 1e-9);
  EXPECT_EQ(win_->footprintSlider()->value(), StudioWindow::footprintSliderValue(def));
  EXPECT_TRUE(win_->footprintAutoBox()->text().contains(QString::number(def, 'f', 2)))
      << win_->footprintAutoBox()->text().toStdString();
  EXPECT_TRUE(win_->footprintText().contains("automatic")) << win_->footprintText().toStdString();
  // A painted F wins over the footprint: the panel says the value is not used.
  studio::Marks painted = win_->marks();
  painted.foreground_mask = cv::Mat(painted.region.size(), CV_8UC1, cv::Scalar(255));
  win_->editMarks(painted, "paint F");
  EXPECT_TRUE(win_->footprintText().contains("Not used")) << win_->footprintText().toStdString();
  win_->undoStack()->undo();
  EXPECT_FALSE(win_->footprintText().contains("Not used")) << win_->footprintText().toStdString();

  // Log scale: the ends are the db's range, and 0.03..0.2 (where trails end) gets at least
  // 45% of the slider's travel (linear would give it 35%).
  QSlider* s = win_->footprintSlider();
  EXPECT_NEAR(StudioWindow::footprintOfSlider(s->minimum()), 0.01, 1e-9);
  EXPECT_NEAR(StudioWindow::footprintOfSlider(s->maximum()), 0.5, 1e-9);
  const int span = StudioWindow::footprintSliderValue(0.2) - StudioWindow::footprintSliderValue(0.03);
  EXPECT_GE(span, 0.45 * (s->maximum() - s->minimum()));

  // Back to the shape: hidden again.
  show(lib_.second);
  EXPECT_FALSE(g->isVisible());
  EXPECT_FALSE(g->isEnabled());
}

TEST_F(StudioFootprint, SliderSetsTheValueSaveStoresItUndoRestoresAndAutomaticClearsIt) {
  show(smudge_);
  QSlider* s = win_->footprintSlider();
  // A drag: several values, one undo step.
  s->setValue(StudioWindow::footprintSliderValue(0.12));
  s->setValue(StudioWindow::footprintSliderValue(0.16));
  s->setValue(StudioWindow::footprintSliderValue(0.2));
  ASSERT_TRUE(win_->marks().footprint_density.has_value());
  EXPECT_NEAR(*win_->marks().footprint_density, 0.2, 0.002);
  EXPECT_FALSE(win_->footprintAutoBox()->isChecked());
  EXPECT_NEAR(win_->footprintSpinBox()->value(), *win_->marks().footprint_density, 1e-9) << "the spin box follows";
  EXPECT_EQ(win_->undoStack()->count(), 1) << "a slider drag is one undo step";
  EXPECT_TRUE(win_->dirty());
  EXPECT_TRUE(win_->isWindowModified());
  EXPECT_FALSE(stored(smudge_).annotation.footprint_density.has_value()) << "nothing written before Save";

  // The spin box sets an exact value (and the slider follows); out of range is clamped.
  win_->footprintSpinBox()->setValue(0.123);
  EXPECT_DOUBLE_EQ(*win_->marks().footprint_density, 0.123);
  EXPECT_EQ(s->value(), StudioWindow::footprintSliderValue(0.123));
  ASSERT_TRUE(win_->save());
  EXPECT_FALSE(win_->dirty());
  const auto saved = stored(smudge_).annotation.footprint_density;
  ASSERT_TRUE(saved.has_value());
  EXPECT_DOUBLE_EQ(*saved, 0.123);

  // Read back by a fresh window.
  {
    StudioWindow again;
    again.resize(1200, 800);
    again.show();
    ASSERT_TRUE(again.openLibrary(QString::fromStdString(lib_.file.string())));
    ASSERT_TRUE(again.selectExemplar(smudge_));
    ASSERT_TRUE(test::waitIdle(again));
    ASSERT_TRUE(again.marks().footprint_density.has_value());
    EXPECT_DOUBLE_EQ(*again.marks().footprint_density, 0.123);
    EXPECT_NEAR(again.footprintSpinBox()->value(), 0.123, 1e-9);
    EXPECT_FALSE(again.footprintAutoBox()->isChecked());
  }

  // Undo (the drag and the spin box value merged): back to unset, the default shown.
  const int steps = win_->undoStack()->count();
  win_->undoStack()->undo();
  EXPECT_FALSE(win_->marks().footprint_density.has_value());
  EXPECT_TRUE(win_->footprintAutoBox()->isChecked());
  EXPECT_EQ(s->value(), StudioWindow::footprintSliderValue(StudioWindow::defaultFootprintDensity()));
  EXPECT_TRUE(win_->dirty()) << "unset differs from the saved 0.123";
  win_->undoStack()->redo();
  EXPECT_DOUBLE_EQ(*win_->marks().footprint_density, 0.123);
  EXPECT_FALSE(win_->dirty());

  // "Automatic" clears it, as a step of its own: undo gives the set value back.
  QTest::mouseClick(win_->footprintAutoBox(), Qt::LeftButton, Qt::NoModifier,
                    QPoint(8, win_->footprintAutoBox()->height() / 2));
  EXPECT_FALSE(win_->marks().footprint_density.has_value());
  EXPECT_EQ(win_->undoStack()->count(), steps + 1);
  win_->undoStack()->undo();
  EXPECT_DOUBLE_EQ(*win_->marks().footprint_density, 0.123);
  win_->undoStack()->redo();
  ASSERT_TRUE(win_->save());
  EXPECT_FALSE(stored(smudge_).annotation.footprint_density.has_value());

  // Unchecking Automatic sets the default explicitly (what the slider showed).
  QTest::mouseClick(win_->footprintAutoBox(), Qt::LeftButton, Qt::NoModifier,
                    QPoint(8, win_->footprintAutoBox()->height() / 2));
  ASSERT_TRUE(win_->marks().footprint_density.has_value());
  EXPECT_DOUBLE_EQ(*win_->marks().footprint_density, StudioWindow::defaultFootprintDensity());
  // The db's range: a value past it is clamped, never refused at Save.
  win_->setFootprintDensity(0.9);
  EXPECT_DOUBLE_EQ(*win_->marks().footprint_density, 0.5);
  win_->setFootprintDensity(0.001);
  EXPECT_DOUBLE_EQ(*win_->marks().footprint_density, 0.01);
  ASSERT_TRUE(win_->save());
  EXPECT_DOUBLE_EQ(*stored(smudge_).annotation.footprint_density, 0.01);
}

TEST_F(StudioFootprint, ExtractWithAHigherDensityEndsTheTrailSoonerAndALowerOneLater) {
  show(smudge_);
  const cv::Mat standard = extractF();
  ASSERT_FALSE(standard.empty());
  const int n_standard = cv::countNonZero(standard), end_standard = trailEnd(standard);

  // Moving the slider says the F shown is from the old value until Extract.
  win_->footprintSlider()->setValue(StudioWindow::footprintSliderValue(0.2));
  const double high = *win_->marks().footprint_density;
  EXPECT_TRUE(win_->footprintText().contains("Extract to see")) << win_->footprintText().toStdString();
  const cv::Mat shorter = extractF();
  ASSERT_FALSE(shorter.empty());
  ASSERT_TRUE(stored(smudge_).annotation.footprint_density.has_value()) << "Extract saves the value it used";
  EXPECT_DOUBLE_EQ(*stored(smudge_).annotation.footprint_density, high);
  EXPECT_FALSE(win_->footprintText().contains("Extract to see")) << win_->footprintText().toStdString();
  const int n_shorter = cv::countNonZero(shorter), end_shorter = trailEnd(shorter);
  test::saveShot(win_.get(), "synthetic_smudge_footprint");

  win_->footprintSpinBox()->setValue(0.04);
  const cv::Mat longer = extractF();
  ASSERT_FALSE(longer.empty());
  const int n_longer = cv::countNonZero(longer), end_longer = trailEnd(longer);
  std::printf("[studio] smudge F: density %.3f: %d px, trail ends at row %d; default %.3f: %d px, row %d; "
              "0.040: %d px, row %d\n",
              high, n_shorter, end_shorter, StudioWindow::defaultFootprintDensity(), n_standard, end_standard,
              n_longer, end_longer);
  // The finger is ~60 px wide: 15 rows of trail are ~900 px.
  EXPECT_LT(end_shorter, end_standard - 15) << "a higher density ends the trail sooner";
  EXPECT_LT(n_shorter, n_standard - 600);
  EXPECT_GT(end_longer, end_standard + 15) << "a lower density runs it on";
  EXPECT_GT(n_longer, n_standard + 600);

  // Undo the value and extract: the default's F again, pixel for pixel.
  win_->undoStack()->undo();
  EXPECT_NEAR(win_->footprintDensity(), high, 1e-9);
  win_->undoStack()->undo();
  EXPECT_FALSE(win_->marks().footprint_density.has_value());
  const cv::Mat again = extractF();
  ASSERT_EQ(again.size(), standard.size());
  EXPECT_EQ(cv::countNonZero(again != standard), 0);
}
