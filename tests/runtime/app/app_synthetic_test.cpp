// rb-paint-app on the synthetic test media (in memory, no fixture): painting by mouse and
// tablet, refusals, undo/redo, PNG and session saving, bad library files.
#include <filesystem>
#include <fstream>
#include <memory>

#include <QMessageBox>
#include <QSignalSpy>
#include <QTest>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app_test_support.hpp"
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
  Window() {
    win.setLibrary(app::describeLibrary(test::syntheticLibrary(), "synthetic (in memory)"));
    win.show();
    EXPECT_TRUE(QTest::qWaitForWindowExposed(&win));
  }
  QWidget* view() { return win.canvasView(); }
  cv::Mat bgr() { return win.session().canvas().toBgr(); }
};

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rb-paint-app-test-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(AppPaint, MouseDragPaintsOnlyNearThePathInTheChosenColour) {
  Window w;
  w.win.setColour(QColor(40, 90, 200));
  w.win.setBrushWidth(20);
  const cv::Mat before = w.bgr();
  const auto path = segment({60, 160}, {400, 150});
  QSignalSpy done(&w.win, &MainWindow::strokeFinished);
  mouseDrag(w.view(), path);
  ASSERT_EQ(done.count(), 1);
  ASSERT_TRUE(done.front().front().toBool()) << w.win.lastMessage().toStdString();
  EXPECT_EQ(w.win.session().strokeCount(), 1u);

  const cv::Mat after = w.bgr();
  const cv::Mat changed = test::changedMask(before, after);
  const int n = cv::countNonZero(changed);
  EXPECT_GT(n, 340 * 8) << "a 340 px stroke 20 px wide";
  // Nothing farther from the path than the brush's half width plus the tip and texture.
  const cv::Mat dist = test::distanceToPath(before.size(), path);
  double far = 0;
  cv::minMaxLoc(dist, nullptr, &far, nullptr, nullptr, changed);
  EXPECT_LT(far, 22.0);

  // Where the paint is opaque it is the chosen colour (user colour model).
  cv::Mat opacity;
  w.win.session().canvas().readOpacity(cv::Rect(0, 0, 480, 320), opacity);
  const cv::Mat solid = opacity > 0.9f;
  ASSERT_GT(cv::countNonZero(solid), 200);
  const cv::Scalar mean = cv::mean(after, solid);
  EXPECT_NEAR(mean[0], 200, 30);  // B
  EXPECT_NEAR(mean[1], 90, 30);   // G
  EXPECT_NEAR(mean[2], 40, 30);   // R

  // What is shown is what was painted.
  EXPECT_LE(test::maxAbsDiff(test::displayedBgr(w.win), after), 1);
  test::saveShot(&w.win, "synthetic-mouse-stroke");
}

TEST(AppPaint, TabletStrokeRecordsPressureAndLightPressurePaintsNarrower) {
  Window w;
  w.win.setBrushWidth(24);
  const auto path = segment({40, 100}, {440, 100});
  std::vector<double> heavy(path.size(), 1.0), light(path.size(), 0.1);
  test::tabletDrag(w.view(), path, heavy);
  ASSERT_TRUE(w.win.lastOutcome().ok) << w.win.lastMessage().toStdString();
  const auto path2 = segment({40, 230}, {440, 230});
  test::tabletDrag(w.view(), path2, light);
  ASSERT_TRUE(w.win.lastOutcome().ok) << w.win.lastMessage().toStdString();

  const nlohmann::json s = w.win.session().script();
  ASSERT_EQ(s["strokes"].size(), 2u);
  for (const auto& p : s["strokes"][0]["points"]) {
    ASSERT_EQ(p.size(), 3u) << "tablet points carry pressure";
    EXPECT_DOUBLE_EQ(p[2].get<double>(), 1.0);
  }
  EXPECT_DOUBLE_EQ(s["strokes"][1]["points"][0][2].get<double>(), 0.1);

  const cv::Mat cov = w.win.session().canvas().coverage();
  const int heavy_px = cv::countNonZero(cov(cv::Rect(0, 0, 480, 165)));
  const int light_px = cv::countNonZero(cov(cv::Rect(0, 165, 480, 155)));
  EXPECT_GT(light_px, 0);
  // width = base x (0.2 + 0.8 pressure): 0.28 of the heavy stroke's, give or take the tips.
  EXPECT_LT(light_px, heavy_px / 2);
  test::saveShot(&w.win, "synthetic-tablet-strokes");
}

