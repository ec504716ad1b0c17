// rb-annotate-studio on a tiny library built here from a synthetic photo: needs no fixture.
// Every mark is made through the real mouse path on the marks view.
#include <QApplication>
#include <QPushButton>
#include <QRadioButton>
#include <QSpinBox>
#include <QSignalSpy>
#include <QSlider>
#include <QTest>
#include <QTreeWidget>
#include <QUndoStack>
#include <QWheelEvent>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/studio/studio_window.hpp"
#include "studio_test_support.hpp"

using namespace realbrush;
using studio::StudioWindow;

namespace {

QString q(const std::filesystem::path& p) { return QString::fromStdString(p.string()); }

QPushButton* button(StudioWindow& w, const QString& text) {
  for (auto* b : w.findChildren<QPushButton*>())
    if (b->text() == text) return b;
  return nullptr;
}

void clickItem(QTreeWidget* tree, QTreeWidgetItem* item) {
  tree->scrollToItem(item);
  QTest::mouseClick(tree->viewport(), Qt::LeftButton, Qt::NoModifier, tree->visualItemRect(item).center());
}

QTreeWidgetItem* treeItem(QTreeWidget* tree, const QString& name) {
  const auto found = tree->findItems(name, Qt::MatchExactly | Qt::MatchRecursive, 0);
  return found.isEmpty() ? nullptr : found.front();
}

class StudioOnSyntheticLibrary : public ::testing::Test {
 protected:
  void open(const std::string& name) {
    lib_ = test::makeSyntheticLibrary(name);
    showExemplar(lib_.first);
  }
  /// A window on lib_ with `exemplar` chosen and ready.
  void showExemplar(std::int64_t exemplar) {
    win_ = std::make_unique<StudioWindow>();
    win_->resize(1200, 800);
    win_->show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(win_.get()));
    ASSERT_TRUE(win_->openLibrary(q(lib_.file))) << win_->lastMessage().toStdString();
    ASSERT_TRUE(win_->selectExemplar(exemplar));
    ASSERT_TRUE(test::waitIdle(*win_));
    ASSERT_TRUE(win_->markView()->hasPhoto()) << win_->lastMessage().toStdString();
  }
  /// The true spine, every 10th point, as the widget points a person would drag through.
  std::vector<QPoint> dragAlongStroke(float dy = 0) {
    runtime::Polyline pts;
    for (std::size_t i = 0; i < lib_.true_spine.size(); i += 10) pts.push_back(lib_.true_spine[i] + cv::Point2f(0, dy));
    const auto w = test::toWidget(*win_, pts);
    test::mouseDrag(win_->markView(), w);
    return w;
  }
  runtime::Polyline mapped(const std::vector<QPoint>& w) const {
    runtime::Polyline out;
    for (const auto& p : w) out.push_back(win_->markView()->toCapture(QPointF(p)));
    return out;
  }
  void TearDown() override { test::stopAnswering(); }
  db::Exemplar stored(std::int64_t id) const {
    return db::Library::open(lib_.file, db::OpenMode::ReadOnly).exemplar(id);
  }

  test::SyntheticLibrary lib_;
  std::unique_ptr<StudioWindow> win_;
};

}  // namespace

