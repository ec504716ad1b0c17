// Helpers for driving rb-annotate-studio's widgets in tests: mouse drags through the real
// event path, waiting for the workers, answering message boxes, a synthetic library.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <QMessageBox>
#include <QPoint>

#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/geometry.hpp"

class QWidget;

namespace realbrush::studio {
class StudioWindow;
}

namespace realbrush::test {

/// Press at points[0], move through the rest, release at the last (QTest mouse events).
void mouseDrag(QWidget* w, const std::vector<QPoint>& points, Qt::MouseButton button = Qt::LeftButton);
/// Capture-px points as widget points under the view's current zoom (rounded to whole px).
std::vector<QPoint> toWidget(const studio::StudioWindow& win, const runtime::Polyline& capture_px);
/// Waits (processing events) until the window has no photo loading / extraction running.
bool waitIdle(studio::StudioWindow& win, int timeout_ms = 60000);
/// Answers the next "unsaved changes" box with `button` once it shows; returns a flag set
/// when it was answered. Replaces any earlier answerer still waiting.
std::shared_ptr<bool> answerUnsavedBox(QMessageBox::StandardButton button);
/// Stops the waiting answerer, if any (tests' TearDown).
void stopAnswering();

/// A fresh path for a library file in the build tree (removed if it exists).
std::filesystem::path tempLibraryPath(const std::string& name);
/// Copies `src` to tempLibraryPath(name): tests never write the fixture itself.
std::filesystem::path copyLibrary(const std::filesystem::path& src, const std::string& name);

/// A library with one medium "synthetic" and one photo (a dark stroke along a curve on a
/// lit paper sheet, 400x220), and two shape exemplars "stroke-1", "stroke-2" over the
/// same region without spines. true_spine: the stroke's centre line in capture px.
struct SyntheticLibrary {
  std::filesystem::path file;
  std::int64_t first = 0, second = 0;
  runtime::Polyline true_spine;
};
SyntheticLibrary makeSyntheticLibrary(const std::string& name);
/// Adds a smudge pair "pair-1" on the same photo with a "before" photo (the photo moved by
/// before_shift px) to the library; returns its id.
std::int64_t addPairWithBefore(const SyntheticLibrary& s, cv::Point before_shift);
/// Adds a smudge pair "smudge-1" on its own before/after photos (test::smudgePair, 600x480,
/// opaque pigment: a finger dragged down x 300 through a blue stroke at rows 120..200 leaves
/// a trail below it) with its spines, region and identity alignment; returns its id.
std::int64_t addSmudgePair(const SyntheticLibrary& s);

/// Largest distance from p to the polyline (a single point: to it), px.
double distanceTo(cv::Point2f p, const runtime::Polyline& line);
/// The mask a brush of `radius` painted along `line` (capture px) over `start` (covering
/// capture rect `area`) should give: `value` within radius - tol of the line, `start`
/// beyond radius + tol; `band` gets 255 where the pixel is in between (not checked).
cv::Mat expectedBrush(const cv::Mat& start, const cv::Rect& area, const runtime::Polyline& line, double radius,
                      uchar value, double tol, cv::Mat& band);
/// Capture px of widget points under the view's zoom (what a drag through them reached).
runtime::Polyline toCapture(const studio::StudioWindow& win, const std::vector<QPoint>& widget_px);

/// Largest distance from each point of a to the polyline b, px.
double maxDistanceTo(const runtime::Polyline& a, const runtime::Polyline& b);

std::string shotsDir();
/// Grabs `w` into shotsDir()/name.png; returns the path.
std::string saveShot(QWidget* w, const std::string& name);

}  // namespace realbrush::test
