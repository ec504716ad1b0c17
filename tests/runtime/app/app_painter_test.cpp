// rb-paint-app as a painter's tool (issue 15), on the synthetic media in memory: nothing lost
// (prompts, autosave, recovery), Ctrl+Y, what counts as a stroke, habits (settings, recent
// colours, eyedropper, brush outline, [ ], pressure curve, tilt), reroll, the exemplar
// pieces panel and repainting in another medium.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include <QAction>
#include <QApplication>
#include <QDockWidget>
#include <QListWidget>
#include <QSettings>
#include <QSignalSpy>
#include <QTest>
#include <QToolButton>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app_test_support.hpp"
#include "realbrush/app/autosave.hpp"
#include "realbrush/app/canvas_view.hpp"
#include "realbrush/app/main_window.hpp"
#include "synthetic_library.hpp"

namespace fs = std::filesystem;
using namespace realbrush;
using app::MainWindow;
using test::mouseDrag;
using test::segment;

namespace {

struct Window {
  MainWindow win{cv::Size(480, 320)};
  explicit Window(bool two_media = false) {
    win.setLibrary(app::describeLibrary(two_media ? test::twoMediaLibrary() : test::syntheticLibrary(),
                                        "synthetic (in memory)"));
    win.show();
    EXPECT_TRUE(QTest::qWaitForWindowExposed(&win));
    win.activateWindow();  // shortcuts (Ctrl+Q, Ctrl+O, [ ]) go to the active window
    EXPECT_TRUE(QTest::qWaitForWindowActive(&win));
  }
  QWidget* view() { return win.canvasView(); }
  cv::Mat bgr() { return win.session().canvas().toBgr(); }
  /// A key to the window as the user types it: the window active again first (a dialog
  /// that closed may have left no window active, and shortcuts go to the active one).
  void key(Qt::Key k, Qt::KeyboardModifiers m = Qt::NoModifier) {
    win.activateWindow();
    EXPECT_TRUE(QTest::qWaitForWindowActive(&win));
    QTest::keyClick(&win, k, m);
  }
  bool stroke(QPoint a, QPoint b) {
    mouseDrag(view(), segment(a, b));
    return win.lastOutcome().ok;
  }
};

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rb-paint-app-painter-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

QString qs(const fs::path& p) { return QString::fromStdString(p.string()); }

}  // namespace

// --- nothing lost ---------------------------------------------------------------------------

TEST(AppNothingLost, CloseWithUnsavedWorkAsksAndCancelKeepsTheWindow) {
  Window w;
  EXPECT_FALSE(w.win.session().modified());
  ASSERT_TRUE(w.stroke({60, 100}, {400, 120}));
  EXPECT_TRUE(w.win.session().modified());
  EXPECT_NE(w.win.windowTitle().indexOf("*"), -1) << w.win.windowTitle().toStdString();

  auto asked = test::answerDialog("unsavedBox", QMessageBox::Cancel);
  EXPECT_FALSE(w.win.close()) << "Cancel keeps the window";
  EXPECT_TRUE(*asked);
  EXPECT_TRUE(w.win.isVisible());
  EXPECT_EQ(w.win.session().paintedStrokeCount(), 1u);

  // Ctrl+Q goes through the same question.
  asked = test::answerDialog("unsavedBox", QMessageBox::Cancel);
  w.key(Qt::Key_Q, Qt::ControlModifier);
  EXPECT_TRUE(*asked) << "Ctrl+Q asks";
  EXPECT_TRUE(w.win.isVisible());

  // Save, with a session file known: written there, then the window closes.
  const fs::path file = tempDir("close") / "painting.json";
  ASSERT_TRUE(w.win.saveSession(qs(file)));
  EXPECT_FALSE(w.win.session().modified());
  ASSERT_TRUE(w.stroke({60, 200}, {400, 220}));
  asked = test::answerDialog("unsavedBox", QMessageBox::Save);
  EXPECT_TRUE(w.win.close());
  EXPECT_TRUE(*asked);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(file));
  EXPECT_EQ(j["strokes"].size(), 2u) << "Save wrote the second stroke too";
}

