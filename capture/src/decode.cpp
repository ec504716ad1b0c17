// Photo headers and decoding. The header is parsed (JPEG SOF, PNG IHDR, libtiff directory,
// libraw identify) and checked against DecodeLimits before any pixel buffer exists.
#include <cstring>
#include <memory>
#include <sstream>

#include <libexif/exif-data.h>
#include <libraw/libraw.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <tiffio.h>

#include "realbrush/capture/import.hpp"
#include "realbrush/db/library.hpp"

namespace realbrush::capture {
namespace {

using json = nlohmann::json;

[[noreturn]] void bad(const std::string& name, const std::string& what) { throw ImportError(name + ": " + what); }

std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] << 8 | p[1]); }
std::uint32_t be32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) << 24 | static_cast<std::uint32_t>(p[1]) << 16 |
         static_cast<std::uint32_t>(p[2]) << 8 | p[3];
}

// "2026:12:13 10:20:30" -> "2026-12-13T10:20:30"
std::string exifDateToIso(std::string s) {
  if (s.size() < 19 || s[4] != ':' || s[7] != ':') return {};
  s[4] = '-';
  s[7] = '-';
  s[10] = 'T';
  return s.substr(0, 19);
}

void checkDimensions(const std::string& name, std::int64_t w, std::int64_t h, const DecodeLimits& lim) {
  if (w <= 0 || h <= 0)
    bad(name, "header says the image is " + std::to_string(w) + "x" + std::to_string(h) + " pixels (empty)");
  if (w > lim.max_side || h > lim.max_side)
    bad(name, "image is " + std::to_string(w) + "x" + std::to_string(h) + " pixels, over the " +
                  std::to_string(lim.max_side) + " px per side limit");
  if (w * h > lim.max_pixels)
    bad(name, "image is " + std::to_string(w) + "x" + std::to_string(h) + " pixels (" + std::to_string(w * h / 1000000) +
                  " MP), over the " + std::to_string(lim.max_pixels / 1000000) + " MP limit");
}

// --- EXIF through libexif (JPEG APP1, or a bare TIFF-structured EXIF block) ----------------
void readExif(const std::vector<std::uint8_t>& bytes, PhotoHeader& h, json& meta) {
  ExifData* ed = exif_data_new_from_data(bytes.data(), static_cast<unsigned>(bytes.size()));
  if (!ed) return;
  std::unique_ptr<ExifData, void (*)(ExifData*)> guard(ed, exif_data_unref);
  const ExifByteOrder order = exif_data_get_byte_order(ed);
  auto text = [&](ExifTag tag) -> std::string {
    ExifEntry* e = exif_data_get_entry(ed, tag);
    if (!e) return {};
    char buf[256] = {};
    exif_entry_get_value(e, buf, sizeof buf);
    std::string s = buf;
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    return s;
  };
  if (ExifEntry* e = exif_data_get_entry(ed, EXIF_TAG_ORIENTATION); e && e->format == EXIF_FORMAT_SHORT && e->size >= 2) {
    const int o = exif_get_short(e->data, order);
    if (o >= 1 && o <= 8) h.orientation = o;
  }
  h.camera_make = text(EXIF_TAG_MAKE);
  h.camera_model = text(EXIF_TAG_MODEL);
  h.camera_serial = text(static_cast<ExifTag>(0xa431));  // BodySerialNumber
  h.taken_at = exifDateToIso(text(EXIF_TAG_DATE_TIME_ORIGINAL));
  if (h.taken_at.empty()) h.taken_at = exifDateToIso(text(EXIF_TAG_DATE_TIME));
  const std::pair<const char*, ExifTag> keep[] = {
      {"make", EXIF_TAG_MAKE},
      {"model", EXIF_TAG_MODEL},
      {"exposure_time", EXIF_TAG_EXPOSURE_TIME},
      {"f_number", EXIF_TAG_FNUMBER},
      {"iso", EXIF_TAG_ISO_SPEED_RATINGS},
      {"focal_length", EXIF_TAG_FOCAL_LENGTH},
      {"exposure_bias", EXIF_TAG_EXPOSURE_BIAS_VALUE},
      {"white_balance", EXIF_TAG_WHITE_BALANCE},
      {"lens", static_cast<ExifTag>(0xa434)},  // LensModel
      {"serial", static_cast<ExifTag>(0xa431)},
      {"datetime_original", EXIF_TAG_DATE_TIME_ORIGINAL},
  };
  for (auto& [key, tag] : keep)
    if (auto v = text(tag); !v.empty()) meta[key] = v;
}

