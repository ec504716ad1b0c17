// Moving media between files: exportMedium writes one medium into a new standalone file,
// importFrom merges every medium of another file. Rows are copied as stored (blobs are not
// re-encoded) with ids remapped; image blobs' headers are checked against limits on the way.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "image_codec.hpp"
#include "library_impl.hpp"

namespace realbrush::db {

using detail::LibraryState;
using detail::Statement;

namespace {

using IdMap = std::map<std::int64_t, std::int64_t>;

struct CopyMaps {
  IdMap calibrations;  // shared across media of one import: one copy per calibration
};

/// Copies the rows `select` yields (its columns in the order of `columns`) into `table` of
/// dst. `fix(col, src_stmt, dst_stmt)` may bind a remapped value instead and return true.
/// `image_cols` are checked against the source's blob limits. Returns old rowid -> new.
template <class Fix>
IdMap copyRows(const LibraryState& src, LibraryState& dst, const std::string& table,
               const std::vector<std::string>& columns, const std::string& where,
               std::int64_t key, const std::vector<std::string>& image_cols,
               const std::string& record, Fix fix) {
  std::string cols, qs;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    cols += (i ? ", " : "") + columns[i];
    qs += i ? ", ?" : "?";
  }
  auto sel = src.stmt("SELECT rowid, " + cols + " FROM " + table + " " + where + " ORDER BY rowid", record);
  sel.bind(1, key);
  auto ins = dst.stmt("INSERT INTO " + table + " (" + cols + ") VALUES (" + qs + ")", record);
  IdMap map;
  while (sel.step()) {
    std::int64_t old_id = sel.int64(0);
    std::string row = record + ": " + table + " row " + std::to_string(old_id);
    for (std::size_t i = 0; i < columns.size(); ++i) {
      int scol = static_cast<int>(i) + 1, dcol = static_cast<int>(i) + 1;
      if (fix(columns[i], sel, ins, dcol)) continue;
      for (const auto& ic : image_cols)
        if (ic == columns[i] && !sel.isNull(scol)) checkImageHeader(sel.blob(scol), src.limits, src.ctx(row + ": " + ic));
      if (sqlite3_bind_value(ins.handle(), dcol, sqlite3_column_value(sel.handle(), scol)) != SQLITE_OK)
        throw Error(dst.ctx(row) + ": cannot copy column " + columns[i]);
    }
    ins.setContext(dst.ctx(row));
    ins.run();
    ins.reset();
    map[old_id] = sqlite3_last_insert_rowid(dst.conn.get());
  }
  return map;
}

std::int64_t mapped(const IdMap& m, std::int64_t id, const LibraryState& src, const std::string& what) {
  auto it = m.find(id);
  if (it == m.end()) throw Error(src.ctx(what + " " + std::to_string(id) + " is not part of the medium"));
  return it->second;
}

/// Copies medium `medium_id` of src into dst as `name`; dst must be inside a transaction.
std::int64_t copyMedium(const LibraryState& src, std::int64_t medium_id, LibraryState& dst,
                        const std::string& name, CopyMaps& maps) {
  const std::string record = src.mediumLabel(medium_id);
  if (std::string p = nameProblem(name); !p.empty()) throw Error(src.ctx(record + ": " + p));
  auto none = [](const std::string&, Statement&, Statement&, int) { return false; };

  IdMap medium = copyRows(src, dst, "media", {"name", "description", "created_at"}, "WHERE id = ?",
                          medium_id, {}, record,
                          [&](const std::string& col, Statement&, Statement& ins, int d) {
                            if (col != "name") return false;
                            ins.bind(d, name);
                            return true;
                          });
  if (medium.size() != 1) throw Error(src.ctx(record + ": no such medium"));
  const std::int64_t new_medium = medium.begin()->second;

  // Calibrations the medium's captures reference, each copied once.
  {
    auto cals = src.stmt("SELECT DISTINCT calibration_id FROM captures WHERE medium_id = ? AND "
                         "calibration_id IS NOT NULL", record);
    cals.bind(1, medium_id);
    while (cals.step()) {
      std::int64_t cid = cals.int64(0);
      if (maps.calibrations.count(cid)) continue;
      IdMap one = copyRows(src, dst, "calibrations",
                           {"name", "white_r", "white_g", "white_b", "flat_field", "homography",
                            "rectified_w", "rectified_h", "px_per_mm", "params_json", "created_at"},
                           "WHERE id = ?", cid, {"flat_field"}, record, none);
      if (one.size() != 1) throw Error(src.ctx(record + ": calibration " + std::to_string(cid) + " is missing"));
      maps.calibrations[cid] = one.begin()->second;
    }
  }
  IdMap captures = copyRows(
      src, dst, "captures",
      {"medium_id", "bytes", "sha256", "format", "width", "height", "source", "camera_model",
       "camera_serial", "port", "taken_at", "original_name", "calibration_id", "metadata_json"},
      "WHERE medium_id = ?", medium_id, {}, record,
      [&](const std::string& col, Statement& sel, Statement& ins, int d) {
        if (col == "medium_id") {
          ins.bind(d, new_medium);
          return true;
        }
        if (col == "calibration_id" && !sel.isNull(d)) {
          ins.bind(d, mapped(maps.calibrations, sel.int64(d), src, record + ": calibration"));
          return true;
        }
        return false;
      });
  IdMap exemplars = copyRows(
      src, dst, "exemplars",
      {"medium_id", "capture_id", "role", "name", "state", "failure_reason", "created_at", "suspect_reason", "accepted"},
      "WHERE medium_id = ?", medium_id, {}, record,
      [&](const std::string& col, Statement& sel, Statement& ins, int d) {
        if (col == "medium_id") {
          ins.bind(d, new_medium);
          return true;
        }
        if (col == "capture_id") {
          ins.bind(d, mapped(captures, sel.int64(d), src, record + ": capture"));
          return true;
        }
        if (col == "name") {
          const std::string n = sel.text(d);
          if (std::string p = nameProblem(n); !p.empty())
            throw Error(src.ctx(record + ": exemplar '" + printable(n) + "': " + p));
        }
        return false;
      });
  for (const auto& pair : exemplars) {
    // Plain copies, not structured bindings: clang 14 (the fuzz build) cannot capture those.
    const std::int64_t old_ex = pair.first, new_ex = pair.second;
    const std::string ex = src.exemplarLabel(old_ex);
    auto fix_annotation = [&](const std::string& col, Statement& sel, Statement& ins, int d) {
      if (col == "exemplar_id") {
        ins.bind(d, new_ex);
        return true;
      }
      if (col == "before_capture_id" && !sel.isNull(d)) {
        ins.bind(d, mapped(captures, sel.int64(d), src, ex + ": before capture"));
        return true;
      }
      return false;
    };
    copyRows(src, dst, "annotations",
             {"exemplar_id", "region_x", "region_y", "region_w", "region_h", "spine",
              "background_spine", "mask", "foreground_mask", "background_mask", "attenuation_mask",
              "mask_threshold", "before_capture_id", "before_alignment", "extra_json", "footprint_density"},
             "WHERE exemplar_id = ?", old_ex,
             {"mask", "foreground_mask", "background_mask", "attenuation_mask"}, ex, fix_annotation);
    copyRows(src, dst, "derived", {"exemplar_id", "name", "image", "json"}, "WHERE exemplar_id = ?",
             old_ex, {"image"}, ex, [&](const std::string& col, Statement&, Statement& ins, int d) {
               if (col != "exemplar_id") return false;
               ins.bind(d, new_ex);
               return true;
             });
  }
  return new_medium;
}

/// The schema version of a file, read without parsing its schema (0 when unreadable: the
/// full open that follows reports why).
int fileVersion(const std::filesystem::path& file, const std::string& label) {
  try {
    detail::Connection c(file.string(), SQLITE_OPEN_READONLY);
    sqlite3_db_config(c.get(), SQLITE_DBCONFIG_DEFENSIVE, 1, nullptr);
    Statement s(c, "PRAGMA user_version", label);
    return s.step() ? static_cast<int>(s.int64(0)) : 0;
  } catch (const Error&) {
    return schemaVersion();  // let Library::open give the real message
  }
}

/// A copy of a library file (and its WAL) beside `near`, removed with its migration backup.
struct TempCopy {
  std::filesystem::path path;
  TempCopy(const std::filesystem::path& src, const std::filesystem::path& near) {
    path = near;
    path += ".import-" + std::to_string(::getpid());
    std::error_code ec;
    std::filesystem::copy_file(src, path, std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) throw Error(src.string() + ": cannot copy for migration: " + ec.message());
    std::filesystem::path wal = src.string() + "-wal";
    if (std::filesystem::exists(wal))
      std::filesystem::copy_file(wal, path.string() + "-wal", std::filesystem::copy_options::overwrite_existing, ec);
  }
  ~TempCopy() {
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(path.parent_path(), ec))
      if (entry.path().filename().string().rfind(path.filename().string(), 0) == 0)
        std::filesystem::remove(entry.path(), ec);
  }
  TempCopy(const TempCopy&) = delete;
  TempCopy& operator=(const TempCopy&) = delete;
};

}  // namespace

