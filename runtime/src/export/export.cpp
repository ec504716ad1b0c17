#include "realbrush/runtime/export.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <system_error>

#include <unistd.h>
#include <zip.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fs = std::filesystem;

namespace realbrush::runtime {

namespace {

std::string xmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&apos;"; break;
      default: o += c;
    }
  }
  return o;
}

std::vector<uchar> encodePng(const cv::Mat& image, const std::string& what, const fs::path& file) {
  std::vector<uchar> buf;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, buf);
  } catch (const cv::Exception& e) {
    throw ExportError(file.string() + ": cannot encode " + what + " as PNG (" + e.what() + ")");
  }
  if (!ok) throw ExportError(file.string() + ": cannot encode " + what + " as PNG");
  return buf;
}

// Renames tmp over file, or removes tmp and throws naming file.
void commit(const fs::path& tmp, const fs::path& file) {
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw ExportError(file.string() + ": cannot replace (" + ec.message() + ")");
  }
}

struct ZipDiscard {
  void operator()(zip_t* z) const {
    if (z) zip_discard(z);
  }
};

}  // namespace

fs::path temporarySibling(const fs::path& target) {
  return target.parent_path() /
         ("." + target.stem().string() + ".tmp-" + std::to_string(::getpid()) + target.extension().string());
}

void writePng(const fs::path& file, const cv::Mat& image) {
  const std::string ext = file.extension().string();
  if (ext != ".png" && ext != ".PNG") throw ExportError(file.string() + ": not a .png file name");
  if (image.empty() || (image.depth() != CV_8U && image.depth() != CV_16U))
    throw ExportError(file.string() + ": a PNG holds 8- or 16-bit pixels");
  const std::vector<uchar> buf = encodePng(image, "the picture", file);
  const fs::path tmp = temporarySibling(file);
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw ExportError(file.string() + ": cannot write (is the folder there and writable?)");
  const bool ok = std::fwrite(buf.data(), 1, buf.size(), f) == buf.size();
  if (std::fclose(f) != 0 || !ok) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw ExportError(file.string() + ": cannot write (disk full?)");
  }
  commit(tmp, file);
}

void writeOpenRaster(const fs::path& file, const std::vector<OraLayer>& layers, const cv::Mat& merged) {
  if (layers.empty()) throw ExportError(file.string() + ": an OpenRaster file needs at least one layer");
  const cv::Size size = merged.size();
  if (merged.empty() || merged.depth() != CV_8U || (merged.channels() != 3 && merged.channels() != 4))
    throw ExportError(file.string() + ": the merged image must be 8-bit BGR or BGRA");
  for (const OraLayer& l : layers)
    if (l.bgra.type() != CV_8UC4 || l.bgra.size() != size)
      throw ExportError(file.string() + ": layer \"" + l.name + "\" is not 8-bit BGRA of the canvas size");

  // Every member encoded first: the buffers must live until zip_close.
  std::vector<std::pair<std::string, std::vector<uchar>>> members;
  const std::string mimetype = "image/openraster";
  members.emplace_back("mimetype", std::vector<uchar>(mimetype.begin(), mimetype.end()));
  std::string stack = "<?xml version='1.0' encoding='UTF-8'?>\n<image version=\"0.0.5\" w=\"" +
                      std::to_string(size.width) + "\" h=\"" + std::to_string(size.height) + "\">\n <stack>\n";
  for (std::size_t k = layers.size(); k-- > 0;) {  // stack.xml lists the top layer first
    const OraLayer& l = layers[k];
    char op[32];
    std::snprintf(op, sizeof op, "%.4f", static_cast<double>(std::clamp(l.opacity, 0.f, 1.f)));
    stack += "  <layer name=\"" + xmlEscape(l.name) + "\" src=\"data/layer" + std::to_string(k) +
             ".png\" x=\"0\" y=\"0\" opacity=\"" + op + "\" visibility=\"" + (l.visible ? "visible" : "hidden") +
             "\" composite-op=\"svg:src-over\"/>\n";
  }
  stack += " </stack>\n</image>\n";
  members.emplace_back("stack.xml", std::vector<uchar>(stack.begin(), stack.end()));
  for (std::size_t k = 0; k < layers.size(); ++k)
    members.emplace_back("data/layer" + std::to_string(k) + ".png",
                         encodePng(layers[k].bgra, "layer \"" + layers[k].name + "\"", file));
  members.emplace_back("mergedimage.png", encodePng(merged, "the merged image", file));
  const double s = std::min(1.0, 256.0 / std::max(size.width, size.height));
  cv::Mat thumb;
  cv::resize(merged, thumb, cv::Size(std::max(1, int(std::lround(size.width * s))),
                                     std::max(1, int(std::lround(size.height * s)))), 0, 0, cv::INTER_AREA);
  members.emplace_back("Thumbnails/thumbnail.png", encodePng(thumb, "the thumbnail", file));

  const fs::path tmp = temporarySibling(file);
  int err = 0;
  std::unique_ptr<zip_t, ZipDiscard> z(zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err));
  if (!z) {
    zip_error_t ze;
    zip_error_init_with_code(&ze, err);
    const std::string why = zip_error_strerror(&ze);
    zip_error_fini(&ze);
    throw ExportError(file.string() + ": cannot write (" + why + ")");
  }
  auto zipFail = [&](const std::string& what) {
    const std::string why = zip_strerror(z.get());
    z.reset();  // zip_discard: nothing is written
    std::error_code ec;
    fs::remove(tmp, ec);
    throw ExportError(file.string() + ": " + what + " (" + why + ")");
  };
  for (const auto& [name, data] : members) {
    zip_source_t* src = zip_source_buffer(z.get(), data.data(), data.size(), 0);
    if (!src) zipFail("cannot add " + name);
    const zip_int64_t idx = zip_file_add(z.get(), name.c_str(), src, ZIP_FL_ENC_UTF_8);
    if (idx < 0) {
      zip_source_free(src);
      zipFail("cannot add " + name);
    }
    // The spec: "mimetype" first and uncompressed, so a reader can sniff it at offset 38.
    // PNGs are compressed already; deflate would only cost time.
    if (zip_set_file_compression(z.get(), static_cast<zip_uint64_t>(idx),
                                 name == "stack.xml" ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0) < 0)
      zipFail("cannot set the compression of " + name);
  }
  if (zip_close(z.get()) < 0) zipFail("cannot write");
  z.release();  // closed: zip_close freed it
  commit(tmp, file);
}

}  // namespace realbrush::runtime
