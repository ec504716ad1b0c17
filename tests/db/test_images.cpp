// Image blob codec: lossless round trips, header peeking, limits checked before decoding.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "helpers.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;
using rbtest::errorOf;

namespace {

void putBe32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  b[at] = v >> 24; b[at + 1] = (v >> 16) & 255; b[at + 2] = (v >> 8) & 255; b[at + 3] = v & 255;
}

}  // namespace

TEST(ImageCodec, PngRoundTripIsLosslessForEveryDepthAndChannelCount) {
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4}) {
    cv::Mat img = rbtest::noiseImage(37, 23, type, 7 + type);
    auto png = encodePng(img);
    cv::Mat back = decodeImage(png, {}, "test");
    ASSERT_EQ(back.type(), type);
    ASSERT_EQ(back.size(), img.size());
    EXPECT_EQ(cv::norm(img, back, cv::NORM_INF), 0.0) << "type " << type;
  }
}

TEST(ImageCodec, EncodePngRefusesFloatAndTwoChannelImages) {
  EXPECT_THROW(encodePng(cv::Mat(4, 4, CV_32FC1, 0.5f)), Error);
  EXPECT_THROW(encodePng(cv::Mat(4, 4, CV_8UC2, cv::Scalar(1, 2))), Error);
  EXPECT_THROW(encodePng(cv::Mat()), Error);
}

TEST(ImageCodec, PeekReadsPngJpegAndTiffDimensions) {
  for (const char* ext : {".png", ".jpg", ".tiff"}) {
    auto bytes = rbtest::photoBytes(ext, 123, 45, 3);
    auto h = peekImageHeader(bytes);
    ASSERT_TRUE(h) << ext;
    EXPECT_EQ(h->width, 123) << ext;
    EXPECT_EQ(h->height, 45) << ext;
  }
  EXPECT_EQ(peekImageHeader(rbtest::photoBytes(".jpg", 8, 8, 1))->format, "jpeg");
  EXPECT_EQ(peekImageHeader(rbtest::photoBytes(".tiff", 8, 8, 1))->format, "tiff");
  // Big-endian TIFF too.
  std::vector<std::uint8_t> mm = {'M', 'M', 0, 42, 0, 0, 0, 8, 0, 2,
                                  1, 0, 0, 4, 0, 0, 0, 1, 0, 0, 0x01, 0x2c,   // width LONG 300
                                  1, 1, 0, 3, 0, 0, 0, 1, 0, 200, 0, 0};      // height SHORT 200
  auto h = peekImageHeader(mm);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->width, 300);
  EXPECT_EQ(h->height, 200);
}

TEST(ImageCodec, PeekGivesNothingForUnknownOrTooShortData) {
  EXPECT_FALSE(peekImageHeader({}));
  EXPECT_FALSE(peekImageHeader({'G', 'I', 'F', '8', '9', 'a'}));
  auto png = encodePng(cv::Mat(4, 4, CV_8UC1, cv::Scalar(9)));
  png.resize(20);  // cut inside IHDR
  EXPECT_FALSE(peekImageHeader(png));
}

TEST(ImageCodec, HugeDimensionsInPngHeaderAreRefusedBeforeDecoding) {
  auto png = encodePng(cv::Mat(4, 4, CV_8UC1, cv::Scalar(9)));
  putBe32(png, 16, 100000);
  putBe32(png, 20, 100000);
  std::string msg = errorOf([&] { decodeImage(png, {}, "lib.rblib: exemplar 3 'x': derived 'uv'"); });
  EXPECT_NE(msg.find("lib.rblib: exemplar 3 'x': derived 'uv'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("100000x100000"), std::string::npos) << msg;
  EXPECT_NE(msg.find("16384 px limit"), std::string::npos) << msg;
}

TEST(ImageCodec, PixelCountLimitAppliesWhenEachSideIsAllowed) {
  BlobLimits lim;
  lim.max_image_pixels = 100;
  auto png = encodePng(cv::Mat(11, 10, CV_8UC1, cv::Scalar(1)));
  std::string msg = errorOf([&] { decodeImage(png, lim, "m"); });
  EXPECT_NE(msg.find("over the 100 pixel limit"), std::string::npos) << msg;
}

TEST(ImageCodec, BlobOverTheSizeLimitIsRefused) {
  BlobLimits lim;
  lim.max_blob_bytes = 1000;
  auto png = encodePng(rbtest::noiseImage(64, 64, CV_8UC3, 5));
  ASSERT_GT(png.size(), 1000u);
  std::string msg = errorOf([&] { decodeImage(png, lim, "blob"); });
  EXPECT_NE(msg.find("over the 1000 byte limit"), std::string::npos) << msg;
}

TEST(ImageCodec, TruncatedPngGivesAClearErrorNotACrash) {
  auto png = encodePng(rbtest::noiseImage(64, 64, CV_8UC3, 5));
  for (std::size_t keep : {std::size_t{30}, png.size() / 2, png.size() - 13}) {
    std::vector<std::uint8_t> cut(png.begin(), png.begin() + static_cast<long>(keep));
    std::string msg = errorOf([&] { decodeImage(cut, {}, "capture 4"); });
    EXPECT_NE(msg.find("capture 4: png does not decode"), std::string::npos) << keep << ": " << msg;
  }
}

TEST(ImageCodec, ZeroSizedHeaderAndUnknownFormatAreRefused) {
  auto png = encodePng(cv::Mat(4, 4, CV_8UC1, cv::Scalar(9)));
  putBe32(png, 16, 0);
  EXPECT_NE(errorOf([&] { decodeImage(png, {}, "z"); }).find("claims 0x4"), std::string::npos);
  std::vector<std::uint8_t> bmp = {'B', 'M', 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_NE(errorOf([&] { decodeImage(bmp, {}, "b"); }).find("not a PNG, JPEG or TIFF"), std::string::npos);
  EXPECT_NE(errorOf([&] { decodeImage({}, {}, "e"); }).find("empty"), std::string::npos);
}

TEST(ImageCodec, BadInputCorpusFilesAllFailCleanly) {
  namespace fs = std::filesystem;
  int seen = 0;
  for (const auto& entry : fs::directory_iterator(REALBRUSH_BAD_CORPUS)) {
    if (entry.path().extension() != ".png" && entry.path().extension() != ".jpg" &&
        entry.path().extension() != ".tiff")
      continue;
    ++seen;
    auto bytes = rbtest::readFile(entry.path());
    EXPECT_THROW(decodeImage(bytes, {}, entry.path().filename().string()), Error) << entry.path();
  }
  EXPECT_GE(seen, 3);
}

TEST(ImageCodec, TruncatedJpegIsRefusedThoughLibjpegWouldFillItWithGrey) {
  auto jpg = rbtest::photoBytes(".jpg", 64, 64, 9);
  EXPECT_NO_THROW(decodeImage(jpg, {}, "whole"));
  std::vector<std::uint8_t> cut(jpg.begin(), jpg.begin() + static_cast<long>(jpg.size() / 2));
  std::string msg = errorOf([&] { decodeImage(cut, {}, "capture 9 'a.jpg'"); });
  EXPECT_NE(msg.find("capture 9 'a.jpg': jpeg is truncated"), std::string::npos) << msg;
  // A camera trailer after the end marker is fine.
  auto trailer = jpg;
  trailer.insert(trailer.end(), 500, 0x00);
  EXPECT_NO_THROW(decodeImage(trailer, {}, "trailer"));
}