TEST(AppPaint, ClickWithoutDragPaintsADabThere) {
  Window w;
  mouseDrag(w.view(), {QPoint(100, 100), QPoint(100, 100)});
  EXPECT_TRUE(w.win.lastOutcome().ok) << w.win.lastMessage().toStdString();
  EXPECT_EQ(w.win.session().strokeCount(), 1u);
  EXPECT_TRUE(w.win.session().canUndo());
  // A dab about the click: paint near it, none far from it.
  const cv::Mat cov = w.win.session().canvas().coverage();
  EXPECT_GT(cv::countNonZero(cov(cv::Rect(70, 70, 60, 60))), 100);
  EXPECT_EQ(cv::countNonZero(cov(cv::Rect(300, 150, 100, 100))), 0);
}

TEST(AppPaint, SmudgeWithAMediumWithoutSmudgeExemplarsIsRefusedAndChangesNothing) {
  Window w;
  mouseDrag(w.view(), segment({60, 160}, {400, 160}));
  ASSERT_TRUE(w.win.lastOutcome().ok);
  const cv::Mat before = w.bgr();
  w.win.selectTool(app::Tool::Smudge);
  mouseDrag(w.view(), segment({200, 100}, {220, 240}));
  EXPECT_FALSE(w.win.lastOutcome().ok);
  EXPECT_NE(w.win.lastMessage().indexOf("no smudge exemplars"), -1) << w.win.lastMessage().toStdString();
  EXPECT_EQ(test::maxAbsDiff(before, w.bgr()), 0);
  EXPECT_EQ(w.win.session().strokeCount(), 1u);
}

TEST(AppHistory, UndoRestoresTheExactPixelsAndRedoReappliesThem) {
  Window w;
  mouseDrag(w.view(), segment({60, 100}, {400, 120}));
  const cv::Mat one = w.bgr();
  const cv::Mat one_cov = w.win.session().canvas().coverage();
  w.win.setColour(QColor(200, 40, 40));
  mouseDrag(w.view(), segment({200, 40}, {230, 280}));
  ASSERT_TRUE(w.win.lastOutcome().ok);
  const cv::Mat two = w.bgr();
  ASSERT_GT(test::maxAbsDiff(one, two), 20);

  w.win.undo();
  EXPECT_EQ(test::maxAbsDiff(one, w.bgr()), 0);
  EXPECT_EQ(cv::norm(one_cov, w.win.session().canvas().coverage(), cv::NORM_INF), 0);
  EXPECT_EQ(w.win.session().strokeCount(), 1u);
  EXPECT_LE(test::maxAbsDiff(test::displayedBgr(w.win), one), 1) << "the view shows the restored canvas";
  w.win.redo();
  EXPECT_EQ(test::maxAbsDiff(two, w.bgr()), 0);
  w.win.clearCanvas();
  EXPECT_EQ(w.win.session().strokeCount(), 0u);
  EXPECT_EQ(cv::countNonZero(w.win.session().canvas().coverage()), 0);
  w.win.undo();
  EXPECT_EQ(test::maxAbsDiff(two, w.bgr()), 0) << "clear is undoable";
}

TEST(AppHistory, UndoDepthIsCapped) {
  Window w;
  w.win.setBrushWidth(6);
  for (std::size_t i = 0; i < app::PaintSession::kUndoDepth + 3; ++i) {
    const int y = 10 + static_cast<int>(i) * 6;
    mouseDrag(w.view(), segment({20, y}, {120, y}, 10));
    ASSERT_TRUE(w.win.lastOutcome().ok) << i << ": " << w.win.lastMessage().toStdString();
  }
  EXPECT_EQ(w.win.session().undoDepth(), app::PaintSession::kUndoDepth);
  int undone = 0;
  while (w.win.session().canUndo()) {
    w.win.undo();
    ++undone;
  }
  EXPECT_EQ(undone, static_cast<int>(app::PaintSession::kUndoDepth));
  EXPECT_EQ(w.win.session().strokeCount(), 3u) << "the three oldest strokes cannot be undone";
}

