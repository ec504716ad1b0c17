// Shared helpers for the samples tests.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include "realbrush/samples/ground_truth.hpp"
#include "realbrush/samples/maker.hpp"
#include "simple_extraction.hpp"

namespace realbrush::samples::testing {

inline std::vector<std::uint8_t> fileBytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Directories this process made, removed when it exits.
struct TempDirs {
  std::vector<std::filesystem::path> dirs;
  ~TempDirs() {
    std::error_code ec;
    for (const auto& d : dirs) std::filesystem::remove_all(d, ec);
  }
};
inline TempDirs& tempDirs() {
  static TempDirs t;
  return t;
}

/// A fresh, empty directory under the system temp dir, named for the test and this process
/// (ctest runs tests of one suite in parallel processes).
inline std::filesystem::path freshDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("rb-samples-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  tempDirs().dirs.push_back(dir);
  return dir;
}

/// The quick sample set: the one the samples.make_quick fixture made (RB_SAMPLES_QUICK_DIR),
/// or, when run outside ctest, one made here once per process.
inline const SampleManifest& quickSamples() {
  static const SampleManifest m = [] {
    if (const char* dir = std::getenv("RB_SAMPLES_QUICK_DIR")) return readManifest(dir);
    MakeOptions o;
    o.out = freshDir("quick");
    o.quick = true;
    makeSamples(o);
    return readManifest(o.out);  // what tests compare with is what is on disk
  }();
  return m;
}

inline cv::Mat photoRegion(const SampleManifest& m, const SampleExemplar& e) {
  cv::Mat photo = cv::imread((m.dir / e.photo_file).string(), cv::IMREAD_COLOR);
  return photo(e.region).clone();
}

/// Lab b* (negative = blue) of a white-balanced crop, CV_32F.
inline cv::Mat blueness(const cv::Mat& bgr8) {
  cv::Mat b;
  cv::extractChannel(whiteBalancedLab(bgr8), b, 2);
  return b;
}

}  // namespace realbrush::samples::testing