TEST_F(StudioOnSyntheticLibrary, DrawnSpineIsSavedAndReadBackWhereItWasDrawn) {
  open("saved_spine");
  // Zoom in first (wheel about the centre): the drawn points must still land where drawn.
  const double z0 = win_->markView()->zoom();
  const QPointF centre(win_->markView()->width() / 2.0, win_->markView()->height() / 2.0);
  QWheelEvent wheel(centre, win_->markView()->mapToGlobal(centre), QPoint(), QPoint(0, 120), Qt::NoButton,
                    Qt::NoModifier, Qt::NoScrollPhase, false);
  QApplication::sendEvent(win_->markView(), &wheel);
  EXPECT_NEAR(win_->markView()->zoom(), 1.25 * z0, 1e-9);

  const auto drawn = dragAlongStroke();
  for (const auto& p : drawn) ASSERT_TRUE(win_->markView()->rect().contains(p));
  EXPECT_TRUE(win_->dirty());
  EXPECT_TRUE(win_->windowTitle().contains("[*]") && win_->isWindowModified());
  EXPECT_TRUE(stored(lib_.first).annotation.spine.empty()) << "nothing may be written before Save";
  ASSERT_TRUE(win_->save());
  EXPECT_FALSE(win_->dirty());
  EXPECT_FALSE(win_->isWindowModified());

  const runtime::Polyline want = mapped(drawn);
  const runtime::Polyline got = stored(lib_.first).annotation.spine;
  ASSERT_EQ(got.size(), want.size());  // points 24 capture px apart: every one kept
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i].x, want[i].x, 0.5) << "point " << i;
    EXPECT_NEAR(got[i].y, want[i].y, 0.5) << "point " << i;
  }
  // And it is the stroke's centre line (rounding to whole widget px moves it < 1 px).
  EXPECT_LT(test::maxDistanceTo(got, lib_.true_spine), 1.0);

  // Reopening the library in the studio shows the same marks.
  StudioWindow again;
  again.resize(1200, 800);
  again.show();
  ASSERT_TRUE(again.openLibrary(q(lib_.file)));
  ASSERT_TRUE(again.selectExemplar(lib_.first));
  ASSERT_TRUE(test::waitIdle(again));
  EXPECT_EQ(again.marks().spine, got);
}

TEST_F(StudioOnSyntheticLibrary, ExtractMarksTheExemplarExtractedAndShowsTheOverlay) {
  open("extract_ok");
  dragAlongStroke();
  QSignalSpy done(win_.get(), &StudioWindow::extractionFinished);
  QPushButton* extract = button(*win_, "Extract");
  ASSERT_NE(extract, nullptr);
  QTest::mouseClick(extract, Qt::LeftButton);
  EXPECT_TRUE(win_->extracting());
  // Marks are frozen while their extraction runs: a drag now changes nothing.
  const runtime::Polyline extracting = win_->marks().spine;
  dragAlongStroke(8.0f);
  EXPECT_EQ(win_->marks().spine, extracting);
  ASSERT_TRUE(done.wait(60000));
  EXPECT_TRUE(done.takeFirst().at(0).toBool()) << win_->lastMessage().toStdString();
  std::printf("[studio] extraction from the studio: %.3f s (save + extract + overlay)\n", win_->lastExtractSeconds());

  const db::Exemplar e = stored(lib_.first);
  EXPECT_EQ(e.state, db::ExemplarState::Extracted);
  EXPECT_FALSE(e.annotation.spine.empty()) << "Extract saves the marks it extracts from";
  EXPECT_FALSE(db::Library::open(lib_.file, db::OpenMode::ReadOnly).derived(lib_.first).empty());
  EXPECT_FALSE(win_->dirty());
  EXPECT_EQ(treeItem(win_->exemplarTree(), "stroke-1")->text(2), "extracted");
  // The overlay is renderOverlay's picture: the crop at scale 2 plus panels beside it.
  ASSERT_FALSE(win_->overlay().isNull());
  EXPECT_GE(win_->overlay().width(), 2 * 200);
  EXPECT_GE(win_->overlay().height(), 2 * 60);
  test::saveShot(win_.get(), "synthetic_extracted");
}

TEST_F(StudioOnSyntheticLibrary, SpineOutsideTheStrokeFailsAndShowsTheStoredReason) {
  open("extract_fails");
  // Along the paper above the stroke (the stroke's top is at y 61).
  const auto w = test::toWidget(*win_, {{40, 35}, {140, 32}, {240, 36}, {360, 34}});
  test::mouseDrag(win_->markView(), w);
  QSignalSpy done(win_.get(), &StudioWindow::extractionFinished);
  win_->extract();
  ASSERT_TRUE(done.wait(60000));
  EXPECT_FALSE(done.takeFirst().at(0).toBool());

  const db::Exemplar e = stored(lib_.first);
  EXPECT_EQ(e.state, db::ExemplarState::Failed);
  ASSERT_FALSE(e.failure_reason.empty());
  std::printf("[studio] failure reason: %s\n", e.failure_reason.c_str());
  const QString reason = QString::fromStdString(e.failure_reason);
  EXPECT_TRUE(win_->resultText().contains(reason)) << win_->resultText().toStdString();
  QTreeWidgetItem* item = treeItem(win_->exemplarTree(), "stroke-1");
  EXPECT_EQ(item->text(2), "failed");
  EXPECT_TRUE(item->toolTip(0).contains(reason));
  EXPECT_TRUE(win_->overlay().isNull());
  test::saveShot(win_.get(), "synthetic_failed");
}

