#include "helpers.hpp"

#include <fstream>
#include <random>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <sqlite3.h>
#include <stdlib.h>

#include "library_impl.hpp"
#include "migrations.hpp"

namespace rbtest {

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "rbdb-test-XXXXXX").string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  dir_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

cv::Mat noiseImage(int w, int h, int type, std::uint64_t seed) {
  cv::Mat m(h, w, type);
  cv::RNG rng(seed);
  double hi = CV_MAT_DEPTH(type) == CV_16U ? 65536 : 256;
  rng.fill(m, cv::RNG::UNIFORM, 0, hi);
  return m;
}

std::vector<std::uint8_t> photoBytes(const std::string& ext, int w, int h, std::uint64_t seed) {
  std::vector<std::uint8_t> out;
  if (!cv::imencode(ext, noiseImage(w, h, CV_8UC3, seed), out)) throw std::runtime_error("imencode");
  return out;
}

std::vector<std::uint8_t> readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void writeFile(const std::filesystem::path& p, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void rawExec(const std::filesystem::path& file, const std::string& sql) {
  sqlite3* db = nullptr;
  if (sqlite3_open(file.c_str(), &db) != SQLITE_OK) throw std::runtime_error("sqlite3_open");
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  if (rc != SQLITE_OK) throw std::runtime_error("rawExec: " + msg);
}

void makeOldLibrary(const std::filesystem::path& file, int version) {
  namespace detail = realbrush::db::detail;
  std::string sql = "PRAGMA application_id = " + std::to_string(realbrush::db::kApplicationId) + ";";
  for (int v = 1; v <= version; ++v) sql += detail::migrations()[static_cast<std::size_t>(v - 1)].sql;
  sql += "PRAGMA user_version = " + std::to_string(version) + ";";
  rawExec(file, sql);
}

Small fillSmall(realbrush::db::Library& lib, const std::string& medium, std::uint64_t seed) {
  using namespace realbrush::db;
  Small s;
  s.medium = lib.addMedium({0, medium, "test medium", ""});
  Capture c;
  c.medium_id = s.medium;
  c.bytes = photoBytes(".png", 64, 48, seed);
  c.format = "png";
  c.width = 64;
  c.height = 48;
  c.original_name = medium + "-sheet.png";
  s.capture = lib.addCapture(c);
  Exemplar e;
  e.medium_id = s.medium;
  e.capture_id = s.capture;
  e.name = medium + "-01";
  e.annotation.region = {4, 4, 32, 20};
  e.annotation.spine = {{5, 10}, {30, 12}};
  s.exemplar = lib.addExemplar(e);
  return s;
}

}  // namespace rbtest
