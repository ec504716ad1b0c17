// Files from elsewhere: garbage, empty, truncated, foreign or hostile schemas, flipped bytes.
// Each is refused with an Error naming the file, never a crash.
#include <gtest/gtest.h>

#include <random>

#include "helpers.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;
using rbtest::TempDir;

namespace {

std::string openError(const std::filesystem::path& p) {
  try {
    Library::open(p);
  } catch (const Error& e) {
    return e.what();
  }
  return "<opened>";
}

std::filesystem::path goodLibrary(const TempDir& dir, const std::string& name, int captures = 3) {
  auto path = dir / name;
  auto lib = Library::create(path);
  auto s = rbtest::fillSmall(lib);
  for (int i = 0; i < captures; ++i) {
    Capture c;
    c.medium_id = s.medium;
    c.bytes = rbtest::photoBytes(".png", 48, 48, 100 + i);
    c.format = "png";
    c.original_name = "extra-" + std::to_string(i) + ".png";
    lib.addCapture(c);
  }
  lib.replaceDerived(s.exemplar, {{"uv", rbtest::noiseImage(32, 20, CV_16UC3, 5), ""}}, ExemplarState::Extracted);
  return path;
}

#define EXPECT_HAS(msg, text) EXPECT_NE((msg).find(text), std::string::npos) << "message: " << (msg)

}  // namespace

TEST(HostileFiles, EmptyFileIsRefused) {
  TempDir dir;
  rbtest::writeFile(dir / "empty.rblib", {});
  EXPECT_HAS(openError(dir / "empty.rblib"), "empty.rblib is not a RealBrush library (empty file)");
}

TEST(HostileFiles, GarbageFileIsRefusedAsNotSqlite) {
  TempDir dir;
  std::mt19937 rng(42);
  std::vector<std::uint8_t> junk(10000);
  for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
  rbtest::writeFile(dir / "junk.rblib", junk);
  EXPECT_HAS(openError(dir / "junk.rblib"), "junk.rblib is not a RealBrush library (not an SQLite file)");
  rbtest::writeFile(dir / "short.rblib", {'S', 'Q', 'L'});
  EXPECT_HAS(openError(dir / "short.rblib"), "not an SQLite file");
}

TEST(HostileFiles, ADirectoryIsRefused) {
  TempDir dir;
  std::filesystem::create_directory(dir / "d.rblib");
  EXPECT_HAS(openError(dir / "d.rblib"), "d.rblib: not a regular file");
}

TEST(HostileFiles, TruncatedLibraryIsRefusedWithoutACrash) {
  TempDir dir;
  auto path = goodLibrary(dir, "a.rblib", 20);
  auto bytes = rbtest::readFile(path);
  ASSERT_GT(bytes.size(), 40000u);
  for (std::size_t keep : {std::size_t{50}, std::size_t{4096}, bytes.size() / 2, bytes.size() - 4096}) {
    auto cut = dir / ("cut-" + std::to_string(keep) + ".rblib");
    rbtest::writeFile(cut, std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + static_cast<long>(keep)));
    std::string msg = openError(cut);
    EXPECT_HAS(msg, cut.string()) ;
    EXPECT_NE(msg, "<opened>") << keep;
  }
}

TEST(HostileFiles, SqliteFileOfAnotherProgramIsRefused) {
  TempDir dir;
  rbtest::rawExec(dir / "other.db", "CREATE TABLE photos (id INTEGER PRIMARY KEY, path TEXT)");
  EXPECT_HAS(openError(dir / "other.db"), "other.db is not a RealBrush library (application_id 0x00000000)");
}

TEST(HostileFiles, ExtraTriggerIsRefusedAsHostileSchema) {
  TempDir dir;
  auto path = goodLibrary(dir, "a.rblib");
  rbtest::rawExec(path, "CREATE TRIGGER t AFTER INSERT ON media BEGIN DELETE FROM captures; END");
  EXPECT_HAS(openError(path), "a.rblib: hostile or foreign schema: unexpected trigger 't'");
}

TEST(HostileFiles, ViewCallingFunctionsIsRefused) {
  TempDir dir;
  auto path = goodLibrary(dir, "a.rblib");
  rbtest::rawExec(path, "CREATE VIEW v AS SELECT randomblob(1000000000), load_extension('evil')");
  EXPECT_HAS(openError(path), "hostile or foreign schema: unexpected view 'v'");
}

TEST(HostileFiles, TableWithAlteredSqlIsRefused) {
  TempDir dir;
  auto path = goodLibrary(dir, "a.rblib");
  rbtest::rawExec(path, "ALTER TABLE media ADD COLUMN evil BLOB DEFAULT x'00'");
  EXPECT_HAS(openError(path), "hostile or foreign schema: table 'media' differs from schema version");
  auto path2 = goodLibrary(dir, "b.rblib");
  rbtest::rawExec(path2, "CREATE TABLE extra (x)");
  EXPECT_HAS(openError(path2), "unexpected table 'extra'");
}

TEST(HostileFiles, MissingTableIsRefused) {
  TempDir dir;
  auto path = goodLibrary(dir, "a.rblib");
  rbtest::rawExec(path, "DROP TABLE derived");
  EXPECT_HAS(openError(path), "hostile or foreign schema: missing table 'derived'");
}

TEST(HostileFiles, SchemaWrittenThroughWritableSchemaIsRefused) {
  TempDir dir;
  auto path = goodLibrary(dir, "a.rblib");
  // A CHECK that calls a function on every read of the row's table would be planted so.
  rbtest::rawExec(path,
                  "PRAGMA writable_schema = ON;"
                  "UPDATE sqlite_schema SET sql = replace(sql, 'description TEXT NOT NULL DEFAULT ''''', "
                  "'description TEXT NOT NULL DEFAULT (hex(randomblob(99)))') WHERE name = 'media';");
  std::string msg = openError(path);
  EXPECT_HAS(msg, "a.rblib");
  EXPECT_NE(msg, "<opened>");
}

TEST(HostileFiles, FlippedBytesGiveErrorsOrCleanReadsNeverCrashes) {
  TempDir dir;
  auto path = goodLibrary(dir, "a.rblib", 10);
  const auto bytes = rbtest::readFile(path);
  std::mt19937 rng(1234);
  int refused = 0;
  for (int round = 0; round < 40; ++round) {
    auto bad = bytes;
    for (int k = 0; k < 16; ++k) bad[100 + rng() % (bad.size() - 100)] = static_cast<std::uint8_t>(rng());
    auto p = dir / ("flip-" + std::to_string(round) + ".rblib");
    rbtest::writeFile(p, bad);
    try {
      auto lib = Library::open(p);
      for (const auto& m : lib.media()) {
        lib.stats(m.id);
        for (const auto& e : lib.exemplars(m.id)) lib.derived(e.id);
        for (const auto& c : lib.captures(m.id, true)) (void)c;
      }
      lib.check();
    } catch (const Error& e) {
      ++refused;
      EXPECT_HAS(std::string(e.what()), p.string());
    }
  }
  EXPECT_GT(refused, 0);
}