// --- formats -----------------------------------------------------------------------------------
void jpegHeader(const std::vector<std::uint8_t>& b, const std::string& name, PhotoHeader& h) {
  std::size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) bad(name, "corrupt JPEG: marker expected at byte " + std::to_string(i));
    const std::uint8_t m = b[i + 1];
    if (m == 0xFF) { ++i; continue; }  // fill byte
    if (m == 0xD8 || (m >= 0xD0 && m <= 0xD7) || m == 0x01) { i += 2; continue; }
    if (m == 0xD9 || m == 0xDA) break;  // no frame header before the scan: corrupt
    const std::size_t len = be16(&b[i + 2]);
    if (len < 2 || i + 2 + len > b.size()) bad(name, "truncated JPEG (segment runs past the end of the file)");
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (len < 8) bad(name, "corrupt JPEG frame header");
      h.bits_per_sample = b[i + 4];
      h.stored_height = be16(&b[i + 5]);
      h.stored_width = be16(&b[i + 7]);
      return;
    }
    i += 2 + len;
  }
  bad(name, "truncated or corrupt JPEG (no frame header)");
}

void pngHeader(const std::vector<std::uint8_t>& b, const std::string& name, PhotoHeader& h) {
  if (b.size() < 33 || std::memcmp(&b[12], "IHDR", 4) != 0) bad(name, "truncated or corrupt PNG (no IHDR)");
  const std::uint32_t w = be32(&b[16]), hh = be32(&b[20]);
  h.stored_width = w > 0x7fffffffu ? -1 : static_cast<int>(w);
  h.stored_height = hh > 0x7fffffffu ? -1 : static_cast<int>(hh);
  h.bits_per_sample = b[24];
  if (h.stored_width < 0 || h.stored_height < 0) bad(name, "PNG header has an impossible size");
}

struct MemTiff {
  const std::vector<std::uint8_t>* bytes;
  toff_t pos = 0;
  std::string errors;
};
tsize_t tiffRead(thandle_t fd, tdata_t buf, tsize_t size) {
  auto* m = static_cast<MemTiff*>(fd);
  const auto avail = m->pos < m->bytes->size() ? m->bytes->size() - m->pos : 0;
  const auto n = std::min<std::size_t>(avail, static_cast<std::size_t>(size));
  std::memcpy(buf, m->bytes->data() + m->pos, n);
  m->pos += n;
  return static_cast<tsize_t>(n);
}
tsize_t tiffWrite(thandle_t, tdata_t, tsize_t) { return 0; }
toff_t tiffSeek(thandle_t fd, toff_t off, int whence) {
  auto* m = static_cast<MemTiff*>(fd);
  const toff_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? m->pos : m->bytes->size();
  m->pos = base + off;
  return m->pos;
}
int tiffClose(thandle_t) { return 0; }
toff_t tiffSize(thandle_t fd) { return static_cast<MemTiff*>(fd)->bytes->size(); }
int tiffMap(thandle_t, tdata_t*, toff_t*) { return 0; }
void tiffUnmap(thandle_t, tdata_t, toff_t) {}
int tiffError(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  char buf[512];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  auto* m = static_cast<MemTiff*>(user);
  if (m->errors.empty()) m->errors = std::string(module ? module : "libtiff") + ": " + buf;
  return 1;
}
int tiffWarning(TIFF*, void*, const char*, const char*, va_list) { return 1; }  // unknown tags are common

