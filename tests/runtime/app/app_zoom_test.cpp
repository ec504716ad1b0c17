// rb-paint-app's zoom and pan on the synthetic test media: strokes drawn at 200% and 40% land on
// (and are recorded at) the canvas points under the pointer, a tablet keeps its sub-pixel
// positions and pressure, zooming about the cursor keeps the point under it, Fit / Ctrl+0,
// panning paints nothing, the preview scales with the zoom.
//
// The mapping these tests expect, written out independently of CanvasView::toCanvas: a view
// pixel is canvas pixel-sized / zoom, canvas pixel centres are at integer coordinates, so a
// position v in the scroll area's viewport is on the canvas at
//   (v - view origin + 0.5) / zoom - 0.5,  view origin = -(scroll offset) once the canvas is
// bigger than the viewport (centred otherwise): (v + scroll + 0.5) / zoom - 0.5.
#include <cmath>
#include <iostream>
#include <memory>

#include <QApplication>
#include <QAction>
#include <QLabel>
#include <QNativeGestureEvent>
#include <QPointingDevice>
#include <QDockWidget>
#include <QScrollArea>
#include <QScrollBar>
#include <QSignalSpy>
#include <QStatusBar>
#include <QTest>
#include <QWheelEvent>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "app_test_support.hpp"
#include "realbrush/app/canvas_view.hpp"
#include "realbrush/app/main_window.hpp"
#include "synthetic_library.hpp"

using namespace realbrush;
using app::CanvasView;
using app::MainWindow;
using test::segment;

namespace {

struct Zoomed {
  MainWindow win;
  CanvasView* view;
  QScrollArea* area;
  Zoomed(cv::Size canvas, QSize window) : win(canvas) {
    win.setLibrary(app::describeLibrary(test::syntheticLibrary(), "synthetic (in memory)"));
    // The zoom cases need the canvas's room at these small window sizes: the Layers panel goes.
    if (auto* layers = win.findChild<QDockWidget*>("layersPanel")) layers->hide();
    win.resize(window);
    win.show();
    EXPECT_TRUE(QTest::qWaitForWindowExposed(&win));
    view = win.canvasView();
    area = qobject_cast<QScrollArea*>(win.centralWidget());
  }
  QSize viewport() const { return area->viewport()->size(); }
  /// Lets the scroll area show or hide its bars (it does so queued) as it would between events.
  static void settle() { QCoreApplication::processEvents(); }
  void zoomTo(double zoom) {
    view->setZoom(zoom);
    settle();
  }
  QPoint scroll() const { return {area->horizontalScrollBar()->value(), area->verticalScrollBar()->value()}; }
  void scrollTo(QPoint s) {
    area->horizontalScrollBar()->setValue(s.x());
    area->verticalScrollBar()->setValue(s.y());
    settle();
  }
  /// A viewport position as the view's own (what its events carry).
  QPointF local(QPointF vp) const { return vp - QPointF(view->pos()); }
  /// The canvas point the tests expect under viewport position vp (see the top of the file).
  QPointF expected(QPointF vp) const {
    const double z = view->zoom();
    const QPointF o(view->pos());
    return {(vp.x() - o.x() + 0.5) / z - 0.5, (vp.y() - o.y() + 0.5) / z - 0.5};
  }
  cv::Mat bgr() { return win.session().canvas().toBgr(); }
  QString zoomText() const { return win.statusBar()->findChild<QLabel*>("zoom")->text(); }
};

std::vector<QPoint> rounded(const std::vector<QPointF>& p) {
  std::vector<QPoint> out;
  for (const QPointF& q : p) out.push_back(q.toPoint());
  return out;
}

double dist(QPointF a, QPointF b) { return std::hypot(a.x() - b.x(), a.y() - b.y()); }

/// Largest distance between the stroke's recorded points and `want` (same count expected).
double recordedError(const nlohmann::json& stroke, const std::vector<QPointF>& want) {
  const auto& pts = stroke["points"];
  EXPECT_EQ(pts.size(), want.size());
  double worst = 0;
  for (std::size_t i = 0; i < std::min(pts.size(), want.size()); ++i)
    worst = std::max(worst, dist(QPointF(pts[i][0].get<double>(), pts[i][1].get<double>()), want[i]));
  return worst;
}

/// Fraction of the polyline's canvas pixels (1 px steps) that `changed` marks.
double pathCovered(const cv::Mat& changed, const std::vector<QPointF>& path) {
  int on = 0, n = 0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const double len = dist(path[i - 1], path[i]);
    for (double t = 0; t < len; t += 1.0, ++n) {
      const QPointF p = path[i - 1] + (path[i] - path[i - 1]) * (t / len);
      const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
      if (x >= 0 && y >= 0 && x < changed.cols && y < changed.rows && changed.at<uchar>(y, x)) ++on;
    }
  }
  return n ? double(on) / n : 0;
}