TEST_F(StudioOnSyntheticLibrary, ThresholdSliderChangesTheMaskShownAndUndoRestoresIt) {
  open("threshold");
  const int auto_pixels = cv::countNonZero(win_->markView()->mask());
  EXPECT_GT(auto_pixels, 5000);  // the stroke: ~240 px long, 28 px wide
  EXPECT_FALSE(win_->marks().mask_threshold.has_value());
  QSlider* s = win_->thresholdSlider();
  EXPECT_NEAR(s->value() / 2.0, win_->autoThreshold(), 0.5);
  {
    // The automatic threshold shown is the one extraction uses.
    db::Library lib = db::Library::open(lib_.file, db::OpenMode::ReadOnly);
    const db::Exemplar e = lib.exemplar(lib_.first);
    db::Annotation a = e.annotation;
    a.spine = {lib_.true_spine.front(), lib_.true_spine[50], lib_.true_spine.back()};
    EXPECT_DOUBLE_EQ(win_->autoThreshold(), annotate::extractShape(lib.decodeCapture(e.capture_id), a).threshold);
  }

  s->setValue(10 * 2);  // L* 10: darker than the stroke
  ASSERT_TRUE(win_->marks().mask_threshold.has_value());
  EXPECT_DOUBLE_EQ(*win_->marks().mask_threshold, 10.0);
  const int dark_pixels = cv::countNonZero(win_->markView()->mask());
  EXPECT_LT(dark_pixels, auto_pixels / 10);
  s->setValue(99 * 2);  // nearly white: the paper's darker side comes in
  EXPECT_GT(cv::countNonZero(win_->markView()->mask()), auto_pixels + 1000);
  EXPECT_EQ(win_->undoStack()->count(), 1) << "a slider drag is one undo step";
  EXPECT_TRUE(win_->dirty());

  win_->undoStack()->undo();
  EXPECT_FALSE(win_->marks().mask_threshold.has_value());
  EXPECT_EQ(cv::countNonZero(win_->markView()->mask()), auto_pixels);
  EXPECT_FALSE(win_->dirty());
}

TEST_F(StudioOnSyntheticLibrary, ShapeMaskShownIsWhatExtractionKeepsAndARefusalIsSaid) {
  lib_ = test::makeSyntheticLibrary("preview");
  std::int64_t id = 0;
  {
    db::Library lib = db::Library::open(lib_.file);
    db::Exemplar e = lib.exemplar(lib_.first);
    cv::Mat img = lib.decodeCapture(e.capture_id);
    // A blot of the same paint apart from the stroke: the threshold takes it, extraction not.
    cv::rectangle(img, cv::Rect(40, 160, 30, 25), cv::Scalar(120, 60, 30), cv::FILLED);
    db::Capture c;
    c.medium_id = e.medium_id;
    c.bytes = db::encodePng(img);
    c.format = "png";
    c.width = img.cols;
    c.height = img.rows;
    c.source = "fake";
    c.original_name = "blotted.png";
    e.capture_id = lib.addCapture(c);
    e.name = "blotted";
    e.annotation.spine = {lib_.true_spine.front(), lib_.true_spine[50], lib_.true_spine.back()};
    id = lib.addExemplar(e);
  }
  showExemplar(id);
  const cv::Point origin(20, 20);  // the region's corner: the mask is in region px
  const cv::Mat shown = win_->markView()->mask();
  ASSERT_FALSE(shown.empty());
  EXPECT_EQ(shown.at<uchar>(cv::Point(55, 172) - origin), 0) << "the blot is not part of the stroke";
  EXPECT_NE(shown.at<uchar>(cv::Point(cvRound(lib_.true_spine[50].x), cvRound(lib_.true_spine[50].y)) - origin), 0);
  EXPECT_FALSE(win_->thresholdText().contains("refuse")) << win_->thresholdText().toStdString();

  // Extraction keeps the same: its crop (the stroke plus a margin) stops short of the blot.
  QSignalSpy done(win_.get(), &StudioWindow::extractionFinished);
  QTest::mouseClick(button(*win_, "Extract"), Qt::LeftButton);
  ASSERT_TRUE(done.wait(60000));
  ASSERT_EQ(stored(id).state, db::ExemplarState::Extracted) << stored(id).failure_reason;
  bool have_crop = false;
  for (const auto& d : db::Library::open(lib_.file, db::OpenMode::ReadOnly).derived(id))
    if (d.name == runtime::derived::kCrop) {
      const auto j = nlohmann::json::parse(d.json);
      EXPECT_LT(j["y"].get<int>() + j["h"].get<int>(), 160) << d.json;
      have_crop = true;
    }
  EXPECT_TRUE(have_crop);

  // A threshold darker than any paint: nothing is left, and the panel says extraction would refuse it.
  win_->thresholdSlider()->setValue(2);
  EXPECT_EQ(cv::countNonZero(win_->markView()->mask()), 0);
  EXPECT_TRUE(win_->thresholdText().contains("extraction would refuse this mask")) << win_->thresholdText().toStdString();
  EXPECT_TRUE(win_->thresholdText().contains("empty")) << win_->thresholdText().toStdString();
}

