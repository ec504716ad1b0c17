// Writing a painting out: PNG at 8 or 16 bits, and OpenRaster (.ora, the layered format
// MyPaint, Krita and GIMP read: a zip of PNG layers with stack.xml). Every write goes to a
// temporary sibling renamed over the target, so a failed write leaves an old file as it was.
// Its own library (realbrush_export: libzip, imgcodecs), so the runtime stays lean.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace realbrush::runtime {

/// A write that failed; the message names the file and the cause.
class ExportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One layer of an OpenRaster file: straight-alpha CV_8UC4 BGRA, the canvas size.
struct OraLayer {
  std::string name;
  cv::Mat bgra;
  float opacity = 1.0f;
  bool visible = true;
};

/// Writes `file` as OpenRaster 0.0.5: "mimetype" first and stored, stack.xml (layers top
/// first, src-over), data/layer<i>.png per layer, mergedimage.png (`merged`: CV_8UC3 or
/// CV_8UC4, the canvas size) and Thumbnails/thumbnail.png (at most 256 px a side).
/// `layers` are bottom first. Throws ExportError naming the file.
void writeOpenRaster(const std::filesystem::path& file, const std::vector<OraLayer>& layers, const cv::Mat& merged);

/// Writes a PNG (CV_8U or CV_16U, 1, 3 or 4 channels) atomically. Throws ExportError.
void writePng(const std::filesystem::path& file, const cv::Mat& image);

/// A temporary sibling of `target` keeping its extension.
std::filesystem::path temporarySibling(const std::filesystem::path& target);

}  // namespace realbrush::runtime
