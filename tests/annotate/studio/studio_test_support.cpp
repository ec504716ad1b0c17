#include "studio_test_support.hpp"

#include <cmath>
#include <memory>

#include <QAbstractButton>
#include <QApplication>
#include <QPixmap>
#include <QPointer>
#include <QTest>
#include <QTimer>
#include <QWidget>

#include <opencv2/imgproc.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/studio/studio_window.hpp"
#include "synthetic_smudge.hpp"

namespace fs = std::filesystem;

namespace realbrush::test {

void mouseDrag(QWidget* w, const std::vector<QPoint>& points, Qt::MouseButton button) {
  QTest::mousePress(w, button, Qt::NoModifier, points.front());
  for (std::size_t i = 1; i < points.size(); ++i) {
    // QTest::mouseMove sends no buttons; a drag needs them held in the event.
    QMouseEvent ev(QEvent::MouseMove, QPointF(points[i]), w->mapToGlobal(QPointF(points[i])), Qt::NoButton, button,
                   Qt::NoModifier);
    QApplication::sendEvent(w, &ev);
  }
  QTest::mouseRelease(w, button, Qt::NoModifier, points.back());
}

std::vector<QPoint> toWidget(const studio::StudioWindow& win, const runtime::Polyline& capture_px) {
  std::vector<QPoint> out;
  for (const auto& p : capture_px) out.push_back(win.markView()->toWidget(p).toPoint());
  return out;
}

bool waitIdle(studio::StudioWindow& win, int timeout_ms) {
  return QTest::qWaitFor([&] { return !win.loading() && !win.extracting(); }, timeout_ms);
}

namespace {
QPointer<QTimer> g_answerer;  // at most one answerer looks for a box at a time
}

void stopAnswering() {
  if (g_answerer) {
    g_answerer->stop();
    g_answerer->deleteLater();
  }
  g_answerer = nullptr;
}

std::shared_ptr<bool> answerUnsavedBox(QMessageBox::StandardButton button) {
  // An earlier answerer whose box never came (the test expected none) must not answer this one.
  stopAnswering();
  auto answered = std::make_shared<bool>(false);
  auto* timer = new QTimer;
  g_answerer = timer;
  timer->setInterval(20);
  QObject::connect(timer, &QTimer::timeout, [timer, answered, button] {
    for (QWidget* w : QApplication::topLevelWidgets()) {
      auto* box = qobject_cast<QMessageBox*>(w);
      if (box && box->isVisible() && box->objectName() == QLatin1String("unsavedChanges")) {
        *answered = true;
        timer->stop();
        timer->deleteLater();
        box->button(button)->click();
        return;
      }
    }
  });
  timer->start();
  return answered;
}

fs::path tempLibraryPath(const std::string& name) {
  const fs::path dir = REALBRUSH_STUDIO_TMP_DIR;
  fs::create_directories(dir);
  const fs::path f = dir / (name + ".rblib");
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(f.string() + suffix);
  return f;
}

fs::path copyLibrary(const fs::path& src, const std::string& name) {
  const fs::path f = tempLibraryPath(name);
  fs::copy_file(src, f);
  return f;
}

namespace {
std::int64_t addPngCapture(db::Library& lib, std::int64_t medium, const cv::Mat& img, const std::string& name) {
  db::Capture c;
  c.medium_id = medium;
  c.bytes = db::encodePng(img);
  c.format = "png";
  c.width = img.cols;
  c.height = img.rows;
  c.source = "fake";
  c.original_name = name;
  return lib.addCapture(c);
}
}  // namespace

SyntheticLibrary makeSyntheticLibrary(const std::string& name) {
  SyntheticLibrary s;
  s.file = tempLibraryPath(name);
  const cv::Size size(400, 220);
  cv::Mat img(size, CV_8UC3, cv::Scalar(225, 235, 240));
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<cv::Vec3b>(y, x) *= 0.85 + 0.15 * x / img.cols;  // uneven light
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  for (int i = 0; i <= 100; ++i) {
    const float t = i / 100.0f;
    s.true_spine.emplace_back(90 + 240 * t, 125 - 50 * std::sin(3.14159f * t));
  }
  for (const auto& p : s.true_spine) cv::circle(mask, cv::Point(cvRound(p.x), cvRound(p.y)), 14, cv::Scalar(255), cv::FILLED);
  img.setTo(cv::Scalar(120, 60, 30), mask);

  db::Library lib = db::Library::create(s.file);
  db::Medium m;
  m.name = "synthetic";
  m.description = "a test stroke";
  const std::int64_t mid = lib.addMedium(m);
  const std::int64_t cid = addPngCapture(lib, mid, img, "synthetic.png");
  for (const char* n : {"stroke-1", "stroke-2"}) {
    db::Exemplar e;
    e.medium_id = mid;
    e.capture_id = cid;
    e.role = db::Role::Shape;
    e.name = n;
    e.annotation.region = cv::Rect(20, 20, 360, 180);
    (n[7] == '1' ? s.first : s.second) = lib.addExemplar(e);
  }
  return s;
}

std::int64_t addPairWithBefore(const SyntheticLibrary& s, cv::Point before_shift) {
  db::Library lib = db::Library::open(s.file);
  const db::Exemplar first = lib.exemplar(s.first);
  const db::Capture cap = lib.capture(first.capture_id);
  const cv::Mat after = lib.decodeCapture(first.capture_id);
  cv::Mat before;
  const cv::Mat T = (cv::Mat_<double>(2, 3) << 1, 0, before_shift.x, 0, 1, before_shift.y);
  cv::warpAffine(after, before, T, after.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  const std::int64_t bid = addPngCapture(lib, cap.medium_id, before, "synthetic-before.png");
  db::Exemplar e;
  e.medium_id = cap.medium_id;
  e.capture_id = first.capture_id;
  e.role = db::Role::Smudge;
  e.name = "pair-1";
  e.annotation.region = first.annotation.region;
  e.annotation.spine = {{100, 120}, {300, 110}};
  e.annotation.background_spine = {{200, 40}, {200, 190}};
  e.annotation.before_capture_id = bid;
  return lib.addExemplar(e);
}

std::int64_t addSmudgePair(const SyntheticLibrary& s) {
  db::Library lib = db::Library::open(s.file);
  const db::Exemplar first = lib.exemplar(s.first);
  cv::Mat before, truth;
  db::Annotation a;
  const cv::Mat after = smudgePair(false, &before, &truth, a);
  const std::int64_t medium = first.medium_id;
  db::Exemplar e;
  e.medium_id = medium;
  e.capture_id = addPngCapture(lib, medium, after, "smudge-after.png");
  e.role = db::Role::Smudge;
  e.name = "smudge-1";
  e.annotation = a;
  e.annotation.before_capture_id = addPngCapture(lib, medium, before, "smudge-before.png");
  return lib.addExemplar(e);
}

double distanceTo(cv::Point2f p, const runtime::Polyline& b) { return maxDistanceTo({p}, b); }

cv::Mat expectedBrush(const cv::Mat& start, const cv::Rect& area, const runtime::Polyline& line, double radius,
                      uchar value, double tol, cv::Mat& band) {
  cv::Mat want = start.clone();
  band = cv::Mat::zeros(start.size(), CV_8UC1);
  for (int y = 0; y < want.rows; ++y)
    for (int x = 0; x < want.cols; ++x) {
      const double d = distanceTo(cv::Point2f(area.x + x + 0.5f, area.y + y + 0.5f), line);
      if (d <= radius - tol) want.at<uchar>(y, x) = value;
      else if (d <= radius + tol) band.at<uchar>(y, x) = 255;
    }
  return want;
}

runtime::Polyline toCapture(const studio::StudioWindow& win, const std::vector<QPoint>& widget_px) {
  runtime::Polyline out;
  for (const auto& p : widget_px) out.push_back(win.markView()->toCapture(QPointF(p)));
  return out;
}

double maxDistanceTo(const runtime::Polyline& a, const runtime::Polyline& b) {
  double worst = 0;
  for (const auto& p : a) {
    double best = 1e18;
    for (std::size_t i = 0; i + 1 < b.size() || (b.size() == 1 && i == 0); ++i) {
      const cv::Point2f u = b[i], v = b.size() == 1 ? b[i] : b[i + 1];
      const cv::Point2f d = v - u;
      const float len2 = d.dot(d);
      const float t = len2 > 0 ? std::clamp((p - u).dot(d) / len2, 0.0f, 1.0f) : 0.0f;
      const cv::Point2f q = u + t * d;
      best = std::min(best, double(std::hypot(p.x - q.x, p.y - q.y)));
    }
    worst = std::max(worst, best);
  }
  return worst;
}

std::string shotsDir() {
  const std::string dir = REALBRUSH_STUDIO_SHOTS_DIR;
  fs::create_directories(dir);
  return dir;
}

std::string saveShot(QWidget* w, const std::string& name) {
  const std::string path = shotsDir() + "/" + name + ".png";
  w->grab().save(QString::fromStdString(path));
  return path;
}

}  // namespace realbrush::test
