// The Annotate view's bugs found by trying it as a new user (issue 16), each driven through
// the real widgets. Widgets the fixes added are found by object name, so every test here
// compiled and failed against the studio before its fix.
#include <QAbstractButton>
#include <QAction>
#include <QApplication>
#include <QLabel>
#include <QLineEdit>
#include <QMenu>
#include <QMenuBar>
#include <QPushButton>
#include <QScrollArea>
#include <QSignalSpy>
#include <QTest>
#include <QTreeWidget>
#include <QWheelEvent>

#include <gtest/gtest.h>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/studio/studio_window.hpp"
#include "studio_test_support.hpp"

using namespace realbrush;
using studio::StudioWindow;

namespace {

QString q(const std::filesystem::path& p) { return QString::fromStdString(p.string()); }

QTreeWidgetItem* treeItem(QTreeWidget* tree, const QString& name) {
  const auto found = tree->findItems(name, Qt::MatchExactly | Qt::MatchRecursive, 0);
  return found.isEmpty() ? nullptr : found.front();
}

void clickItem(QTreeWidget* tree, QTreeWidgetItem* item) {
  tree->scrollToItem(item);
  QTest::mouseClick(tree->viewport(), Qt::LeftButton, Qt::NoModifier, tree->visualItemRect(item).center());
}

QStringList selectedNames(QTreeWidget* tree) {
  QStringList out;
  for (auto* it : tree->selectedItems()) out << it->text(0);
  return out;
}

class AnnotateFixes : public ::testing::Test {
 protected:
  void show(std::int64_t exemplar) {
    win_ = std::make_unique<StudioWindow>();
    win_->resize(1200, 800);
    win_->show();
    ASSERT_TRUE(QTest::qWaitForWindowActive(win_.get()));
    ASSERT_TRUE(win_->openLibrary(q(lib_.file))) << win_->lastMessage().toStdString();
    ASSERT_TRUE(win_->selectExemplar(exemplar));
    ASSERT_TRUE(test::waitIdle(*win_));
    ASSERT_TRUE(win_->markView()->hasPhoto()) << win_->lastMessage().toStdString();
  }
  void open(const std::string& name) {
    lib_ = test::makeSyntheticLibrary(name);
    show(lib_.first);
  }
  void drawSpine(float dy = 0) {
    runtime::Polyline pts;
    for (std::size_t i = 0; i < lib_.true_spine.size(); i += 10) pts.push_back(lib_.true_spine[i] + cv::Point2f(0, dy));
    test::mouseDrag(win_->markView(), test::toWidget(*win_, pts));
  }
  bool extract() {
    QSignalSpy done(win_.get(), &StudioWindow::extractionFinished);
    win_->extract();
    EXPECT_TRUE(done.wait(60000));
    return !done.isEmpty() && done.takeFirst().at(0).toBool();
  }
  db::Exemplar stored(std::int64_t id) const { return db::Library::open(lib_.file, db::OpenMode::ReadOnly).exemplar(id); }
  std::size_t derivedCount(std::int64_t id) const {
    return db::Library::open(lib_.file, db::OpenMode::ReadOnly).derived(id).size();
  }
  void TearDown() override { test::stopAnswering(); }

  test::SyntheticLibrary lib_;
  std::unique_ptr<StudioWindow> win_;
};

}  // namespace

// Cancel used to revert only the tree's current item: the click's selection landed on the
// other exemplar afterwards, so the tree highlighted stroke-2 while the editor showed stroke-1.
TEST_F(AnnotateFixes, CancelOnTheUnsavedPromptKeepsTheTreeOnTheEditedExemplar) {
  open("fix_cancel");
  drawSpine();
  QTreeWidget* tree = win_->exemplarTree();
  auto answered = test::answerUnsavedBox(QMessageBox::Cancel);
  clickItem(tree, treeItem(tree, "stroke-2"));
  ASSERT_TRUE(*answered);
  QTest::qWait(50);  // anything queued by the click runs
  EXPECT_EQ(win_->current()->id, lib_.first);
  EXPECT_EQ(tree->currentItem()->text(0), "stroke-1");
  EXPECT_EQ(selectedNames(tree), QStringList{"stroke-1"});

  // The keyboard's way there: Down from stroke-1, Cancel.
  tree->setFocus();
  answered = test::answerUnsavedBox(QMessageBox::Cancel);
  QTest::keyClick(tree, Qt::Key_Down);
  ASSERT_TRUE(*answered);
  QTest::qWait(50);
  EXPECT_EQ(win_->current()->id, lib_.first);
  EXPECT_EQ(tree->currentItem()->text(0), "stroke-1");
  EXPECT_EQ(selectedNames(tree), QStringList{"stroke-1"});
  EXPECT_TRUE(win_->dirty());
}

