// Thin RAII over the SQLite C API: a connection, prepared statements with bound values, and
// savepoint-based transactions. Every failure becomes db::Error with a caller-given context.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <sqlite3.h>

#include "realbrush/db/library.hpp"

namespace realbrush::db::detail {

/// Owns a sqlite3 connection.
class Connection {
 public:
  Connection() = default;
  Connection(const std::string& path, int flags);
  Connection(Connection&& o) noexcept : db_(o.db_) { o.db_ = nullptr; }
  Connection& operator=(Connection&& o) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection();

  sqlite3* get() const { return db_; }
  std::string errmsg() const { return db_ ? sqlite3_errmsg(db_) : "no connection"; }
  /// Runs SQL without values (pragmas, migrations). `context` prefixes error messages.
  void exec(const char* sql, const std::string& context) const;
  void close();

 private:
  sqlite3* db_ = nullptr;
};

/// One prepared statement. bind() is 1-based like SQLite; step() returns true on a row.
class Statement {
 public:
  Statement(const Connection& c, std::string_view sql, std::string context);
  Statement(Statement&& o) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, double v);
  Statement& bind(int i, const std::string& v);
  Statement& bind(int i, const char* v) { return bind(i, std::string(v)); }
  Statement& bindBlob(int i, const std::vector<std::uint8_t>& v);  ///< empty binds NULL
  Statement& bindNull(int i);
  template <class T>
  Statement& bind(int i, const std::optional<T>& v) {
    return v ? bind(i, *v) : bindNull(i);
  }

  /// Steps once; true when a row is available. Throws Error on failure. `context` (if given)
  /// replaces the statement's context for this failure, so callers can name the record.
  bool step();
  /// Steps to completion (for INSERT/UPDATE/DELETE).
  void run() { while (step()) {} }
  void reset();
  int extendedErrcode() const { return last_rc_; }

  bool isNull(int col) const;
  std::int64_t int64(int col) const;
  int int32(int col) const;
  double real(int col) const;
  std::optional<double> optReal(int col) const;
  std::optional<std::int64_t> optInt64(int col) const;
  std::string text(int col) const;
  std::vector<std::uint8_t> blob(int col) const;
  int bytes(int col) const;

  sqlite3_stmt* handle() const { return stmt_; }
  const std::string& context() const { return context_; }
  void setContext(std::string c) { context_ = std::move(c); }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string context_;
  int last_rc_ = SQLITE_OK;
};

/// A (possibly nested) transaction: the outermost is BEGIN IMMEDIATE, inner ones are
/// savepoints, so a failed inner step rolls back only itself. Rolls back unless commit().
class Transaction {
 public:
  Transaction(const Connection& c, int& depth, const std::string& context);
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();
  void commit();

 private:
  const Connection& conn_;
  int& depth_;
  int level_;
  std::string context_;
  bool done_ = false;
};

/// "UNIQUE constraint failed" and friends: true for any SQLITE_CONSTRAINT_* code.
inline bool isConstraint(int extended_rc) { return (extended_rc & 0xff) == SQLITE_CONSTRAINT; }

}  // namespace realbrush::db::detail
