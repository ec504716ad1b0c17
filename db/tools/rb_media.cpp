// rb-media: look after media library files from the shell. Exit codes: 0 ok, 1 problems or
// errors (message on stderr starting "rb-media: "), 2 usage.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "realbrush/db/library.hpp"

namespace db = realbrush::db;
namespace fs = std::filesystem;

namespace {

std::string counts(const db::RoleCounts& c) {
  if (c.total() == 0) return "0";
  std::vector<std::string> parts;
  if (c.annotated) parts.push_back(std::to_string(c.annotated) + " annotated");
  if (c.extracted) parts.push_back(std::to_string(c.extracted) + " extracted");
  if (c.suspect) parts.push_back(std::to_string(c.suspect) + " suspect");
  if (c.failed) parts.push_back(std::to_string(c.failed) + " failed");
  std::string s = std::to_string(c.total()) + " (";
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? ", " : "") + parts[i];
  return s + ")";
}

std::string human(std::int64_t bytes) {
  char buf[32];
  if (bytes < 1024) std::snprintf(buf, sizeof buf, "%lld B", static_cast<long long>(bytes));
  else if (bytes < (1 << 20)) std::snprintf(buf, sizeof buf, "%.1f KiB", bytes / 1024.0);
  else if (bytes < (1ll << 30)) std::snprintf(buf, sizeof buf, "%.1f MiB", bytes / 1048576.0);
  else std::snprintf(buf, sizeof buf, "%.2f GiB", bytes / 1073741824.0);
  return buf;
}

// Names, reasons and descriptions come from the library file: escaped before printing, so a
// file cannot send terminal escapes or fake rows (db::printable).
void printTable(std::vector<std::vector<std::string>> rows) {
  for (auto& r : rows)
    for (auto& cell : r) cell = db::printable(cell);
  std::vector<std::size_t> w;
  for (const auto& r : rows)
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (w.size() <= i) w.push_back(0);
      w[i] = std::max(w[i], r[i].size());
    }
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t i = 0; i < r.size(); ++i) {
      line += r[i];
      if (i + 1 < r.size()) line += std::string(w[i] - r[i].size() + 2, ' ');
    }
    std::cout << line << "\n";
  }
}

db::Medium mediumByName(const db::Library& lib, const std::string& name) {
  auto m = lib.findMedium(name);
  if (!m) throw db::Error(lib.file().string() + ": no medium named '" + name + "'");
  return *m;
}

int cmdList(const std::string& file) {
  auto lib = db::Library::open(file, db::OpenMode::ReadOnly);
  std::vector<std::vector<std::string>> rows{{"medium", "captures", "shape", "smear", "smudge"}};
  for (const auto& m : lib.media()) {
    auto st = lib.stats(m.id);
    rows.push_back({m.name, std::to_string(st.captures), counts(st.shape), counts(st.smear), counts(st.smudge)});
  }
  printTable(rows);
  if (rows.size() == 1) std::cout << "(no media)\n";
  return 0;
}

std::int64_t fileBytes(const fs::path& p) {
  std::error_code ec;
  auto n = fs::file_size(p, ec);
  return ec ? 0 : static_cast<std::int64_t>(n);
}

void printMedium(const db::Library& lib, const db::Medium& m) {
  auto st = lib.stats(m.id);
  auto sz = lib.sizes(m.id);
  std::cout << "\nmedium '" << db::printable(m.name) << "' (id " << m.id << ")\n";
  if (!m.description.empty()) std::cout << "  description:  " << db::printable(m.description) << "\n";
  std::cout << "  created:      " << db::printable(m.created_at) << "\n";
  std::cout << "  captures:     " << st.captures << " (" << human(sz.capture_bytes) << ")";
  if (sz.raw_captures) std::cout << ", " << sz.raw_captures << " RAW";
  std::cout << "\n";
  std::cout << "  shape:        " << counts(st.shape) << "\n";
  std::cout << "  smear:        " << counts(st.smear) << "\n";
  std::cout << "  smudge:       " << counts(st.smudge) << "\n";
  std::cout << "  annotations:  " << human(sz.annotation_bytes) << "\n";
  std::cout << "  derived:      " << sz.derived_records << " records (" << human(sz.derived_bytes) << ")\n";
  for (const auto& e : lib.exemplars(m.id))
    if (e.state == db::ExemplarState::Failed)
      std::cout << "  failed:       " << db::printable(e.name) << ": " << db::printable(e.failure_reason) << "\n";
    else if (e.state == db::ExemplarState::Suspect)
      std::cout << "  suspect:      " << db::printable(e.name) << ": " << db::printable(e.suspect_reason) << "\n";
}

