// File import: every format, EXIF orientation and metadata, duplicates, folders, bad input.
#include <gtest/gtest.h>
#include <tiffio.h>

#include <nlohmann/json.hpp>

#include "helpers.hpp"
#include "realbrush/capture/import.hpp"

using namespace capture_test;
namespace rc = realbrush::capture;
using Status = rc::ImportOutcome::Status;

namespace {

// --- hand-made files --------------------------------------------------------------------------

// A little-endian TIFF-structured EXIF block: IFD0 (Make, Model, Orientation, ExifIFD) and an
// Exif IFD (ExposureTime, ISO, DateTimeOriginal), wrapped as a JPEG APP1 segment.
std::vector<std::uint8_t> exifApp1(std::uint16_t orientation, const std::string& make, const std::string& model,
                                   std::uint16_t iso) {
  std::vector<std::uint8_t> t;
  auto u16 = [&](std::uint32_t v) { t.push_back(v & 0xff); t.push_back((v >> 8) & 0xff); };
  auto u32 = [&](std::uint32_t v) { u16(v & 0xffff); u16(v >> 16); };
  const std::string date = "2026:12:13 10:20:30";
  const std::uint32_t ifd0 = 8, ifd0_size = 2 + 4 * 12 + 4;
  const std::uint32_t make_off = ifd0 + ifd0_size, model_off = make_off + static_cast<std::uint32_t>(make.size() + 1);
  const std::uint32_t exif_off = model_off + static_cast<std::uint32_t>(model.size() + 1);
  const std::uint32_t exif_size = 2 + 3 * 12 + 4;
  const std::uint32_t rational_off = exif_off + exif_size, date_off = rational_off + 8;
  t.insert(t.end(), {'I', 'I', 42, 0});
  u32(ifd0);
  u16(4);
  u16(0x010F); u16(2); u32(static_cast<std::uint32_t>(make.size() + 1)); u32(make_off);
  u16(0x0110); u16(2); u32(static_cast<std::uint32_t>(model.size() + 1)); u32(model_off);
  u16(0x0112); u16(3); u32(1); u16(orientation); u16(0);
  u16(0x8769); u16(4); u32(1); u32(exif_off);
  u32(0);
  t.insert(t.end(), make.begin(), make.end()); t.push_back(0);
  t.insert(t.end(), model.begin(), model.end()); t.push_back(0);
  u16(3);
  u16(0x829A); u16(5); u32(1); u32(rational_off);
  u16(0x8827); u16(3); u32(1); u16(iso); u16(0);
  u16(0x9003); u16(2); u32(static_cast<std::uint32_t>(date.size() + 1)); u32(date_off);
  u32(0);
  u32(1); u32(125);
  t.insert(t.end(), date.begin(), date.end()); t.push_back(0);

  std::vector<std::uint8_t> app1 = {0xFF, 0xE1, 0, 0, 'E', 'x', 'i', 'f', 0, 0};
  app1.insert(app1.end(), t.begin(), t.end());
  const std::size_t len = app1.size() - 2;
  app1[2] = static_cast<std::uint8_t>(len >> 8);
  app1[3] = static_cast<std::uint8_t>(len & 0xff);
  return app1;
}

std::vector<std::uint8_t> jpegWithExif(const cv::Mat& img, std::uint16_t orientation, const std::string& make = "Canon",
                                       const std::string& model = "Canon EOS Test", std::uint16_t iso = 400) {
  std::vector<std::uint8_t> j = encode(".jpg", img, {cv::IMWRITE_JPEG_QUALITY, 95});
  const auto app1 = exifApp1(orientation, make, model, iso);
  j.insert(j.begin() + 2, app1.begin(), app1.end());  // right after SOI
  return j;
}

// A 16-bit CFA DNG written with libtiff: the smallest RAW libraw develops (RGGB, no compression).
std::vector<std::uint8_t> makeDng(const fs::path& p, int w, int h) {
  TIFF* t = TIFFOpen(p.c_str(), "w");
  TIFFSetField(t, TIFFTAG_SUBFILETYPE, 0);
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, h);
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
  TIFFSetField(t, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, 32803);  // CFA
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, h);
  TIFFSetField(t, TIFFTAG_MAKE, "RealBrush");
  TIFFSetField(t, TIFFTAG_MODEL, "TestCam");
  std::uint16_t dim[2] = {2, 2};
  TIFFSetField(t, TIFFTAG_CFAREPEATPATTERNDIM, dim);
  std::uint8_t pattern[4] = {0, 1, 1, 2};
  TIFFSetField(t, TIFFTAG_CFAPATTERN, 4, pattern);
  std::uint8_t version[4] = {1, 4, 0, 0};
  TIFFSetField(t, TIFFTAG_DNGVERSION, version);
  TIFFSetField(t, TIFFTAG_UNIQUECAMERAMODEL, "RealBrush TestCam");
  float cm[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  TIFFSetField(t, TIFFTAG_COLORMATRIX1, 9, cm);
  std::vector<std::uint16_t> row(static_cast<std::size_t>(w));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) row[static_cast<std::size_t>(x)] = static_cast<std::uint16_t>(1000 + x * 60000 / w);
    TIFFWriteScanline(t, row.data(), static_cast<std::uint32_t>(y), 0);
  }
  TIFFClose(t);
  return readBytes(p);
}