double farthestChanged(const cv::Mat& changed, const std::vector<QPointF>& path) {
  const cv::Mat d = test::distanceToPath(changed.size(), rounded(path));
  double far = 0;
  cv::minMaxLoc(d, nullptr, &far, nullptr, nullptr, changed);
  return far;
}

void wheel(Zoomed& z, QPointF vp, int angle, Qt::KeyboardModifiers mods) {
  const QPointF at = z.local(vp);
  QWheelEvent e(at, z.view->mapToGlobal(at), QPoint(), QPoint(0, angle), Qt::NoButton, mods, Qt::NoScrollPhase, false);
  QApplication::sendEvent(z.view, &e);
  Zoomed::settle();
}

cv::Mat grabBgr(QWidget* w, const QRect& r) {
  QImage img = w->grab(r).toImage().convertToFormat(QImage::Format_BGR888);
  return cv::Mat(img.height(), img.width(), CV_8UC3, img.bits(), static_cast<std::size_t>(img.bytesPerLine())).clone();
}

}  // namespace

TEST(AppZoom, MouseStrokeAt200PercentPaintsAndRecordsTheCanvasPathUnderThePointer) {
  Zoomed z(cv::Size(480, 320), QSize(640, 480));
  z.win.setBrushWidth(20);
  z.zoomTo(2.0);
  ASSERT_EQ(z.view->zoom(), 2.0);
  EXPECT_EQ(z.view->size(), QSize(960, 640));
  EXPECT_EQ(z.zoomText(), "200%");
  const QSize vp = z.viewport();
  ASSERT_GE(vp.width(), 540);
  ASSERT_GE(vp.height(), 160);
  z.scrollTo({200, 150});
  ASSERT_EQ(z.scroll(), QPoint(200, 150));
  EXPECT_EQ(z.view->pos(), QPoint(-200, -150)) << "the view origin is minus the scroll offset";

  std::vector<QPointF> vp_path, want, naive;
  for (const QPoint& p : segment({40, 40}, {500, 120})) {
    vp_path.emplace_back(p);
    want.push_back(QPointF((p.x() + 200 + 0.5) / 2 - 0.5, (p.y() + 150 + 0.5) / 2 - 0.5));
    naive.emplace_back(p);  // what a view that ignored zoom and scroll would paint
  }
  for (std::size_t i = 0; i < want.size(); ++i) ASSERT_LT(dist(want[i], z.expected(vp_path[i])), 1e-9);
  ASSERT_GT(dist(want.front(), naive.front()), 40) << "the test tells the mappings apart";

  const cv::Mat before = z.bgr();
  std::vector<QPoint> local;
  for (const QPointF& p : vp_path) local.push_back(z.local(p).toPoint());
  test::mouseDrag(z.view, local);
  ASSERT_TRUE(z.win.lastOutcome().ok) << z.win.lastMessage().toStdString();

  const double err = recordedError(z.win.session().script()["strokes"][0], want);
  std::cout << "[zoom] 200%: recorded mouse points vs mapped canvas points, max " << err << " canvas px\n";
  EXPECT_LE(err, 0.006) << "saved to 0.01 canvas px";

  const cv::Mat changed = test::changedMask(before, z.bgr());
  EXPECT_GT(cv::countNonZero(changed), 240 * 8) << "a ~240 canvas px stroke 20 px wide";
  EXPECT_LT(farthestChanged(changed, want), 22.0) << "paint only near the mapped path";
  EXPECT_GT(pathCovered(changed, want), 0.9) << "and along all of it";
  EXPECT_LT(pathCovered(changed, naive), 0.2);

  // What is on screen is drawn with the same transform: view pixel u shows canvas pixel
  // floor((u + 0.5) / 2), nearest neighbour (crisp). The pointer leaves first: the brush
  // outline drawn about it is not canvas.
  QEvent leave(QEvent::Leave);
  QApplication::sendEvent(z.view, &leave);
  EXPECT_TRUE(z.view->brushOutline().isEmpty());
  const QRect visible(-z.view->pos(), vp);
  const QImage shown = z.view->grab(visible).toImage().convertToFormat(QImage::Format_RGB32);
  const QImage& canvas = z.view->image();
  int wrong = 0;
  for (int y = 0; y < shown.height(); ++y)
    for (int x = 0; x < shown.width(); ++x) {
      const int cx = static_cast<int>(std::floor((visible.x() + x + 0.5) / 2)),
                cy = static_cast<int>(std::floor((visible.y() + y + 0.5) / 2));
      if ((shown.pixel(x, y) & 0xffffff) != (canvas.pixel(cx, cy) & 0xffffff)) ++wrong;
    }
  EXPECT_EQ(wrong, 0) << "of " << shown.width() * shown.height() << " view pixels";
  EXPECT_LE(test::maxAbsDiff(test::displayedBgr(z.win), z.bgr()), 1);
  test::saveShot(&z.win, "zoom-200-mouse-stroke");
}