// Every strip or tile of the current directory must lie inside the file: a file cut short
// mid-transfer otherwise decodes into rows of zeros without complaint (TIFF-based RAWs too).
void checkDataInFile(TIFF* t, std::size_t file_size, const std::string& name, const char* what) {
  const bool tiled = TIFFIsTiled(t);
  const std::uint32_t n = tiled ? TIFFNumberOfTiles(t) : TIFFNumberOfStrips(t);
  std::uint64_t *offsets = nullptr, *counts = nullptr;
  if (!TIFFGetField(t, tiled ? TIFFTAG_TILEOFFSETS : TIFFTAG_STRIPOFFSETS, &offsets) ||
      !TIFFGetField(t, tiled ? TIFFTAG_TILEBYTECOUNTS : TIFFTAG_STRIPBYTECOUNTS, &counts) || !offsets || !counts)
    return;  // no image data in this directory (a DNG's IFD0 may hold only a preview)
  for (std::uint32_t i = 0; i < n; ++i)
    if (offsets[i] > file_size || counts[i] > file_size - offsets[i])
      bad(name, std::string("truncated ") + what + ": image data runs past the end of the file (" +
                    std::to_string(file_size) + " bytes; " + (tiled ? "tile " : "strip ") + std::to_string(i) +
                    " ends at byte " + std::to_string(offsets[i] + counts[i]) + ")");
}

void checkAllDataInFile(TIFF* t, std::size_t file_size, const std::string& name, const char* what) {
  checkDataInFile(t, file_size, name, what);
  std::uint16_t nsub = 0;
  std::uint64_t* sub = nullptr;
  if (TIFFGetField(t, TIFFTAG_SUBIFD, &nsub, &sub) && sub) {
    const std::vector<std::uint64_t> subs(sub, sub + std::min<std::uint16_t>(nsub, 16));
    for (std::uint64_t off : subs)
      if (TIFFSetSubDirectory(t, off)) checkDataInFile(t, file_size, name, what);
  }
}

// Opens an in-memory TIFF with our error/warning handlers; nullptr when libtiff refuses it.
TIFF* openMemTiff(MemTiff& m, const std::string& name) {
  std::unique_ptr<TIFFOpenOptions, void (*)(TIFFOpenOptions*)> opts(TIFFOpenOptionsAlloc(), TIFFOpenOptionsFree);
  TIFFOpenOptionsSetErrorHandlerExtR(opts.get(), tiffError, &m);
  TIFFOpenOptionsSetWarningHandlerExtR(opts.get(), tiffWarning, &m);
  // Sanity check: absurd tag counts must not make libtiff allocate gigabytes.
  TIFFOpenOptionsSetMaxSingleMemAlloc(opts.get(), 64 << 20);
  return TIFFClientOpenExt(name.c_str(), "rm", &m, tiffRead, tiffWrite, tiffSeek, tiffClose, tiffSize, tiffMap,
                           tiffUnmap, opts.get());
}

// A TIFF-structured RAW named as such (.dng, .nef...): only the data-extent check; libtiff
// not understanding a maker's layout is not an error (libraw decides).
void checkTiffRawExtents(const std::vector<std::uint8_t>& b, const std::string& name);