// The tools' one-letter shortcuts fired while typing in the tree (or its filter box).
TEST_F(AnnotateFixes, TypingInTheTreeDoesNotTriggerToolShortcuts) {
  open("fix_keys");
  studio::MarkView* v = win_->markView();
  QTreeWidget* tree = win_->exemplarTree();
  win_->setTool(studio::MarkTool::Region);
  const double zoom = v->zoom();
  v->zoomBy(1.5, QPointF(v->width() / 2.0, v->height() / 2.0));  // F (fit) would undo this
  const double zoomed = v->zoom();
  ASSERT_NE(zoomed, zoom);
  const bool erase = v->brushErase();
  tree->setFocus();
  ASSERT_TRUE(tree->hasFocus());
  for (Qt::Key k : {Qt::Key_D, Qt::Key_M, Qt::Key_B, Qt::Key_A, Qt::Key_X, Qt::Key_F}) {
    QTest::keyClick(tree, k);
    EXPECT_EQ(v->tool(), studio::MarkTool::Region) << "key " << QKeySequence(k).toString().toStdString();
  }
  EXPECT_EQ(v->brushErase(), erase) << "X swapped paint/erase";
  EXPECT_DOUBLE_EQ(v->zoom(), zoomed) << "F fitted the photo";
  win_->setTool(studio::MarkTool::DrawSpine);
  QTest::keyClick(tree, Qt::Key_R);
  EXPECT_EQ(v->tool(), studio::MarkTool::DrawSpine);
  EXPECT_EQ(win_->current()->id, lib_.first);

  // The filter box takes letters too.
  auto* filter = win_->findChild<QLineEdit*>(QStringLiteral("exemplarFilter"));
  ASSERT_NE(filter, nullptr);
  filter->setFocus();
  QTest::keyClicks(filter, "mbr");
  EXPECT_EQ(v->tool(), studio::MarkTool::DrawSpine);
  EXPECT_EQ(filter->text(), "mbr");
  filter->clear();

  // Over the photo the shortcuts still work.
  v->setFocus();
  QTest::keyClick(v, Qt::Key_M);
  EXPECT_EQ(v->tool(), studio::MarkTool::MovePoints);
  QTest::keyClick(v, Qt::Key_B);
  EXPECT_EQ(v->tool(), studio::MarkTool::Brush);
}

// Save marks drops the derived data in the library; the overlay pane kept showing it.
TEST_F(AnnotateFixes, SaveMarksClearsTheDroppedExtractionFromTheOverlay) {
  open("fix_save_overlay");
  drawSpine();
  ASSERT_TRUE(extract()) << win_->lastMessage().toStdString();
  ASSERT_FALSE(win_->overlay().isNull());
  drawSpine(2.0f);
  ASSERT_TRUE(win_->save());
  EXPECT_EQ(stored(lib_.first).state, db::ExemplarState::Annotated);
  EXPECT_TRUE(win_->overlay().isNull()) << "the overlay shows an extraction the library dropped";
}

