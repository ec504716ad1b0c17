// rb-annotate-studio on a tiny library built here from a synthetic photo: needs no fixture.
// Every mark is made through the real mouse path on the marks view.
#include <QApplication>
#include <QPushButton>
#include <QSignalSpy>
#include <QSlider>
#include <QTest>
#include <QTreeWidget>
#include <QUndoStack>
#include <QWheelEvent>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "realbrush/db/library.hpp"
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
    win_ = std::make_unique<StudioWindow>();
    win_->resize(1200, 800);
    win_->show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(win_.get()));
    ASSERT_TRUE(win_->openLibrary(q(lib_.file))) << win_->lastMessage().toStdString();
    ASSERT_TRUE(win_->selectExemplar(lib_.first));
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