TEST(AppZoom, MouseStrokeAt40PercentPaintsAndRecordsTheCanvasPathUnderThePointer) {
  Zoomed z(cv::Size(480, 320), QSize(640, 480));
  z.win.setBrushWidth(20);
  z.zoomTo(0.4);
  ASSERT_DOUBLE_EQ(z.view->zoom(), 0.4);
  EXPECT_EQ(z.view->size(), QSize(192, 128));
  EXPECT_EQ(z.zoomText(), "40%");
  const QPoint o = z.view->pos();
  EXPECT_NEAR(o.x(), (z.viewport().width() - 192) / 2.0, 1.0) << "smaller than the viewport: centred";
  EXPECT_NEAR(o.y(), (z.viewport().height() - 128) / 2.0, 1.0);

  std::vector<QPointF> vp_path, want, local_f;
  for (const QPoint& p : segment(o + QPoint(10, 20), o + QPoint(180, 100))) {
    vp_path.emplace_back(p);
    want.push_back(QPointF((p.x() - o.x() + 0.5) / 0.4 - 0.5, (p.y() - o.y() + 0.5) / 0.4 - 0.5));
    local_f.push_back(z.local(p));
  }
  for (std::size_t i = 0; i < want.size(); ++i) ASSERT_LT(dist(want[i], z.expected(vp_path[i])), 1e-9);

  const cv::Mat before = z.bgr();
  const cv::Mat shown_before = grabBgr(z.view, z.view->rect());
  test::mouseDrag(z.view, rounded(local_f));
  ASSERT_TRUE(z.win.lastOutcome().ok) << z.win.lastMessage().toStdString();
  const double err = recordedError(z.win.session().script()["strokes"][0], want);
  std::cout << "[zoom] 40%: recorded mouse points vs mapped canvas points, max " << err << " canvas px\n";
  EXPECT_LE(err, 0.006);

  const cv::Mat changed = test::changedMask(before, z.bgr());
  EXPECT_GT(cv::countNonZero(changed), 420 * 8);
  EXPECT_LT(farthestChanged(changed, want), 22.0);
  EXPECT_GT(pathCovered(changed, want), 0.9);

  // On screen: the stroke where the pointer went, and the picture smooth (box-filtered) at 40%.
  const cv::Mat shown = grabBgr(z.view, z.view->rect());
  const cv::Mat shown_changed = test::changedMask(shown_before, shown);
  EXPECT_GT(cv::countNonZero(shown_changed), 170 * 4);
  EXPECT_LT(farthestChanged(shown_changed, local_f), 22.0 * 0.4 + 2);
  cv::Mat area;
  cv::resize(z.bgr(), area, cv::Size(192, 128), 0, 0, cv::INTER_AREA);
  cv::Mat d;
  cv::absdiff(shown, area, d);
  const double mean_diff = cv::mean(cv::mean(d))[0];
  std::cout << "[zoom] 40% view vs INTER_AREA-resized canvas: mean |diff| " << mean_diff << " levels\n";
  EXPECT_LT(mean_diff, 4.0);
  test::saveShot(&z.win, "zoom-40-mouse-stroke");
}

