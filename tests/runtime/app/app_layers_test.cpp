// rb-paint-app's document on the synthetic test media: the Layers panel driven by events
// (add, select, hide, opacity, reorder, delete, undo), the new-canvas dialog, and export:
// OpenRaster read back with libzip (mimetype first and stored, stack.xml, every layer PNG
// against the app's layers) and a 16-bit PNG that really holds 16 bits.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <QCheckBox>
#include <QDialog>
#include <QDialogButtonBox>
#include <QLineEdit>
#include <QListWidget>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTest>
#include <QToolButton>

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
#include "realbrush/runtime/script.hpp"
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
    win.resize(820, 560);
    win.show();
    EXPECT_TRUE(QTest::qWaitForWindowExposed(&win));
  }
  QWidget* view() { return win.canvasView(); }
  QListWidget* layers() { return win.layersList(); }
  template <class T>
  T* child(const char* name) {
    T* c = win.findChild<T*>(name);
    EXPECT_NE(c, nullptr) << name;
    return c;
  }
  void click(const char* button) { QTest::mouseClick(child<QToolButton>(button), Qt::LeftButton); }
  /// Clicks the panel's row of layer i (rows are top first).
  void selectLayer(int i) {
    const int row = static_cast<int>(win.session().layerCount()) - 1 - i;
    const QRect r = layers()->visualItemRect(layers()->item(row));
    QTest::mouseClick(layers()->viewport(), Qt::LeftButton, {}, r.center());
  }
  bool paint(QPoint a, QPoint b) {
    QSignalSpy done(&win, &MainWindow::strokeFinished);
    mouseDrag(view(), segment(a, b));
    return done.count() == 1 && done.front().front().toBool();
  }
};

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rb-paint-app-test-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

int changedCount(const cv::Mat& a, const cv::Mat& b) { return cv::countNonZero(test::changedMask(a, b)); }

// One member of a zip as bytes, through libzip (as any OpenRaster reader would).
std::vector<uchar> readMember(zip_t* z, const std::string& name) {
  zip_stat_t st;
  if (zip_stat(z, name.c_str(), 0, &st) != 0) return {};
  std::vector<uchar> buf(st.size);
  zip_file_t* f = zip_fopen(z, name.c_str(), 0);
  if (!f) return {};
  const zip_int64_t n = zip_fread(f, buf.data(), buf.size());
  zip_fclose(f);
  if (n != static_cast<zip_int64_t>(buf.size())) return {};
  return buf;
}

}  // namespace

