// Helpers for driving rb-paint-app's widgets in tests: mouse and tablet drags through the
// real event path, pixel comparisons, and where screenshots go.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <QMessageBox>

#include <QPoint>
#include <QPointF>
#include <QString>

#include <opencv2/core/mat.hpp>

class QWidget;

namespace realbrush::app {
class MainWindow;
}

namespace realbrush::test {

/// Press at points[0], move through the rest, release at the last (QTest mouse events).
void mouseDrag(QWidget* w, const std::vector<QPoint>& points);
/// The same with synthetic QTabletEvents from a pen device, pressure one per point.
void tabletDrag(QWidget* w, const std::vector<QPoint>& points, const std::vector<double>& pressure);
/// The same at sub-pixel positions (a tablet reports fractions of a pixel).
void tabletDrag(QWidget* w, const std::vector<QPointF>& points, const std::vector<double>& pressure);
/// The same with the pen tilted (xTilt, yTilt degrees per point).
void tabletDrag(QWidget* w, const std::vector<QPointF>& points, const std::vector<double>& pressure,
                const std::vector<QPointF>& tilt);
/// Points every `step` px on the segment a -> b (both ends included).
std::vector<QPoint> segment(QPoint a, QPoint b, int step = 6);

/// Pixels whose BGR differs anywhere between a and b (CV_8UC3, same size): CV_8UC1 0/255.
cv::Mat changedMask(const cv::Mat& a, const cv::Mat& b);
/// Largest absolute channel difference.
int maxAbsDiff(const cv::Mat& a, const cv::Mat& b);
/// Distance of every pixel to the polyline through `points`, px (CV_32FC1).
cv::Mat distanceToPath(cv::Size size, const std::vector<QPoint>& points);

/// Waits (in the event loop, up to timeout_ms) for a modal dialog with this object name and
/// clicks its standard button `button`; the flag turns true once it has. For the dialogs a
/// slot opens with exec() (the call that opens it blocks until the click).
std::shared_ptr<bool> answerDialog(const QString& object_name, QMessageBox::StandardButton button, int timeout_ms = 5000);
/// The same, clicking the dialog's push button named `button_name`.
std::shared_ptr<bool> answerDialog(const QString& object_name, const QString& button_name, int timeout_ms = 5000);
/// Cancels the next modal file dialog; the flag turns true once it has.
std::shared_ptr<bool> cancelFileDialog(int timeout_ms = 5000);

/// build-tree folder for screenshots (created).
std::string shotsDir();
/// Grabs `w` into shotsDir()/name.png; returns the path.
std::string saveShot(QWidget* w, const std::string& name);
/// The window's canvas as displayed (the view's image) as BGR.
cv::Mat displayedBgr(app::MainWindow& win);

}  // namespace realbrush::test