std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

// A PNG whose IHDR claims w x h (with a correct CRC), followed by a tiny IDAT and IEND.
std::vector<std::uint8_t> pngHeaderOnly(std::uint32_t w, std::uint32_t h) {
  std::vector<std::uint8_t> b = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  auto be32 = [&](std::uint32_t v) { for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s)); };
  auto chunk = [&](const char* type, const std::vector<std::uint8_t>& data) {
    be32(static_cast<std::uint32_t>(data.size()));
    const std::size_t start = b.size();
    b.insert(b.end(), type, type + 4);
    b.insert(b.end(), data.begin(), data.end());
    be32(crc32(&b[start], b.size() - start));
  };
  std::vector<std::uint8_t> ihdr;
  for (std::uint32_t v : {w, h}) for (int s = 24; s >= 0; s -= 8) ihdr.push_back(static_cast<std::uint8_t>(v >> s));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});
  chunk("IHDR", ihdr);
  chunk("IDAT", {0x78, 0x9C, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01});
  chunk("IEND", {});
  return b;
}

// A hand-made little-endian TIFF with the given (tag, type, value) entries and no pixel data.
std::vector<std::uint8_t> tiffWithTags(const std::vector<std::array<std::uint32_t, 3>>& entries) {
  std::vector<std::uint8_t> t = {'I', 'I', 42, 0, 8, 0, 0, 0};
  auto u16 = [&](std::uint32_t v) { t.push_back(v & 0xff); t.push_back((v >> 8) & 0xff); };
  auto u32 = [&](std::uint32_t v) { u16(v & 0xffff); u16(v >> 16); };
  u16(static_cast<std::uint32_t>(entries.size()));
  for (const auto& [tag, type, value] : entries) {
    u16(tag); u16(type); u32(1);
    if (type == 3) { u16(value); u16(0); } else { u32(value); }
  }
  u32(0);
  t.resize(t.size() + 64, 0x55);
  return t;
}