TEST(AppZoom, TabletStrokeAt200PercentRecordsSubPixelCanvasPositionsAndPressure) {
  Zoomed z(cv::Size(480, 320), QSize(640, 480));
  z.win.setBrushWidth(24);
  z.zoomTo(2.0);
  z.scrollTo({100, 80});
  ASSERT_EQ(z.view->pos(), QPoint(-100, -80));

  const auto stroke = [&](double y0, double p0, double p1, std::vector<QPointF>& want, std::vector<double>& pressure) {
    std::vector<QPointF> local;
    for (int i = 0; i < 60; ++i) {
      const QPointF vp(30.25 + 7.5 * i, y0 + 0.35 * i);
      want.push_back(QPointF((vp.x() + 100 + 0.5) / 2 - 0.5, (vp.y() + 80 + 0.5) / 2 - 0.5));
      local.push_back(z.local(vp));
      pressure.push_back(p0 + (p1 - p0) * i / 59.0);
    }
    test::tabletDrag(z.view, local, pressure);
    ASSERT_TRUE(z.win.lastOutcome().ok) << z.win.lastMessage().toStdString();
  };
  std::vector<QPointF> heavy_at, light_at;
  std::vector<double> heavy_p, light_p;
  stroke(40.6, 0.6, 1.0, heavy_at, heavy_p);   // canvas y ~ 60..70
  stroke(180.3, 0.1, 0.1, light_at, light_p);  // canvas y ~ 130..140

  const nlohmann::json s = z.win.session().script();
  ASSERT_EQ(s["strokes"].size(), 2u);
  const double err = std::max(recordedError(s["strokes"][0], heavy_at), recordedError(s["strokes"][1], light_at));
  std::cout << "[zoom] 200% tablet (sub-pixel positions): recorded vs mapped, max " << err << " canvas px\n";
  EXPECT_LE(err, 0.0075) << "saved to 0.01 canvas px: 0.005 each way at most";
  for (std::size_t i = 0; i < heavy_p.size(); ++i) {
    ASSERT_EQ(s["strokes"][0]["points"][i].size(), 3u);
    EXPECT_NEAR(s["strokes"][0]["points"][i][2].get<double>(), heavy_p[i], 5e-4) << i;
  }
  EXPECT_NEAR(s["strokes"][1]["points"][5][2].get<double>(), 0.1, 5e-4);

  // Pressure still sets the width in canvas px: 0.28 of the heavy stroke's at 0.1.
  const cv::Mat cov = z.win.session().canvas().coverage();
  const int heavy_px = cv::countNonZero(cov(cv::Rect(0, 0, 480, 100)));
  const int light_px = cv::countNonZero(cov(cv::Rect(0, 100, 480, 220)));
  EXPECT_GT(light_px, 0);
  EXPECT_LT(light_px, heavy_px / 2);
  test::saveShot(&z.win, "zoom-200-tablet-strokes");
}

TEST(AppZoom, ZoomingAboutTheCursorKeepsTheCanvasPointUnderIt) {
  Zoomed z(cv::Size(1200, 900), QSize(760, 560));
  const QSize vp = z.viewport();
  ASSERT_GT(vp.width(), 600);
  ASSERT_GT(vp.height(), 300);
  z.scrollTo({200, 150});
  const QPointF cursor(300, 200);
  const QPointF c0 = z.expected(cursor);
  ASSERT_LT(dist(c0, QPointF(500, 350)), 1e-9);

  // Ctrl+wheel notches in up to 800%, then out while the canvas still overflows the viewport
  // (below that it is centred and cannot keep the point). Every step is measured against the
  // point under the cursor before the first: no drift from rounding to whole scroll steps.
  double worst = 0;
  int steps = 0;
  const auto check = [&](double zoom_before) {
    const double zoom = z.view->zoom();
    EXPECT_NE(zoom, zoom_before);
    const double e = dist(z.expected(cursor), c0);
    worst = std::max(worst, e);
    EXPECT_LT(e, 1.0) << "at " << zoom;
    EXPECT_LE(e, 0.5 * std::sqrt(2.0) / zoom + 1e-9) << "half a view px each way at " << zoom;
    ++steps;
  };
  for (int i = 0; i < 10; ++i) {
    const double before = z.view->zoom();
    wheel(z, cursor, 120, Qt::ControlModifier);
    check(before);
  }
  EXPECT_EQ(z.view->zoom(), CanvasView::kMaxZoom);
  EXPECT_EQ(z.zoomText(), "800%");
  while (z.view->zoom() / CanvasView::kWheelStep > 0.66) {
    const double before = z.view->zoom();
    wheel(z, cursor, -120, Qt::ControlModifier);
    check(before);
  }
  std::cout << "[zoom] " << steps << " Ctrl+wheel steps (100% -> 800% -> " << z.view->zoom() * 100
            << "%): canvas point under the cursor moved at most " << worst << " canvas px\n";

  // A trackpad pinch (zoom by 1 + value) about another point.
  const QPointF cursor2(520, 260);
  const QPointF c2 = z.expected(cursor2);
  const double before = z.view->zoom();
  {
    const QPointF at = z.local(cursor2);
    QNativeGestureEvent pinch(Qt::ZoomNativeGesture, QPointingDevice::primaryPointingDevice(), 2, at, at,
                              z.view->mapToGlobal(at), 0.5, QPointF());
    QApplication::sendEvent(z.view, &pinch);
    z.settle();
  }
  EXPECT_NEAR(z.view->zoom(), before * 1.5, 1e-9);
  EXPECT_LT(dist(z.expected(cursor2), c2), 1.0);

  // The plain wheel scrolls and does not zoom.
  const double zoom = z.view->zoom();
  const QPoint scroll = z.scroll();
  wheel(z, cursor2, -120, Qt::NoModifier);
  EXPECT_EQ(z.view->zoom(), zoom);
  EXPECT_GT(z.scroll().y(), scroll.y());
}

