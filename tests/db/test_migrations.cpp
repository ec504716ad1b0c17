// Migrations: from empty, and from every earlier schema version (fixtures built with that
// version's SQL), to a schema identical to a fresh file's; newer files are refused.
#include <gtest/gtest.h>

#include <algorithm>

#include <sqlite3.h>

#include "helpers.hpp"
#include "library_impl.hpp"
#include "migrations.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;
using rbtest::TempDir;

namespace {

std::vector<std::string> schemaRows(const std::filesystem::path& file) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "SELECT type, name, tbl_name, coalesce(sql, '') FROM sqlite_schema ORDER BY name", -1, &st, nullptr);
  std::vector<std::string> rows;
  while (sqlite3_step(st) == SQLITE_ROW) {
    std::string row;
    for (int i = 0; i < 4; ++i) row += std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, i))) + "|";
    rows.push_back(row);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return rows;
}

}  // namespace

TEST(Migrations, AreNumberedConsecutivelyFromOne) {
  const auto& all = detail::migrations();
  ASSERT_GE(all.size(), 2u);
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i].version, static_cast<int>(i + 1)) << all[i].file;
  EXPECT_EQ(schemaVersion(), static_cast<int>(all.size()));
}

TEST(Migrations, FromEmptyGiveTheCurrentSchema) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  EXPECT_EQ(lib.userVersion(), schemaVersion());
  auto rows = schemaRows(dir / "a.rblib");
  for (const char* t : {"media", "calibrations", "captures", "exemplars", "annotations", "derived"}) {
    bool found = false;
    for (const auto& r : rows) found |= r.rfind(std::string("table|") + t + "|", 0) == 0;
    EXPECT_TRUE(found) << t;
  }
}

TEST(Migrations, EveryEarlierVersionMigratesToTheFreshSchemaKeepingItsData) {
  TempDir dir;
  auto fresh = dir / "fresh.rblib";
  Library::create(fresh);
  const auto want = schemaRows(fresh);
  for (int v = 1; v < schemaVersion(); ++v) {
    SCOPED_TRACE("from version " + std::to_string(v));
    auto old = dir / ("v" + std::to_string(v) + ".rblib");
    rbtest::makeOldLibrary(old, v);
    // Data as the old version wrote it (columns every version has).
    rbtest::rawExec(old,
                    "INSERT INTO media (id, name, description, created_at) VALUES (1, 'oil', 'd', 't');"
                    "INSERT INTO captures (id, medium_id, bytes, sha256, format, width, height) VALUES "
                    "(1, 1, x'0102', '" + std::string(64, 'a') + "', 'raw', 10, 20);"
                    "INSERT INTO exemplars (id, medium_id, capture_id, role, name, created_at) VALUES "
                    "(1, 1, 1, 'smear', 's-1', 't');"
                    "INSERT INTO annotations (exemplar_id, region_x, region_y, region_w, region_h, spine) "
                    "VALUES (1, 1, 2, 3, 4, '[[1,2],[3,4]]');");
    {
      auto lib = Library::open(old);
      EXPECT_EQ(lib.userVersion(), schemaVersion());
      Exemplar e = lib.exemplar(1);
      EXPECT_EQ(e.role, Role::Smear);
      EXPECT_EQ(e.annotation.region, cv::Rect(1, 2, 3, 4));
      ASSERT_EQ(e.annotation.spine.size(), 2u);
      EXPECT_EQ(e.annotation.spine[1], cv::Point2f(3, 4));
      EXPECT_EQ(e.annotation.extra_json, "{}");
      Capture c = lib.capture(1);
      EXPECT_EQ(c.bytes, (std::vector<std::uint8_t>{1, 2}));
      EXPECT_EQ(c.metadata_json, "{}");
    }
    EXPECT_EQ(schemaRows(old), want);
    // Snapshot of the old version taken before upgrading.
    auto backup = old;
    backup += ".v" + std::to_string(v) + "-backup";
    EXPECT_TRUE(std::filesystem::exists(backup));
  }
}

TEST(Migrations, ReadOnlyOpenOfAnOlderFileAsksForAMigration) {
  TempDir dir;
  rbtest::makeOldLibrary(dir / "v1.rblib", 1);
  try {
    Library::open(dir / "v1.rblib", OpenMode::ReadOnly);
    FAIL() << "opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("v1.rblib: schema version 1 is older than"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("run 'rb-media upgrade "), std::string::npos) << "names the way out: " << e.what();
  }
}

TEST(Migrations, OpenedVersionSaysWhatTheFileWasBeforeThisOpenMigratedIt) {
  TempDir dir;
  rbtest::makeOldLibrary(dir / "old.rblib", 1);
  {
    Library lib = Library::open(dir / "old.rblib");
    EXPECT_EQ(lib.openedVersion(), 1);
    EXPECT_EQ(lib.userVersion(), schemaVersion());
  }
  Library again = Library::open(dir / "old.rblib", OpenMode::ReadOnly);
  EXPECT_EQ(again.openedVersion(), schemaVersion());
  EXPECT_EQ(again.userVersion(), schemaVersion());
}

