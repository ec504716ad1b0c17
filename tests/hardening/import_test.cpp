// Issue 18, capture side: a photo and what it asked for commit together; JPEG bombs and JPEGs
// cut short are refused at import, naming the file and the limit.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "realbrush/capture/import.hpp"
#include "realbrush/db/library.hpp"

namespace rc = realbrush::capture;
namespace db = realbrush::db;
namespace fs = std::filesystem;

namespace {
struct Tmp {
  fs::path dir = fs::temp_directory_path() / ("rb-hardening-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Tmp() { fs::create_directories(dir); }
  ~Tmp() { std::error_code ec; fs::remove_all(dir, ec); }
};
std::vector<std::uint8_t> photo(int w, int h) {
  cv::Mat m(h, w, CV_8UC3);
  cv::randu(m, 0, 255);
  std::vector<std::uint8_t> out;
  cv::imencode(".jpg", m, out, {cv::IMWRITE_JPEG_QUALITY, 90});
  return out;
}
void write(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
}  // namespace

TEST(HardeningImport, PhotoAndItsExemplarCommitTogether) {
  Tmp t;
  auto lib = db::Library::create(t.dir / "lib.rblib");
  const auto mid = lib.addMedium({0, "ink", "", ""});
  write(t.dir / "a.jpg", photo(64, 48));
  rc::ImportOptions o;
  o.exemplar_role = "shape";
  o.with_capture = [&](std::int64_t) { throw db::Error("killed between capture and exemplar"); };
  const auto failed = rc::importFile(lib, mid, t.dir / "a.jpg", o);
  EXPECT_EQ(failed.status, rc::ImportOutcome::Status::Failed);
  EXPECT_TRUE(lib.captures(mid).empty()) << "the capture was committed without what it asked for";
  o.with_capture = [&](std::int64_t c) {
    db::Exemplar e;
    e.medium_id = mid;
    e.capture_id = c;
    e.name = "a";
    e.annotation.region = {0, 0, 64, 48};
    lib.addExemplar(e);
  };
  const auto ok = rc::importFile(lib, mid, t.dir / "a.jpg", o);
  ASSERT_EQ(ok.status, rc::ImportOutcome::Status::Imported) << ok.message;
  EXPECT_EQ(lib.exemplarIdsOfCapture(*ok.capture_id).size(), 1u);
  EXPECT_NE(lib.capture(*ok.capture_id).metadata_json.find("\"exemplar_role\":\"shape\""), std::string::npos);
  EXPECT_TRUE(lib.check().empty());
}

TEST(HardeningImport, TruncatedJpegWithAnEndMarkerIsRefused) {
  Tmp t;
  auto lib = db::Library::create(t.dir / "lib.rblib");
  const auto mid = lib.addMedium({0, "ink", "", ""});
  auto b = photo(320, 240);
  b.resize(b.size() / 2);
  b.insert(b.end(), {0xFF, 0xD9});
  write(t.dir / "cut.jpg", b);
  const auto o = rc::importFile(lib, mid, t.dir / "cut.jpg");
  EXPECT_EQ(o.status, rc::ImportOutcome::Status::Failed);
  EXPECT_NE(o.message.find("cut.jpg: jpeg is truncated or corrupt"), std::string::npos) << o.message;
  EXPECT_TRUE(lib.captures(mid).empty());
}

TEST(HardeningImport, TinyJpegClaimingHugeDimensionsIsRefusedQuickly) {
  Tmp t;
  auto lib = db::Library::create(t.dir / "lib.rblib");
  const auto mid = lib.addMedium({0, "ink", "", ""});
  auto b = photo(16, 16);
  for (std::size_t i = 2; i + 9 < b.size(); ++i)
    if (b[i] == 0xFF && b[i + 1] == 0xC0) {
      b[i + 5] = 7500 >> 8, b[i + 6] = 7500 & 255, b[i + 7] = 16000 >> 8, b[i + 8] = 16000 & 255;
      break;
    }
  write(t.dir / "bomb.jpg", b);
  const auto t0 = std::chrono::steady_clock::now();
  const auto o = rc::importFile(lib, mid, t.dir / "bomb.jpg");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  EXPECT_EQ(o.status, rc::ImportOutcome::Status::Failed);
  EXPECT_NE(o.message.find("16000x7500 claims pixels per byte"), std::string::npos) << o.message;
}