TEST_F(StudioOnSyntheticLibrary, UndoRestoresThePreviousSpine) {
  open("undo");
  dragAlongStroke();
  const runtime::Polyline first = win_->marks().spine;
  ASSERT_GE(first.size(), 5u);
  dragAlongStroke(6.0f);
  const runtime::Polyline second = win_->marks().spine;
  ASSERT_NE(second, first);
  win_->undoStack()->undo();
  EXPECT_EQ(win_->marks().spine, first);
  EXPECT_EQ(win_->markView()->marks().spine, first) << "the view shows the restored spine";
  win_->undoStack()->undo();
  EXPECT_TRUE(win_->marks().spine.empty());
  EXPECT_FALSE(win_->dirty());
  win_->undoStack()->redo();
  win_->undoStack()->redo();
  EXPECT_EQ(win_->marks().spine, second);
}

TEST_F(StudioOnSyntheticLibrary, SwitchingExemplarsWithUnsavedMarksAsks) {
  open("switch");
  dragAlongStroke();
  const runtime::Polyline drawn = win_->marks().spine;
  QTreeWidget* tree = win_->exemplarTree();

  // Cancel: stay on stroke-1 with the marks still there.
  auto answered = test::answerUnsavedBox(QMessageBox::Cancel);
  clickItem(tree, treeItem(tree, "stroke-2"));
  EXPECT_TRUE(*answered);
  EXPECT_EQ(win_->current()->id, lib_.first);
  EXPECT_EQ(tree->currentItem()->text(0), "stroke-1");
  EXPECT_EQ(win_->marks().spine, drawn);
  EXPECT_TRUE(win_->dirty());

  // Save: written, then switched.
  answered = test::answerUnsavedBox(QMessageBox::Save);
  clickItem(tree, treeItem(tree, "stroke-2"));
  EXPECT_TRUE(*answered);
  EXPECT_EQ(win_->current()->id, lib_.second);
  EXPECT_EQ(stored(lib_.first).annotation.spine, drawn);
  ASSERT_TRUE(test::waitIdle(*win_));

  // Discard: switched, nothing written.
  dragAlongStroke(4.0f);
  answered = test::answerUnsavedBox(QMessageBox::Discard);
  clickItem(tree, treeItem(tree, "stroke-1"));
  EXPECT_TRUE(*answered);
  EXPECT_EQ(win_->current()->id, lib_.first);
  EXPECT_TRUE(stored(lib_.second).annotation.spine.empty());
  EXPECT_EQ(win_->marks().spine, drawn) << "stroke-1's saved marks are shown";
  ASSERT_TRUE(test::waitIdle(*win_));

  // Unchanged marks: no question.
  answered = test::answerUnsavedBox(QMessageBox::Cancel);
  clickItem(tree, treeItem(tree, "stroke-2"));
  EXPECT_FALSE(*answered);
  EXPECT_EQ(win_->current()->id, lib_.second);
}