TEST(Migrations, ANewerFileIsRefusedNamingTheFileAndBothVersions) {
  TempDir dir;
  auto path = dir / "new.rblib";
  Library::create(path);
  int newer = schemaVersion() + 5;
  rbtest::rawExec(path, "PRAGMA user_version = " + std::to_string(newer));
  try {
    Library::open(path);
    FAIL() << "opened";
  } catch (const Error& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find("new.rblib: schema version " + std::to_string(newer) + " is newer than this program's " +
                       std::to_string(schemaVersion())), std::string::npos) << msg;
  }
}

TEST(Migrations, AFailedStepRollsBackWholeAndLeavesThePreviousVersion) {
  TempDir dir;
  auto path = dir / "v1.rblib";
  rbtest::makeOldLibrary(path, 1);
  // Step 2 adds columns, then creates this index: a clashing name makes it fail part way.
  rbtest::rawExec(path, "CREATE TABLE captures_by_calibration (x)");
  {
    detail::Connection c(path.string(), SQLITE_OPEN_READWRITE);
    try {
      detail::migrate(c, 1, 2, "v1.rblib");
      FAIL() << "migrated";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("v1.rblib: migration 0002_"), std::string::npos) << e.what();
    }
  }
  // Nothing of step 2 is left: still version 1, and its first ALTER TABLE was rolled back.
  sqlite3* db = nullptr;
  sqlite3_open(path.c_str(), &db);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &st, nullptr);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 1);
  sqlite3_finalize(st);
  EXPECT_NE(sqlite3_prepare_v2(db, "SELECT metadata_json FROM captures", -1, &st, nullptr), SQLITE_OK);
  sqlite3_finalize(st);
  sqlite3_close(db);
  // And the library refuses the file: its schema is not one we made.
  EXPECT_THROW(Library::open(path), Error);
}

TEST(Migrations, ImportFromAnOlderFileMigratesAPrivateCopyAndLeavesTheFileAlone) {
  TempDir dir;
  auto old = dir / "v1.rblib";
  rbtest::makeOldLibrary(old, 1);
  rbtest::rawExec(old,
                  "INSERT INTO media (id, name, description, created_at) VALUES (1, 'oil', 'd', 't');"
                  "INSERT INTO captures (id, medium_id, bytes, sha256, format, width, height) VALUES "
                  "(1, 1, x'0102', '" + std::string(64, 'a') + "', 'raw', 10, 20);");
  const auto before = rbtest::readFile(old);
  {
    auto lib = Library::create(dir / "new.rblib");
    auto ids = lib.importFrom(old);
    ASSERT_EQ(ids.size(), 1u);
    EXPECT_EQ(lib.medium(ids[0]).name, "oil");
    EXPECT_EQ(lib.captures(ids[0], true).at(0).bytes, (std::vector<std::uint8_t>{1, 2}));
  }
  EXPECT_EQ(rbtest::readFile(old), before);
  std::vector<std::string> left;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"new.rblib", "v1.rblib"}));
}

// Step 4 (suspect exemplars) adds columns beside the state: an extracted exemplar of a
// version-3 file stays extracted and is painted with (no reason, not accepted).
TEST(Migrations, AnExtractedExemplarOfVersion3StaysExtractedWithNoSuspectReason) {
  TempDir dir;
  auto old = dir / "v3.rblib";
  rbtest::makeOldLibrary(old, 3);
  rbtest::rawExec(old,
                  "INSERT INTO media (id, name, description, created_at) VALUES (1, 'ink', '', 't');"
                  "INSERT INTO captures (id, medium_id, bytes, sha256, format, width, height) VALUES "
                  "(1, 1, x'0102', '" + std::string(64, 'b') + "', 'raw', 10, 20);"
                  "INSERT INTO exemplars (id, medium_id, capture_id, role, name, state, created_at) VALUES "
                  "(1, 1, 1, 'shape', '01-01', 'extracted', 't'), (2, 1, 1, 'shape', '01-02', 'failed', 't');"
                  "INSERT INTO annotations (exemplar_id, region_x, region_y, region_w, region_h) VALUES "
                  "(1, 0, 0, 5, 5), (2, 0, 0, 5, 5);");
  auto lib = Library::open(old);
  EXPECT_EQ(lib.openedVersion(), 3);
  const Exemplar e = lib.exemplar(1);
  EXPECT_EQ(e.state, ExemplarState::Extracted);
  EXPECT_EQ(e.suspect_reason, "");
  EXPECT_FALSE(e.accepted);
  EXPECT_EQ(lib.exemplar(2).state, ExemplarState::Failed);
  EXPECT_EQ(lib.stats(1).shape.extracted, 1);
  EXPECT_EQ(lib.stats(1).shape.suspect, 0);
}