TEST(AppNothingLost, DiscardClosesAndSavedWorkClosesWithoutAsking) {
  {
    Window w;
    ASSERT_TRUE(w.stroke({60, 100}, {400, 120}));
    auto asked = test::answerDialog("unsavedBox", QMessageBox::Discard);
    EXPECT_TRUE(w.win.close());
    EXPECT_TRUE(*asked);
  }
  {
    Window w;
    ASSERT_TRUE(w.stroke({60, 100}, {400, 120}));
    ASSERT_TRUE(w.win.saveSession(qs(tempDir("saved") / "p.json")));
    // Undo and redo back to the saved state: unmodified again, no question.
    w.win.undo();
    EXPECT_TRUE(w.win.session().modified());
    w.win.redo();
    EXPECT_FALSE(w.win.session().modified());
    auto asked = test::answerDialog("unsavedBox", QMessageBox::Cancel, 300);
    EXPECT_TRUE(w.win.close());
    QTest::qWait(350);
    EXPECT_FALSE(*asked) << "no question for saved work";
  }
}

TEST(AppNothingLost, OpenSessionAsksBeforeReplacingUnsavedStrokes) {
  Window w;
  ASSERT_TRUE(w.stroke({60, 100}, {400, 120}));
  // Ctrl+O: asked first; Cancel opens no file dialog and keeps the strokes.
  auto asked = test::answerDialog("unsavedBox", QMessageBox::Cancel);
  auto file_dialog = test::cancelFileDialog(400);
  w.key(Qt::Key_O, Qt::ControlModifier);
  EXPECT_TRUE(*asked);
  QTest::qWait(450);
  EXPECT_FALSE(*file_dialog) << "cancelled before the file dialog";
  EXPECT_EQ(w.win.session().paintedStrokeCount(), 1u);
  // Discard: the file dialog comes (cancelled here), the strokes are still there.
  asked = test::answerDialog("unsavedBox", QMessageBox::Discard);
  file_dialog = test::cancelFileDialog();
  w.key(Qt::Key_O, Qt::ControlModifier);
  EXPECT_TRUE(*asked);
  EXPECT_TRUE(*file_dialog);
  EXPECT_EQ(w.win.session().paintedStrokeCount(), 1u);
}

TEST(AppNothingLost, AutosaveWritesScriptAndCanvasWithinTheIntervalAndACleanExitRemovesIt) {
  const fs::path root = tempDir("autosave");
  auto w = std::make_unique<Window>();
  ASSERT_TRUE(w->win.enableAutosave(qs(root), 200));
  const QString dir = w->win.autosave()->dir();
  QSignalSpy saved(&w->win, &MainWindow::autosaved);
  ASSERT_TRUE(w->stroke({60, 100}, {400, 120}));
  ASSERT_TRUE(w->stroke({100, 250}, {300, 60}));
  ASSERT_TRUE(saved.wait(2000)) << "autosaved within the interval";
  EXPECT_EQ(saved.count(), 1) << "one autosave for both strokes";
  EXPECT_EQ(saved.front().front().toInt(), 2);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(dir.toStdString() + "/session.json"));
  EXPECT_EQ(j["strokes"].size(), 2u);
  const cv::Mat png = cv::imread(dir.toStdString() + "/" + j["autosave"]["canvas_png"].get<std::string>());
  EXPECT_EQ(test::maxAbsDiff(png, w->bgr()), 0) << "the rendered canvas beside the script";
  // Only the current pair (and the lock) in the folder.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.toStdString())) ++files;
  EXPECT_EQ(files, 3);
  // A live window's autosave is not offered as a crash.
  EXPECT_TRUE(app::Autosave::findCrashed(qs(root)).empty());
  // Nothing changed: no rewrite.
  EXPECT_FALSE(saved.wait(500));
  w->win.undo();
  ASSERT_TRUE(saved.wait(2000)) << "an undo is a change too";
  EXPECT_EQ(saved.back().front().toInt(), 1);
  auto asked = test::answerDialog("unsavedBox", QMessageBox::Discard);
  EXPECT_TRUE(w->win.close());
  EXPECT_FALSE(fs::exists(dir.toStdString())) << "a clean exit leaves no autosave";
}