void Library::exportMedium(std::int64_t medium_id, const std::filesystem::path& dest) const {
  const std::string what = impl_->mediumLabel(medium_id);
  Medium m = medium(medium_id);
  const std::string out = dest.string();
  if (std::filesystem::exists(dest)) throw Error(out + ": already exists (export writes a new file)");
  std::filesystem::path tmp = dest;
  tmp += ".exporting-" + std::to_string(::getpid());
  auto cleanup = [&] {
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::filesystem::remove(tmp.string() + suffix, ec);
  };
  try {
    {
      Library dst = Library::create(tmp);
      dst.impl_->label = out;  // messages name the file the user asked for
      auto t = dst.impl_->txn("export of " + impl_->ctx(what));
      CopyMaps maps;
      copyMedium(*impl_, medium_id, *dst.impl_, m.name, maps);
      t.commit();
      dst.impl_->conn.exec("PRAGMA wal_checkpoint(TRUNCATE)", out + ": checkpoint");
    }  // closing the last connection folds the WAL into the file
    if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, dest.c_str(), RENAME_NOREPLACE) != 0)
      throw Error(out + ": cannot move the export in place: " + std::strerror(errno));
  } catch (...) {
    cleanup();
    throw;
  }
  cleanup();  // -wal / -shm left by nothing, normally; the file itself is renamed
}

