// Shared test helpers: a temp directory per test and small synthetic images.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/db/library.hpp"

namespace rbtest {

/// The message of the realbrush::db::Error fn throws, or "<no error>".
inline std::string errorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const realbrush::db::Error& e) {
    return e.what();
  }
  return "<no error>";
}

/// A fresh directory under $TMPDIR, removed with everything in it at the end of the test.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::filesystem::path operator/(const std::string& name) const { return dir_ / name; }
  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

/// Seeded noise image, 8- or 16-bit, 1/3/4 channels.
cv::Mat noiseImage(int w, int h, int type, std::uint64_t seed);
/// JPEG/PNG bytes of a seeded noise photo, unique per seed.
std::vector<std::uint8_t> photoBytes(const std::string& ext, int w, int h, std::uint64_t seed);
/// Reads / writes a whole file.
std::vector<std::uint8_t> readFile(const std::filesystem::path& p);
void writeFile(const std::filesystem::path& p, const std::vector<std::uint8_t>& bytes);
/// Runs sqlite SQL directly on a file (no RealBrush checks): for building hostile fixtures.
void rawExec(const std::filesystem::path& file, const std::string& sql);
/// A library file at schema `version`, made with the SQL of steps 1..version as an older
/// build did (empty; application_id set).
void makeOldLibrary(const std::filesystem::path& file, int version);
/// A small library: one medium "oil" with one capture and a shape exemplar.
struct Small {
  std::int64_t medium = 0, capture = 0, exemplar = 0;
};
Small fillSmall(realbrush::db::Library& lib, const std::string& medium = "oil", std::uint64_t seed = 1);

}  // namespace rbtest
