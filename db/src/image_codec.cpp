// Image blobs: lossless PNG out; PNG/JPEG/TIFF in, with the header's dimensions checked
// against BlobLimits before anything is decoded (a hostile header cannot make us allocate).
#include <algorithm>
#include <cstring>

#include <opencv2/imgcodecs.hpp>

#include "image_codec.hpp"
#include "realbrush/db/library.hpp"

namespace realbrush::db {

std::vector<std::uint8_t> encodePng(const cv::Mat& image) {
  if (image.empty()) throw Error("encodePng: empty image");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    throw Error("encodePng: image depth must be 8 or 16 bit unsigned (got depth " +
                std::to_string(image.depth()) + ")");
  int ch = image.channels();
  if (ch != 1 && ch != 3 && ch != 4)
    throw Error("encodePng: image must have 1, 3 or 4 channels (got " + std::to_string(ch) + ")");
  std::vector<std::uint8_t> out;
  // Level 3: most of level 9's size at a fraction of its time for photo-like content.
  std::vector<int> params{cv::IMWRITE_PNG_COMPRESSION, 3};
  if (!cv::imencode(".png", image, out, params)) throw Error("encodePng: PNG encoder failed");
  return out;
}

namespace {

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}
std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }

std::optional<ImageHeader> peekPng(const std::vector<std::uint8_t>& b) {
  // Signature (8) + IHDR length (4) + "IHDR" (4) + width (4) + height (4).
  if (b.size() < 24 || std::memcmp(b.data() + 12, "IHDR", 4) != 0) return std::nullopt;
  std::uint32_t w = be32(b.data() + 16), h = be32(b.data() + 20);
  if (w > 0x7fffffffu || h > 0x7fffffffu) return ImageHeader{0x7fffffff, 0x7fffffff, "png"};
  return ImageHeader{static_cast<int>(w), static_cast<int>(h), "png"};
}

std::optional<ImageHeader> peekJpeg(const std::vector<std::uint8_t>& b) {
  std::size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return std::nullopt;
    std::uint8_t marker = b[i + 1];
    if (marker == 0xFF) { ++i; continue; }  // fill byte
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) { i += 2; continue; }
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // no frame header before scan
    std::uint16_t len = be16(b.data() + i + 2);
    if (len < 2) return std::nullopt;
    bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (i + 9 > b.size()) return std::nullopt;
      int h = be16(b.data() + i + 5), w = be16(b.data() + i + 7);
      return ImageHeader{w, h, "jpeg"};
    }
    i += 2 + len;
  }
  return std::nullopt;
}

std::optional<ImageHeader> peekTiff(const std::vector<std::uint8_t>& b) {
  if (b.size() < 8) return std::nullopt;
  bool le = b[0] == 'I';
  auto u16 = [&](std::size_t o) -> std::uint32_t {
    return le ? (b[o] | (b[o + 1] << 8)) : ((b[o] << 8) | b[o + 1]);
  };
  auto u32 = [&](std::size_t o) -> std::uint32_t {
    return le ? (std::uint32_t{b[o]} | (std::uint32_t{b[o + 1]} << 8) | (std::uint32_t{b[o + 2]} << 16) |
                 (std::uint32_t{b[o + 3]} << 24))
              : be32(b.data() + o);
  };
  if (u16(2) != 42) return std::nullopt;  // BigTIFF (43) and others: not checked, so refused
  std::uint64_t ifd = u32(4);
  if (ifd + 2 > b.size()) return std::nullopt;
  std::uint32_t n = u16(ifd);
  std::int64_t w = -1, h = -1;
  for (std::uint32_t k = 0; k < n; ++k) {
    std::uint64_t e = ifd + 2 + 12ull * k;
    if (e + 12 > b.size()) return std::nullopt;
    std::uint32_t tag = u16(e), type = u16(e + 2);
    std::uint32_t value = type == 3 ? u16(e + 8) : type == 4 ? u32(e + 8) : 0xffffffffu;
    if (tag == 256) w = value;
    if (tag == 257) h = value;
  }
  if (w < 0 || h < 0) return std::nullopt;
  auto clamp = [](std::int64_t v) { return static_cast<int>(std::min<std::int64_t>(v, 0x7fffffff)); };
  return ImageHeader{clamp(w), clamp(h), "tiff"};
}

/// libjpeg decodes a truncated file with grey filler and only a warning, so look for the
/// EOI marker ourselves. Entropy-coded data stuffs 0xFF as FF 00, so FF D9 near the end
/// means the scan finished; cameras may append trailers after it, hence the window.
bool hasJpegEnd(const std::vector<std::uint8_t>& b) {
  std::size_t from = b.size() > (64u << 10) ? b.size() - (64u << 10) : 0;
  for (std::size_t i = b.size(); i-- > from + 1;)
    if (b[i - 1] == 0xFF && b[i] == 0xD9) return true;
  return false;
}

}  // namespace