TEST_F(StudioOnSyntheticLibrary, SpinePointsMoveByDraggingAndTheDirectionReverses) {
  open("move");
  dragAlongStroke();
  const runtime::Polyline before = win_->marks().spine;
  win_->setTool(studio::MarkTool::MovePoints);
  const QPointF from = win_->markView()->toWidget(before[3]);
  test::mouseDrag(win_->markView(), {from.toPoint(), (from + QPointF(5, 9)).toPoint(), (from + QPointF(10, 18)).toPoint()});
  const runtime::Polyline after = win_->marks().spine;
  ASSERT_EQ(after.size(), before.size());
  const cv::Point2f want = win_->markView()->toCapture((from + QPointF(10, 18)).toPoint());
  EXPECT_NEAR(after[3].x, want.x, 0.5);
  EXPECT_NEAR(after[3].y, want.y, 0.5);
  for (std::size_t i = 0; i < after.size(); ++i)
    if (i != 3) {
      EXPECT_EQ(after[i], before[i]);
    }
  // A press far from every point moves nothing.
  test::mouseDrag(win_->markView(), {QPoint(3, 3), QPoint(40, 40)});
  EXPECT_EQ(win_->marks().spine, after);

  QPushButton* rev = button(*win_, "Reverse direction");
  ASSERT_NE(rev, nullptr);
  QTest::mouseClick(rev, Qt::LeftButton);
  EXPECT_EQ(win_->marks().spine.front(), after.back());
  EXPECT_EQ(win_->marks().spine.back(), after.front());
  EXPECT_EQ(win_->undoStack()->count(), 3);
}

TEST_F(StudioOnSyntheticLibrary, SuggestSpineFollowsTheStrokeFromItsTopLeftEnd) {
  open("suggest");
  QPushButton* suggest = button(*win_, "Suggest spine");
  ASSERT_NE(suggest, nullptr);
  QTest::mouseClick(suggest, Qt::LeftButton);
  const runtime::Polyline s = win_->marks().spine;
  ASSERT_GE(s.size(), 2u) << win_->lastMessage().toStdString();
  // Every part of the stroke's centre line is followed; the suggestion runs on into the
  // round tips (radius 14) where the centre line stops.
  EXPECT_LT(test::maxDistanceTo(lib_.true_spine, s), 4.0);
  EXPECT_LT(test::maxDistanceTo(s, lib_.true_spine), 14.5);
  EXPECT_LT(cv::norm(s.front() - lib_.true_spine.front()), 20.0);
  EXPECT_GT(runtime::polylineLength(s), 0.9 * runtime::polylineLength(lib_.true_spine));
}

TEST_F(StudioOnSyntheticLibrary, DraggedRegionBecomesTheAnnotationsRegionWithItsMask) {
  open("region");
  win_->setTool(studio::MarkTool::Region);
  const auto w = test::toWidget(*win_, {{60, 40}, {200, 120}, {350, 195}});
  test::mouseDrag(win_->markView(), w);
  const cv::Rect r = win_->marks().region;
  const cv::Point2f a = win_->markView()->toCapture(QPointF(w.front())), b = win_->markView()->toCapture(QPointF(w.back()));
  EXPECT_NEAR(r.x, a.x, 1.0);
  EXPECT_NEAR(r.y, a.y, 1.0);
  EXPECT_NEAR(r.br().x, b.x, 1.0);
  EXPECT_NEAR(r.br().y, b.y, 1.0);
  ASSERT_TRUE(test::waitIdle(*win_));
  EXPECT_EQ(win_->markView()->mask().size(), r.size()) << "the mask follows the new region";
  ASSERT_TRUE(win_->save());
  EXPECT_EQ(stored(lib_.first).annotation.region, r);
}

TEST_F(StudioOnSyntheticLibrary, ClosingWithUnsavedMarksAsksAndCancelKeepsTheWindow) {
  open("close");
  dragAlongStroke();
  auto answered = test::answerUnsavedBox(QMessageBox::Cancel);
  EXPECT_FALSE(win_->close());
  EXPECT_TRUE(*answered);
  EXPECT_TRUE(win_->isVisible());
  EXPECT_TRUE(win_->dirty());
  answered = test::answerUnsavedBox(QMessageBox::Discard);
  EXPECT_TRUE(win_->close());
  EXPECT_TRUE(*answered);
  EXPECT_TRUE(stored(lib_.first).annotation.spine.empty()) << "discarded marks are not written";
}

// --- mask overrides and the before photo ---------------------------------------------------