// Returns false when the TIFF is a DNG (a camera RAW in TIFF clothes): libraw reads it instead.
bool tiffHeader(const std::vector<std::uint8_t>& b, const std::string& name, const DecodeLimits& lim,
                PhotoHeader& h, json& meta) {
  MemTiff m{&b, 0, {}};
  TIFF* t = openMemTiff(m, name);
  if (!t) bad(name, "not a readable TIFF" + (m.errors.empty() ? std::string() : " (" + m.errors + ")"));
  std::unique_ptr<TIFF, void (*)(TIFF*)> guard(t, TIFFClose);
  void* dng_version = nullptr;
  if (TIFFGetField(t, TIFFTAG_DNGVERSION, &dng_version)) {
    checkAllDataInFile(t, b.size(), name, "DNG");
    return false;
  }
  std::uint32_t w = 0, hh = 0;
  std::uint16_t bps = 0, spp = 1, orient = 1, photometric = 0, planar = 1;
  TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(t, TIFFTAG_IMAGELENGTH, &hh);
  TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(t, TIFFTAG_ORIENTATION, &orient);
  TIFFGetFieldDefaulted(t, TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetField(t, TIFFTAG_PHOTOMETRIC, &photometric);
  checkDimensions(name, w, hh, lim);
  if (bps != 8 && bps != 16)
    bad(name, "TIFF has " + std::to_string(bps) + " bits per sample; only 8 and 16 are supported");
  if (spp < 1 || spp > 4) bad(name, "TIFF has " + std::to_string(spp) + " samples per pixel; expected 1 to 4");
  // Strips must lie inside the file for an uncompressed image (a lying header otherwise makes
  // the decoder read garbage or allocate for data that is not there).
  std::uint16_t compression = 1;
  TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &compression);
  if (compression == COMPRESSION_NONE) {
    const std::uint64_t need = std::uint64_t(w) * hh * spp * (bps / 8);
    if (need > b.size()) bad(name, "truncated TIFF: header promises " + std::to_string(need) +
                                       " bytes of pixels, the file has " + std::to_string(b.size()));
  }
  if (!m.errors.empty()) bad(name, "corrupt TIFF (" + m.errors + ")");
  h.stored_width = static_cast<int>(w);
  h.stored_height = static_cast<int>(hh);
  h.bits_per_sample = bps;
  h.orientation = orient >= 1 && orient <= 8 ? orient : 1;
  char* s = nullptr;
  if (TIFFGetField(t, TIFFTAG_MAKE, &s) && s) meta["make"] = h.camera_make = s;
  if (TIFFGetField(t, TIFFTAG_MODEL, &s) && s) meta["model"] = h.camera_model = s;
  if (TIFFGetField(t, TIFFTAG_DATETIME, &s) && s) h.taken_at = exifDateToIso(s);
  meta["photometric"] = photometric;
  meta["samples_per_pixel"] = spp;
  checkAllDataInFile(t, b.size(), name, "TIFF");  // last: it moves to other directories
  if (!m.errors.empty()) bad(name, "corrupt TIFF (" + m.errors + ")");
  return true;
}

void rawHeader(const std::vector<std::uint8_t>& b, const std::string& name, const DecodeLimits& lim,
               PhotoHeader& h, json& meta) {
  auto raw = std::make_unique<LibRaw>();
  const int r = raw->open_buffer(const_cast<std::uint8_t*>(b.data()), b.size());
  if (r != LIBRAW_SUCCESS) bad(name, std::string("not a camera RAW libraw can read (") + libraw_strerror(r) + ")");
  const auto& s = raw->imgdata.sizes;
  checkDimensions(name, s.raw_width, s.raw_height, lim);
  checkDimensions(name, s.width, s.height, lim);
  h.stored_width = s.width;
  h.stored_height = s.height;
  h.bits_per_sample = 16;
  // libraw's flip: bit 2 swaps axes (90 degree turns); map to the EXIF numbers.
  switch (s.flip) {
    case 3: h.orientation = 3; break;
    case 5: h.orientation = 8; break;
    case 6: h.orientation = 6; break;
    default: h.orientation = 1;
  }
  const auto& id = raw->imgdata.idata;
  const auto& o = raw->imgdata.other;
  h.camera_make = id.make;
  h.camera_model = id.model;
  h.camera_serial = raw->imgdata.shootinginfo.BodySerial;
  meta["make"] = h.camera_make;
  meta["model"] = h.camera_model;
  if (!h.camera_serial.empty()) meta["serial"] = h.camera_serial;
  if (o.iso_speed > 0) meta["iso"] = o.iso_speed;
  if (o.shutter > 0) meta["exposure_time"] = o.shutter;
  if (o.aperture > 0) meta["f_number"] = o.aperture;
  if (o.focal_len > 0) meta["focal_length"] = o.focal_len;
  if (o.timestamp > 0) {
    char buf[32];
    std::tm tm{};
    gmtime_r(&o.timestamp, &tm);
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
    h.taken_at = buf;
  }
  meta["raw_size"] = {s.raw_width, s.raw_height};
}