// A TIFF laid out as cameras write them: header, directory, tag data, then the pixels, so that
// cutting the file short loses pixels but keeps the directory. Tag 273 (StripOffsets) is
// filled in to point at the pixels.
struct TiffEntry {
  std::uint16_t tag, type;
  std::uint32_t count;
  std::vector<std::uint8_t> data;  ///< little-endian values
};
std::vector<std::uint8_t> le(std::initializer_list<std::uint32_t> vs, int width) {
  std::vector<std::uint8_t> b;
  for (auto v : vs)
    for (int i = 0; i < width; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  return b;
}
std::vector<std::uint8_t> str(const std::string& s) {
  std::vector<std::uint8_t> b(s.begin(), s.end());
  b.push_back(0);
  return b;
}
std::vector<std::uint8_t> directoryFirstTiff(std::vector<TiffEntry> entries, const std::vector<std::uint8_t>& pixels) {
  std::sort(entries.begin(), entries.end(), [](auto& a, auto& b) { return a.tag < b.tag; });
  const std::uint32_t ifd_size = 2 + 12 * static_cast<std::uint32_t>(entries.size()) + 4;
  std::uint32_t extra = 8 + ifd_size;
  for (auto& e : entries) if (e.data.size() > 4) extra += static_cast<std::uint32_t>((e.data.size() + 1) & ~std::size_t{1});
  const std::uint32_t pixel_offset = extra;
  std::vector<std::uint8_t> out = {'I', 'I', 42, 0, 8, 0, 0, 0}, tail;
  auto put = [&](const std::vector<std::uint8_t>& v) { out.insert(out.end(), v.begin(), v.end()); };
  put(le({static_cast<std::uint32_t>(entries.size())}, 2));
  std::uint32_t next_extra = 8 + ifd_size;
  for (auto& e : entries) {
    if (e.tag == 273) e.data = le({pixel_offset}, 4);
    put(le({e.tag, e.type}, 2));
    put(le({e.count}, 4));
    if (e.data.size() <= 4) {
      std::vector<std::uint8_t> v = e.data;
      v.resize(4, 0);
      put(v);
    } else {
      put(le({next_extra}, 4));
      tail.insert(tail.end(), e.data.begin(), e.data.end());
      if (e.data.size() & 1) tail.push_back(0);
      next_extra += static_cast<std::uint32_t>((e.data.size() + 1) & ~std::size_t{1});
    }
  }
  put(le({0}, 4));
  put(tail);
  put(pixels);
  return out;
}
std::vector<std::uint8_t> directoryFirstDng(std::uint32_t w, std::uint32_t h) {
  std::vector<std::uint8_t> pixels;
  for (std::uint32_t y = 0; y < h; ++y)
    for (std::uint32_t x = 0; x < w; ++x) {
      const auto v = le({1000 + x * 60000 / w}, 2);
      pixels.insert(pixels.end(), v.begin(), v.end());
    }
  std::vector<std::uint8_t> matrix;
  for (int i = 0; i < 9; ++i) {
    const auto v = le({i % 4 == 0 ? 1u : 0u, 1u}, 4);
    matrix.insert(matrix.end(), v.begin(), v.end());
  }
  return directoryFirstTiff({{254, 4, 1, le({0}, 4)}, {256, 4, 1, le({w}, 4)}, {257, 4, 1, le({h}, 4)},
                             {258, 3, 1, le({16}, 2)}, {259, 3, 1, le({1}, 2)}, {262, 3, 1, le({32803}, 2)},
                             {271, 2, 10, str("RealBrush")}, {272, 2, 8, str("TestCam")}, {273, 4, 1, {}},
                             {277, 3, 1, le({1}, 2)}, {278, 4, 1, le({h}, 4)}, {279, 4, 1, le({w * h * 2}, 4)},
                             {284, 3, 1, le({1}, 2)}, {33421, 3, 2, le({2, 2}, 2)}, {33422, 1, 4, {0, 1, 1, 2}},
                             {50706, 1, 4, {1, 4, 0, 0}}, {50708, 2, 18, str("RealBrush TestCam")},
                             {50721, 10, 9, matrix}},
                            pixels);
}

std::vector<std::uint8_t> jpegWithSof(std::uint16_t w, std::uint16_t h) {
  std::vector<std::uint8_t> j = encode(".jpg", testPhoto(16, 16, 1));
  for (std::size_t i = 2; i + 9 < j.size(); ++i)
    if (j[i] == 0xFF && j[i + 1] == 0xC0) {
      j[i + 5] = static_cast<std::uint8_t>(h >> 8); j[i + 6] = static_cast<std::uint8_t>(h);
      j[i + 7] = static_cast<std::uint8_t>(w >> 8); j[i + 8] = static_cast<std::uint8_t>(w);
      break;
    }
  return j;
}

}  // namespace

// --- formats ------------------------------------------------------------------------------------

TEST(Import, JpegIsStoredWithItsOriginalBytesAndSize) {
  TestLibrary t;
  TempDir d("jpeg");
  const auto bytes = encode(".jpg", testPhoto(120, 80, 1));
  writeBytes(d / "a.jpg", bytes);
  const auto o = rc::importFile(t.lib, t.medium, d / "a.jpg");
  ASSERT_EQ(o.status, Status::Imported) << o.message;
  const auto c = t.lib.capture(*o.capture_id);
  EXPECT_EQ(c.bytes, bytes);
  EXPECT_EQ(c.format, "jpeg");
  EXPECT_EQ(c.width, 120);
  EXPECT_EQ(c.height, 80);
  EXPECT_EQ(c.source, "file");
  EXPECT_EQ(c.original_name, "a.jpg");
  EXPECT_EQ(c.sha256, rc::sha256Hex(bytes));
  const cv::Mat img = rc::decodeCapture(t.lib, c.id);
  EXPECT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.size(), cv::Size(120, 80));
}