// A failed Extract of an extracted exemplar used to replace the good extraction with the
// failure. Now the library keeps the last good one (and the marks it came from); the new
// marks stay unsaved in the studio and the failure is said.
TEST_F(AnnotateFixes, FailedExtractKeepsTheLastGoodExtraction) {
  open("fix_keep_good");
  drawSpine();
  ASSERT_TRUE(extract()) << win_->lastMessage().toStdString();
  const db::Exemplar good = stored(lib_.first);
  ASSERT_EQ(good.state, db::ExemplarState::Extracted);
  const std::size_t n = derivedCount(lib_.first);
  ASSERT_GT(n, 0u);

  // Along the paper above the stroke: extraction refuses it.
  test::mouseDrag(win_->markView(), test::toWidget(*win_, {{40, 35}, {140, 32}, {240, 36}, {360, 34}}));
  const runtime::Polyline bad = win_->marks().spine;
  EXPECT_FALSE(extract());
  const db::Exemplar after = stored(lib_.first);
  EXPECT_EQ(after.state, db::ExemplarState::Extracted);
  EXPECT_EQ(after.annotation.spine, good.annotation.spine) << "the good extraction's marks are kept";
  EXPECT_EQ(derivedCount(lib_.first), n);
  EXPECT_EQ(win_->current()->state, db::ExemplarState::Extracted);
  EXPECT_EQ(win_->marks().spine, bad) << "the new marks stay in the editor";
  EXPECT_TRUE(win_->dirty()) << "and are not saved";
  EXPECT_TRUE(win_->resultText().contains("kept")) << win_->resultText().toStdString();
  EXPECT_FALSE(win_->overlay().isNull()) << "the good extraction is still shown";
  EXPECT_EQ(treeItem(win_->exemplarTree(), "stroke-1")->text(2), "extracted");

  // An exemplar never extracted fails as the CLI does (stored failed, with its reason).
  ASSERT_TRUE(win_->save());
  EXPECT_FALSE(extract());
  EXPECT_EQ(stored(lib_.first).state, db::ExemplarState::Failed);
}

// The overlay was fitted into its pane with no way to zoom: its labels were unreadable.
TEST_F(AnnotateFixes, OverlayPaneZoomsAboutTheCursorAndShowsOneToOne) {
  open("fix_overlay_zoom");
  drawSpine();
  ASSERT_TRUE(extract()) << win_->lastMessage().toStdString();
  auto* pane = win_->findChild<QWidget*>(QStringLiteral("overlayView"));
  ASSERT_NE(pane, nullptr);
  const double fitted = pane->property("zoom").toDouble();
  ASSERT_GT(fitted, 0.0);
  const QImage before = pane->grab().toImage();
  const QPointF at(pane->width() / 3.0, pane->height() / 2.0);
  QWheelEvent wheel(at, pane->mapToGlobal(at), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier,
                    Qt::NoScrollPhase, false);
  QApplication::sendEvent(pane, &wheel);
  EXPECT_NEAR(pane->property("zoom").toDouble(), 1.25 * fitted, 1e-9);
  EXPECT_NE(pane->grab().toImage(), before);
  // 1:1 (the labels at their drawn size) and back to fit, from the pane's context menu actions.
  QAction* one = nullptr;
  QAction* fit = nullptr;
  for (QAction* a : pane->actions()) {
    if (a->objectName() == QLatin1String("overlayOneToOne")) one = a;
    if (a->objectName() == QLatin1String("overlayFit")) fit = a;
  }
  ASSERT_NE(one, nullptr);
  ASSERT_NE(fit, nullptr);
  one->trigger();
  EXPECT_DOUBLE_EQ(pane->property("zoom").toDouble(), 1.0);
  // Dragging pans: the picture moves with the mouse.
  const QImage still = pane->grab().toImage();
  test::mouseDrag(pane, {QPoint(100, 60), QPoint(80, 50), QPoint(60, 40)});
  EXPECT_NE(pane->grab().toImage(), still);
  fit->trigger();
  EXPECT_NEAR(pane->property("zoom").toDouble(), fitted, 1e-9);
}