std::optional<ImageHeader> peekImageHeader(const std::vector<std::uint8_t>& bytes) {
  static const std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), kPng, 8) == 0) return peekPng(bytes);
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF)
    return peekJpeg(bytes);
  if (bytes.size() >= 4 && ((bytes[0] == 'I' && bytes[1] == 'I') || (bytes[0] == 'M' && bytes[1] == 'M')))
    return peekTiff(bytes);
  return std::nullopt;
}

void checkImageHeader(const std::vector<std::uint8_t>& bytes, const BlobLimits& limits,
                      const std::string& what, ImageHeader* out) {
  if (bytes.empty()) throw Error(what + ": image blob is empty");
  if (static_cast<std::int64_t>(bytes.size()) > limits.max_blob_bytes)
    throw Error(what + ": image blob is " + std::to_string(bytes.size()) + " bytes, over the " +
                std::to_string(limits.max_blob_bytes) + " byte limit");
  auto h = peekImageHeader(bytes);
  if (!h) throw Error(what + ": not a PNG, JPEG or TIFF image (or its header is unreadable)");
  std::string dims = std::to_string(h->width) + "x" + std::to_string(h->height);
  if (h->width <= 0 || h->height <= 0)
    throw Error(what + ": " + h->format + " header claims " + dims + " pixels");
  if (h->width > limits.max_image_side || h->height > limits.max_image_side)
    throw Error(what + ": " + h->format + " is " + dims + ", over the " +
                std::to_string(limits.max_image_side) + " px limit");
  if (std::int64_t{h->width} * h->height > limits.max_image_pixels)
    throw Error(what + ": " + h->format + " is " + dims + ", over the " +
                std::to_string(limits.max_image_pixels) + " pixel limit");
  if (out) *out = *h;
}

cv::Mat decodeImage(const std::vector<std::uint8_t>& bytes, const BlobLimits& limits,
                    const std::string& what, int flags) {
  ImageHeader h;
  checkImageHeader(bytes, limits, what, &h);
  if (h.format == "jpeg" && !hasJpegEnd(bytes))
    throw Error(what + ": jpeg is truncated (no end-of-image marker)");
  checkDecodeWork(bytes, limits, what);
  cv::Mat img;
  try {
    img = cv::imdecode(bytes, flags);
  } catch (const cv::Exception& e) {
    throw Error(what + ": " + h.format + " does not decode: " + e.what());
  }
  if (img.empty()) throw Error(what + ": " + h.format + " does not decode (truncated or corrupt)");
  // EXIF orientation may swap the sides of a JPEG; anything else must match the header.
  bool same = img.cols == h.width && img.rows == h.height;
  bool swapped = img.cols == h.height && img.rows == h.width;
  if (!same && !(swapped && h.format == "jpeg"))
    throw Error(what + ": decoded " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                " but the header says " + std::to_string(h.width) + "x" + std::to_string(h.height));
  return img;
}

cv::Mat decodeImage(const std::vector<std::uint8_t>& bytes, const BlobLimits& limits,
                    const std::string& what) {
  return decodeImage(bytes, limits, what, cv::IMREAD_UNCHANGED);
}

}  // namespace realbrush::db

// --- decode work ------------------------------------------------------------------------------

#include <csetjmp>
#include <cstdio>

#include <jpeglib.h>

