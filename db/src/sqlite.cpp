#include "sqlite.hpp"

#include <utility>

namespace realbrush::db::detail {

Connection::Connection(const std::string& path, int flags) {
  sqlite3* db = nullptr;
  // Serialized mode: a Library shared across threads by mistake stays memory-safe.
  int rc = sqlite3_open_v2(path.c_str(), &db, flags | SQLITE_OPEN_FULLMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close_v2(db);
    throw Error(path + ": cannot open: " + msg);
  }
  sqlite3_extended_result_codes(db, 1);
  db_ = db;
}

Connection& Connection::operator=(Connection&& o) noexcept {
  if (this != &o) {
    close();
    db_ = std::exchange(o.db_, nullptr);
  }
  return *this;
}

Connection::~Connection() { close(); }

void Connection::close() {
  if (db_) {
    sqlite3_close_v2(db_);
    db_ = nullptr;
  }
}

void Connection::exec(const char* sql, const std::string& context) const {
  char* err = nullptr;
  int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    throw Error(context + ": " + msg);
  }
}

Statement::Statement(const Connection& c, std::string_view sql, std::string context)
    : db_(c.get()), context_(std::move(context)) {
  int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = sqlite3_errmsg(db_);
    sqlite3_finalize(stmt_);
    stmt_ = nullptr;
    throw Error(context_ + ": " + msg);
  }
}

Statement::Statement(Statement&& o) noexcept
    : db_(o.db_), stmt_(std::exchange(o.stmt_, nullptr)), context_(std::move(o.context_)),
      last_rc_(o.last_rc_) {}

Statement::~Statement() { sqlite3_finalize(stmt_); }

namespace {
void checkBind(sqlite3* db, int rc, const std::string& context) {
  if (rc != SQLITE_OK) throw Error(context + ": cannot bind value: " + sqlite3_errmsg(db));
}
}  // namespace

Statement& Statement::bind(int i, std::int64_t v) {
  checkBind(db_, sqlite3_bind_int64(stmt_, i, v), context_);
  return *this;
}
Statement& Statement::bind(int i, double v) {
  checkBind(db_, sqlite3_bind_double(stmt_, i, v), context_);
  return *this;
}
Statement& Statement::bind(int i, const std::string& v) {
  checkBind(db_, sqlite3_bind_text64(stmt_, i, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8),
            context_);
  return *this;
}
Statement& Statement::bindBlob(int i, const std::vector<std::uint8_t>& v) {
  if (v.empty()) return bindNull(i);
  // SQLITE_STATIC: the caller's vector outlives the step (bind and step happen in one call).
  checkBind(db_, sqlite3_bind_blob64(stmt_, i, v.data(), v.size(), SQLITE_STATIC), context_);
  return *this;
}
Statement& Statement::bindNull(int i) {
  checkBind(db_, sqlite3_bind_null(stmt_, i), context_);
  return *this;
}

bool Statement::step() {
  int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  last_rc_ = sqlite3_extended_errcode(db_);
  std::string msg = sqlite3_errmsg(db_);
  sqlite3_reset(stmt_);
  throw Error(context_ + ": " + msg);
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

bool Statement::isNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
std::int64_t Statement::int64(int col) const { return sqlite3_column_int64(stmt_, col); }
int Statement::int32(int col) const {
  std::int64_t v = sqlite3_column_int64(stmt_, col);
  if (v < INT32_MIN || v > INT32_MAX)
    throw Error(context_ + ": value " + std::to_string(v) + " in column '" +
                sqlite3_column_name(stmt_, col) + "' is out of range");
  return static_cast<int>(v);
}
double Statement::real(int col) const { return sqlite3_column_double(stmt_, col); }
std::optional<double> Statement::optReal(int col) const {
  if (isNull(col)) return std::nullopt;
  return real(col);
}
std::optional<std::int64_t> Statement::optInt64(int col) const {
  if (isNull(col)) return std::nullopt;
  return int64(col);
}
std::string Statement::text(int col) const {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
  if (!p) return {};
  return std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)));
}
std::vector<std::uint8_t> Statement::blob(int col) const {
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
  int n = sqlite3_column_bytes(stmt_, col);
  if (!p || n <= 0) return {};
  return std::vector<std::uint8_t>(p, p + n);
}
int Statement::bytes(int col) const { return sqlite3_column_bytes(stmt_, col); }

Transaction::Transaction(const Connection& c, int& depth, const std::string& context)
    : conn_(c), depth_(depth), level_(depth), context_(context) {
  if (level_ == 0)
    conn_.exec("BEGIN IMMEDIATE", context_ + ": cannot begin transaction");
  else
    conn_.exec(("SAVEPOINT rb_sp" + std::to_string(level_)).c_str(),
               context_ + ": cannot begin savepoint");
  ++depth_;
}

void Transaction::commit() {
  if (done_) return;
  if (level_ == 0)
    conn_.exec("COMMIT", context_ + ": cannot commit");
  else
    conn_.exec(("RELEASE rb_sp" + std::to_string(level_)).c_str(), context_ + ": cannot release");
  done_ = true;
  --depth_;
}

Transaction::~Transaction() {
  if (done_) return;
  // Best effort: a failed rollback leaves SQLite to roll back when the connection closes.
  if (level_ == 0) {
    sqlite3_exec(conn_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
  } else {
    std::string sp = "rb_sp" + std::to_string(level_);
    sqlite3_exec(conn_.get(), ("ROLLBACK TO " + sp + "; RELEASE " + sp).c_str(), nullptr,
                 nullptr, nullptr);
  }
  --depth_;
}

}  // namespace realbrush::db::detail
