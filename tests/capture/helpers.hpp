// Shared helpers for capture tests: temp folders, files and small synthetic photos.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/db/library.hpp"

namespace capture_test {

namespace fs = std::filesystem;

/// A fresh folder removed at scope end.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static std::atomic<int> counter{0};
    path_ = fs::temp_directory_path() /
            ("rbcap-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

inline void writeBytes(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

inline std::vector<std::uint8_t> readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::vector<std::uint8_t> encode(const std::string& ext, const cv::Mat& img, const std::vector<int>& params = {}) {
  std::vector<std::uint8_t> out;
  cv::imencode(ext, img, out, params);
  return out;
}

/// A photo-like test image: paper-coloured, a dark diagonal stroke, seeded noise.
inline cv::Mat testPhoto(int w, int h, int seed, int depth = CV_8U) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(225, 230, 235));
  cv::line(img, cv::Point(w / 8, h / 4), cv::Point(w * 7 / 8, h * 3 / 4), cv::Scalar(40, 50, 120), std::max(2, h / 10));
  cv::Mat noise(h, w, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(noise, cv::RNG::UNIFORM, 0, 12);
  img -= noise;
  if (depth == CV_16U) img.convertTo(img, CV_16U, 257.0);
  return img;
}

/// A library file with one medium.
struct TestLibrary {
  TempDir dir{"lib"};
  fs::path file = dir / "test.rblib";
  realbrush::db::Library lib = realbrush::db::Library::create(file);
  std::int64_t medium = [this] {
    realbrush::db::Medium m;
    m.name = "ink";
    return lib.addMedium(m);
  }();
};

}  // namespace capture_test