namespace realbrush::db {

namespace {

struct JpegGuard {
  jpeg_error_mgr mgr{};
  std::jmp_buf jump{};
  std::string first_warning;
  char message[JMSG_LENGTH_MAX] = {};
};

void jpegErrorExit(j_common_ptr c) {
  auto* g = reinterpret_cast<JpegGuard*>(c->err);
  (*c->err->format_message)(c, g->message);
  std::longjmp(g->jump, 1);
}

void jpegEmit(j_common_ptr c, int level) {
  auto* g = reinterpret_cast<JpegGuard*>(c->err);
  if (level < 0 && g->first_warning.empty()) {
    char buf[JMSG_LENGTH_MAX];
    (*c->err->format_message)(c, buf);
    g->first_warning = buf;
  }
}

/// Decodes the JPEG at 1/8 scale (every entropy-coded byte is still read) and fails on any
/// libjpeg warning: premature end of data, corrupt data, extraneous bytes.
void verifyJpeg(const std::vector<std::uint8_t>& b, const std::string& what) {
  jpeg_decompress_struct d{};
  JpegGuard g;
  d.err = jpeg_std_error(&g.mgr);
  g.mgr.error_exit = jpegErrorExit;
  g.mgr.emit_message = jpegEmit;
  if (setjmp(g.jump)) {
    jpeg_destroy_decompress(&d);
    throw Error(what + ": jpeg does not decode (libjpeg: " + std::string(g.message) + ")");
  }
  jpeg_create_decompress(&d);
  jpeg_mem_src(&d, b.data(), static_cast<unsigned long>(b.size()));
  jpeg_read_header(&d, TRUE);
  d.scale_num = 1;
  d.scale_denom = 8;
  d.dct_method = JDCT_IFAST;
  jpeg_start_decompress(&d);
  // The row lives in libjpeg's own pool, freed by jpeg_destroy_decompress: an error longjmps
  // out of jpeg_read_scanlines past this frame, so nothing here may own memory (a std::vector
  // leaked its buffer on every corrupt JPEG: fuzz corpus image_header/leak-row-buffer.jpg).
  JSAMPARRAY rows = (*d.mem->alloc_sarray)(reinterpret_cast<j_common_ptr>(&d), JPOOL_IMAGE,
                                           d.output_width * static_cast<JDIMENSION>(d.output_components), 1);
  while (d.output_scanline < d.output_height) jpeg_read_scanlines(&d, rows, 1);
  jpeg_finish_decompress(&d);
  jpeg_destroy_decompress(&d);
  if (!g.first_warning.empty())
    throw Error(what + ": jpeg is truncated or corrupt (libjpeg: " + g.first_warning + ")");
}

std::uint32_t be32at(const std::vector<std::uint8_t>& b, std::size_t o) {
  return (std::uint32_t{b[o]} << 24) | (std::uint32_t{b[o + 1]} << 16) | (std::uint32_t{b[o + 2]} << 8) | b[o + 3];
}

}  // namespace

void checkDecodeWork(const std::vector<std::uint8_t>& b, const BlobLimits& limits, const std::string& what) {
  ImageHeader h;
  checkImageHeader(b, limits, what, &h);
  const std::int64_t pixels = std::int64_t{h.width} * h.height;
  std::int64_t channels = 3, sample_bytes = 1;
  auto over = [&](std::int64_t v, std::int64_t cap, const std::string& of) {
    if (v > cap)
      throw Error(what + ": " + h.format + " " + std::to_string(h.width) + "x" + std::to_string(h.height) + " " + of +
                  " (" + std::to_string(v) + "), over the limit of " + std::to_string(cap));
  };
  if (h.format == "png" && b.size() >= 26) {
    const int depth = b[24], type = b[25];
    channels = type == 0 ? 1 : type == 4 ? 2 : type == 6 ? 4 : 3;
    sample_bytes = depth == 16 ? 2 : 1;
  } else if (h.format == "jpeg") {
    // Scans: FF DA only occurs as a marker (entropy data stuffs FF as FF 00).
    int scans = 0;
    for (std::size_t i = 0; i + 1 < b.size(); ++i)
      if (b[i] == 0xFF && b[i + 1] == 0xDA) ++scans;
    over(scans, limits.max_jpeg_scans, "has scans");
    over(pixels * std::max(scans, 1) / 8, limits.max_decoded_bytes, "pixels x scans / 8");
    over(pixels / static_cast<std::int64_t>(b.size()), limits.max_pixels_per_byte,
         "claims pixels per byte of file (" + std::to_string(b.size()) + " bytes)");
    if (scans > 1) channels = 3 * 2;  // progressive: libjpeg keeps every coefficient (2 bytes)
  } else if (h.format == "tiff" && b.size() >= 8) {
    const bool le = b[0] == 'I';
    auto u16 = [&](std::size_t o) -> std::uint32_t { return le ? (b[o] | (b[o + 1] << 8)) : ((b[o] << 8) | b[o + 1]); };
    auto u32 = [&](std::size_t o) -> std::uint32_t {
      return le ? (std::uint32_t{b[o]} | (std::uint32_t{b[o + 1]} << 8) | (std::uint32_t{b[o + 2]} << 16) |
                   (std::uint32_t{b[o + 3]} << 24))
                : be32at(b, o);
    };
    const std::uint64_t ifd = u32(4);
    std::int64_t tw = 0, tl = 0, rows = 0, spp = 1, bps = 8;
    if (ifd + 2 <= b.size()) {
      const std::uint32_t n = u16(ifd);
      for (std::uint32_t k = 0; k < n; ++k) {
        const std::uint64_t e = ifd + 2 + 12ull * k;
        if (e + 12 > b.size()) break;
        const std::uint32_t tag = u16(e), type = u16(e + 2), count = u32(e + 4);
        const std::int64_t v = type == 3 ? u16(e + 8) : type == 4 ? u32(e + 8) : 0;
        if (tag == 322) tw = v;
        if (tag == 323) tl = v;
        if (tag == 278) rows = v;
        if (tag == 277) spp = std::max<std::int64_t>(v, 1);
        if (tag == 258 && count == 1) bps = std::max<std::int64_t>(v, 1);
      }
    }
    channels = spp;
    sample_bytes = bps > 8 ? 2 : 1;
    const std::int64_t px = spp * sample_bytes;
    if (tw > 0 || tl > 0) over(tw * tl * px, limits.max_tile_bytes, "has tiles of " + std::to_string(tw) + "x" + std::to_string(tl) + " bytes");
    if (rows > 0) over(std::min<std::int64_t>(rows, h.height) * h.width * px, limits.max_tile_bytes, "has strips of bytes");
  }
  over(pixels * std::max<std::int64_t>(channels, 3) * sample_bytes, limits.max_decoded_bytes, "decodes to bytes");
  if (h.format == "jpeg") verifyJpeg(b, what);
}

}  // namespace realbrush::db
