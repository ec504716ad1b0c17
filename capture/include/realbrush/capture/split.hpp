// Multi-stroke sheets: one photo of many strokes becomes one exemplar per stroke.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "realbrush/capture/import.hpp"
#include "realbrush/capture/sheet.hpp"
#include "realbrush/db/library.hpp"

namespace realbrush::capture {

struct SplitParams {
  int version = 2;
  enum class Mode { Components, Grid } mode = Mode::Components;
  /// Ink is darker than this fraction of the paper's level (paper = the image's 90th
  /// percentile of lightness; light-on-dark photos are inverted first).
  double ink_fraction = 0.7;
  /// Pixel sizes below are for a photo whose short side is `reference_side_px`; they scale
  /// with the photo's short side (a 100-dpi scan gets half of them, a 400-dpi scan 1.6 times).
  int reference_side_px = 2000;
  /// Marks thinner than this (grid lines, printed numbers, handwriting) are not stroke bodies, px.
  int thin_px = 9;
  /// A stroke's body (what stays after removing thin marks) is at least this big, px^2.
  int min_area_px = 400;
  /// Pieces of one stroke closer than this are one stroke (dry brush breaks up), px.
  int merge_px = 15;
  /// Pieces closer than this fraction of the wider piece's stroke width are also one stroke:
  /// dry-brush gaps grow with the stroke, separate strokes lie further apart.
  double gap_width_fraction = 0.5;
  /// Loose marks (specks, split bristle ends) join a stroke within this fraction of its width.
  double speck_width_fraction = 0.35;
  /// A taken stroke is at least this fraction of the median stroke's ink (smaller: a speck or a number).
  double min_relative_area = 0.06;
  int padding_px = 12;
  /// Look for printed grid lines (thin lines across a good part of the sheet) and keep each
  /// stroke to its cell.
  bool find_grid = true;
  Polarity polarity = Polarity::Auto;
  /// Grid mode: a cell holds a stroke when this fraction of it is ink.
  double min_cell_coverage = 0.01;
};

/// Printed grid found on a sheet.
struct SheetGrid {
  cv::Rect box;                 ///< the grid's outer lines
  std::vector<cv::Rect> cells;  ///< bounding box of each cell, reading order
  cv::Mat cell_labels;          ///< CV_32S, image size: 1 + cell index, 0 on lines and outside
  cv::Mat lines;                ///< CV_8UC1, image size: the grid's line pixels
  cv::Mat lattice;              ///< CV_8UC1, image size: the fitted lines (lengthened a little at their ends)
  int horizontal = 0, vertical = 0;  ///< line segments found
};

struct FoundStroke {
  cv::Rect region;  ///< image px
  cv::Mat mask;     ///< CV_8UC1 0/255, region size: the stroke (gaps of dry brush spanned), nothing else
  int cell = -1;    ///< grid cell index, -1 without a grid
  int pieces = 1;   ///< separate ink pieces joined into this stroke
  int ink_px = 0;   ///< ink pixels in the mask
  bool at_edge = false;  ///< touches the photo's edge (extraction refuses such a stroke as cut)
};

struct LeftOut {
  cv::Rect box;  ///< image px
  std::string reason;
};

struct SheetAnalysis {
  std::vector<FoundStroke> strokes;  ///< reading order (by cell when there is a grid)
  std::vector<LeftOut> left_out;     ///< what looked like ink but was not taken, and why
  std::optional<SheetGrid> grid;
  Polarity polarity = Polarity::DarkOnLight;  ///< as used
  bool alpha_mask = false;                    ///< the alpha channel gave the ink
  double scale = 1;                           ///< pixel sizes were multiplied by this
  int specks = 0;                             ///< tiny marks left out (counted, not listed)
};

/// Finds the strokes of a sheet: ink (alpha when `alpha` is given and not all opaque), the grid
/// and its cells when there is one, stroke bodies, and the pieces that belong to each (dry-brush
/// fragments, detached specks); leaves out grid lines, numbers and handwriting, scale bars,
/// marker squares, the sheet edge and whatever lies outside the grid, and pixels set in
/// `ignore` (CV_8UC1, image size, optional).
SheetAnalysis analyseSheet(const cv::Mat& image, const SplitParams& p = {}, const cv::Mat& ignore = cv::Mat(),
                           const cv::Mat& alpha = cv::Mat());

/// Stroke regions in image pixels, in reading order: analyseSheet's strokes' regions.
std::vector<cv::Rect> findStrokeRegions(const cv::Mat& image, const SplitParams& p = {},
                                        const cv::Mat& ignore = cv::Mat());

/// Grid mode on a rectified sheet image: one region per printed cell that holds ink.
std::vector<cv::Rect> findStrokeCells(const cv::Mat& rectified, const SheetLayout& layout,
                                      double px_per_mm, const SplitParams& p = {});

/// A picture of what was taken (each mask's outline and its name, green) and what was left out
/// (box and reason, red; the grid's lines blue), scaled to fit `max_side`.
cv::Mat drawSplitOverview(const cv::Mat& image, const SheetAnalysis& a, const std::vector<std::string>& names,
                          int max_side = 1800);

struct SplitResult {
  std::vector<std::int64_t> exemplar_ids;
  std::vector<std::string> names;
  std::vector<cv::Rect> regions;  ///< capture pixels
  SheetAnalysis analysis;         ///< components mode: masks, grid, what was left out
};

/// Splits a stored capture: its calibrated image (flat field and white applied when it has a
/// calibration; grid mode needs the calibration's homography) is searched for strokes, and each
/// becomes an Exemplar of `role` with annotation.region set and, in components mode,
/// annotation.mask (the stroke's own mask, so a neighbour in the region's box is not in it);
/// spine left empty for the annotator. The capture's polarity (recorded at import) is used
/// unless `p.polarity` says otherwise; a PNG/TIFF alpha channel that is not all opaque is the
/// ink. Names are "<prefix>-<NN>"; all exemplars are added in one transaction.
SplitResult splitCapture(db::Library& lib, std::int64_t capture_id, db::Role role, const std::string& prefix,
                         const SplitParams& p = {}, const SheetLayout& layout = {});

/// The alpha channel of a PNG or TIFF (CV_8UC1), empty when it has none or it is all opaque.
cv::Mat decodeAlpha(const std::vector<std::uint8_t>& bytes);

}  // namespace realbrush::capture
