// Nothing lost to a kill: app_crash_child paints and autosaves (every 250 ms here; the app's
// own interval is 10 s, at most 30 s) and is SIGKILLed at a random moment, 20 times. Each
// time the autosave left must be complete and the last one written (the one of the last
// "done" logged, or the next one when the kill came between its commit and the log line),
// its script must paint exactly its canvas PNG, and no stroke finished an interval (plus
// the time of a write) before the kill may be missing. Then a window offers the last
// crashed session and recovers it.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

#include <QDateTime>
#include <QProcess>
#include <QTest>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "app_test_support.hpp"
#include "realbrush/app/autosave.hpp"
#include "realbrush/app/main_window.hpp"
#include "synthetic_library.hpp"

namespace fs = std::filesystem;
using namespace realbrush;

namespace {

struct Event {
  std::string what;
  long long n = 0, t = 0;
};

std::vector<Event> readLog(const fs::path& file) {
  std::vector<Event> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    Event e;
    if (s >> e.what >> e.n >> e.t) out.push_back(e);  // a torn last line is dropped
  }
  return out;
}

}  // namespace

TEST(AppCrash, SigkillAtRandomMomentsLeavesTheLastAutosave) {
  constexpr int kRuns = 20;
  constexpr int kIntervalMs = 250;
  const fs::path work = fs::temp_directory_path() / "rb-paint-app-crash";
  fs::remove_all(work);
  fs::create_directories(work);
  std::random_device rd;
  const unsigned seed = qEnvironmentVariableIsSet("RB_CRASH_SEED") ? qEnvironmentVariableIntValue("RB_CRASH_SEED") : rd();
  std::cout << "[crash] seed " << seed << " (RB_CRASH_SEED reproduces the kill moments)\n";
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> delay(50, 1500);
  int with_autosave = 0, mid_write = 0;
  long long worst_loss_ms = 0;
  fs::path last_root;
  for (int run = 0; run < kRuns; ++run) {
    const fs::path root = work / ("run" + std::to_string(run));
    const fs::path log = work / ("run" + std::to_string(run) + ".log");
    QProcess child;
    child.setProcessChannelMode(QProcess::ForwardedErrorChannel);
    child.start(QStringLiteral(APP_CRASH_CHILD),
                {QString::fromStdString(root.string()), QString::fromStdString(log.string()), QString::number(kIntervalMs)});
    ASSERT_TRUE(child.waitForStarted(10000));
    // Wait for "ready", then kill after a random delay.
    for (int i = 0; i < 500 && (readLog(log).empty()); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_FALSE(readLog(log).empty()) << "run " << run << ": the child never got ready";
    const int ms = delay(rng);
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    const long long kill_t = QDateTime::currentMSecsSinceEpoch();
    child.kill();  // SIGKILL
    ASSERT_TRUE(child.waitForFinished(10000));
    ASSERT_EQ(child.exitStatus(), QProcess::CrashExit);

    const std::vector<Event> ev = readLog(log);
    long long last_done = -1, pending = -1, done_t = 0;
    std::vector<Event> strokes;
    for (const Event& e : ev) {
      if (e.what == "begin") pending = e.n;
      if (e.what == "done") {
        last_done = e.n;
        done_t = e.t;
        pending = -1;
      }
      if (e.what == "stroke") strokes.push_back(e);
    }
    const auto crashed = app::Autosave::findCrashed(QString::fromStdString(root.string()));
    if (last_done < 0 && pending < 0) {
      EXPECT_TRUE(crashed.empty()) << "run " << run << ": killed before any autosave";
      continue;
    }
    if (last_done < 0) {  // killed during the first write: there may be none yet
      ASSERT_LE(crashed.size(), 1u);
      if (crashed.empty()) continue;
    }
    ASSERT_EQ(crashed.size(), 1u) << "run " << run;
    const app::CrashedSession& c = crashed.front();
    ++with_autosave;
    if (pending >= 0) ++mid_write;
    EXPECT_TRUE(c.strokes == last_done || c.strokes == pending)
        << "run " << run << ": recovered " << c.strokes << " strokes; last autosave done " << last_done
        << ", one being written " << pending;
    // No stroke that finished an interval and a write's time before the kill is lost.
    long long lost_ms = 0;
    for (const Event& s : strokes)
      if (s.n > c.strokes) lost_ms = std::max(lost_ms, kill_t - s.t);
    worst_loss_ms = std::max(worst_loss_ms, lost_ms);
    EXPECT_LE(lost_ms, kIntervalMs + 2750) << "run " << run << ": lost a stroke painted " << lost_ms << " ms before the kill";
    (void)done_t;
    // The script paints exactly the canvas saved beside it.
    auto session = app::PaintSession::fromScript(c.script.toStdString(), test::syntheticLibrary());
    EXPECT_EQ(static_cast<int>(session->paintedStrokeCount()), c.strokes);
    const cv::Mat png = cv::imread(c.png.toStdString(), cv::IMREAD_COLOR);
    ASSERT_FALSE(png.empty()) << c.png.toStdString();
    EXPECT_EQ(test::maxAbsDiff(png, session->canvas().toBgr()), 0) << "run " << run;
    last_root = root;
  }
  std::cout << "[crash] " << kRuns << " kills: " << with_autosave << " left an autosave, " << mid_write
            << " came during a write; the most painting time lost: " << worst_loss_ms << " ms\n";
  EXPECT_GE(with_autosave, kRuns / 2) << "most kills come after the first autosave";
  ASSERT_FALSE(last_root.empty());

  // The next start offers the crashed session and recovers it to the autosaved canvas.
  const QString root = QString::fromStdString(last_root.string());
  const auto crashed = app::Autosave::findCrashed(root);
  ASSERT_EQ(crashed.size(), 1u);
  const cv::Mat png = cv::imread(crashed.front().png.toStdString(), cv::IMREAD_COLOR);
  app::MainWindow win(cv::Size(200, 100));
  win.setLibrary(app::describeLibrary(test::syntheticLibrary(), "synthetic (in memory)"));
  win.show();
  auto asked = test::answerDialog("recoverBox", QStringLiteral("recover"));
  ASSERT_TRUE(win.offerRecovery(root));
  EXPECT_TRUE(*asked);
  EXPECT_EQ(static_cast<int>(win.session().paintedStrokeCount()), crashed.front().strokes);
  EXPECT_EQ(test::maxAbsDiff(png, win.session().canvas().toBgr()), 0);
  EXPECT_TRUE(win.session().modified()) << "recovered work is not saved in any file yet";
  EXPECT_FALSE(fs::exists(crashed.front().dir.toStdString())) << "the dead window's folder goes once recovered";
  test::saveShot(&win, "recovered-after-kill");
  auto discard = test::answerDialog("unsavedBox", QMessageBox::Discard);
  win.close();
}
