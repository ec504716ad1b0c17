// rb-paint-app on the extracted sample media (fixture sample_extracted): the library loads off
// the GUI thread, mouse and tablet strokes paint, smear and smudge, and rb-paint re-renders
// the saved session to the same pixels as the app's canvas.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include <QApplication>
#include <QElapsedTimer>
#include <QListWidget>
#include <QSignalSpy>
#include <QTest>
#include <QTimer>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <zip.h>

#include "app_test_support.hpp"
#include "realbrush/app/canvas_view.hpp"
#include "realbrush/app/main_window.hpp"
#include "realbrush/runtime/painting.hpp"

namespace fs = std::filesystem;
using namespace realbrush;
using app::MainWindow;
using test::mouseDrag;
using test::segment;

namespace {

fs::path libraryFile() {
  const char* dir = std::getenv("REALBRUSH_SAMPLES_DIR");
  return fs::path(dir ? dir : "samples-out") / "extracted.rblib";
}

// Lab distance of a BGR pixel to a colour, for "moved towards the paint's colour".
double labDistance(const cv::Vec3b& bgr, const cv::Vec3b& ref_bgr) {
  cv::Mat a(1, 2, CV_8UC3);
  a.at<cv::Vec3b>(0, 0) = bgr;
  a.at<cv::Vec3b>(0, 1) = ref_bgr;
  cv::Mat f, lab;
  a.convertTo(f, CV_32FC3, 1.0 / 255);
  cv::cvtColor(f, lab, cv::COLOR_BGR2Lab);
  return cv::norm(lab.at<cv::Vec3f>(0, 0) - lab.at<cv::Vec3f>(0, 1));
}

}  // namespace

