#include "app_test_support.hpp"

#include <cmath>
#include <filesystem>

#include <QAbstractButton>
#include <QApplication>
#include <QFileDialog>
#include <QTimer>
#include <QImage>
#include <QPixmap>
#include <QPointingDevice>
#include <QTabletEvent>
#include <QTest>
#include <QWidget>

#include <opencv2/imgproc.hpp>

#include "realbrush/app/canvas_view.hpp"
#include "realbrush/app/main_window.hpp"

namespace realbrush::test {

void mouseDrag(QWidget* w, const std::vector<QPoint>& points) {
  QTest::mousePress(w, Qt::LeftButton, Qt::NoModifier, points.front());
  for (std::size_t i = 1; i < points.size(); ++i) QTest::mouseMove(w, points[i]);
  QTest::mouseRelease(w, Qt::LeftButton, Qt::NoModifier, points.back());
}

void tabletDrag(QWidget* w, const std::vector<QPoint>& points, const std::vector<double>& pressure) {
  tabletDrag(w, std::vector<QPointF>(points.begin(), points.end()), pressure);
}

void tabletDrag(QWidget* w, const std::vector<QPointF>& points, const std::vector<double>& pressure) {
  tabletDrag(w, points, pressure, std::vector<QPointF>(points.size()));
}

void tabletDrag(QWidget* w, const std::vector<QPointF>& points, const std::vector<double>& pressure,
                const std::vector<QPointF>& tilt) {
  // A pen that reports pressure, as a Wacom tablet's stylus does.
  static const QPointingDevice pen(QStringLiteral("test pen"), 4242, QInputDevice::DeviceType::Stylus,
                                   QPointingDevice::PointerType::Pen,
                                   QInputDevice::Capability::Position | QInputDevice::Capability::Pressure, 1, 2);
  const auto send = [&](QEvent::Type type, std::size_t i, Qt::MouseButton button, Qt::MouseButtons buttons) {
    const QPointF pos = points[i];
    QTabletEvent ev(type, &pen, pos, w->mapToGlobal(pos), pressure[i], static_cast<float>(tilt[i].x()),
                    static_cast<float>(tilt[i].y()), 0.f, 0.0, 0.f, Qt::NoModifier, button, buttons);
    QApplication::sendEvent(w, &ev);
  };
  send(QEvent::TabletPress, 0, Qt::LeftButton, Qt::LeftButton);
  for (std::size_t i = 1; i < points.size(); ++i) send(QEvent::TabletMove, i, Qt::NoButton, Qt::LeftButton);
  send(QEvent::TabletRelease, points.size() - 1, Qt::LeftButton, Qt::NoButton);
}

std::vector<QPoint> segment(QPoint a, QPoint b, int step) {
  std::vector<QPoint> out;
  const double len = std::hypot(b.x() - a.x(), b.y() - a.y());
  const int n = std::max(1, static_cast<int>(len / step));
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n;
    out.emplace_back(static_cast<int>(std::lround(a.x() + t * (b.x() - a.x()))),
                     static_cast<int>(std::lround(a.y() + t * (b.y() - a.y()))));
  }
  return out;
}

cv::Mat changedMask(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  cv::Mat ch[3];
  cv::split(d, ch);
  return (ch[0] > 0) | (ch[1] > 0) | (ch[2] > 0);
}

int maxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  double mx = 0;
  cv::minMaxLoc(d.reshape(1), nullptr, &mx);
  return static_cast<int>(mx);
}

cv::Mat distanceToPath(cv::Size size, const std::vector<QPoint>& points) {
  cv::Mat path(size, CV_8UC1, cv::Scalar(255));
  for (std::size_t i = 1; i < points.size(); ++i)
    cv::line(path, {points[i - 1].x(), points[i - 1].y()}, {points[i].x(), points[i].y()}, cv::Scalar(0), 1);
  cv::Mat dist;
  cv::distanceTransform(path, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return dist;
}

namespace {
std::shared_ptr<bool> whenModal(const std::function<bool(QWidget*)>& act, int timeout_ms) {
  auto done = std::make_shared<bool>(false);
  auto* timer = new QTimer(qApp);
  timer->setObjectName("rb-answer-dialog");  // the test main drops those left at a test's end
  auto waited = std::make_shared<int>(0);
  QObject::connect(timer, &QTimer::timeout, timer, [timer, done, waited, act, timeout_ms] {
    *waited += 20;
    QWidget* w = QApplication::activeModalWidget();
    if (w && act(w)) {
      *done = true;
      timer->deleteLater();
      timer->stop();
    } else if (*waited > timeout_ms) {
      timer->deleteLater();
      timer->stop();
    }
  });
  timer->start(20);
  return done;
}
}  // namespace

std::shared_ptr<bool> answerDialog(const QString& name, QMessageBox::StandardButton button, int timeout_ms) {
  return whenModal(
      [name, button](QWidget* w) {
        auto* box = qobject_cast<QMessageBox*>(w);
        if (!box || box->objectName() != name || !box->button(button)) return false;
        box->button(button)->click();
        return true;
      },
      timeout_ms);
}

std::shared_ptr<bool> answerDialog(const QString& name, const QString& button_name, int timeout_ms) {
  return whenModal(
      [name, button_name](QWidget* w) {
        if (w->objectName() != name) return false;
        auto* b = w->findChild<QAbstractButton*>(button_name);
        if (!b) return false;
        b->click();
        return true;
      },
      timeout_ms);
}

std::shared_ptr<bool> cancelFileDialog(int timeout_ms) {
  return whenModal(
      [](QWidget* w) {
        auto* d = qobject_cast<QFileDialog*>(w);
        if (!d) return false;
        d->reject();
        return true;
      },
      timeout_ms);
}

std::string shotsDir() {
  const std::string dir = REALBRUSH_APP_SHOTS_DIR;
  std::filesystem::create_directories(dir);
  return dir;
}

std::string saveShot(QWidget* w, const std::string& name) {
  const std::string path = shotsDir() + "/" + name + ".png";
  w->grab().save(QString::fromStdString(path));
  return path;
}

cv::Mat displayedBgr(app::MainWindow& win) {
  QImage img = win.canvasView()->image().convertToFormat(QImage::Format_BGR888);
  cv::Mat view(img.height(), img.width(), CV_8UC3, img.bits(), static_cast<std::size_t>(img.bytesPerLine()));
  return view.clone();
}

}  // namespace realbrush::test
