// Schema: numbered migrations applied one transaction per step, and the check that a file's
// schema is exactly what our migrations produce (no extra triggers, views or odd tables).
#include <map>
#include <mutex>
#include <tuple>

#include "library_impl.hpp"
#include "migrations.hpp"

namespace realbrush::db {

int schemaVersion() { return static_cast<int>(detail::migrations().size()); }

namespace detail {

void migrate(Connection& conn, int from, int to, const std::string& label) {
  const auto& all = migrations();
  for (int v = from + 1; v <= to; ++v) {
    const Migration& m = all.at(static_cast<std::size_t>(v - 1));
    std::string context = label + ": migration " + m.file;
    conn.exec("BEGIN IMMEDIATE", context);
    try {
      conn.exec(m.sql, context);
      // PRAGMA takes no bound parameters; v is our own integer.
      conn.exec(("PRAGMA user_version = " + std::to_string(v)).c_str(), context);
      conn.exec("COMMIT", context);
    } catch (...) {
      sqlite3_exec(conn.get(), "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }
}

namespace {

using SchemaRow = std::tuple<std::string, std::string, std::string, std::string>;  // type name tbl sql

std::map<std::string, SchemaRow> schemaOf(const Connection& conn, const std::string& label) {
  Statement s(conn, "SELECT type, name, tbl_name, sql FROM sqlite_schema", label + ": reading schema");
  std::map<std::string, SchemaRow> rows;
  while (s.step()) {
    std::string name = s.text(1);
    // ANALYZE statistics only steer the query planner; tolerate them.
    if (name.rfind("sqlite_stat", 0) == 0) continue;
    rows[name] = {s.text(0), name, s.text(2), s.isNull(3) ? std::string("<null>") : s.text(3)};
  }
  return rows;
}

const std::map<std::string, SchemaRow>& expectedSchema(int version) {
  static std::mutex mu;
  static std::map<int, std::map<std::string, SchemaRow>> cache;
  std::lock_guard lock(mu);
  auto it = cache.find(version);
  if (it != cache.end()) return it->second;
  Connection mem(":memory:", SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  migrate(mem, 0, version, "<expected schema>");
  return cache[version] = schemaOf(mem, "<expected schema>");
}

}  // namespace

void validateSchema(const Connection& conn, int version, const std::string& label) {
  const auto& want = expectedSchema(version);
  auto have = schemaOf(conn, label);
  const std::string prefix = label + ": hostile or foreign schema: ";
  for (const auto& [name, row] : have) {
    auto it = want.find(name);
    if (it == want.end())
      throw Error(prefix + "unexpected " + std::get<0>(row) + " '" + name + "'");
    if (it->second != row)
      throw Error(prefix + std::get<0>(row) + " '" + name + "' differs from schema version " +
                  std::to_string(version));
  }
  for (const auto& [name, row] : want)
    if (!have.count(name)) throw Error(prefix + "missing " + std::get<0>(row) + " '" + name + "'");
}

}  // namespace detail
}  // namespace realbrush::db