TEST(AppFiles, SavedPngIsTheCanvasAndAFailedSaveKeepsTheOldFile) {
  Window w;
  mouseDrag(w.view(), segment({60, 100}, {400, 200}));
  const fs::path dir = tempDir("png");
  const fs::path png = dir / "picture.png";
  ASSERT_TRUE(w.win.savePng(QString::fromStdString(png.string())));
  const cv::Mat read = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(read.empty());
  EXPECT_EQ(test::maxAbsDiff(read, w.bgr()), 0);

  // A target the encoder refuses: the old bytes stay, no temporary is left, the message says which file.
  const fs::path odd = dir / "picture.unknownformat";
  { std::ofstream(odd) << "old contents"; }
  EXPECT_FALSE(w.win.savePng(QString::fromStdString(odd.string())));
  EXPECT_NE(w.win.lastMessage().indexOf(QString::fromStdString(odd.string())), -1);
  std::ifstream in(odd);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "old contents");
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 2) << "no temporary file left behind";
  // A folder that is not there.
  EXPECT_FALSE(w.win.savePng(QString::fromStdString((dir / "missing" / "p.png").string())));
  EXPECT_NE(w.win.lastMessage().indexOf("missing"), -1);
  EXPECT_NE(w.win.findChild<QMessageBox*>("errorBox"), nullptr);
}

TEST(AppHistory, LetDryIsSavedInTheSessionAndUndoable) {
  Window w;
  mouseDrag(w.view(), segment({60, 100}, {400, 160}));
  ASSERT_TRUE(w.win.lastOutcome().ok) << w.win.lastMessage().toStdString();
  w.win.dryCanvas();
  cv::Mat wet;
  w.win.session().canvas().readWet(cv::Rect(0, 0, 480, 320), wet);
  EXPECT_EQ(cv::countNonZero(wet), 0);
  mouseDrag(w.view(), segment({100, 250}, {300, 60}));
  ASSERT_TRUE(w.win.lastOutcome().ok) << w.win.lastMessage().toStdString();
  w.win.session().canvas().readWet(cv::Rect(0, 0, 480, 320), wet);
  EXPECT_GT(cv::countNonZero(wet), 500) << "the stroke after drying is wet";
  const cv::Mat painted = w.bgr();
  const fs::path file = tempDir("dry") / "session.json";
  ASSERT_TRUE(w.win.saveSession(QString::fromStdString(file.string())));
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(file));
  ASSERT_EQ(j["strokes"].size(), 3u);
  EXPECT_EQ(j["strokes"][1], nlohmann::json({{"tool", "dry"}}));
  EXPECT_EQ(j["strokes"][2]["seed"], 2);
  ASSERT_TRUE(w.win.openSession(QString::fromStdString(file.string()))) << w.win.lastMessage().toStdString();
  EXPECT_EQ(test::maxAbsDiff(painted, w.bgr()), 0);
  w.win.session().canvas().readWet(cv::Rect(0, 0, 480, 320), wet);
  const int wet_after_reopen = cv::countNonZero(wet);
  // Undo the last stroke, then the drying: the first stroke is wet again.
  w.win.undo();
  w.win.undo();
  w.win.session().canvas().readWet(cv::Rect(0, 0, 480, 320), wet);
  EXPECT_GT(cv::countNonZero(wet), 500);
  EXPECT_GT(wet_after_reopen, 500);
}

TEST(AppFiles, SavedSessionReopensToTheSamePixels) {
  Window w;
  w.win.setColour(QColor(30, 120, 60));
  mouseDrag(w.view(), segment({60, 100}, {400, 160}));
  w.win.setColour(QColor(180, 60, 30));
  test::tabletDrag(w.view(), segment({100, 250}, {300, 60}), std::vector<double>(40, 0.7));
  w.win.setSmear(false);
  mouseDrag(w.view(), segment({80, 280}, {420, 270}));
  ASSERT_EQ(w.win.session().strokeCount(), 3u) << w.win.lastMessage().toStdString();
  const cv::Mat painted = w.bgr();

  const fs::path file = tempDir("session") / "session.json";
  ASSERT_TRUE(w.win.saveSession(QString::fromStdString(file.string())));
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(file));
  EXPECT_EQ(j["canvas"]["width"], 480);
  EXPECT_EQ(j["strokes"][2]["smear"], false);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(j["strokes"][i]["seed"], i);

  w.win.clearCanvas();
  ASSERT_TRUE(w.win.openSession(QString::fromStdString(file.string()))) << w.win.lastMessage().toStdString();
  EXPECT_EQ(w.win.session().strokeCount(), 3u);
  EXPECT_EQ(test::maxAbsDiff(painted, w.bgr()), 0);
  EXPECT_LE(test::maxAbsDiff(painted, test::displayedBgr(w.win)), 1);
  // Painting goes on after a reopened session.
  mouseDrag(w.view(), segment({60, 40}, {300, 40}));
  EXPECT_TRUE(w.win.lastOutcome().ok);
  EXPECT_EQ(w.win.session().strokeCount(), 4u);
}