namespace {

/// Pixels where a and b differ outside `skip` (nonzero = not compared).
int differingOutside(const cv::Mat& a, const cv::Mat& b, const cv::Mat& skip) {
  cv::Mat d = (a != b) & (skip == 0);
  return cv::countNonZero(d);
}

QRadioButton* radio(StudioWindow& w, const QString& text) {
  for (auto* b : w.findChildren<QRadioButton*>())
    if (b->text() == text) return b;
  return nullptr;
}

}  // namespace

TEST_F(StudioOnSyntheticLibrary, BrushPaintsErasesUndoesAndClearsTheShapeMaskOverride) {
  open("brush");
  win_->setTool(studio::MarkTool::Brush);
  win_->brushRadiusBox()->setValue(5);  // the spin box sets the brush
  EXPECT_DOUBLE_EQ(win_->markView()->brushRadius(), 5.0);
  const cv::Rect region = win_->marks().region;
  const cv::Mat automatic = win_->layerMask(studio::MaskLayer::Shape).clone();
  ASSERT_EQ(automatic.size(), region.size());
  ASSERT_GT(cv::countNonZero(automatic), 5000) << "the threshold mask is the start";
  EXPECT_TRUE(win_->marks().mask.empty());

  // A stroke on the paper above the paint (the stroke's top is at y >= 61 there).
  const auto w = test::toWidget(*win_, {{130, 40}, {160, 42}, {190, 38}, {250, 40}});
  test::mouseDrag(win_->markView(), w);
  const runtime::Polyline line = test::toCapture(*win_, w);
  cv::Mat band;
  const cv::Mat want = test::expectedBrush(automatic, region, line, 5.0, 255, 0.02, band);
  ASSERT_GT(cv::countNonZero(want != automatic), 500) << "the stroke adds paper pixels";
  EXPECT_EQ(win_->undoStack()->count(), 1) << "one brush drag, one undo step";
  ASSERT_TRUE(win_->save());
  const cv::Mat saved = stored(lib_.first).annotation.mask;
  ASSERT_EQ(saved.size(), region.size());
  ASSERT_EQ(saved.type(), CV_8UC1);
  EXPECT_EQ(differingOutside(saved, want, band), 0) << "painted exactly within the radius, nothing else changed";
  EXPECT_EQ(saved.at<uchar>(40 - region.y, 200 - region.x), 255);
  EXPECT_EQ(saved.at<uchar>(50 - region.y, 200 - region.x), 0) << "10 px from the stroke: paper";
  EXPECT_EQ(cv::countNonZero(win_->markView()->mask()), cv::countNonZero(saved)) << "the view shows the override";
  const cv::Mat painted = win_->marks().mask.clone();
  test::saveShot(win_.get(), "synthetic_brush_painted");

  // Erase part of it with the right button (the Paint mode's opposite), radius 8.
  win_->setBrushRadius(8);
  EXPECT_EQ(win_->brushRadiusBox()->value(), 8);
  const auto e = test::toWidget(*win_, {{150, 40}, {175, 41}});
  test::mouseDrag(win_->markView(), e, Qt::RightButton);
  const cv::Mat want_erased = test::expectedBrush(painted, region, test::toCapture(*win_, e), 8.0, 0, 0.02, band);
  ASSERT_TRUE(win_->save());
  const cv::Mat erased = stored(lib_.first).annotation.mask;
  EXPECT_EQ(differingOutside(erased, want_erased, band), 0);
  EXPECT_EQ(erased.at<uchar>(40 - region.y, 160 - region.x), 0);
  EXPECT_EQ(erased.at<uchar>(40 - region.y, 230 - region.x), 255) << "beyond the eraser the paint stays";

  // The Erase radio button: a left drag erases too.
  QRadioButton* erase = radio(*win_, "Erase");
  ASSERT_NE(erase, nullptr);
  QTest::mouseClick(erase, Qt::LeftButton);
  EXPECT_TRUE(win_->markView()->brushErase());
  const auto e2 = test::toWidget(*win_, {{240, 40}, {245, 40}});
  test::mouseDrag(win_->markView(), e2);
  EXPECT_EQ(win_->marks().mask.at<uchar>(40 - region.y, 242 - region.x), 0);

  // Undo: exactly the previous masks, then automatic again.
  win_->undoStack()->undo();
  EXPECT_TRUE(studio::sameMask(win_->marks().mask, erased));
  win_->undoStack()->undo();
  EXPECT_TRUE(studio::sameMask(win_->marks().mask, painted));
  win_->undoStack()->undo();
  EXPECT_TRUE(win_->marks().mask.empty());
  EXPECT_EQ(cv::countNonZero(win_->markView()->mask()), cv::countNonZero(automatic)) << "the threshold mask again";
  win_->undoStack()->redo();
  EXPECT_TRUE(studio::sameMask(win_->marks().mask, painted));

  // Clear override: back to automatic, saved as no mask.
  QPushButton* clear = button(*win_, "Clear override");
  ASSERT_NE(clear, nullptr);
  EXPECT_TRUE(clear->isEnabled());
  QTest::mouseClick(clear, Qt::LeftButton);
  EXPECT_TRUE(win_->marks().mask.empty());
  EXPECT_FALSE(clear->isEnabled());
  ASSERT_TRUE(win_->save());
  EXPECT_TRUE(stored(lib_.first).annotation.mask.empty());
}