void checkTiffRawExtents(const std::vector<std::uint8_t>& b, const std::string& name) {
  MemTiff m{&b, 0, {}};
  TIFF* t = openMemTiff(m, name);
  if (!t) return;
  std::unique_ptr<TIFF, void (*)(TIFF*)> guard(t, TIFFClose);
  checkAllDataInFile(t, b.size(), name, "RAW");
}

cv::Mat applyOrientation(cv::Mat img, int o) {
  cv::Mat out;
  switch (o) {
    case 2: cv::flip(img, out, 1); return out;
    case 3: cv::flip(img, out, -1); return out;
    case 4: cv::flip(img, out, 0); return out;
    case 5: cv::transpose(img, out); return out;
    case 6: cv::transpose(img, out); cv::flip(out, out, 1); return out;
    case 7: cv::transpose(img, out); cv::flip(out, out, -1); return out;
    case 8: cv::transpose(img, out); cv::flip(out, out, 0); return out;
    default: return img;
  }
}

cv::Mat decodeRaw(const std::vector<std::uint8_t>& b, const std::string& name) {
  auto raw = std::make_unique<LibRaw>();
  if (int r = raw->open_buffer(const_cast<std::uint8_t*>(b.data()), b.size()); r != LIBRAW_SUCCESS)
    bad(name, std::string("libraw: ") + libraw_strerror(r));
  auto& p = raw->imgdata.params;
  p.output_bps = 16;
  p.use_camera_wb = 1;
  p.no_auto_bright = 1;  // keep exposure as shot: calibration corrects it, not a histogram guess
  if (int r = raw->unpack(); r != LIBRAW_SUCCESS) bad(name, std::string("truncated or corrupt RAW: ") + libraw_strerror(r));
  if (int r = raw->dcraw_process(); r != LIBRAW_SUCCESS) bad(name, std::string("cannot develop RAW: ") + libraw_strerror(r));
  int err = 0;
  libraw_processed_image_t* img = raw->dcraw_make_mem_image(&err);
  if (!img) bad(name, std::string("cannot develop RAW: ") + libraw_strerror(err));
  std::unique_ptr<libraw_processed_image_t, void (*)(libraw_processed_image_t*)> guard(img, LibRaw::dcraw_clear_mem);
  if (img->type != LIBRAW_IMAGE_BITMAP || img->bits != 16 || (img->colors != 3 && img->colors != 1))
    bad(name, "RAW developed into an unexpected layout");
  cv::Mat m(img->height, img->width, img->colors == 3 ? CV_16UC3 : CV_16UC1, img->data);
  cv::Mat bgr;
  if (img->colors == 3) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);  // copies out of libraw's buffer
  else cv::cvtColor(m, bgr, cv::COLOR_GRAY2BGR);
  return bgr;  // libraw already applied the flip
}

}  // namespace