TEST(AppLibrary, MissingLibraryShowsAnErrorNamingTheFileAndTheAppStaysUsable) {
  Window w;
  const std::string missing = (tempDir("missing") / "nope.rblib").string();
  QSignalSpy loaded(&w.win, &MainWindow::libraryLoaded);
  w.win.openLibrary(QString::fromStdString(missing));
  ASSERT_TRUE(loaded.wait(20000));
  EXPECT_FALSE(loaded.front().front().toBool());
  EXPECT_NE(w.win.lastMessage().indexOf(QString::fromStdString(missing)), -1) << w.win.lastMessage().toStdString();
  auto* box = w.win.findChild<QMessageBox*>("errorBox");
  ASSERT_NE(box, nullptr);
  EXPECT_NE(box->text().indexOf("nope.rblib"), -1);
  // The synthetic media are still there to paint with.
  mouseDrag(w.view(), segment({60, 100}, {400, 120}));
  EXPECT_TRUE(w.win.lastOutcome().ok) << w.win.lastMessage().toStdString();
}

TEST(AppLibrary, AFileThatIsNotALibraryIsRefusedByName) {
  Window w;
  const fs::path bad = tempDir("bad") / "garbage.rblib";
  { std::ofstream(bad) << "this is not a SQLite database\n"; }
  QSignalSpy loaded(&w.win, &MainWindow::libraryLoaded);
  w.win.openLibrary(QString::fromStdString(bad.string()));
  ASSERT_TRUE(loaded.wait(20000));
  EXPECT_FALSE(loaded.front().front().toBool());
  EXPECT_NE(w.win.lastMessage().indexOf("garbage.rblib"), -1) << w.win.lastMessage().toStdString();
  EXPECT_EQ(w.win.media().size(), 1u) << "the synthetic media stay";
}

TEST(AppStart, NoLibraryMeansNoStrokeAndSaysSo) {
  MainWindow win(cv::Size(200, 100));
  win.show();
  mouseDrag(win.canvasView(), segment({20, 50}, {180, 50}));
  EXPECT_EQ(win.session().strokeCount(), 0u);
  EXPECT_NE(win.lastMessage().indexOf("library"), -1);
}

TEST(AppFiles, PhotoBackgroundIsSavedInTheSessionAndReopensToTheSamePixels) {
  const fs::path dir = tempDir("photo");
  cv::Mat photo(150, 240, CV_8UC3);
  for (int y = 0; y < photo.rows; ++y)
    for (int x = 0; x < photo.cols; ++x) photo.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(x), uchar(120), uchar(2 * y));
  const fs::path photo_file = dir / "photo.png";
  ASSERT_TRUE(cv::imwrite(photo_file.string(), photo));

  Window w;
  app::Background bg;
  bg.photo = photo_file;
  ASSERT_TRUE(w.win.newCanvas(cv::Size(480, 300), bg)) << w.win.lastMessage().toStdString();
  EXPECT_TRUE(w.win.session().canvas().backgroundIsPaint());
  const cv::Mat bare = w.bgr();
  cv::Mat resized;
  cv::resize(photo, resized, cv::Size(480, 300), 0, 0, cv::INTER_AREA);
  EXPECT_EQ(test::maxAbsDiff(bare, resized), 0) << "the photo, resized as rb-paint resizes it";
  mouseDrag(w.view(), segment({60, 100}, {400, 200}));
  ASSERT_TRUE(w.win.lastOutcome().ok) << w.win.lastMessage().toStdString();
  const cv::Mat painted = w.bgr();

  const fs::path file = dir / "session.json";
  ASSERT_TRUE(w.win.saveSession(QString::fromStdString(file.string())));
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(file));
  EXPECT_EQ(fs::path(j["canvas"]["background"].get<std::string>()), fs::absolute(photo_file));
  ASSERT_TRUE(w.win.newCanvas(cv::Size(100, 100), {}));
  ASSERT_TRUE(w.win.openSession(QString::fromStdString(file.string()))) << w.win.lastMessage().toStdString();
  EXPECT_EQ(test::maxAbsDiff(painted, w.bgr()), 0);

  // A photo that is not there: refused by name, the canvas stays.
  bg.photo = dir / "gone.jpg";
  EXPECT_FALSE(w.win.newCanvas(cv::Size(200, 200), bg));
  EXPECT_NE(w.win.lastMessage().indexOf("gone.jpg"), -1);
  EXPECT_EQ(w.win.session().strokeCount(), 1u);
}