TEST_F(StudioOnSyntheticLibrary, ExtractionUsesThePaintedShapeMask) {
  open("brush_extract");
  dragAlongStroke();
  const auto derivedMaskAt = [&](cv::Point capture_px) {
    db::Library lib = db::Library::open(lib_.file, db::OpenMode::ReadOnly);
    const auto crop = nlohmann::json::parse(lib.derived(lib_.first, "crop")->json);
    const cv::Mat m = lib.derivedImage(lib_.first, "mask");
    const cv::Point p = capture_px - cv::Point(crop["x"].get<int>(), crop["y"].get<int>());
    return cv::Rect(0, 0, m.cols, m.rows).contains(p) ? int(m.at<uchar>(p)) : 0;
  };
  QSignalSpy done(win_.get(), &StudioWindow::extractionFinished);
  win_->extract();
  ASSERT_TRUE(done.wait(60000));
  ASSERT_TRUE(done.takeFirst().at(0).toBool()) << win_->resultText().toStdString();
  const cv::Point blob(210, 50);  // 11 px above the stroke's top at x = 210
  EXPECT_EQ(derivedMaskAt(blob), 0) << "automatic: paper";

  // A blob joined to the stroke's top: it is part of the stroke for extraction now.
  win_->setTool(studio::MarkTool::Brush);
  win_->setBrushRadius(9);
  test::mouseDrag(win_->markView(), test::toWidget(*win_, {{210, 52}, {211, 56}}));
  ASSERT_FALSE(win_->marks().mask.empty());
  win_->extract();
  ASSERT_TRUE(done.wait(60000));
  ASSERT_TRUE(done.takeFirst().at(0).toBool()) << win_->resultText().toStdString();
  EXPECT_EQ(stored(lib_.first).state, db::ExemplarState::Extracted);
  EXPECT_FALSE(stored(lib_.first).annotation.mask.empty()) << "extract saved the override";
  EXPECT_EQ(derivedMaskAt(blob), 255) << "the painted blob is in the extracted mask";
  EXPECT_EQ(derivedMaskAt({90, 205}), 0) << "far from both: still paper";
}