TEST(AppLayers, PanelAddsSelectsHidesFadesReordersAndDeletesLayersByEvents) {
  Window w;
  app::PaintSession& s = w.win.session();
  ASSERT_EQ(s.layerCount(), 1u);
  ASSERT_EQ(w.layers()->count(), 1);
  const cv::Mat paper = test::displayedBgr(w.win);

  // Add: a paint layer above the background, current; the stroke lands on it, not on the paper.
  w.click("addLayer");
  ASSERT_EQ(s.layerCount(), 2u);
  EXPECT_EQ(s.currentLayer(), 1);
  EXPECT_EQ(w.layers()->count(), 2);
  EXPECT_EQ(w.layers()->currentRow(), 0) << "the new layer is the top row";
  w.win.setColour(QColor(200, 40, 30));
  w.win.setBrushWidth(24);
  ASSERT_TRUE(w.paint({60, 120}, {420, 130})) << w.win.lastMessage().toStdString();
  EXPECT_EQ(s.entry(0).value("layer", 0), 1);
  EXPECT_EQ(cv::countNonZero(s.canvas().coverage()), 0) << "the background holds no paint";
  EXPECT_GT(cv::countNonZero(s.layerCanvas(1).coverage()), 1000);
  const cv::Mat red = test::displayedBgr(w.win);
  EXPECT_GT(changedCount(paper, red), 1000);
  EXPECT_EQ(test::maxAbsDiff(red, s.flattened()), 0) << "the view shows the flattened layers";

  // A second layer, then back to the background by a click on its row: painting there.
  w.click("addLayer");
  ASSERT_EQ(s.layerCount(), 3u);
  w.win.setColour(QColor(30, 60, 200));
  ASSERT_TRUE(w.paint({240, 40}, {250, 280}));
  EXPECT_EQ(s.entry(1).value("layer", 0), 2);
  w.selectLayer(0);
  EXPECT_EQ(s.currentLayer(), 0);
  w.win.setColour(QColor(20, 150, 60));
  ASSERT_TRUE(w.paint({40, 260}, {440, 250}));
  EXPECT_FALSE(s.entry(2).contains("layer")) << "a background stroke is saved as scripts without layers have it";
  EXPECT_GT(cv::countNonZero(s.canvas().coverage()), 1000);
  const cv::Mat three = test::displayedBgr(w.win);
  test::saveShot(&w.win, "layers-panel-three-layers");

  // Hide the blue layer: Space on its row unticks it; the view loses its strokes only.
  w.selectLayer(2);
  QTest::keyClick(w.layers(), Qt::Key_Space);
  EXPECT_FALSE(s.layer(2).visible);
  EXPECT_EQ(w.layers()->item(0)->checkState(), Qt::Unchecked);
  const cv::Mat hidden = test::displayedBgr(w.win);
  const cv::Mat blue_mask = s.layerCanvas(2).coverage();
  const cv::Mat diff = test::changedMask(three, hidden);
  EXPECT_GT(cv::countNonZero(diff), 500);
  EXPECT_EQ(cv::countNonZero(diff & ~blue_mask), 0) << "only pixels the hidden layer painted change";
  const cv::Point blue_only(247, 60);
  ASSERT_GT(blue_mask.at<uchar>(blue_only), 0);
  EXPECT_EQ(s.strokeAt(blue_only), -1) << "a stroke on a hidden layer is not picked";
  QTest::keyClick(w.layers(), Qt::Key_Space);
  EXPECT_TRUE(s.layer(2).visible);
  EXPECT_EQ(s.strokeAt(blue_only), 1);
  EXPECT_EQ(test::maxAbsDiff(test::displayedBgr(w.win), three), 0);

  // Opacity 40% on the red layer by typing into the box: its pixels move towards the paper.
  w.selectLayer(1);
  auto* opacity = w.child<QSpinBox>("layerOpacity");
  EXPECT_EQ(opacity->value(), 100);
  opacity->setFocus();
  opacity->selectAll();
  QTest::keyClicks(opacity, "40");
  QTest::keyClick(opacity, Qt::Key_Enter);
  EXPECT_FLOAT_EQ(s.layer(1).opacity, 0.4f);
  const cv::Mat faded = test::displayedBgr(w.win);
  const cv::Point on_red(100, 124);
  ASSERT_GT(s.layerCanvas(1).coverage().at<uchar>(on_red), 0);
  const cv::Vec3b p0 = paper.at<cv::Vec3b>(on_red), full = three.at<cv::Vec3b>(on_red), f = faded.at<cv::Vec3b>(on_red);
  EXPECT_GT(cv::norm(full, p0), 60.0);
  EXPECT_LT(cv::norm(f, p0), cv::norm(full, p0) * 0.6) << "40% opacity: nearer the paper";
  EXPECT_GT(cv::norm(f, p0), cv::norm(full, p0) * 0.2);

  // Reorder: red goes above blue; where they cross, red now shows. The strokes keep their layer.
  w.click("layerUp");
  EXPECT_EQ(s.currentLayer(), 2);
  EXPECT_EQ(s.layer(2).name, "Layer 1");
  EXPECT_EQ(s.entry(0).value("layer", 0), 2);
  EXPECT_EQ(s.entry(1).value("layer", 0), 1);
  EXPECT_EQ(w.layers()->item(0)->text().toStdString(), "Layer 1 (40%)");
  opacity->setFocus();
  opacity->selectAll();
  QTest::keyClicks(opacity, "100");
  QTest::keyClick(opacity, Qt::Key_Enter);
  const cv::Mat red_on_top = test::displayedBgr(w.win);
  const cv::Point cross(245, 125);
  const cv::Vec3b top = red_on_top.at<cv::Vec3b>(cross), before = three.at<cv::Vec3b>(cross);
  EXPECT_GT(top[2], before[2] + 30) << "red over blue is redder than blue over red";
  test::saveShot(&w.win, "layers-panel-red-on-top");

  // Delete the red layer: its stroke goes with it; Undo brings both back.
  const std::size_t entries = s.strokeCount();
  w.click("deleteLayer");
  EXPECT_EQ(s.layerCount(), 2u);
  EXPECT_EQ(s.strokeCount(), entries - 1);
  EXPECT_EQ(w.layers()->count(), 2);
  w.win.undo();
  EXPECT_EQ(s.layerCount(), 3u);
  EXPECT_EQ(s.strokeCount(), entries);
  EXPECT_EQ(test::maxAbsDiff(test::displayedBgr(w.win), red_on_top), 0);
  // The background cannot be deleted.
  w.selectLayer(0);
  EXPECT_FALSE(w.child<QToolButton>("deleteLayer")->isEnabled());
}