TEST(Import, PngDecodesPixelExact) {
  TestLibrary t;
  TempDir d("png");
  const cv::Mat src = testPhoto(50, 30, 2);
  writeBytes(d / "b.png", encode(".png", src));
  const auto o = rc::importFile(t.lib, t.medium, d / "b.png");
  ASSERT_EQ(o.status, Status::Imported) << o.message;
  EXPECT_EQ(t.lib.capture(*o.capture_id, false).format, "png");
  const cv::Mat img = rc::decodeCapture(t.lib, *o.capture_id);
  EXPECT_EQ(cv::norm(img, src, cv::NORM_INF), 0.0);
}

TEST(Import, Tiff8And16BitKeepTheirDepth) {
  TestLibrary t;
  TempDir d("tiff");
  const cv::Mat src8 = testPhoto(64, 40, 3);
  const cv::Mat src16 = testPhoto(64, 40, 4, CV_16U) + cv::Scalar(7, 3, 1);  // values that are not multiples of 257
  writeBytes(d / "c8.tif", encode(".tiff", src8));
  writeBytes(d / "c16.tif", encode(".tiff", src16));
  const auto o8 = rc::importFile(t.lib, t.medium, d / "c8.tif");
  const auto o16 = rc::importFile(t.lib, t.medium, d / "c16.tif");
  ASSERT_EQ(o8.status, Status::Imported) << o8.message;
  ASSERT_EQ(o16.status, Status::Imported) << o16.message;
  const cv::Mat i8 = rc::decodeCapture(t.lib, *o8.capture_id);
  const cv::Mat i16 = rc::decodeCapture(t.lib, *o16.capture_id);
  EXPECT_EQ(i8.type(), CV_8UC3);
  EXPECT_EQ(i16.type(), CV_16UC3);
  EXPECT_EQ(cv::norm(i8, src8, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(i16, src16, cv::NORM_INF), 0.0);
  const auto meta = nlohmann::json::parse(t.lib.capture(*o16.capture_id, false).metadata_json);
  EXPECT_EQ(meta.at("bits_per_sample"), 16);
}

TEST(Import, DngRawIsDevelopedByLibrawAndKeepsCameraMetadata) {
  TestLibrary t;
  TempDir d("raw");
  const auto bytes = makeDng(d / "shot.dng", 64, 48);
  const auto o = rc::importFile(t.lib, t.medium, d / "shot.dng");
  ASSERT_EQ(o.status, Status::Imported) << o.message;
  const auto c = t.lib.capture(*o.capture_id);
  EXPECT_EQ(c.format, "raw");
  EXPECT_EQ(c.bytes, bytes);  // the RAW itself, not a developed copy
  EXPECT_EQ(c.width, 64);
  EXPECT_EQ(c.height, 48);
  EXPECT_NE(c.camera_model.find("TestCam"), std::string::npos) << c.camera_model;
  const auto meta = nlohmann::json::parse(c.metadata_json);
  EXPECT_EQ(meta.at("make"), "RealBrush");
  const cv::Mat img = rc::decodeCapture(t.lib, c.id);
  ASSERT_EQ(img.type(), CV_16UC3);
  ASSERT_EQ(img.size(), cv::Size(64, 48));
  // The sensor data ramps up left to right; the developed image must too.
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  EXPECT_LT(cv::mean(grey.colRange(0, 8))[0] * 2, cv::mean(grey.colRange(56, 64))[0]);
}

TEST(Import, ExifOrientationSixTurnsThePhotoClockwise) {
  TestLibrary t;
  TempDir d("exif");
  cv::Mat src(40, 60, CV_8UC3, cv::Scalar(235, 235, 235));
  src(cv::Rect(0, 0, 12, 12)).setTo(cv::Scalar(0, 0, 255));  // red block at the stored top-left
  writeBytes(d / "rot.jpg", jpegWithExif(src, 6));
  const auto o = rc::importFile(t.lib, t.medium, d / "rot.jpg");
  ASSERT_EQ(o.status, Status::Imported) << o.message;
  const auto c = t.lib.capture(*o.capture_id, false);
  EXPECT_EQ(c.width, 40);  // as displayed
  EXPECT_EQ(c.height, 60);
  const cv::Mat img = rc::decodeCapture(t.lib, c.id);
  ASSERT_EQ(img.size(), cv::Size(40, 60));
  // Turned 90 degrees clockwise, the stored top-left lands top-right.
  const cv::Vec3b tr = img.at<cv::Vec3b>(5, 34), tl = img.at<cv::Vec3b>(5, 5);
  EXPECT_GT(tr[2], 200);
  EXPECT_LT(tr[1], 60);
  EXPECT_GT(tl[1], 200);
}

TEST(Import, ExifCameraMetadataIsKept) {
  TestLibrary t;
  TempDir d("meta");
  writeBytes(d / "m.jpg", jpegWithExif(testPhoto(32, 24, 5), 1, "Canon", "Canon EOS Test", 400));
  const auto o = rc::importFile(t.lib, t.medium, d / "m.jpg");
  ASSERT_EQ(o.status, Status::Imported) << o.message;
  const auto c = t.lib.capture(*o.capture_id, false);
  EXPECT_EQ(c.camera_model, "Canon EOS Test");
  EXPECT_EQ(c.taken_at, "2026-12-13T10:20:30");
  const auto meta = nlohmann::json::parse(c.metadata_json);
  EXPECT_EQ(meta.at("make"), "Canon");
  EXPECT_EQ(meta.at("iso"), "400");
  EXPECT_EQ(meta.at("exposure_time"), "1/125 sec.");
}

TEST(Import, SameBytesTwiceAreSkippedAsDuplicateWithAMessage) {
  TestLibrary t;
  TempDir d("dup");
  const auto bytes = encode(".png", testPhoto(20, 20, 6));
  writeBytes(d / "first.png", bytes);
  writeBytes(d / "copy-of-first.png", bytes);
  const auto a = rc::importFile(t.lib, t.medium, d / "first.png");
  const auto b = rc::importFile(t.lib, t.medium, d / "copy-of-first.png");
  ASSERT_EQ(a.status, Status::Imported) << a.message;
  ASSERT_EQ(b.status, Status::Duplicate) << b.message;
  EXPECT_EQ(b.capture_id, a.capture_id);
  EXPECT_NE(b.message.find("copy-of-first.png"), std::string::npos) << b.message;
  EXPECT_NE(b.message.find("already"), std::string::npos) << b.message;
  EXPECT_EQ(t.lib.captures(t.medium).size(), 1u);
}

TEST(Import, FolderImportsImagesInNameOrderAndReportsProgress) {
  TestLibrary t;
  TempDir d("folder");
  writeBytes(d / "03.png", encode(".png", testPhoto(20, 20, 7)));
  writeBytes(d / "01.jpg", encode(".jpg", testPhoto(20, 20, 8)));
  writeBytes(d / "02.tif", encode(".tiff", testPhoto(20, 20, 9)));
  writeBytes(d / "notes.txt", {'h', 'i'});
  std::vector<std::pair<int, int>> progress;
  rc::ImportOptions opt;
  opt.progress = [&](int done, int total, const fs::path&) { progress.emplace_back(done, total); };
  const auto out = rc::importFiles(t.lib, t.medium, {d.path()}, opt);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].file.filename(), "01.jpg");
  EXPECT_EQ(out[1].file.filename(), "02.tif");
  EXPECT_EQ(out[2].file.filename(), "03.png");
  for (const auto& o : out) EXPECT_EQ(o.status, Status::Imported) << o.message;
  EXPECT_EQ(progress, (std::vector<std::pair<int, int>>{{1, 3}, {2, 3}, {3, 3}}));
  std::ostringstream bar;
  rc::drawProgressBar(bar, 2, 4, "x.png");
  EXPECT_NE(bar.str().find("[###############...............]"), std::string::npos) << bar.str();
}