TEST_F(StudioOnSyntheticLibrary, BeforePhotoDragAndArrowKeysStoreATranslationAndResetClearsIt) {
  lib_ = test::makeSyntheticLibrary("align");
  const std::int64_t pair = test::addPairWithBefore(lib_, {6, -4});
  showExemplar(pair);
  if (HasFatalFailure()) return;
  studio::MarkView* v = win_->markView();
  ASSERT_TRUE(v->hasBefore()) << win_->lastMessage().toStdString();
  win_->setTool(studio::MarkTool::AlignBefore);
  const double z = v->zoom();
  ASSERT_GT(z, 1.2) << "the drag must go through the zoom mapping";

  // The before photo starts where extraction's own registration puts it: the before photo is
  // this one moved by (6, -4), so it is shown moved back by (-6, 4).
  const cv::Point2f start = win_->beforeOffset();
  EXPECT_NEAR(start.x, -6.0, 1.0);
  EXPECT_NEAR(start.y, 4.0, 1.0);
  // Drag by (-29, 17) widget px, in three moves.
  const QPoint a = v->toWidget({200, 110}).toPoint();
  test::mouseDrag(v, {a, a + QPoint(-10, 5), a + QPoint(-20, 12), a + QPoint(-29, 17)});
  ASSERT_TRUE(win_->marks().before_alignment.has_value());
  EXPECT_NEAR(win_->beforeOffset().x, start.x - 29 / z, 1e-4);
  EXPECT_NEAR(win_->beforeOffset().y, start.y + 17 / z, 1e-4);
  EXPECT_EQ(win_->undoStack()->count(), 1);

  // Arrow keys: 1 px, Shift 10 px; the nudges are one undo step.
  QTest::keyClick(v, Qt::Key_Right);
  QTest::keyClick(v, Qt::Key_Right);
  QTest::keyClick(v, Qt::Key_Up);
  QTest::keyClick(v, Qt::Key_Down, Qt::ShiftModifier);
  const cv::Point2f want = start + cv::Point2f(float(-29 / z + 2), float(17 / z - 1 + 10));
  ASSERT_TRUE(win_->save());
  const auto h = stored(pair).annotation.before_alignment;
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR((*h)[2], want.x, 0.5);
  EXPECT_NEAR((*h)[5], want.y, 0.5);
  for (int i : {0, 4, 8}) EXPECT_EQ((*h)[i], 1.0);
  for (int i : {1, 3, 6, 7}) EXPECT_EQ((*h)[i], 0.0);
  EXPECT_NEAR(v->beforeOffset().x, want.x, 1e-3) << "the view draws it there";
  EXPECT_EQ(win_->undoStack()->count(), 2);
  test::saveShot(win_.get(), "synthetic_before_aligned");

  win_->undoStack()->undo();
  EXPECT_NEAR(win_->beforeOffset().x, start.x - 29 / z, 1e-4) << "undo: back to the dragged offset";
  win_->undoStack()->redo();

  QPushButton* reset = button(*win_, "Reset alignment");
  ASSERT_NE(reset, nullptr);
  ASSERT_TRUE(reset->isEnabled());
  QTest::mouseClick(reset, Qt::LeftButton);
  EXPECT_FALSE(win_->marks().before_alignment.has_value());
  EXPECT_EQ(v->beforeOffset(), start) << "back to the automatic registration";
  ASSERT_TRUE(win_->save());
  EXPECT_FALSE(stored(pair).annotation.before_alignment.has_value());
}

TEST_F(StudioOnSyntheticLibrary, SmudgeAttenuationIsPaintedAtTheChosenGreyLevel) {
  lib_ = test::makeSyntheticLibrary("attenuation");
  const std::int64_t pair = test::addPairWithBefore(lib_, {3, 1});
  showExemplar(pair);
  if (HasFatalFailure()) return;
  win_->setTool(studio::MarkTool::Brush);
  // A pair has no shape layer: the brush goes to F.
  win_->setMaskLayer(studio::MaskLayer::Shape);
  EXPECT_EQ(win_->maskLayer(), studio::MaskLayer::Foreground);
  win_->setMaskLayer(studio::MaskLayer::Attenuation);
  ASSERT_EQ(win_->maskLayer(), studio::MaskLayer::Attenuation);
  const cv::Rect region = win_->marks().region;
  const cv::Mat start = win_->layerMask(studio::MaskLayer::Attenuation);
  ASSERT_EQ(start.size(), region.size());
  EXPECT_EQ(cv::countNonZero(start), 0) << "not extracted: the attenuation starts at 0";
  QSpinBox* level = nullptr;
  for (auto* b : win_->findChildren<QSpinBox*>())
    if (b->prefix().startsWith("level")) level = b;
  ASSERT_NE(level, nullptr);
  ASSERT_TRUE(level->isEnabled());
  level->setValue(128);
  win_->setBrushRadius(4);
  const auto w = test::toWidget(*win_, {{120, 60}, {180, 60}});
  test::mouseDrag(win_->markView(), w);
  cv::Mat band;
  const cv::Mat want = test::expectedBrush(start, region, test::toCapture(*win_, w), 4.0, 128, 0.02, band);
  ASSERT_TRUE(win_->save());
  const cv::Mat got = stored(pair).annotation.attenuation_mask;
  ASSERT_EQ(got.size(), region.size());
  EXPECT_EQ(differingOutside(got, want, band), 0);
  EXPECT_EQ(got.at<uchar>(60 - region.y, 150 - region.x), 128);
  EXPECT_TRUE(stored(pair).annotation.foreground_mask.empty()) << "only the attenuation layer was painted";
}
