// Library's private state, shared by the library_*.cpp files (one per group of entities).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "realbrush/db/library.hpp"
#include "sqlite.hpp"

namespace realbrush::db {

/// "RBrL": set as PRAGMA application_id on create, required on open.
inline constexpr std::int32_t kApplicationId = 0x5242724C;

namespace detail {
/// Library's state; Library::Impl derives from it so helper functions outside the class
/// (which cannot name the private Impl) can take it.
struct LibraryState {
  std::filesystem::path file;
  std::string label;  ///< file as written in messages
  detail::Connection conn;
  BlobLimits limits;
  OpenMode mode = OpenMode::ReadWrite;
  bool immutable = false;  ///< read-only folder: opened with SQLite's immutable URI
  int version = 0;
  int opened_version = 0;  ///< the file's schema version before this open migrated it
  int txn_depth = 0;

  /// "lib.rblib: <record>" for messages.
  std::string ctx(const std::string& record) const { return label + ": " + record; }
  detail::Statement stmt(std::string_view sql, const std::string& record) const {
    return detail::Statement(conn, sql, ctx(record));
  }
  /// Outermost: BEGIN IMMEDIATE; nested: a savepoint. Refused on a read-only library.
  detail::Transaction txn(const std::string& record) {
    if (mode == OpenMode::ReadOnly) throw Error(ctx(record) + ": library is open read-only");
    return detail::Transaction(conn, txn_depth, ctx(record));
  }
  [[noreturn]] void fail(const std::string& record, const std::string& what) const {
    throw Error(ctx(record) + ": " + what);
  }
  /// Record names used in messages: "medium 3 'oil'", "exemplar 12 'oil-03'".
  std::string mediumLabel(std::int64_t id) const;
  std::string exemplarLabel(std::int64_t id) const;
};
}  // namespace detail

struct Library::Impl : detail::LibraryState {};

namespace detail {
/// Lower-case hex SHA-256 of bytes (what captures.sha256 stores).
std::string sha256Hex(const std::vector<std::uint8_t>& bytes);
/// Write side: refuses text over `cap` bytes, naming the record and field.
inline void checkTextSize(const std::string& text, std::size_t cap, const std::string& what) {
  if (text.size() > cap)
    throw Error(what + ": " + std::to_string(text.size()) + " bytes, over the " + std::to_string(cap) + " byte limit");
}
/// Read side: refuses a stored text column over `cap` bytes before it is parsed or copied.
inline void checkColumnSize(const Statement& s, int col, std::size_t cap, const std::string& what) {
  auto n = static_cast<std::size_t>(s.bytes(col));
  if (n > cap)
    throw Error(what + ": stored text is " + std::to_string(n) + " bytes, over the " + std::to_string(cap) +
                " byte limit");
}
}  // namespace detail

/// ISO 8601 UTC, second resolution: created_at stamps.
std::string nowUtc();

namespace detail {
/// Applies migrations from `from` to `to` on conn, one transaction per step.
void migrate(Connection& conn, int from, int to, const std::string& label);
/// Throws Error unless conn's schema is exactly what the migrations make at `version`.
void validateSchema(const Connection& conn, int version, const std::string& label);
/// Validates and configures a freshly opened connection (defensive settings, checks).
}  // namespace detail

}  // namespace realbrush::db
