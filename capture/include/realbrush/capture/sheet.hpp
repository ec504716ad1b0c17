// The printed capture sheet: four ArUco markers at the corners and a numbered grid of cells
// for strokes. Rendering, detection in a photo, and the homography to the rectified sheet.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace realbrush::capture {

/// Geometry of the sheet in millimetres (version 1: A4 portrait, DICT_4X4_50 ids 0..3
/// clockwise from top-left).
struct SheetLayout {
  int version = 1;
  double width_mm = 210, height_mm = 297;
  double marker_mm = 20;     ///< side of each marker, black border included
  double margin_mm = 10;     ///< paper edge to marker
  int marker_ids[4] = {0, 1, 2, 3};  ///< top-left, top-right, bottom-right, bottom-left
  int grid_cols = 3, grid_rows = 4;
  double grid_gap_mm = 6;    ///< markers' band to the grid
  double line_mm = 0.3;      ///< grid line width
  double number_mm = 4;      ///< height of the printed cell numbers

  /// Top-left corner of marker i on the sheet, mm.
  cv::Point2d markerOrigin(int i) const;
  /// The grid's outer rectangle, mm.
  cv::Rect2d gridRect() const;
  /// Cell k (0-based, row-major; printed as k+1), mm.
  cv::Rect2d cell(int k) const;
  int cells() const { return grid_cols * grid_rows; }
};

/// The sheet as an image, white paper, at px_per_mm (BGR 8-bit).
cv::Mat renderMarkerSheet(const SheetLayout& layout, double px_per_mm);

/// Writes the sheet as PNG (OpenCV) or PDF (a one-page PDF wrapping the image, 300 dpi),
/// chosen by the extension; temp file + rename.
void writeMarkerSheet(const SheetLayout& layout, const std::string& path);

struct SheetDetection {
  std::vector<int> marker_ids;            ///< layout marker indices found (0..3)
  cv::Matx33d homography;                 ///< photo px -> rectified sheet px
  cv::Size rectified_size;                ///< the sheet at px_per_mm
  double px_per_mm = 0;                   ///< of the rectified sheet
  double photo_px_per_mm = 0;             ///< measured from marker size in the photo
  double reprojection_rms_px = 0;         ///< of the marker corners, rectified px
};

/// Finds at least three of the four markers and fits the homography from their corners.
/// nullopt when fewer are visible.
std::optional<SheetDetection> detectMarkerSheet(const cv::Mat& photo, const SheetLayout& layout,
                                                double px_per_mm = 8.0);

/// Without markers: the sheet as the largest bright quadrilateral on a darker background;
/// corners ordered top-left, top-right, bottom-right, bottom-left.
std::optional<std::array<cv::Point2f, 4>> findSheetCorners(const cv::Mat& photo);
/// Homography from four sheet corners (ordered as above) to the rectified sheet.
SheetDetection sheetFromCorners(const std::array<cv::Point2f, 4>& corners, const SheetLayout& layout,
                                double px_per_mm = 8.0);

/// Warps a photo onto the rectified sheet.
cv::Mat rectify(const cv::Mat& photo, const cv::Matx33d& homography, cv::Size rectified_size);

}  // namespace realbrush::capture