TEST(AppOnSampleMedia, PaintsSmearsSmudgesAndRbPaintReRendersTheSession) {
  ASSERT_TRUE(fs::exists(libraryFile())) << libraryFile();
  MainWindow win(cv::Size(640, 440));
  win.resize(880, 580);
  win.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&win));

  // Loading happens on a worker: the call returns at once and the window keeps running.
  QSignalSpy loaded(&win, &MainWindow::libraryLoaded);
  QElapsedTimer load_timer;
  load_timer.start();
  win.openLibrary(QString::fromStdString(libraryFile().string()));
  EXPECT_TRUE(win.loading());
  test::saveShot(&win, "sample-loading");
  // The GUI thread keeps serving events meanwhile: a 20 ms timer keeps ticking.
  int ticks = 0;
  QTimer ticker;
  QObject::connect(&ticker, &QTimer::timeout, [&] { ++ticks; });
  ticker.start(20);
  ASSERT_TRUE(loaded.wait(300000));
  ticker.stop();
  const double load_ms = static_cast<double>(load_timer.elapsed());
  // A tenth of the ticks is plenty on a loaded machine; a stalled loop gets none or one.
  EXPECT_GT(ticks, static_cast<int>(load_ms / 20 / 10)) << "the event loop stalled while loading";
  ASSERT_TRUE(loaded.front().front().toBool()) << win.lastMessage().toStdString();
  std::vector<std::string> names;
  for (const auto& m : win.media()) {
    EXPECT_TRUE(m.usable) << m.name << ": " << m.error;
    names.push_back(m.name);
    std::cout << "[app] medium " << m.name << ": " << m.exemplars << " shape, " << m.smear_exemplars << " smear, "
              << m.smudge_exemplars << " smudge exemplars, loaded in " << m.load_ms << " ms\n";
  }
  std::cout << "[app] library loaded in " << load_ms << " ms (worker thread)\n";
  for (const char* n : {"oil", "watercolor", "charcoal"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;

  QWidget* view = win.canvasView();
  std::vector<double> latency, paint_ms;
  const auto stroke = [&](const std::vector<QPoint>& path) {
    mouseDrag(view, path);
    EXPECT_TRUE(win.lastOutcome().ok) << win.lastMessage().toStdString();
    latency.push_back(win.lastStrokeLatencyMs());
    paint_ms.push_back(win.lastOutcome().milliseconds);
  };

  // Watercolour washes, then oil across them (smears), charcoal, a tablet stroke.
  ASSERT_TRUE(win.setMedium("watercolor"));
  win.setColour(QColor(0x3a, 0x6f, 0xb0));
  win.setBrushWidth(40);
  stroke(segment({30, 90}, {610, 80}));
  stroke(segment({30, 140}, {610, 135}));
  ASSERT_TRUE(win.setMedium("oil"));
  win.setColour(QColor(0xb0, 0x30, 0x20));
  win.setBrushWidth(28);
  stroke(segment({200, 40}, {230, 300}));
  EXPECT_FALSE(win.lastOutcome().report.interactions.regions.empty()) << "the oil stroke smears into the washes";
  win.setColour(QColor(0xe0, 0xb0, 0x30));
  stroke(segment({360, 30}, {420, 280}));
  ASSERT_TRUE(win.setMedium("charcoal"));
  win.setColour(QColor(0x20, 0x20, 0x20));
  win.setBrushWidth(16);
  stroke(segment({40, 380}, {600, 330}));
  ASSERT_TRUE(win.setMedium("oil"));
  win.setColour(QColor(0x2a, 0x80, 0x40));
  win.setBrushWidth(30);
  {
    const auto path = segment({60, 250}, {300, 410});
    std::vector<double> p(path.size());
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = 0.3 + 0.7 * std::sin(3.14159 * double(i) / double(p.size() - 1));
    test::tabletDrag(view, path, p);
    ASSERT_TRUE(win.lastOutcome().ok) << win.lastMessage().toStdString();
    latency.push_back(win.lastStrokeLatencyMs());
    paint_ms.push_back(win.lastOutcome().milliseconds);
  }

  // Let the paint dry: an oil stroke across the washes now paints over them without smearing
  // (the saved session holds the "dry" entry, so the rb-paint round trip below covers it).
  win.dryCanvas();
  win.setColour(QColor(0x80, 0x20, 0x90));
  win.setBrushWidth(24);
  stroke(segment({120, 40}, {135, 200}));
  EXPECT_TRUE(win.lastOutcome().report.interactions.regions.empty()) << "dry paint does not smear";

  // A red oil bar on bare paper, then a finger dragged from inside it out over the paper.
  win.setColour(QColor(0xc0, 0x20, 0x20));
  win.setBrushWidth(30);
  stroke(segment({500, 180}, {500, 300}));
  const cv::Mat before_smudge = win.session().canvas().toBgr();
  win.selectTool(app::Tool::Smudge);
  win.setBrushWidth(26);
  const auto finger = segment({485, 240}, {600, 240});
  stroke(finger);
  const cv::Mat after_smudge = win.session().canvas().toBgr();
  const cv::Mat moved = test::changedMask(before_smudge, after_smudge);
  EXPECT_GT(cv::countNonZero(moved), 100);
  double far = 0;
  cv::minMaxLoc(test::distanceToPath(moved.size(), finger), nullptr, &far, nullptr, nullptr, moved);
  EXPECT_LT(far, 30.0) << "the finger changes nothing outside its footprint";
  // Colour moved downstream: pixels right of the bar, along the finger, got nearer the red.
  const cv::Vec3b red(0x20, 0x20, 0xc0);
  int redder = 0, checked = 0;
  for (int x = 525; x < 600; ++x) {
    for (int y = 234; y <= 246; ++y) {
      ++checked;
      if (labDistance(after_smudge.at<cv::Vec3b>(y, x), red) + 2.0 < labDistance(before_smudge.at<cv::Vec3b>(y, x), red))
        ++redder;
    }
  }
  std::cout << "[app] smudge: " << cv::countNonZero(moved) << " px changed; " << redder << " of " << checked
            << " px right of the bar moved towards its red\n";
  EXPECT_GT(redder, checked / 10);
  win.selectTool(app::Tool::Paint);

  std::sort(latency.begin(), latency.end());
  std::sort(paint_ms.begin(), paint_ms.end());
  std::cout << "[app] pen-up to displayed stroke: median " << latency[latency.size() / 2] << " ms, max "
            << latency.back() << " ms over " << latency.size() << " strokes (640x440 canvas); of which paintScript "
            << "median " << paint_ms[paint_ms.size() / 2] << " ms, max " << paint_ms.back() << " ms\n";
  QTest::qWait(50);  // let the status bar lay out before the screenshot
  const std::string shot = test::saveShot(&win, "sample-painting");
  std::cout << "[app] screenshot " << shot << "\n";

  // The session through rb-paint gives the app's pixels exactly.
  const fs::path dir = fs::path(test::shotsDir()) / "roundtrip";
  fs::create_directories(dir);
  const fs::path script = dir / "session.json", app_png = dir / "app.png", cli_png = dir / "rb-paint.png";
  fs::remove(cli_png);
  ASSERT_TRUE(win.saveSession(QString::fromStdString(script.string())));
  ASSERT_TRUE(win.savePng(QString::fromStdString(app_png.string())));
  const std::string cmd = std::string(RB_PAINT) + " '" + script.string() + "' --library '" + libraryFile().string() +
                          "' -o '" + cli_png.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const cv::Mat a = cv::imread(app_png.string(), cv::IMREAD_COLOR), b = cv::imread(cli_png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(test::maxAbsDiff(a, b), 0) << "rb-paint on the saved script differs from the app's canvas";
  EXPECT_EQ(test::maxAbsDiff(a, win.session().canvas().toBgr()), 0);
  EXPECT_LE(test::maxAbsDiff(a, test::displayedBgr(win)), 1) << "the view shows the canvas";

  // Undo of the smudge gives back the exact canvas before it.
  win.undo();
  EXPECT_EQ(test::maxAbsDiff(win.session().canvas().toBgr(), before_smudge), 0);

  // At 200%, about where the oil crosses the washes, a charcoal stroke lands on the canvas
  // points under the pointer: (viewport + scroll + 0.5) / 2 - 0.5.
  auto* cv_view = win.canvasView();
  cv_view->zoomAt(2.0, cv_view->toView(QPointF(215, 110)));
  QApplication::processEvents();
  ASSERT_EQ(cv_view->zoom(), 2.0);
  ASSERT_LT(cv_view->pos().x(), 0);
  ASSERT_LT(cv_view->pos().y(), 0);
  ASSERT_TRUE(win.setMedium("charcoal"));
  win.setColour(QColor(0x20, 0x20, 0x20));
  win.setBrushWidth(10);
  const QPoint origin = cv_view->pos();
  std::vector<QPoint> at_view;
  std::vector<QPointF> want;
  for (const QPoint& vp : segment({120, 60}, {560, 240})) {
    at_view.push_back(vp - origin);
    want.emplace_back((vp.x() - origin.x() + 0.5) / 2 - 0.5, (vp.y() - origin.y() + 0.5) / 2 - 0.5);
  }
  const std::size_t n_before = win.session().strokeCount();
  mouseDrag(view, at_view);
  ASSERT_TRUE(win.lastOutcome().ok) << win.lastMessage().toStdString();
  ASSERT_EQ(win.session().strokeCount(), n_before + 1);
  const nlohmann::json script_now = win.session().script();
  const auto& pts = script_now["strokes"].back()["points"];
  ASSERT_EQ(pts.size(), want.size());
  double worst = 0;
  for (std::size_t i = 0; i < want.size(); ++i)
    worst = std::max(worst, std::hypot(pts[i][0].get<double>() - want[i].x(), pts[i][1].get<double>() - want[i].y()));
  EXPECT_LE(worst, 0.0075);
  QTest::qWait(50);
  std::cout << "[app] screenshot at 200% " << test::saveShot(&win, "sample-painting-200") << "\n";
  cv_view->actualSize();
  EXPECT_EQ(cv_view->size(), QSize(640, 440));

  // A finger through dried paint moves nothing: refused, not counted.
  win.dryCanvas();
  const std::size_t entries = win.session().strokeCount(), painted = win.session().paintedStrokeCount();
  const cv::Mat dried = win.session().canvas().toBgr();
  win.selectTool(app::Tool::Smudge);
  win.setBrushWidth(26);
  mouseDrag(view, segment({485, 200}, {600, 200}));
  EXPECT_FALSE(win.lastOutcome().ok);
  EXPECT_NE(win.lastMessage().indexOf("moved no paint"), -1) << win.lastMessage().toStdString();
  EXPECT_EQ(win.session().strokeCount(), entries);
  EXPECT_EQ(win.session().paintedStrokeCount(), painted);
  EXPECT_EQ(test::maxAbsDiff(dried, win.session().canvas().toBgr()), 0);

  // Pick the first oil stroke where nothing lies over it: its pieces, with thumbnails from
  // the library; reroll it; rb-paint renders the rerolled session to the app's pixels.
  win.selectTool(app::Tool::Pick);
  mouseDrag(view, {QPoint(226, 270), QPoint(226, 270)});
  ASSERT_EQ(win.selectedStroke(), 2) << win.lastMessage().toStdString();
  ASSERT_GT(win.piecesList()->count(), 0);
  for (int i = 0; i < win.piecesList()->count(); ++i) {
    const QImage icon = win.piecesList()->item(i)->icon().pixmap(120, 72).toImage();
    int dark = 0;  // a photographed exemplar has paint in it; the placeholder is flat grey
    for (int y = 0; y < icon.height(); ++y)
      for (int x = 0; x < icon.width(); ++x) dark += qGray(icon.pixel(x, y)) < 120;
    EXPECT_GT(dark, 20) << "piece " << i << " has a thumbnail of its exemplar";
  }
  QTest::qWait(50);
  std::cout << "[app] pieces panel " << test::saveShot(&win, "sample-pieces-panel") << "\n";
  ASSERT_TRUE(win.rerollSelected()) << win.lastMessage().toStdString();
  QTest::qWait(50);
  std::cout << "[app] rerolled " << test::saveShot(&win, "sample-rerolled") << "\n";
  ASSERT_TRUE(win.saveSession(QString::fromStdString(script.string())));
  ASSERT_TRUE(win.savePng(QString::fromStdString(app_png.string())));
  fs::remove(cli_png);
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  EXPECT_EQ(test::maxAbsDiff(cv::imread(app_png.string(), cv::IMREAD_COLOR), cv::imread(cli_png.string(), cv::IMREAD_COLOR)), 0)
      << "rb-paint on the rerolled session";
  win.selectTool(app::Tool::Paint);
}

namespace {

// The members of an OpenRaster file that carry pixels, decoded (libzip, as a reader would).
std::map<std::string, cv::Mat> oraImages(const fs::path& file, std::string* stack_xml) {
  std::map<std::string, cv::Mat> out;
  int err = 0;
  zip_t* z = zip_open(file.c_str(), ZIP_RDONLY, &err);
  if (!z) return out;
  for (zip_int64_t i = 0; i < zip_get_num_entries(z, 0); ++i) {
    zip_stat_t st;
    if (zip_stat_index(z, static_cast<zip_uint64_t>(i), 0, &st) != 0) continue;
    std::vector<uchar> buf(st.size);
    zip_file_t* f = zip_fopen_index(z, static_cast<zip_uint64_t>(i), 0);
    if (!f) continue;
    zip_fread(f, buf.data(), buf.size());
    zip_fclose(f);
    const std::string name = st.name;
    if (name == "stack.xml" && stack_xml) *stack_xml = std::string(buf.begin(), buf.end());
    if (name.size() > 4 && name.substr(name.size() - 4) == ".png") out[name] = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  }
  zip_close(z);
  return out;
}

}  // namespace

// Layers on the sample media: a watercolour wash on the paper, oil on a paint layer over it at
// 60%, a finger on a third layer (it moves its own layer's paint only), a hidden layer. The saved
// session through rb-paint gives the app's PNG (8 and 16 bit) and OpenRaster layers exactly.
TEST(AppOnSampleMedia, LayeredSessionRendersThroughRbPaintToTheAppsPixels) {
  ASSERT_TRUE(fs::exists(libraryFile())) << libraryFile();
  MainWindow win(cv::Size(480, 320));
  win.resize(900, 560);
  win.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&win));
  win.setLibrary(app::loadLibrary(libraryFile()));
  ASSERT_TRUE(win.session().hasLibrary()) << win.lastMessage().toStdString();
  QWidget* view = win.canvasView();
  const auto stroke = [&](const std::vector<QPoint>& path) {
    mouseDrag(view, path);
    EXPECT_TRUE(win.lastOutcome().ok) << win.lastMessage().toStdString();
  };
  app::PaintSession& s = win.session();
  ASSERT_TRUE(win.setMedium("watercolor"));
  win.setColour(QColor(0xe0, 0xb0, 0x30));
  win.setBrushWidth(50);
  stroke(segment({40, 160}, {440, 170}));                       // background
  win.addLayer();
  ASSERT_TRUE(win.setMedium("oil"));
  win.setColour(QColor(0xb0, 0x30, 0x20));
  win.setBrushWidth(30);
  stroke(segment({240, 30}, {250, 290}));                       // layer 1
  stroke(segment({120, 60}, {380, 260}));                       // layer 1, smears into the first
  win.addLayer();
  win.setColour(QColor(0x20, 0x50, 0xa0));
  stroke(segment({60, 250}, {200, 80}));                        // layer 2
  const cv::Mat layer1 = runtime::paintLayerBgra(s.layerCanvas(1));
  win.selectTool(app::Tool::Smudge);
  win.setBrushWidth(26);
  stroke(segment({100, 190}, {220, 200}));                      // a finger on layer 2
  EXPECT_EQ(s.entry(s.strokeCount() - 1).value("layer", 0), 2);
  EXPECT_EQ(test::maxAbsDiff(runtime::paintLayerBgra(s.layerCanvas(1)), layer1), 0)
      << "the finger on layer 2 leaves layer 1's paint as it was";
  win.selectTool(app::Tool::Paint);
  win.addLayer();
  ASSERT_TRUE(win.setMedium("charcoal"));
  win.setColour(QColor(0x20, 0x20, 0x20));
  stroke(segment({30, 40}, {450, 40}));                         // layer 3, then hidden
  win.layersList()->item(0)->setCheckState(Qt::Unchecked);  // the top row: layer 3
  EXPECT_FALSE(s.layer(3).visible);
  s.setCurrentLayer(1);
  win.setLayerOpacity(60);
  EXPECT_FLOAT_EQ(s.layer(1).opacity, 0.6f);
  QTest::qWait(50);
  std::cout << "[app] layers " << test::saveShot(&win, "sample-layers") << "\n";

  const fs::path dir = fs::path(test::shotsDir()) / "layers-roundtrip";
  fs::create_directories(dir);
  const fs::path script = dir / "session.json";
  ASSERT_TRUE(win.saveSession(QString::fromStdString(script.string())));
  for (const std::string ext : {"png", "16.png", "ora"}) {
    const fs::path app_out = dir / ("app." + ext), cli_out = dir / ("rb-paint." + ext);
    fs::remove(cli_out);
    ASSERT_TRUE(win.exportPicture(QString::fromStdString(app_out.string()), ext == "16.png" ? 16 : 8));
    const std::string cmd = std::string(RB_PAINT) + " '" + script.string() + "' --library '" + libraryFile().string() +
                            "' -o '" + cli_out.string() + "'" + (ext == "16.png" ? " --depth 16" : "");
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    if (ext != "ora") {
      const cv::Mat a = cv::imread(app_out.string(), cv::IMREAD_UNCHANGED), b = cv::imread(cli_out.string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(a.empty());
      EXPECT_EQ(a.type(), ext == "png" ? CV_8UC3 : CV_16UC3);
      ASSERT_EQ(a.type(), b.type());
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << "rb-paint " << ext << " differs from the app's";
      if (ext == "png") {
        EXPECT_EQ(test::maxAbsDiff(a, test::displayedBgr(win)), 0) << "the view shows the picture";
      }
      continue;
    }
    std::string xa, xb;
    const auto a = oraImages(app_out, &xa), b = oraImages(cli_out, &xb);
    EXPECT_EQ(a.size(), 6u) << "4 layers, the merged image and the thumbnail";
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(xa, xb) << "the same stack.xml";
    for (const auto& [name, img] : a) {
      ASSERT_TRUE(b.count(name)) << name;
      ASSERT_EQ(img.type(), b.at(name).type()) << name;
      EXPECT_EQ(cv::norm(img, b.at(name), cv::NORM_INF), 0) << name;
    }
  }
}
