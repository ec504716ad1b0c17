// Calibration: white reference (paper or grey card), flat field (a photo of the blank sheet)
// and sheet rectification. Free functions over images; a Calibration is stored once in the
// library and referenced by its captures; the calibrated image is derived on demand, the
// original bytes never change.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

#include "realbrush/capture/sheet.hpp"
#include "realbrush/db/library.hpp"

namespace realbrush::capture {

/// Version 1 of the calibration parameters (stored in Calibration::params_json).
struct CalibrationParams {
  int version = 1;
  double white_target = 0.92;  ///< the white reference maps to this fraction of full scale
  int flat_degree = 4;         ///< polynomial degree of the lighting model, 1..6
  int flat_stored_side = 256;  ///< stored flat-field map's longer side, px
  double px_per_mm = 8.0;      ///< scale of the rectified sheet
};

/// Per-channel gains (R, G, B) mapping the reference patch to white_target.
/// roi empty: the central half of the image. Input BGR 8/16-bit or float [0,1].
std::array<double, 3> whiteGains(const cv::Mat& white_photo, const cv::Rect& roi = {},
                                 double white_target = 0.92);

/// Lighting model of a blank sheet photo: a smooth per-channel surface (polynomial, fitted
/// robustly to the paper only, so the table around the sheet, printed marks and specks do not
/// bend it). Returns the gain map (CV_32FC3, about 1 on the paper, at most 1.99, longer side
/// flat_stored_side): multiply a photo by it to even out light.
cv::Mat flatFieldGain(const cv::Mat& blank_photo, const CalibrationParams& p = {});

/// Photo times the gain map (resized smoothly to the photo), same depth as the input.
cv::Mat applyFlatField(const cv::Mat& photo, const cv::Mat& gain);
/// Photo times per-channel gains (R, G, B), same depth.
cv::Mat applyWhite(const cv::Mat& photo, const std::array<double, 3>& gains_rgb);

struct CalibrationInputs {
  std::string name;
  cv::Mat white;        ///< paper or grey card; optional
  cv::Rect white_roi;   ///< where the card is; empty = centre
  cv::Mat flat;         ///< blank sheet; optional
  cv::Mat markers;      ///< sheet with markers (or a sheet on a dark background); optional
  SheetLayout layout;
  CalibrationParams params;
};

/// Computes a calibration record (not yet stored). Throws std::runtime_error when the
/// markers photo shows neither markers nor a sheet outline.
db::Calibration computeCalibration(const CalibrationInputs& in);

struct ApplyOptions {
  bool flat = true, white = true, rectify = true;
};
/// The calibrated image from a photo and a calibration record.
cv::Mat applyCalibration(const cv::Mat& photo, const db::Calibration& c, const ApplyOptions& o = {});

/// Derived on demand: the capture's original bytes decoded and its calibration applied
/// (the photo unchanged when it has none).
cv::Mat calibratedCapture(const db::Library& lib, std::int64_t capture_id, const ApplyOptions& o = {});

}  // namespace realbrush::capture