PhotoHeader readPhotoHeader(const std::vector<std::uint8_t>& bytes, const std::string& name, const DecodeLimits& lim) {
  if (bytes.empty()) bad(name, "file is empty");
  if (static_cast<std::int64_t>(bytes.size()) > lim.max_file_bytes)
    bad(name, "file is " + std::to_string(bytes.size() >> 20) + " MiB, over the " +
                  std::to_string(lim.max_file_bytes >> 20) + " MiB limit");
  PhotoHeader h;
  h.format = guessFormat(bytes, name);
  json meta = json::object();
  if (h.format == "jpeg") {
    jpegHeader(bytes, name, h);
    // libjpeg decodes a cut-off file into grey rows with only a warning; a photo cut short
    // mid-transfer must be refused, so the end-of-image marker has to be there.
    std::size_t end = bytes.size();
    while (end > 2 && (bytes[end - 1] == 0x00 || (bytes[end - 1] == 0xFF && bytes[end - 2] != 0xFF))) --end;
    if (end < 4 || bytes[end - 2] != 0xFF || bytes[end - 1] != 0xD9)
      bad(name, "truncated JPEG (no end-of-image marker: the file was cut short)");
    readExif(bytes, h, meta);
  } else if (h.format == "png") {
    pngHeader(bytes, name, h);
  } else if (h.format == "tiff" && tiffHeader(bytes, name, lim, h, meta)) {
  } else if (h.format == "tiff" || h.format == "raw") {
    if (h.format == "raw" && bytes[0] == bytes[1] && (bytes[0] == 'I' || bytes[0] == 'M'))
      checkTiffRawExtents(bytes, name);  // DNG, NEF, CR2, ARW... are TIFF inside
    h.format = "raw";
    rawHeader(bytes, name, lim, h, meta);
  } else {
    bad(name, "not a photo this program reads (expected JPEG, PNG, TIFF or a camera RAW)");
  }
  checkDimensions(name, h.stored_width, h.stored_height, lim);
  const bool swap = h.orientation >= 5;
  h.width = swap ? h.stored_height : h.stored_width;
  h.height = swap ? h.stored_width : h.stored_height;
  meta["orientation"] = h.orientation;
  meta["bits_per_sample"] = h.bits_per_sample;
  h.metadata_json = meta.dump();
  return h;
}

cv::Mat decodePhoto(const std::vector<std::uint8_t>& bytes, const std::string& name, const DecodeLimits& lim) {
  const PhotoHeader h = readPhotoHeader(bytes, name, lim);
  cv::Mat img;
  if (h.format == "raw") {
    img = decodeRaw(bytes, name);
  } else {
    // The work the header asks for (decoded bytes, JPEG scans and pixels per file byte, TIFF
    // tiles) before anything is allocated, and a JPEG cut short refused on libjpeg's warning.
    try {
      db::BlobLimits bl;
      bl.max_blob_bytes = lim.max_file_bytes;
      bl.max_image_side = lim.max_side;
      bl.max_image_pixels = lim.max_pixels;
      db::checkDecodeWork(bytes, bl, name);
    } catch (const db::Error& e) {
      std::string msg = e.what();
      if (msg.rfind(name + ": ", 0) == 0) msg = msg.substr(name.size() + 2);
      bad(name, msg);
    }
    try {
      const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::uint8_t*>(bytes.data()));
      img = cv::imdecode(buf, cv::IMREAD_COLOR | cv::IMREAD_ANYDEPTH | cv::IMREAD_IGNORE_ORIENTATION);
    } catch (const cv::Exception& e) {
      bad(name, std::string("cannot decode ") + h.format + ": " + e.what());
    }
    if (img.empty()) bad(name, "truncated or corrupt " + h.format + " (the decoder gave no image)");
    if (img.cols != h.stored_width || img.rows != h.stored_height)
      bad(name, "decoded size differs from the header's");
    if (img.depth() != CV_8U && img.depth() != CV_16U) img.convertTo(img, CV_16U);
    img = applyOrientation(img, h.orientation);
  }
  return img;
}

cv::Mat decodeCapture(const db::Library& lib, std::int64_t capture_id, const DecodeLimits& limits) {
  const db::Capture c = lib.capture(capture_id, true);
  const std::string name = lib.file().filename().string() + ": capture " + std::to_string(capture_id) +
                           (c.original_name.empty() ? "" : " '" + c.original_name + "'");
  return decodePhoto(c.bytes, name, limits);
}

}  // namespace realbrush::capture