TEST(AppNothingLost, AFailedAutosaveKeepsTheLastGoodOne) {
  const fs::path root = tempDir("autosave-fail");
  Window w;
  ASSERT_TRUE(w.win.enableAutosave(qs(root), 100000));
  ASSERT_TRUE(w.stroke({60, 100}, {400, 120}));
  ASSERT_TRUE(w.win.autosaveNow());
  const std::string dir = w.win.autosave()->dir().toStdString();
  const std::string good = nlohmann::json::parse(std::ifstream(dir + "/session.json")).dump();
  // The next canvas file cannot be written (a folder stands in its name).
  fs::create_directories(fs::path(dir) / "canvas-2.png");
  ASSERT_TRUE(w.stroke({60, 200}, {400, 220}));
  EXPECT_FALSE(w.win.autosaveNow());
  EXPECT_NE(w.win.lastMessage().indexOf("Autosave failed"), -1) << w.win.lastMessage().toStdString();
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir + "/session.json")).dump(), good);
  const nlohmann::json j = nlohmann::json::parse(good);
  EXPECT_TRUE(fs::exists(fs::path(dir) / j["autosave"]["canvas_png"].get<std::string>()));
  auto asked = test::answerDialog("unsavedBox", QMessageBox::Discard);
  w.win.close();
}

// --- strokes that are no strokes, Ctrl+Y -------------------------------------------------------

TEST(AppStrokes, LetDryIsNotCountedAndDryingNothingRecordsNothing) {
  // (A finger through dried paint, refused as a stroke that changed nothing, is checked in
  // app.OnSampleMedia: the synthetic medium has no smudge exemplars.)
  Window w;
  ASSERT_TRUE(w.stroke({60, 100}, {400, 120}));
  w.win.dryCanvas();
  EXPECT_EQ(w.win.session().strokeCount(), 2u) << "the dry entry is in the script";
  EXPECT_EQ(w.win.session().paintedStrokeCount(), 1u) << "but it is no stroke";
  EXPECT_NE(w.win.lastMessage().indexOf("dried"), -1);
  // Drying again with nothing wet records nothing.
  w.win.dryCanvas();
  EXPECT_EQ(w.win.session().strokeCount(), 2u);
  EXPECT_NE(w.win.lastMessage().indexOf("Nothing to dry"), -1);
  ASSERT_TRUE(w.stroke({60, 200}, {400, 220}));
  EXPECT_NE(w.win.lastMessage().indexOf("Stroke 2 "), -1) << w.win.lastMessage().toStdString();
}