TEST(AppZoom, ShortcutsStepTheZoomAndCtrl0RestoresOneToOne) {
  Zoomed z(cv::Size(480, 320), QSize(640, 480));
  z.win.activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(&z.win));
  z.view->setFocus();
  EXPECT_EQ(z.zoomText(), "100%");
  QTest::keyClick(z.view, Qt::Key_Equal, Qt::ControlModifier);
  EXPECT_DOUBLE_EQ(z.view->zoom(), 1.25);
  QTest::keyClick(z.view, Qt::Key_Plus, Qt::ControlModifier);
  EXPECT_DOUBLE_EQ(z.view->zoom(), 1.5);
  QTest::keyClick(z.view, Qt::Key_Plus, Qt::ControlModifier);
  EXPECT_DOUBLE_EQ(z.view->zoom(), 2.0);
  EXPECT_EQ(z.zoomText(), "200%");
  QTest::keyClick(z.view, Qt::Key_Minus, Qt::ControlModifier);
  EXPECT_DOUBLE_EQ(z.view->zoom(), 1.5);
  for (int i = 0; i < 20; ++i) QTest::keyClick(z.view, Qt::Key_Minus, Qt::ControlModifier);
  EXPECT_DOUBLE_EQ(z.view->zoom(), CanvasView::kMinZoom);
  EXPECT_EQ(z.zoomText(), "10%");
  wheel(z, QPointF(100, 100), 3 * 120, Qt::ControlModifier);  // off the ladder: 19.5%
  EXPECT_EQ(z.zoomText(), "19.5%");

  QTest::keyClick(z.view, Qt::Key_0, Qt::ControlModifier);
  EXPECT_EQ(z.view->zoom(), 1.0);
  EXPECT_EQ(z.view->size(), QSize(480, 320));
  EXPECT_EQ(z.zoomText(), "100%");
  // At 1:1 a view position is the canvas position, exactly.
  const auto path = segment({60, 100}, {400, 160});
  test::mouseDrag(z.view, path);
  ASSERT_TRUE(z.win.lastOutcome().ok) << z.win.lastMessage().toStdString();
  std::vector<QPointF> want(path.begin(), path.end());
  EXPECT_EQ(recordedError(z.win.session().script()["strokes"][0], want), 0.0);
  EXPECT_LE(test::maxAbsDiff(test::displayedBgr(z.win), z.bgr()), 1);
}

TEST(AppZoom, FitShowsTheWholeCanvasInsideTheViewport) {
  Zoomed z(cv::Size(2000, 1200), QSize(700, 500));
  z.win.activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(&z.win));
  z.view->setFocus();
  ASSERT_GT(z.area->horizontalScrollBar()->maximum(), 0) << "1:1 it overflows";
  QTest::keyClick(z.view, Qt::Key_9, Qt::ControlModifier);
  z.settle();
  const double zoom = z.view->zoom();
  EXPECT_LT(zoom, 1.0);
  const QRect vp = z.area->viewport()->rect();
  EXPECT_TRUE(vp.contains(z.view->geometry())) << "view " << z.view->geometry().width() << "x"
                                               << z.view->geometry().height() << " in " << vp.width() << "x"
                                               << vp.height();
  EXPECT_EQ(z.area->horizontalScrollBar()->maximum(), 0);
  EXPECT_EQ(z.area->verticalScrollBar()->maximum(), 0);
  EXPECT_TRUE(z.view->width() == vp.width() || z.view->height() == vp.height()) << "as large as fits";
  // The canvas' outer corners, through the view's transform, are inside the viewport.
  const QPointF tl = z.view->toView({-0.5, -0.5}) + QPointF(0.5, 0.5) + QPointF(z.view->pos());
  const QPointF br = z.view->toView({1999.5, 1199.5}) + QPointF(0.5, 0.5) + QPointF(z.view->pos());
  EXPECT_GE(tl.x(), -1e-9);
  EXPECT_GE(tl.y(), -1e-9);
  EXPECT_LE(br.x(), vp.width() + 1e-9);
  EXPECT_LE(br.y(), vp.height() + 1e-9);
  test::saveShot(&z.win, "zoom-fit");

  // A small canvas fits by zooming in (up to 800%).
  ASSERT_TRUE(z.win.newCanvas(cv::Size(120, 60), {}));
  z.view->fitToWindow();
  z.settle();
  EXPECT_GT(z.view->zoom(), 1.0);
  EXPECT_LE(z.view->zoom(), CanvasView::kMaxZoom);
  EXPECT_TRUE(z.area->viewport()->rect().contains(z.view->geometry()));
  QTest::keyClick(z.view, Qt::Key_0, Qt::ControlModifier);
  EXPECT_EQ(z.view->size(), QSize(120, 60));
}