// --- bad input -----------------------------------------------------------------------------------

struct BadCase {
  std::string name;
  std::vector<std::uint8_t> bytes;
  std::string expect;  ///< part of the message
};

TEST(Import, BadInputCorpusFailsNamingTheFileAndLeavesTheLibraryUnchanged) {
  TestLibrary t;
  TempDir d("bad");
  const auto good_jpeg = encode(".jpg", testPhoto(64, 64, 10));
  const auto good_png = encode(".png", testPhoto(64, 64, 11));
  const auto good_tiff16 = encode(".tiff", testPhoto(64, 64, 12, CV_16U));
  const auto good_lzw = encode(".tiff", testPhoto(64, 64, 13));  // OpenCV writes LZW
  const auto good_dng = directoryFirstDng(64, 48);
  std::vector<BadCase> cases = {
      {"empty.png", {}, "empty"},
      {"text.jpg", {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'}, "not a photo"},
      {"truncated.jpg", {good_jpeg.begin(), good_jpeg.begin() + static_cast<long>(good_jpeg.size() / 2)}, "truncated"},
      {"header-only.jpg", {good_jpeg.begin(), good_jpeg.begin() + 40}, "JPEG"},
      {"truncated.png", {good_png.begin(), good_png.begin() + static_cast<long>(good_png.size() / 2)}, "png"},
      {"zero.png", pngHeaderOnly(0, 0), "0x0"},
      {"huge.png", pngHeaderOnly(100000, 100000), "100000x100000"},
      {"huge.jpg", jpegWithSof(60000, 60000), "limit"},
      {"tall.png", pngHeaderOnly(100, 20000), "16384"},
      {"pixels.png", pngHeaderOnly(15000, 15000), "MP"},
      {"truncated16.tif", {good_tiff16.begin(), good_tiff16.begin() + static_cast<long>(good_tiff16.size() / 3)}, "TIFF"},
      // width, height, bits, spp, strip offsets/counts pointing nowhere: absurd tag values
      {"absurd-spp.tif", tiffWithTags({{256, 4, 64}, {257, 4, 64}, {258, 3, 8}, {262, 3, 2}, {273, 4, 200}, {277, 3, 60000}, {279, 4, 12288}}), "TIFF"},
      {"absurd-bits.tif", tiffWithTags({{256, 4, 64}, {257, 4, 64}, {258, 3, 999}, {262, 3, 1}, {273, 4, 200}, {277, 3, 1}, {279, 4, 4096}}), "TIFF"},
      {"absurd-size.tif", tiffWithTags({{256, 4, 100000}, {257, 4, 100000}, {258, 3, 8}, {262, 3, 1}, {273, 4, 200}, {277, 3, 1}, {279, 4, 4096}}), "100000x100000"},
      {"strips-past-end.tif", tiffWithTags({{256, 4, 256}, {257, 4, 256}, {258, 3, 8}, {262, 3, 1}, {273, 4, 0x7fffff00u}, {277, 3, 1}, {279, 4, 65536}}), "TIFF"},
      {"truncated-lzw.tif", {good_lzw.begin(), good_lzw.begin() + static_cast<long>(good_lzw.size() * 2 / 3)}, "TIFF"},
      {"truncated.dng", {good_dng.begin(), good_dng.begin() + static_cast<long>(good_dng.size() / 2)}, "truncated RAW"},
      {"garbage.dng", [] { std::vector<std::uint8_t> b = {'I', 'I', 42, 0, 8, 0, 0, 0}; b.resize(300, 0xEE); return b; }(), "RAW"},
  };
  for (const auto& c : cases) writeBytes(d / c.name, c.bytes);
  // The directory-first DNG itself is fine: only its cut-short copy is bad.
  ASSERT_NO_THROW(rc::decodePhoto(good_dng, "good.dng"));
  const auto before = t.lib.stats(t.medium);
  for (const auto& c : cases) {
    const auto o = rc::importFile(t.lib, t.medium, d / c.name);
    EXPECT_EQ(o.status, Status::Failed) << c.name << ": " << o.message;
    EXPECT_NE(o.message.find((d / c.name).string()), std::string::npos) << "message must name the file: " << o.message;
    EXPECT_NE(o.message.find(c.expect), std::string::npos) << c.name << ": " << o.message;
  }
  const auto missing = rc::importFile(t.lib, t.medium, d / "no-such.jpg");
  EXPECT_EQ(missing.status, Status::Failed);
  EXPECT_NE(missing.message.find("no such file"), std::string::npos) << missing.message;
  EXPECT_EQ(t.lib.stats(t.medium).captures, before.captures);
  EXPECT_TRUE(t.lib.captures(t.medium).empty());
  // A good file after all that still imports: the failures left nothing half-done.
  writeBytes(d / "good.png", good_png);
  EXPECT_EQ(rc::importFile(t.lib, t.medium, d / "good.png").status, Status::Imported);
}

TEST(Import, HeaderLimitsAreCheckedBeforeDecoding) {
  // 100000 x 100000 would be 30 GB of pixels: the header check must refuse it first.
  const auto png = pngHeaderOnly(100000, 100000);
  try {
    rc::decodePhoto(png, "huge.png");
    FAIL() << "decoded a 100000x100000 header";
  } catch (const rc::ImportError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.png: image is 100000x100000 pixels, over the 16384 px per side limit"),
              std::string::npos)
        << e.what();
  }
  rc::DecodeLimits tight;
  tight.max_side = 50;
  EXPECT_THROW(rc::readPhotoHeader(encode(".png", testPhoto(64, 20, 1)), "x.png", tight), rc::ImportError);
  EXPECT_NO_THROW(rc::readPhotoHeader(encode(".png", testPhoto(40, 20, 1)), "x.png", tight));
}