TEST(AppStrokes, CtrlYRedoes) {
  Window w;
  ASSERT_TRUE(w.stroke({60, 100}, {400, 120}));
  const cv::Mat one = w.bgr();
  w.key(Qt::Key_Z, Qt::ControlModifier);
  EXPECT_EQ(w.win.session().strokeCount(), 0u);
  w.key(Qt::Key_Y, Qt::ControlModifier);
  EXPECT_EQ(w.win.session().strokeCount(), 1u);
  EXPECT_EQ(test::maxAbsDiff(one, w.bgr()), 0);
  w.key(Qt::Key_Z, Qt::ControlModifier);
  w.key(Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
  EXPECT_EQ(w.win.session().strokeCount(), 1u) << "Ctrl+Shift+Z too";
}

// --- habits ---------------------------------------------------------------------------------

TEST(AppHabits, ColourWidthMediumAndPressureCurveAreRememberedAndAMediumKeepsTheUsersWidth) {
  {
    Window w(true);
    w.win.setColour(QColor(20, 140, 90));
    w.win.setBrushWidth(17);
    ASSERT_TRUE(w.win.setMedium("other"));
    EXPECT_EQ(w.win.brushWidth(), 17) << "choosing a medium keeps the width the user set";
    w.win.setPressureCurve(2.0);
  }
  Window w(true);
  EXPECT_EQ(w.win.colour(), QColor(20, 140, 90));
  EXPECT_EQ(w.win.brushWidth(), 17);
  EXPECT_EQ(w.win.medium(), "other");
  EXPECT_DOUBLE_EQ(w.win.pressureCurve(), 2.0);
}

TEST(AppHabits, WithoutAChosenWidthAMediumSetsItsTypicalWidth) {
  Window w(true);
  const int first = w.win.brushWidth();
  ASSERT_TRUE(w.win.setMedium("other"));
  const auto& media = w.win.media();
  float other = 0;
  for (const auto& m : media)
    if (m.name == "other") other = m.typical_width;
  EXPECT_EQ(w.win.brushWidth(), static_cast<int>(std::lround(other))) << "was " << first;
}

TEST(AppHabits, RecentColoursEyedropperAndBracketsChangeTheBrush) {
  Window w;
  w.win.setColour(QColor(30, 60, 200));
  ASSERT_TRUE(w.stroke({60, 100}, {400, 100}));
  w.win.setColour(QColor(200, 40, 30));
  ASSERT_TRUE(w.stroke({60, 220}, {400, 220}));
  ASSERT_EQ(w.win.recentColours().size(), 2);
  EXPECT_EQ(w.win.recentColours()[0], QColor(200, 40, 30));
  EXPECT_EQ(w.win.recentColours()[1], QColor(30, 60, 200));
  // A click on the second swatch paints blue again.
  auto* swatch = w.win.findChild<QToolButton*>("recentColour1");
  ASSERT_NE(swatch, nullptr);
  QTest::qWait(50);  // the tool bar lays a shown item out from the event loop
  EXPECT_TRUE(swatch->isVisibleTo(&w.win));
  EXPECT_FALSE(w.win.findChild<QToolButton*>("recentColour2")->isVisibleTo(&w.win)) << "two colours so far";
  test::saveShot(&w.win, "recent-colours");
  swatch->click();
  EXPECT_EQ(w.win.colour(), QColor(30, 60, 200));

  // Eyedropper: Alt+click on the red stroke's most opaque pixel takes the colour shown there.
  cv::Mat opacity;
  w.win.session().canvas().readOpacity(cv::Rect(0, 0, 480, 320), opacity);
  cv::Point best;
  cv::minMaxLoc(opacity(cv::Rect(0, 160, 480, 160)), nullptr, nullptr, nullptr, &best);
  best.y += 160;
  const cv::Vec3b shown = w.bgr().at<cv::Vec3b>(best);
  QTest::mouseClick(w.view(), Qt::LeftButton, Qt::AltModifier, QPoint(best.x, best.y));
  EXPECT_EQ(w.win.colour(), QColor(shown[2], shown[1], shown[0]));
  EXPECT_GT(w.win.colour().red(), 120) << "red paint";
  EXPECT_EQ(w.win.session().paintedStrokeCount(), 2u) << "the eyedropper paints nothing";

  // [ and ] step the width, at least a pixel a step.
  w.win.setBrushWidth(20);
  w.key(Qt::Key_BracketRight);
  EXPECT_EQ(w.win.brushWidth(), 23);
  w.key(Qt::Key_BracketLeft);
  w.key(Qt::Key_BracketLeft);
  EXPECT_EQ(w.win.brushWidth(), 17);
  w.win.setBrushWidth(2);
  w.key(Qt::Key_BracketRight);
  EXPECT_EQ(w.win.brushWidth(), 3);
  // Remembered across windows.
  Window again;
  ASSERT_EQ(again.win.recentColours().size(), 2);
  EXPECT_EQ(again.win.recentColours()[0], QColor(200, 40, 30));
}

TEST(AppHabits, BrushOutlineFollowsThePointerAtWidthAndZoom) {
  Window w;
  w.win.setBrushWidth(30);
  auto* view = w.win.canvasView();
  QTest::mouseMove(view, QPoint(200, 150));
  QRectF o = view->brushOutline();
  EXPECT_NEAR(o.width(), 30, 1e-9);
  EXPECT_NEAR(o.center().x(), 200, 1e-9);
  const QImage shot = view->grab().toImage();
  test::saveShot(&w.win, "brush-outline-100");
  // The ring is drawn: in every 10-degree sector a darkened pixel 14-16 px from the
  // pointer on the bare paper; nothing inside it.
  int sectors = 0, inside = 0;
  for (int a = 0; a < 36; ++a) {
    bool dark = false;
    for (int y = 130; y <= 170; ++y)
      for (int x = 180; x <= 220; ++x) {
        const double r = std::hypot(x - 200, y - 150), ang = std::atan2(y - 150, x - 200) * 180 / M_PI + 180;
        const bool darker = qGray(shot.pixel(x, y)) < 160;
        if (r < 12) inside += darker;
        if (r >= 13.5 && r <= 16.5 && static_cast<int>(ang / 10) % 36 == a) dark = dark || darker;
      }
    sectors += dark;
  }
  EXPECT_EQ(sectors, 36);
  EXPECT_EQ(inside, 0);
  view->setZoom(2.0);
  QTest::mouseMove(view, QPoint(220, 160));
  o = view->brushOutline();
  EXPECT_NEAR(o.width(), 60, 1e-9) << "the width at 200%";
  w.key(Qt::Key_BracketRight);
  EXPECT_NEAR(view->brushOutline().width(), 2.0 * w.win.brushWidth(), 1e-9) << "follows [ ]";
}

TEST(AppHabits, PressureCurveAndTiltAreStoredWithTheTabletPoints) {
  Window w;
  w.win.setPressureCurve(2.0);
  std::vector<QPointF> path;
  for (const QPoint& p : segment({40, 100}, {440, 100})) path.emplace_back(p);
  std::vector<double> pressure(path.size(), 0.5);
  std::vector<QPointF> tilt(path.size(), QPointF(25, -10));
  test::tabletDrag(w.view(), path, pressure, tilt);
  ASSERT_TRUE(w.win.lastOutcome().ok) << w.win.lastMessage().toStdString();
  const nlohmann::json s = w.win.session().script()["strokes"][0];
  EXPECT_DOUBLE_EQ(s["points"][3][2].get<double>(), 0.25) << "0.5 through the curve p^2";
  ASSERT_EQ(s["tilt"].size(), s["points"].size());
  EXPECT_DOUBLE_EQ(s["tilt"][3][0].get<double>(), 25);
  EXPECT_DOUBLE_EQ(s["tilt"][3][1].get<double>(), -10);
  // Mouse strokes carry none.
  ASSERT_TRUE(w.stroke({60, 220}, {400, 220}));
  EXPECT_FALSE(w.win.session().script()["strokes"][1].contains("tilt"));
}

TEST(AppHabits, ADragWithoutALibrarySaysWhy) {
  MainWindow win(cv::Size(200, 100));
  win.show();
  win.canvasView()->setFocus();
  mouseDrag(win.canvasView(), segment({20, 50}, {180, 50}));
  EXPECT_EQ(win.session().strokeCount(), 0u);
  EXPECT_NE(win.lastMessage().indexOf("Nothing painted"), -1) << win.lastMessage().toStdString();
  EXPECT_NE(win.lastMessage().indexOf("library"), -1);
}

// --- reroll, pieces, repaint -------------------------------------------------------------------

TEST(AppReroll, RerollChangesOnlyThatStrokeAndTheStrokesOverItAndIsUndoable) {
  Window w;
  w.win.setBrushWidth(22);
  w.win.setColour(QColor(40, 90, 200));
  ASSERT_TRUE(w.stroke({40, 80}, {440, 90}));    // 0: under B
  w.win.setColour(QColor(200, 60, 30));
  ASSERT_TRUE(w.stroke({200, 20}, {230, 300}));  // 1: B, rerolled
  w.win.setColour(QColor(40, 160, 60));
  ASSERT_TRUE(w.stroke({40, 260}, {150, 280}));  // 2: after B, away from it
  w.win.setColour(QColor(120, 40, 160));
  ASSERT_TRUE(w.stroke({120, 180}, {400, 200}));  // 3: over B
  const cv::Mat before = w.bgr();
  const auto mask = [&](std::size_t i) {
    const app::StrokeInfo& info = w.win.session().info(i);
    cv::Mat m = cv::Mat::zeros(before.size(), CV_8UC1);
    info.changed.copyTo(m(info.rect));
    return m;
  };
  const cv::Mat old_b = mask(1), old_d = mask(3), c = mask(2), a = mask(0);
  ASSERT_EQ(cv::countNonZero(c & old_b), 0) << "stroke 2 must not touch B for this test";

  // Pick B where it is on top, reroll.
  w.win.selectTool(app::Tool::Pick);
  cv::Mat only_b = old_b & ~old_d;
  std::vector<cv::Point> pts;
  cv::findNonZero(only_b, pts);
  ASSERT_FALSE(pts.empty());
  const cv::Point at = pts[pts.size() / 2];
  QTest::mouseClick(w.view(), Qt::LeftButton, Qt::NoModifier, QPoint(at.x, at.y));
  ASSERT_EQ(w.win.selectedStroke(), 1) << w.win.lastMessage().toStdString();
  EXPECT_EQ(w.win.session().paintedStrokeCount(), 4u) << "a pick paints nothing";
  const std::uint64_t old_seed = w.win.session().info(1).seed;
  w.key(Qt::Key_R, Qt::ControlModifier);
  ASSERT_NE(w.win.session().info(1).seed, old_seed) << w.win.lastMessage().toStdString();
  const cv::Mat after = w.bgr();
  const cv::Mat changed = test::changedMask(before, after);
  const cv::Mat allowed = old_b | mask(1) | old_d | mask(3);
  const int outside = cv::countNonZero(changed & ~allowed);
  const int inside = cv::countNonZero(changed & old_b);
  std::cout << "[reroll] changed px: " << cv::countNonZero(changed) << ", inside B " << inside << ", outside B and D "
            << outside << "\n";
  EXPECT_EQ(outside, 0) << "only B's pixels and those of the strokes over it change";
  EXPECT_GT(inside, 200) << "another seed paints B differently";
  EXPECT_EQ(cv::countNonZero(changed & c), 0) << "the stroke beside it is untouched";
  EXPECT_EQ(cv::countNonZero(changed & a & ~allowed), 0);
  // The saved script has the new seed: rb-paint paints the rerolled picture.
  EXPECT_EQ(w.win.session().script()["strokes"][1]["seed"], w.win.session().info(1).seed);
  EXPECT_LE(test::maxAbsDiff(test::displayedBgr(w.win), after), 1);
  test::saveShot(&w.win, "reroll-after");
  w.win.undo();
  EXPECT_EQ(test::maxAbsDiff(before, w.bgr()), 0) << "Undo brings the old stroke back";
  EXPECT_EQ(w.win.session().info(1).seed, old_seed);
}

TEST(AppReroll, PiecesPanelListsTheTracePiecesOfThePickedStroke) {
  Window w;
  w.win.setBrushWidth(24);
  ASSERT_TRUE(w.stroke({40, 160}, {440, 150}));
  w.win.selectTool(app::Tool::Pick);
  QTest::mouseClick(w.view(), Qt::LeftButton, Qt::NoModifier, QPoint(240, 155));
  ASSERT_EQ(w.win.selectedStroke(), 0);
  const auto& segs = w.win.session().info(0).segments;
  ASSERT_FALSE(segs.empty());
  QListWidget* list = w.win.piecesList();
  ASSERT_EQ(list->count(), static_cast<int>(segs.size()));
  std::set<std::string> names;
  for (const auto& e : w.win.session().library()->medium("synthetic").exemplars()) names.insert(e.name);
  for (int i = 0; i < list->count(); ++i) {
    const std::string text = list->item(i)->text().toStdString();
    EXPECT_NE(text.find(segs[static_cast<std::size_t>(i)].exemplar), std::string::npos) << text;
    EXPECT_TRUE(names.count(segs[static_cast<std::size_t>(i)].exemplar)) << "a piece of one of the medium's exemplars";
    EXPECT_FALSE(list->item(i)->icon().isNull());
  }
  EXPECT_TRUE(w.win.findChild<QDockWidget*>("strokePanel")->isVisible());
  test::saveShot(&w.win, "pieces-panel");
  // A click on bare paper selects nothing.
  QTest::mouseClick(w.view(), Qt::LeftButton, Qt::NoModifier, QPoint(240, 300));
  EXPECT_EQ(w.win.selectedStroke(), -1);
  EXPECT_EQ(list->count(), 0);
}

TEST(AppRepaint, RepaintInAnotherMediumKeepsPathsColoursAndOrder) {
  Window w(true);
  ASSERT_TRUE(w.win.setMedium("synthetic"));
  w.win.setBrushWidth(22);
  w.win.setColour(QColor(40, 90, 200));
  ASSERT_TRUE(w.stroke({40, 80}, {440, 90}));
  w.win.setColour(QColor(200, 60, 30));
  ASSERT_TRUE(w.stroke({200, 20}, {230, 300}));
  w.win.dryCanvas();
  w.win.setColour(QColor(40, 160, 60));
  ASSERT_TRUE(w.stroke({40, 260}, {400, 200}));
  const nlohmann::json before = w.win.session().script();
  std::vector<cv::Rect> rect_before;
  for (std::size_t i = 0; i < w.win.session().strokeCount(); ++i) rect_before.push_back(w.win.session().info(i).rect);
  const cv::Mat pic_before = w.bgr();

  ASSERT_TRUE(w.win.setMedium("other"));
  ASSERT_TRUE(w.win.repaintInMedium("other", true)) << w.win.lastMessage().toStdString();
  const nlohmann::json after = w.win.session().script();
  ASSERT_EQ(after["strokes"].size(), before["strokes"].size());
  std::set<std::string> other_names;
  for (const auto& e : w.win.session().library()->medium("other").exemplars()) other_names.insert(e.name);
  for (std::size_t i = 0; i < after["strokes"].size(); ++i) {
    nlohmann::json a = after["strokes"][i], b = before["strokes"][i];
    if (b.value("tool", "paint") == "dry") {
      EXPECT_EQ(a, b);
      continue;
    }
    EXPECT_EQ(a["medium"], "other");
    a.erase("medium");
    b.erase("medium");
    EXPECT_EQ(a, b) << "path, colour, width, seed kept";
    // Trace check: the new pieces come from the other medium, one after the other along
    // the whole query, and the stroke lies where it lay (its rectangle, to the tips).
    const app::StrokeInfo& info = w.win.session().info(i);
    ASSERT_FALSE(info.segments.empty());
    EXPECT_EQ(info.segments.front().query_first, 0);
    for (std::size_t k = 1; k < info.segments.size(); ++k)
      EXPECT_LE(info.segments[k].query_first, info.segments[k - 1].query_last + 1) << "pieces cover the path";
    for (const auto& s : info.segments) EXPECT_TRUE(other_names.count(s.exemplar)) << s.exemplar;
    const cv::Rect o = rect_before[i], n = info.rect;
    const double iou = double((o & n).area()) / double((o | n).area());
    std::cout << "[repaint] stroke " << i << ": rect IoU " << iou << ", " << info.segments.size() << " pieces\n";
    EXPECT_GT(iou, 0.8) << "the same path";
  }
  EXPECT_GT(test::maxAbsDiff(pic_before, w.bgr()), 20) << "other pieces, other pixels";
  test::saveShot(&w.win, "repaint-other-medium");
  w.win.undo();
  EXPECT_EQ(test::maxAbsDiff(pic_before, w.bgr()), 0);
}