TEST(AppZoom, SpaceDragAndMiddleDragPanWithoutPainting) {
  Zoomed z(cv::Size(1200, 900), QSize(760, 560));
  z.scrollTo({200, 150});
  z.view->setFocus();
  const cv::Mat before = z.bgr();
  // A hand moving over the screen: each event is at a fixed viewport position, whatever the
  // view has scrolled to meanwhile.
  const auto drag = [&](Qt::MouseButton button, QPoint from, QPoint to) {
    QTest::mousePress(z.view, button, Qt::NoModifier, z.local(from).toPoint());
    for (int i = 1; i <= 5; ++i) QTest::mouseMove(z.view, z.local(from + (to - from) * i / 5).toPoint());
    QTest::mouseRelease(z.view, button, Qt::NoModifier, z.local(to).toPoint());
  };
  QTest::keyPress(z.view, Qt::Key_Space);
  drag(Qt::LeftButton, {400, 300}, {300, 220});
  QTest::keyRelease(z.view, Qt::Key_Space);
  EXPECT_EQ(z.scroll(), QPoint(300, 230)) << "the canvas follows the hand";
  drag(Qt::MiddleButton, {300, 200}, {350, 260});
  EXPECT_EQ(z.scroll(), QPoint(250, 170));
  EXPECT_FALSE(z.view->panning());
  EXPECT_EQ(z.win.session().strokeCount(), 0u);
  EXPECT_EQ(test::maxAbsDiff(before, z.bgr()), 0);
  // Space is up again: a left drag paints.
  test::mouseDrag(z.view, rounded({z.local({100, 100}), z.local({300, 140})}));
  EXPECT_TRUE(z.win.lastOutcome().ok) << z.win.lastMessage().toStdString();
  EXPECT_EQ(z.win.session().strokeCount(), 1u);
}

TEST(AppZoom, ThePreviewScalesWithTheZoom) {
  // Mid-stroke, the preview band across a column is the brush width in canvas px, times the zoom.
  const auto band = [](double zoom) {
    Zoomed z(cv::Size(480, 320), QSize(640, 480));
    z.win.setBrushWidth(20);
    z.zoomTo(zoom);
    z.scrollTo({0, 0});
    const QRect r(QPoint(0, 0), z.viewport().boundedTo(z.view->size()));
    const cv::Mat bare = grabBgr(z.view, r);
    const QPoint a = z.view->toView({20, 60}).toPoint(), b = z.view->toView({220, 60}).toPoint();
    QTest::mousePress(z.view, Qt::LeftButton, Qt::NoModifier, a);
    for (const QPoint& p : segment(a, b)) QTest::mouseMove(z.view, p);
    EXPECT_TRUE(z.view->drawing());
    const cv::Mat shown = grabBgr(z.view, r);
    QTest::mouseRelease(z.view, Qt::LeftButton, Qt::NoModifier, b);
    const cv::Mat changed = test::changedMask(bare, shown);
    const int column = (a.x() + b.x()) / 2;
    return cv::countNonZero(changed.col(column));
  };
  const int one = band(1.0), two = band(2.0);
  std::cout << "[zoom] preview band, brush 20 px: " << one << " view px at 100%, " << two << " at 200%\n";
  EXPECT_NEAR(one, 20, 3);
  EXPECT_NEAR(two, 40, 4);
}