/// The figures of annotate's "quality" record, short: "spine 4% ribs 0x reach 97% folds 0.0% repair 0.00"
/// (a pair: F's then B's). "-" without one; the record is untrusted text.
std::string qualityText(const db::Library& lib, const db::Exemplar& e) {
  const auto rec = lib.derived(e.id, "quality");
  if (!rec || rec->json.empty()) return "-";
  const auto j = nlohmann::json::parse(rec->json, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return "(unreadable)";
  std::string out;
  for (const char* part : {"stroke", "foreground", "background"}) {
    if (!j.contains(part) || !j[part].is_object()) continue;
    const auto& q = j[part];
    auto num = [&](const char* k) { return q.contains(k) && q[k].is_number() ? q[k].get<double>() : -1.0; };
    char buf[160];
    std::snprintf(buf, sizeof buf, "%sspine %.0f%% ribs %dx reach %.0f%% folds %.1f%% repair %.2f",
                  std::string(part) == "stroke" ? "" : (std::string(part) == "foreground" ? "F: " : "B: "),
                  100 * num("spine_offset"), static_cast<int>(num("rib_crossings")), 100 * num("rib_coverage"),
                  100 * num("folded_before_repair"), num("repair_shift"));
    out += (out.empty() ? "" : "  ") + std::string(buf);
  }
  return out.empty() ? "-" : out;
}

int cmdExemplars(const std::string& file, const std::string& medium) {
  auto lib = db::Library::open(file, db::OpenMode::ReadOnly);
  std::vector<std::vector<std::string>> rows{{"medium", "exemplar", "role", "state", "quality", "reason"}};
  for (const auto& m : lib.media()) {
    if (!medium.empty() && m.name != medium) continue;
    for (const auto& e : lib.exemplars(m.id)) {
      std::string state = db::toString(e.state), reason;
      if (e.state == db::ExemplarState::Failed) reason = e.failure_reason;
      else if (!e.suspect_reason.empty()) reason = e.suspect_reason;
      if (e.accepted) state += " (accepted suspect)";
      const bool derived = e.state == db::ExemplarState::Extracted || e.state == db::ExemplarState::Suspect;
      rows.push_back({m.name, e.name, db::toString(e.role), state, derived ? qualityText(lib, e) : "-", reason});
    }
  }
  if (!medium.empty()) mediumByName(lib, medium);  // names an unknown medium
  printTable(rows);
  if (rows.size() == 1) std::cout << "(no exemplars)\n";
  return 0;
}

/// The exemplar NAME (in MEDIUM when given; the name must be unique otherwise).
db::Exemplar exemplarByName(const db::Library& lib, const std::string& name, const std::string& medium) {
  std::optional<db::Exemplar> found;
  std::vector<db::Medium> media;
  if (!medium.empty()) media.push_back(mediumByName(lib, medium));
  else media = lib.media();
  for (const auto& m : media)
    if (auto e = lib.findExemplar(m.id, name)) {
      if (found) throw db::Error(lib.file().string() + ": exemplar '" + name + "' is in several media; give --medium");
      found = *e;
    }
  if (!found)
    throw db::Error(lib.file().string() + ": no exemplar named '" + name + "'" +
                    (medium.empty() ? std::string() : " in medium '" + medium + "'"));
  return *found;
}

int cmdInfo(const std::string& file, const std::string& medium) {
  auto lib = db::Library::open(file, db::OpenMode::ReadOnly);
  std::cout << "file:           " << file << "\n";
  std::cout << "schema version: " << lib.userVersion() << " (this program: " << db::schemaVersion() << ")\n";
  std::cout << "size:           " << human(fileBytes(file)) << " (+ " << human(fileBytes(file + "-wal"))
            << " write-ahead log)\n";
  auto media = lib.media();
  std::cout << "media:          " << media.size() << "\n";
  std::cout << "calibrations:   " << lib.calibrations().size() << "\n";
  if (!medium.empty()) {
    printMedium(lib, mediumByName(lib, medium));
  } else {
    for (const auto& m : media) printMedium(lib, m);
  }
  return 0;
}

int cmdCheck(const std::string& file) {
  auto lib = db::Library::open(file, db::OpenMode::ReadOnly);
  bool tty = isatty(STDERR_FILENO);
  int last_shown = -1;
  auto problems = lib.check([&](int done, int total) {
    // Progress on stderr: a rewritten line on a terminal, every ~10% otherwise.
    int pct = total ? done * 100 / total : 100;
    if (tty) {
      std::cerr << "\rchecking blobs " << done << "/" << total << std::flush;
    } else if (pct / 10 != last_shown) {
      last_shown = pct / 10;
      std::cerr << "checking blobs " << done << "/" << total << "\n";
    }
  });
  if (tty) std::cerr << "\n";
  int raw = 0;
  for (const auto& m : lib.media()) raw += lib.sizes(m.id).raw_captures;
  if (raw) std::cerr << "note: " << raw << " RAW capture(s) not decoded (capture/ decodes RAW)\n";
  for (const auto& p : problems) std::cout << db::printable(p) << "\n";
  if (!problems.empty()) {
    std::cerr << "rb-media: " << file << ": " << problems.size() << " problem(s)\n";
    return 1;
  }
  std::cerr << file << ": ok\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rb-media: create, inspect, check and move media between RealBrush library files "
               "(one SQLite file holds media, their captures, exemplars and derived data).\n"
               "Exit status: 0 ok, 1 problems or errors, 2 usage."};
  app.require_subcommand(1);
  std::string file, medium, other, out, new_name;
  bool yes = false, rename = false;

  auto* create = app.add_subcommand("create", "Create a new, empty library file (fails if FILE exists).");
  create->add_option("FILE", file, "library file to create")->required();

  auto* list = app.add_subcommand("list", "List media with their captures and exemplar counts by role "
                                          "and state (annotated, extracted, suspect, failed).");
  list->add_option("FILE", file, "library file")->required();

  auto* info = app.add_subcommand("info", "Show the schema version, file size and per-medium detail "
                                          "(captures, counts, stored bytes, failed and suspect exemplars).");
  info->add_option("FILE", file, "library file")->required();
  info->add_option("MEDIUM", medium, "only this medium (by name)");

  auto* exs = app.add_subcommand("exemplars", "List exemplars: medium, name, role, state (annotated, "
                                              "extracted, suspect, failed), quality figures and the reason of a "
                                              "suspect or failed one.");
  exs->add_option("FILE", file, "library file")->required();
  exs->add_option("--medium", medium, "only this medium (by name)");

  std::string exemplar;
  auto* delx = app.add_subcommand("delete-exemplar", "Delete one exemplar with its marks and derived data "
                                                     "(one transaction; its capture stays).");
  delx->add_option("FILE", file, "library file")->required();
  delx->add_option("EXEMPLAR", exemplar, "exemplar name (e.g. 01-03, as rb-capture split names them)")->required();
  delx->add_option("--medium", medium, "medium of the exemplar (when the name is in several)");

  auto* acc = app.add_subcommand("accept-exemplar", "Accept a suspect exemplar for painting as it is (its "
                                                    "reason is kept; the next extraction judges it again).");
  acc->add_option("FILE", file, "library file")->required();
  acc->add_option("EXEMPLAR", exemplar, "exemplar name")->required();
  acc->add_option("--medium", medium, "medium of the exemplar (when the name is in several)");

  auto* ren = app.add_subcommand("rename", "Rename medium OLD to NEW (fails if NEW exists).");
  ren->add_option("FILE", file, "library file")->required();
  ren->add_option("OLD", medium, "current medium name")->required();
  ren->add_option("NEW", new_name, "new medium name")->required();

  auto* del = app.add_subcommand("delete", "Delete a medium and everything it owns (captures, exemplars, "
                                           "derived data). Refuses without --yes.");
  del->add_option("FILE", file, "library file")->required();
  del->add_option("MEDIUM", medium, "medium name")->required();
  del->add_flag("--yes", yes, "confirm the deletion");

  auto* exp = app.add_subcommand("export", "Copy one medium, with its captures, the calibrations they use, "
                                           "exemplars and derived data, into a NEW standalone file OUT.");
  exp->add_option("FILE", file, "library file")->required();
  exp->add_option("MEDIUM", medium, "medium name")->required();
  exp->add_option("OUT", out, "new library file to write (must not exist)")->required();

  auto* imp = app.add_subcommand("import", "Merge every medium of OTHER into FILE in one transaction. A "
                                           "medium name already in FILE is refused unless --rename. OTHER is never changed (an "
                                           "older OTHER is migrated in a private copy).");
  imp->add_option("FILE", file, "library file to import into")->required();
  imp->add_option("OTHER", other, "library file to import from (read only)")->required();
  imp->add_flag("--rename", rename, "import a clashing medium as 'name (2)' instead of failing");

  auto* chk = app.add_subcommand("check", "Check the file: SQLite integrity, foreign keys, and that every "
                                          "image blob is within limits and decodes. Progress on stderr, "
                                          "problems on stdout; exit 1 if there are any.");
  chk->add_option("FILE", file, "library file")->required();

  auto* upg = app.add_subcommand("upgrade", "Migrate FILE to this program's schema version, keeping a "
                                            "FILE.vN-backup copy first (read-only tools such as rb-paint "
                                            "refuse an older file). Nothing else changes.");
  upg->add_option("FILE", file, "library file")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  try {
    if (*create) {
      db::Library::create(file);
      std::cout << "created " << file << " (schema version " << db::schemaVersion() << ")\n";
      return 0;
    }
    if (*list) return cmdList(file);
    if (*info) return cmdInfo(file, medium);
    if (*chk) return cmdCheck(file);
    if (*exs) return cmdExemplars(file, medium);
    if (*delx) {
      auto lib = db::Library::open(file);
      const db::Exemplar e = exemplarByName(lib, exemplar, medium);
      lib.deleteExemplar(e.id);
      std::cout << "deleted exemplar '" << db::printable(e.name) << "' of medium '" << db::printable(lib.medium(e.medium_id).name) << "'\n";
      return 0;
    }
    if (*acc) {
      auto lib = db::Library::open(file);
      const db::Exemplar e = exemplarByName(lib, exemplar, medium);
      lib.acceptExemplar(e.id);
      std::cout << "accepted suspect exemplar '" << db::printable(e.name) << "' (" << db::printable(e.suspect_reason) << "): it is painted with\n";
      return 0;
    }
    if (*upg) {
      auto lib = db::Library::open(file);
      if (lib.openedVersion() == lib.userVersion()) {
        std::cout << file << ": already at schema version " << lib.userVersion() << "\n";
      } else {
        std::cout << file << ": upgraded from schema version " << lib.openedVersion() << " to " << lib.userVersion()
                  << " (the old file is kept as " << file << ".v" << lib.openedVersion() << "-backup)\n";
      }
      return 0;
    }
    if (*ren) {
      auto lib = db::Library::open(file);
      lib.renameMedium(mediumByName(lib, medium).id, new_name);
      std::cout << "renamed '" << medium << "' to '" << new_name << "'\n";
      return 0;
    }
    if (*del) {
      auto lib = db::Library::open(file);
      auto m = mediumByName(lib, medium);
      if (!yes) {
        auto st = lib.stats(m.id);
        std::cerr << "rb-media: would delete medium '" << db::printable(m.name) << "' with " << st.captures << " captures and "
                  << st.shape.total() + st.smear.total() + st.smudge.total()
                  << " exemplars; run again with --yes to delete it\n";
        return 1;
      }
      lib.deleteMedium(m.id);
      std::cout << "deleted medium '" << db::printable(m.name) << "'\n";
      return 0;
    }
    if (*exp) {
      auto lib = db::Library::open(file, db::OpenMode::ReadOnly);
      lib.exportMedium(mediumByName(lib, medium).id, out);
      std::cout << "exported '" << medium << "' to " << out << "\n";
      return 0;
    }
    if (*imp) {
      auto lib = db::Library::open(file);
      auto ids = lib.importFrom(other, {.allow_rename = rename});
      for (auto id : ids) std::cout << "imported '" << db::printable(lib.medium(id).name) << "'\n";
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "rb-media: " << db::printable(e.what()) << "\n";
    return 1;
  }
  return 2;
}
