// Multi-stroke sheets: one photo of many strokes becomes one exemplar per stroke.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "realbrush/capture/sheet.hpp"
#include "realbrush/db/library.hpp"

namespace realbrush::capture {

struct SplitParams {
  int version = 1;
  enum class Mode { Components, Grid } mode = Mode::Components;
  /// Ink is darker than this fraction of the paper's level (paper = the image's 90th
  /// percentile of lightness).
  double ink_fraction = 0.7;
  /// Marks thinner than this (grid lines, printed numbers) are removed, px.
  int thin_px = 9;
  /// Blobs smaller than this after removing thin marks are specks, px^2.
  int min_area_px = 400;
  /// Pieces of one stroke closer than this are merged (dry brush breaks up), px.
  int merge_px = 15;
  /// Pieces closer than this fraction of the wider piece's stroke width are also merged: grain
  /// and dry-brush gaps grow with the stroke, separate strokes lie several widths apart.
  double gap_width_fraction = 0.5;
  int padding_px = 12;
  /// Grid mode: a cell holds a stroke when this fraction of it is ink.
  double min_cell_coverage = 0.01;
};

/// Stroke regions in image pixels, in reading order (top to bottom, then left to right):
/// connected ink blobs, ignoring thin lines, printed numbers, specks, ArUco markers, the
/// background around the sheet (a border-touching blob over half the frame) and pixels set
/// in `ignore` (CV_8UC1, image size, optional).
std::vector<cv::Rect> findStrokeRegions(const cv::Mat& image, const SplitParams& p = {},
                                        const cv::Mat& ignore = cv::Mat());

/// Grid mode on a rectified sheet image: one region per printed cell that holds ink.
std::vector<cv::Rect> findStrokeCells(const cv::Mat& rectified, const SheetLayout& layout,
                                      double px_per_mm, const SplitParams& p = {});

struct SplitResult {
  std::vector<std::int64_t> exemplar_ids;
  std::vector<cv::Rect> regions;  ///< capture pixels
};

/// Splits a stored capture: its calibrated image (flat field and white applied when it has a
/// calibration; grid mode needs the calibration's homography) is searched for strokes, and each
/// becomes an Exemplar of `role` with annotation.region set, spine left empty for the
/// annotator. Names are "<prefix>-<NN>"; all exemplars are added in one transaction.
SplitResult splitCapture(db::Library& lib, std::int64_t capture_id, db::Role role, const std::string& prefix,
                         const SplitParams& p = {}, const SheetLayout& layout = {});

}  // namespace realbrush::capture
