// The painting app for the kill test (app_crash_test.cpp): a MainWindow on the synthetic
// media with autosave into ROOT every INTERVAL_MS, painting a stroke every ~40 ms through
// real mouse drags, until it is killed. It logs to LOG, one line per event with the wall
// clock in ms: "ready T", "stroke N T" (N painted strokes so far), "begin N T" / "done N T"
// around each autosave write.
// Usage: app_crash_child ROOT LOG INTERVAL_MS
#include <cstdio>
#include <cstdlib>

#include <QApplication>
#include <QDateTime>
#include <QTest>
#include <QTimer>

#include "app_test_support.hpp"
#include "realbrush/app/canvas_view.hpp"
#include "realbrush/app/main_window.hpp"
#include "synthetic_library.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: app_crash_child ROOT LOG INTERVAL_MS\n");
    return 2;
  }
  if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  QApplication::setOrganizationName("RealBrush");
  QApplication::setApplicationName("rb-paint-app-crash-child");
  std::FILE* log = std::fopen(argv[2], "w");
  if (!log) return 1;
  const auto say = [log](const char* what, long long n) {
    std::fprintf(log, "%s %lld %lld\n", what, n, static_cast<long long>(QDateTime::currentMSecsSinceEpoch()));
    std::fflush(log);  // in the kernel before the next step: a SIGKILL loses nothing logged
  };
  realbrush::app::MainWindow win(cv::Size(400, 300));
  win.setLibrary(realbrush::app::describeLibrary(realbrush::test::syntheticLibrary(), "synthetic (in memory)"));
  win.show();
  if (!win.enableAutosave(QString::fromLocal8Bit(argv[1]), std::atoi(argv[3]))) return 1;
  QObject::connect(&win, &realbrush::app::MainWindow::autosaveStarting, [&](int n) { say("begin", n); });
  QObject::connect(&win, &realbrush::app::MainWindow::autosaved, [&](int n) { say("done", n); });
  say("ready", 0);
  int k = 0;
  QTimer timer;
  QObject::connect(&timer, &QTimer::timeout, [&] {
    const int y = 20 + (k * 23) % 260, x = 20 + (k * 37) % 120;
    realbrush::test::mouseDrag(win.canvasView(), realbrush::test::segment({x, y}, {x + 200, y + 15 - (k % 3) * 10}));
    ++k;
    if (win.lastOutcome().ok) say("stroke", static_cast<long long>(win.session().paintedStrokeCount()));
  });
  timer.start(40);
  return app.exec();
}