TEST(AppLayers, SessionKeepsLayersAndReopensToTheSamePixels) {
  Window w;
  app::PaintSession& s = w.win.session();
  w.win.addLayer();
  w.win.setColour(QColor(200, 40, 30));
  ASSERT_TRUE(w.paint({60, 120}, {420, 130}));
  w.win.addLayer();
  ASSERT_TRUE(s.renameLayer(2, "Glaze <&>"));
  w.win.setColour(QColor(30, 60, 200));
  ASSERT_TRUE(w.paint({240, 40}, {250, 280}));
  ASSERT_TRUE(s.setLayerOpacity(2, 0.55f));
  ASSERT_TRUE(s.setLayerVisible(1, false));
  const fs::path dir = tempDir("layers-session");
  const fs::path file = dir / "session.json";
  ASSERT_TRUE(w.win.saveSession(QString::fromStdString(file.string())));
  std::ifstream in(file);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["canvas"]["layers"].size(), 3u);
  EXPECT_EQ(j["canvas"]["layers"][2]["name"], "Glaze <&>");
  EXPECT_DOUBLE_EQ(j["canvas"]["layers"][2]["opacity"].get<double>(), 0.55);
  EXPECT_EQ(j["canvas"]["layers"][1]["visible"], false);
  EXPECT_EQ(j["strokes"][1]["layer"], 2);

  auto re = app::PaintSession::fromScript(file, test::syntheticLibrary());
  ASSERT_EQ(re->layerCount(), 3u);
  EXPECT_EQ(re->layer(2).name, "Glaze <&>");
  EXPECT_FALSE(re->layer(1).visible);
  EXPECT_EQ(test::maxAbsDiff(re->flattened(), s.flattened()), 0);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_EQ(test::maxAbsDiff(runtime::paintLayerBgra(re->layerCanvas(i)), runtime::paintLayerBgra(s.layerCanvas(i))), 0)
        << "layer " << i;
}

