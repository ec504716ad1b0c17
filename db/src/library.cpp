// Opening and creating library files. A library file may come from someone else, so open
// checks it is an SQLite file of ours (header, application_id, schema; quick_check on a
// writable open) with the connection locked down (defensive mode, untrusted schema, no
// triggers or views run).
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include "library_impl.hpp"
#include "migrations.hpp"

namespace realbrush::db {

std::string nowUtc() {
  std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

namespace {

using detail::Connection;
using detail::Statement;

std::int64_t pragmaInt(const Connection& c, const char* pragma, const std::string& label) {
  Statement s(c, std::string("PRAGMA ") + pragma, label + ": reading " + pragma);
  if (!s.step()) throw Error(label + ": PRAGMA " + pragma + " returned nothing");
  return s.int64(0);
}

/// "file:/abs/path?mode=ro&immutable=1", the path percent-encoded where a URI needs it.
std::string uriForImmutable(const std::filesystem::path& abs) {
  static const char* hex = "0123456789ABCDEF";
  std::string uri = "file:";
  for (unsigned char ch : abs.string()) {
    if (std::isalnum(ch) || ch == '/' || ch == '.' || ch == '-' || ch == '_' || ch == '~') {
      uri += static_cast<char>(ch);
    } else {
      uri += '%';
      uri += hex[ch >> 4];
      uri += hex[ch & 15];
    }
  }
  return uri + "?mode=ro&immutable=1";
}

/// Checks the 16-byte SQLite magic before SQLite parses anything.
void checkSqliteHeader(const std::filesystem::path& file, const std::string& label) {
  std::error_code ec;
  auto st = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(st)) throw Error(label + ": no such file");
  if (!std::filesystem::is_regular_file(st)) throw Error(label + ": not a regular file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(label + ": cannot read: " + std::strerror(errno));
  char head[100] = {};
  in.read(head, sizeof head);
  auto n = in.gcount();
  if (n == 0) throw Error(label + " is not a RealBrush library (empty file)");
  if (n < 100 || std::memcmp(head, "SQLite format 3", 16) != 0)
    throw Error(label + " is not a RealBrush library (not an SQLite file)");
}

/// FILE.creating-PID (and its -wal/-shm) left by a creation that was killed: removed when
/// that process is gone. A live creator's file is left alone.
void removeStaleCreations(const std::filesystem::path& file) {
  std::filesystem::path dir = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  const std::string prefix = file.filename().string() + ".creating-";
  std::error_code ec;
  std::vector<std::filesystem::path> stale;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string n = entry.path().filename().string();
    if (n.rfind(prefix, 0) != 0) continue;
    std::string rest = n.substr(prefix.size());
    for (const char* suffix : {"-wal", "-shm", "-journal"})
      if (rest.size() > std::strlen(suffix) && rest.compare(rest.size() - std::strlen(suffix), std::string::npos, suffix) == 0)
        rest.resize(rest.size() - std::strlen(suffix));
    if (rest.empty() || rest.size() > 10 || rest.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(rest);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // still running (or not ours to judge)
    stale.push_back(entry.path());
  }
  for (const auto& p : stale) std::filesystem::remove(p, ec);
}

void lockDown(const Connection& c, const BlobLimits& limits, const std::string& label) {
  sqlite3* db = c.get();
  int off = 0, on = 1;
  // Defensive: no writable_schema, no shadow-table writes; the schema is untrusted, so SQL
  // functions inside it are refused; triggers and views never run (our schema has none).
  sqlite3_db_config(db, SQLITE_DBCONFIG_DEFENSIVE, on, nullptr);
  sqlite3_db_config(db, SQLITE_DBCONFIG_TRUSTED_SCHEMA, off, nullptr);
  sqlite3_db_config(db, SQLITE_DBCONFIG_ENABLE_TRIGGER, off, nullptr);
  sqlite3_db_config(db, SQLITE_DBCONFIG_ENABLE_VIEW, off, nullptr);
  sqlite3_db_config(db, SQLITE_DBCONFIG_ENABLE_LOAD_EXTENSION, off, nullptr);
  // SQLite itself refuses to materialize a blob much larger than our per-blob limit.
  std::int64_t cap = std::min<std::int64_t>(limits.max_blob_bytes + (1 << 20), 0x7ffffffe);
  sqlite3_limit(db, SQLITE_LIMIT_LENGTH, static_cast<int>(cap));
  sqlite3_busy_timeout(db, 5000);
  c.exec("PRAGMA trusted_schema = OFF; PRAGMA cell_size_check = ON; PRAGMA foreign_keys = ON;",
         label + ": configuring connection");
}

void quickCheck(const Connection& c, const std::string& label) {
  Statement s(c, "PRAGMA quick_check(20)", label + ": quick_check");
  std::string problems;
  while (s.step()) {
    std::string line = s.text(0);
    if (line == "ok") continue;
    problems += (problems.empty() ? "" : "; ") + line;
  }
  if (!problems.empty()) throw Error(label + ": damaged file (quick_check: " + problems + ")");
}

}  // namespace

Library::Library(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Library::Library(Library&&) noexcept = default;
Library& Library::operator=(Library&&) noexcept = default;
Library::~Library() = default;

const std::filesystem::path& Library::file() const { return impl_->file; }
int Library::userVersion() const { return impl_->version; }
int Library::openedVersion() const { return impl_->opened_version; }

Library Library::open(const std::filesystem::path& file, OpenMode mode, BlobLimits limits) {
  auto impl = std::make_unique<Impl>();
  impl->file = file;
  impl->label = file.string();
  impl->limits = limits;
  impl->mode = mode;
  const std::string& label = impl->label;

  checkSqliteHeader(file, label);
  int flags = mode == OpenMode::ReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
  std::string path = file.string();
  if (mode == OpenMode::ReadOnly) {
    // A WAL library needs FILE-shm beside it, which a read-only folder (a shared mount, a
    // file someone sent) cannot hold. Where the folder is not writable and there is no
    // -shm, open it immutable: nobody can change it there, and with no -wal (or an empty
    // one) everything committed is in the file itself.
    std::filesystem::path dir = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
    std::error_code ec;
    const std::string wal = file.string() + "-wal", shm = file.string() + "-shm";
    if (::access(dir.c_str(), W_OK) != 0 && !std::filesystem::exists(shm, ec)) {
      if (std::filesystem::exists(wal, ec) && std::filesystem::file_size(wal, ec) > 0)
        throw Error(label + ": its folder is read-only and " + wal +
                    " holds changes not yet in the file (no -shm beside it to read them): "
                    "copy the library with its -wal into a writable folder and open it there once");
      path = uriForImmutable(std::filesystem::absolute(file, ec));
      flags |= SQLITE_OPEN_URI;
      impl->immutable = true;
    }
  }
  impl->conn = Connection(path, flags);
  Connection& c = impl->conn;
  lockDown(c, limits, label);

  std::int64_t app = pragmaInt(c, "application_id", label);
  if (app != kApplicationId) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%08llx", static_cast<unsigned long long>(app & 0xffffffff));
    throw Error(label + " is not a RealBrush library (application_id " + hex + ")");
  }
  int version = static_cast<int>(pragmaInt(c, "user_version", label));
  impl->opened_version = version;
  const int current = schemaVersion();
  if (version > current)
    throw Error(label + ": schema version " + std::to_string(version) +
                " is newer than this program's " + std::to_string(current) +
                "; open it with a newer RealBrush");
  if (version < 1) throw Error(label + " is not a RealBrush library (schema version " +
                               std::to_string(version) + ")");
  if (mode == OpenMode::ReadOnly && version < current)
    throw Error(label + ": schema version " + std::to_string(version) + " is older than " +
                std::to_string(current) + "; run 'rb-media upgrade " + file.string() +
                "' once to migrate it (a backup copy is kept)");
  detail::validateSchema(c, version, label);
  // quick_check reads every page (0.6 s at 168 MB, 7.7 s at 2 GB), so only a writer runs it:
  // nothing is built on a damaged file. A reader meets damage where it reads it (SQLite checks
  // each page it loads, cell_size_check on: "database disk image is malformed", with the file
  // named), and `rb-media check` reads it all.
  if (mode == OpenMode::ReadWrite) quickCheck(c, label);

  if (mode == OpenMode::ReadWrite) {
    {
      Statement wal(c, "PRAGMA journal_mode = WAL", label + ": setting WAL mode");
      if (!wal.step() || wal.text(0) != "wal") throw Error(label + ": cannot switch to WAL mode");
    }
    c.exec("PRAGMA synchronous = NORMAL", label + ": setting synchronous");
    if (version < current) {
      // Snapshot before upgrade, as darktable does: an older program can still read the copy.
      std::filesystem::path backup = file;
      backup += ".v" + std::to_string(version) + "-backup";
      if (!std::filesystem::exists(backup)) {
        Statement vac(c, "VACUUM INTO ?", label + ": snapshot before migration");
        vac.bind(1, backup.string());
        vac.run();
      }
      detail::migrate(c, version, current, label);
      detail::validateSchema(c, current, label);
      version = current;
    }
  }
  impl->version = version;
  return Library(std::move(impl));
}

Library Library::create(const std::filesystem::path& file) {
  const std::string label = file.string();
  if (std::filesystem::exists(file)) throw Error(label + ": already exists");
  // Build the schema in a temp file beside it, then move it in place without replacing
  // anything: a half-made library is never visible under the real name.
  removeStaleCreations(file);
  std::filesystem::path tmp = file;
  tmp += ".creating-" + std::to_string(::getpid());
  {
    int fd = ::open(tmp.c_str(), O_CREAT | O_EXCL | O_WRONLY | O_CLOEXEC, 0644);
    if (fd < 0) throw Error(label + ": cannot create: " + std::strerror(errno));
    ::close(fd);
  }
  try {
    Connection c(tmp.string(), SQLITE_OPEN_READWRITE);
    lockDown(c, {}, label);
    c.exec(("PRAGMA application_id = " + std::to_string(kApplicationId)).c_str(),
           label + ": setting application_id");
    detail::migrate(c, 0, schemaVersion(), label);
    Statement(c, "PRAGMA journal_mode = WAL", label + ": setting WAL mode").run();
    c.close();
    if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, file.c_str(), RENAME_NOREPLACE) != 0)
      throw Error(label + ": cannot create: " + std::strerror(errno));
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    std::filesystem::remove(tmp.string() + "-wal", ec);
    std::filesystem::remove(tmp.string() + "-shm", ec);
    std::filesystem::remove(tmp.string() + "-journal", ec);  // the migration's rollback journal
    throw;
  }
  // The complete, empty library is in place under its name: another process may be opening
  // it already (two imports creating one library), so a failure to open it here leaves it.
  try {
    return open(file);
  } catch (const Error& e) {
    throw Error(std::string(e.what()) + " (the new library was created empty; opening it again may work)");
  }
}

void Library::transaction(const std::function<void()>& fn) {
  auto t = impl_->txn("transaction");
  fn();
  t.commit();
}

}  // namespace realbrush::db