// A pair's panel (spines, mask, footprint, brush, before photo) ran past its column.
TEST_F(AnnotateFixes, PairPanelFitsItsColumn) {
  lib_ = test::makeSyntheticLibrary("fix_pair_panel");
  const std::int64_t pair = test::addSmudgePair(lib_);
  show(pair);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(extract()) << win_->lastMessage().toStdString();
  test::saveShot(win_.get(), "fix_pair_panel");
  QScrollArea* scroll = nullptr;
  for (auto* s : win_->findChildren<QScrollArea*>())
    if (s->widget() && s->widget()->findChild<QAbstractButton*>()) scroll = s;
  ASSERT_NE(scroll, nullptr);
  QWidget* vp = scroll->viewport();
  int checked = 0;
  for (QWidget* w : scroll->widget()->findChildren<QWidget*>()) {
    if (!w->isVisibleTo(scroll->widget()) || w->width() <= 0) continue;
    const QPoint tl = w->mapTo(vp, QPoint(0, 0));
    EXPECT_LE(tl.x() + w->width(), vp->width()) << w->metaObject()->className() << " '"
                                                << w->objectName().toStdString() << "' runs past the column";
    // Nothing is squeezed below what it needs to be read.
    if (qobject_cast<QAbstractButton*>(w)) {
      EXPECT_GE(w->width(), w->minimumSizeHint().width()) << w->metaObject()->className();
    }
    // A label that does not wrap must fit: "L* 76.4 (automatic; automatic 76." was cut off.
    if (auto* l = qobject_cast<QLabel*>(w); l && !l->wordWrap()) {
      EXPECT_LE(l->sizeHint().width(), l->width()) << "label cut off: " << l->text().toStdString();
    }
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

// Thumbnails, a filter box, a Help menu listing the shortcuts.
TEST_F(AnnotateFixes, TreeHasThumbnailsAndAFilterAndHelpListsTheShortcuts) {
  open("fix_tree");
  QTreeWidget* tree = win_->exemplarTree();
  QTreeWidgetItem* s1 = treeItem(tree, "stroke-1");
  ASSERT_NE(s1, nullptr);
  EXPECT_TRUE(QTest::qWaitFor([&] { return !s1->icon(0).isNull(); }, 10000)) << "no thumbnail";

  auto* filter = win_->findChild<QLineEdit*>(QStringLiteral("exemplarFilter"));
  ASSERT_NE(filter, nullptr);
  filter->setText("stroke-2");
  EXPECT_TRUE(treeItem(tree, "stroke-1")->isHidden());
  EXPECT_FALSE(treeItem(tree, "stroke-2")->isHidden());
  filter->setText("annotated");  // by state too
  EXPECT_FALSE(treeItem(tree, "stroke-1")->isHidden());
  filter->setText("nothing-like-this");
  EXPECT_TRUE(treeItem(tree, "stroke-2")->isHidden());
  filter->clear();
  EXPECT_FALSE(treeItem(tree, "stroke-1")->isHidden());

  QMenu* help = nullptr;
  for (QAction* a : win_->menuBar()->actions())
    if (a->menu() && a->text().remove('&') == "Help") help = a->menu();
  ASSERT_NE(help, nullptr);
  QAction* keys = nullptr;
  for (QAction* a : help->actions())
    if (a->objectName() == QLatin1String("helpShortcuts")) keys = a;
  ASSERT_NE(keys, nullptr);
  const QString text = keys->data().toString();  // what the dialog shows
  for (const char* s : {"Draw spine", "D", "Move points", "M", "Region", "R", "Brush mask", "B", "Align before photo",
                        "A", "Fit", "F", "Ctrl+S", "Ctrl+E", "Ctrl+Z"})
    EXPECT_TRUE(text.contains(QLatin1String(s))) << s << " missing from: " << text.toStdString();
}

// Issue 12's suspect state (quality figures over a limit) shown in the tree and the editor,
// and accepted from there.
TEST_F(AnnotateFixes, SuspectExemplarIsShownWithItsReasonAndCanBeAccepted) {
  lib_ = test::makeSyntheticLibrary("fix_suspect");
  {
    db::Library lib = db::Library::open(lib_.file);
    db::Derived d;
    d.name = "quality";
    d.json = "{}";
    lib.replaceDerived(lib_.second, {d}, db::ExemplarState::Suspect, "ribs fold at 7 samples");
  }
  show(lib_.second);
  if (HasFatalFailure()) return;
  QTreeWidgetItem* it = treeItem(win_->exemplarTree(), "stroke-2");
  ASSERT_NE(it, nullptr);
  EXPECT_EQ(it->text(2), "suspect");
  EXPECT_TRUE(it->toolTip(0).contains("ribs fold at 7 samples")) << it->toolTip(0).toStdString();
  EXPECT_NE(it->foreground(0).color(), QColor(Qt::black));
  EXPECT_TRUE(win_->resultText().contains("ribs fold at 7 samples")) << win_->resultText().toStdString();
  auto* accept = win_->findChild<QPushButton*>(QStringLiteral("acceptSuspect"));
  ASSERT_NE(accept, nullptr);
  ASSERT_TRUE(accept->isVisible() && accept->isEnabled());
  QTest::mouseClick(accept, Qt::LeftButton);
  const db::Exemplar e = stored(lib_.second);
  EXPECT_EQ(e.state, db::ExemplarState::Extracted);
  EXPECT_TRUE(e.accepted);
  EXPECT_EQ(it->text(2), "extracted");
  EXPECT_TRUE(it->toolTip(0).contains("accepted")) << it->toolTip(0).toStdString();
  EXPECT_FALSE(accept->isVisible());
}