std::vector<std::int64_t> Library::importFrom(const std::filesystem::path& other, ImportOptions o) {
  std::error_code ec;
  if (std::filesystem::equivalent(other, impl_->file, ec))
    throw Error(impl_->ctx("cannot import a library into itself"));
  // An older file is migrated in a private copy: importing must not change the other file.
  std::optional<TempCopy> copy;
  std::filesystem::path from = other;
  if (fileVersion(other, impl_->label) < schemaVersion()) {
    copy.emplace(other, impl_->file);
    from = copy->path;
  }
  Library src = Library::open(from, copy ? OpenMode::ReadWrite : OpenMode::ReadOnly, impl_->limits);
  src.impl_->label = other.string();
  auto t = impl_->txn("import of " + other.string());
  std::vector<std::int64_t> ids;
  CopyMaps maps;
  for (const Medium& m : src.media()) {
    std::string name = m.name;
    if (findMedium(name)) {
      if (!o.allow_rename)
        impl_->fail("import of " + other.string(),
                    "medium '" + m.name + "' already exists here (allow renaming to import it as '" +
                        m.name + " (2)')");
      for (int n = 2; findMedium(name); ++n) name = m.name + " (" + std::to_string(n) + ")";
    }
    ids.push_back(copyMedium(*src.impl_, m.id, *impl_, name, maps));
  }
  t.commit();
  return ids;
}

}  // namespace realbrush::db