TEST(AppExport, OpenRasterHoldsEveryLayerAsTheAppHasIt) {
  Window w;
  app::PaintSession& s = w.win.session();
  w.win.setColour(QColor(20, 150, 60));
  ASSERT_TRUE(w.paint({40, 260}, {440, 250}));  // on the background
  w.win.addLayer();
  w.win.setColour(QColor(200, 40, 30));
  ASSERT_TRUE(w.paint({60, 120}, {420, 130}));
  w.win.addLayer();
  w.win.setColour(QColor(30, 60, 200));
  ASSERT_TRUE(w.paint({240, 40}, {250, 280}));
  w.win.setLayerOpacity(50);                                   // the current layer, 2
  w.layers()->item(1)->setCheckState(Qt::Unchecked);           // row 1: layer 1
  ASSERT_FLOAT_EQ(s.layer(2).opacity, 0.5f);
  ASSERT_FALSE(s.layer(1).visible);
  const fs::path dir = tempDir("ora");
  const fs::path ora = dir / "painting.ora";
  ASSERT_TRUE(w.win.exportPicture(QString::fromStdString(ora.string())));

  int err = 0;
  zip_t* z = zip_open(ora.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err);
  ASSERT_NE(z, nullptr) << "libzip error " << err;
  // The spec: "mimetype" is the first member, stored, and says image/openraster.
  zip_stat_t st;
  ASSERT_EQ(zip_stat_index(z, 0, 0, &st), 0);
  EXPECT_STREQ(st.name, "mimetype");
  EXPECT_EQ(st.comp_method, ZIP_CM_STORE);
  const std::vector<uchar> mt = readMember(z, "mimetype");
  EXPECT_EQ(std::string(mt.begin(), mt.end()), "image/openraster");
  const std::vector<uchar> sx = readMember(z, "stack.xml");
  const std::string xml(sx.begin(), sx.end());
  EXPECT_NE(xml.find("<image version=\"0.0.5\" w=\"480\" h=\"320\">"), std::string::npos) << xml;
  // Top first: layer 2 (50%), the hidden layer 1, the background.
  const auto p2 = xml.find("name=\"Layer 2\" src=\"data/layer2.png\" x=\"0\" y=\"0\" opacity=\"0.5000\" visibility=\"visible\"");
  const auto p1 = xml.find("name=\"Layer 1\" src=\"data/layer1.png\" x=\"0\" y=\"0\" opacity=\"1.0000\" visibility=\"hidden\"");
  const auto p0 = xml.find("name=\"Background\" src=\"data/layer0.png\" x=\"0\" y=\"0\" opacity=\"1.0000\" visibility=\"visible\"");
  ASSERT_NE(p2, std::string::npos) << xml;
  ASSERT_NE(p1, std::string::npos) << xml;
  ASSERT_NE(p0, std::string::npos) << xml;
  EXPECT_LT(p2, p1);
  EXPECT_LT(p1, p0);

  // Each layer PNG is the app's layer: the background opaque, paint layers straight alpha.
  for (int i = 0; i < 3; ++i) {
    const std::vector<uchar> png = readMember(z, "data/layer" + std::to_string(i) + ".png");
    const cv::Mat layer = cv::imdecode(png, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(layer.type(), CV_8UC4) << "layer " << i;
    ASSERT_EQ(layer.size(), cv::Size(480, 320));
    cv::Mat alpha;
    cv::extractChannel(layer, alpha, 3);
    if (i == 0) {
      EXPECT_EQ(cv::countNonZero(alpha != 255), 0) << "the background is opaque";
      cv::Mat bgr;
      cv::cvtColor(layer, bgr, cv::COLOR_BGRA2BGR);
      EXPECT_EQ(test::maxAbsDiff(bgr, s.canvas().toBgr()), 0);
    } else {
      EXPECT_EQ(test::maxAbsDiff(layer, runtime::paintLayerBgra(s.layerCanvas(i))), 0) << "layer " << i;
      EXPECT_GT(cv::countNonZero(alpha), 1000);
      EXPECT_GT(cv::countNonZero(alpha == 0), 100000) << "transparent where unpainted";
      // Its paint over the paper colour gives back the layer as the app painted it.
      const cv::Mat over_paper = s.layerCanvas(i).toBgr();
      cv::Mat lf, pf(layer.size(), CV_32FC3, cv::Scalar(228, 239, 244)), af;
      layer.convertTo(lf, CV_32F);
      alpha.convertTo(af, CV_32F, 1.0 / 255);
      cv::Mat af3;
      cv::merge(std::vector<cv::Mat>{af, af, af}, af3);
      cv::Mat bgr_l;
      cv::cvtColor(lf, bgr_l, cv::COLOR_BGRA2BGR);
      cv::Mat comp = bgr_l.mul(af3) + pf.mul(cv::Scalar::all(1.0) - af3), comp8;
      comp.convertTo(comp8, CV_8U);
      EXPECT_LE(test::maxAbsDiff(comp8, over_paper), 2) << "layer " << i << " over the paper in sRGB, 8-bit rounding";
    }
  }
  const cv::Mat merged = cv::imdecode(readMember(z, "mergedimage.png"), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(test::maxAbsDiff(merged, s.flattened()), 0);
  const cv::Mat thumb = cv::imdecode(readMember(z, "Thumbnails/thumbnail.png"), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(thumb.size(), cv::Size(256, 171));
  zip_close(z);
  test::saveShot(&w.win, "layers-export");
}

TEST(AppExport, SixteenBitPngHoldsSixteenBitsAndMatchesTheEightBitOne) {
  Window w;
  w.win.addLayer();
  w.win.setColour(QColor(200, 40, 30));
  ASSERT_TRUE(w.paint({60, 120}, {420, 130}));
  ASSERT_TRUE(w.win.session().setLayerOpacity(1, 0.7f));
  const fs::path dir = tempDir("png16");
  const fs::path p8 = dir / "eight.png", p16 = dir / "sixteen.png";
  ASSERT_TRUE(w.win.exportPicture(QString::fromStdString(p8.string()), 8));
  ASSERT_TRUE(w.win.exportPicture(QString::fromStdString(p16.string()), 16));
  const cv::Mat a = cv::imread(p8.string(), cv::IMREAD_UNCHANGED), b = cv::imread(p16.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(a.type(), CV_8UC3);
  ASSERT_EQ(b.type(), CV_16UC3);
  EXPECT_EQ(test::maxAbsDiff(a, w.win.session().flattened()), 0);
  // Really 16 bits: in the paint, levels that are no multiple of 257 (an 8-bit picture scaled up).
  const cv::Mat cov = w.win.session().layerCanvas(1).coverage();
  int odd = 0, painted = 0;
  for (int y = 0; y < b.rows; ++y)
    for (int x = 0; x < b.cols; ++x) {
      if (!cov.at<uchar>(y, x)) continue;
      ++painted;
      const cv::Vec3w v = b.at<cv::Vec3w>(y, x);
      odd += (v[0] % 257 != 0) || (v[1] % 257 != 0) || (v[2] % 257 != 0);
    }
  EXPECT_GT(painted, 1000);
  EXPECT_GT(odd, painted * 9 / 10);
  cv::Mat b8;
  b.convertTo(b8, CV_8U, 1.0 / 257);
  EXPECT_LE(test::maxAbsDiff(a, b8), 1) << "the same picture at 8 bits, within rounding";
  // A failed write names the file and leaves nothing.
  EXPECT_FALSE(w.win.exportPicture(QString::fromStdString((dir / "no-such-folder" / "x.png").string()), 16));
  EXPECT_NE(w.win.lastMessage().indexOf("no-such-folder"), -1);
}

TEST(AppDocument, NewCanvasDialogMakesThePaperAndAPaintLayer) {
  Window w;
  QDialog* dlg = w.win.showNewCanvasDialog();
  ASSERT_NE(dlg, nullptr);
  auto* width = dlg->findChild<QSpinBox*>("canvasWidth");
  auto* height = dlg->findChild<QSpinBox*>("canvasHeight");
  ASSERT_TRUE(width && height);
  width->setFocus();
  width->selectAll();
  QTest::keyClicks(width, "300");
  height->setFocus();
  height->selectAll();
  QTest::keyClicks(height, "200");
  EXPECT_TRUE(dlg->findChild<QCheckBox*>("paintLayer")->isChecked());
  test::saveShot(dlg, "new-canvas-dialog");
  QTest::mouseClick(dlg->findChild<QDialogButtonBox*>()->button(QDialogButtonBox::Ok), Qt::LeftButton);
  EXPECT_EQ(w.win.session().size(), cv::Size(300, 200));
  EXPECT_EQ(w.win.session().layerCount(), 2u);
  EXPECT_EQ(w.win.session().currentLayer(), 1);
  EXPECT_FALSE(w.win.session().modified()) << "an empty canvas is nothing to lose";
  ASSERT_TRUE(w.paint({40, 100}, {260, 100}));
  EXPECT_EQ(w.win.session().entry(0).value("layer", 0), 1);

  // A photo to paint over: its size comes with it.
  const fs::path dir = tempDir("new-canvas");
  cv::Mat photo(90, 160, CV_8UC3, cv::Scalar(40, 120, 200));
  cv::imwrite((dir / "photo.png").string(), photo);
  QDialog* dlg2 = w.win.showNewCanvasDialog();
  auto* edit = dlg2->findChild<QLineEdit*>("photo");
  edit->setFocus();
  QTest::keyClicks(edit, QString::fromStdString((dir / "photo.png").string()));
  EXPECT_EQ(dlg2->findChild<QSpinBox*>("canvasWidth")->value(), 160);
  dlg2->findChild<QCheckBox*>("paintLayer")->setChecked(false);
  auto answered = test::answerDialog("unsavedBox", QMessageBox::Discard);
  QTest::mouseClick(dlg2->findChild<QDialogButtonBox*>()->button(QDialogButtonBox::Ok), Qt::LeftButton);
  EXPECT_TRUE(*answered);
  EXPECT_EQ(w.win.session().size(), cv::Size(160, 90));
  EXPECT_EQ(w.win.session().layerCount(), 1u);
  EXPECT_EQ(test::maxAbsDiff(test::displayedBgr(w.win), photo), 0);
}

TEST(AppDocument, ColourModelIsSavedPerStroke) {
  Window w;
  w.win.setColourModel("full");
  ASSERT_TRUE(w.paint({60, 120}, {420, 130}));
  EXPECT_EQ(w.win.session().entry(0).value("colour_model", ""), "full");
  w.win.setColourModel("L");
  ASSERT_TRUE(w.paint({60, 220}, {420, 230}));
  EXPECT_FALSE(w.win.session().entry(1).contains("colour_model")) << "L is rb-paint's default";
}

TEST(ScriptLayers, LayersAreReadAndBadOnesAreRefusedNamingThem) {
  using nlohmann::json;
  const json stroke{{"medium", "m"}, {"points", json::array({json::array({10, 10}), json::array({50, 12})})}};
  json j{{"canvas", {{"width", 100}, {"height", 80}}}, {"strokes", json::array({stroke})}};
  runtime::Script plain = runtime::parseScript(j);
  EXPECT_FALSE(plain.layered);
  ASSERT_EQ(plain.layers.size(), 1u);
  EXPECT_EQ(plain.strokes[0].layer, 0);

  j["canvas"]["layers"] = json::array({json::object(), {{"name", "Ink"}, {"opacity", 0.25}, {"visible", false}}});
  j["strokes"][0]["layer"] = 1;
  const runtime::Script layered = runtime::parseScript(j);
  EXPECT_TRUE(layered.layered);
  ASSERT_EQ(layered.layers.size(), 2u);
  EXPECT_EQ(layered.layers[0].name, "Background");
  EXPECT_EQ(layered.layers[1].name, "Ink");
  EXPECT_FLOAT_EQ(layered.layers[1].opacity, 0.25f);
  EXPECT_FALSE(layered.layers[1].visible);
  EXPECT_EQ(layered.strokes[0].layer, 1);

  auto refused = [](const json& bad, const std::string& says) {
    try {
      runtime::parseScript(bad);
    } catch (const runtime::ScriptError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << "accepted: " << bad.dump();
  };
  json b = j;
  b["strokes"][0]["layer"] = 2;
  refused(b, "stroke 0: \"layer\" 2 is not one of the canvas's layers (0..1)");
  b = j;
  b["canvas"]["layers"][1]["opacity"] = 1.5;
  refused(b, "canvas: layer 1: \"opacity\" must be in 0..1");
  b = j;
  b["canvas"]["layers"] = json::array();
  refused(b, "canvas: \"layers\" must be an array of 1..64 layers");
  b = j;
  b["strokes"].push_back({{"tool", "dry"}, {"layer", 1}});
  refused(b, "stroke 1: a \"dry\" entry takes no \"layer\"");
}
