// Issue 18: I/O errors and a full disk, injected by a VFS shim (fault_vfs.hpp) into every
// write, sync, truncate and open of a few write paths, one N at a time until the operation
// needs fewer than N: creating a library, importing a photo with its --role exemplar, storing
// an exemplar's derived records, marking one failed, renaming and deleting, export and import.
// After each injected failure the operation reports an error, the library passes
// integrity_check and Library::check, holds exactly what it held before (every row of every
// table compared), and a retry succeeds and gives what a run without faults gives.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sqlite3.h>

#include "fault_vfs.hpp"
#include "realbrush/capture/import.hpp"
#include "realbrush/db/library.hpp"

namespace db = realbrush::db;
namespace rc = realbrush::capture;
namespace fs = std::filesystem;
namespace fault = rbtest::fault;

namespace {

struct Tmp {
  fs::path dir = fs::temp_directory_path() / ("rb-fault-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Tmp() {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Tmp() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

/// Everything a file holds, table by table, each row as its columns' types and bytes (rows
/// sorted); created_at columns left out (a retry stamps its own time). "" when there is no file.
std::string snapshot(const fs::path& file) {
  if (!fs::exists(file)) return "";
  sqlite3* c = nullptr;
  if (sqlite3_open_v2(file.c_str(), &c, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    std::string e = std::string("<cannot open: ") + sqlite3_errmsg(c) + ">";
    sqlite3_close(c);
    return e;
  }
  std::string out;
  auto each = [&](const std::string& sql, const std::function<void(sqlite3_stmt*)>& row) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(c, sql.c_str(), -1, &s, nullptr) != SQLITE_OK) {
      out += "<" + sql + ": " + sqlite3_errmsg(c) + ">";
      return;
    }
    int rc;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) row(s);
    if (rc != SQLITE_DONE) out += "<" + sql + ": " + sqlite3_errmsg(c) + ">";
    sqlite3_finalize(s);
  };
  each("PRAGMA integrity_check", [&](sqlite3_stmt* s) { out += std::string("integrity: ") + reinterpret_cast<const char*>(sqlite3_column_text(s, 0)) + "\n"; });
  each("PRAGMA user_version", [&](sqlite3_stmt* s) { out += "version " + std::to_string(sqlite3_column_int(s, 0)) + "\n"; });
  std::vector<std::string> tables;
  each("SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name",
       [&](sqlite3_stmt* s) { tables.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 0))); });
  for (const auto& t : tables) {
    std::vector<std::string> rows;
    each("SELECT * FROM \"" + t + "\"", [&](sqlite3_stmt* s) {
      std::string r;
      for (int i = 0; i < sqlite3_column_count(s); ++i) {
        if (std::string(sqlite3_column_name(s, i)) == "created_at") continue;
        const int type = sqlite3_column_type(s, i);
        const void* p = type == SQLITE_BLOB ? sqlite3_column_blob(s, i) : sqlite3_column_text(s, i);
        const int n = sqlite3_column_bytes(s, i);
        r += std::to_string(type) + ":" + std::to_string(n) + ":" + (p ? std::string(static_cast<const char*>(p), n) : "") + "|";
      }
      rows.push_back(std::move(r));
    });
    std::sort(rows.begin(), rows.end());
    out += "table " + t + " " + std::to_string(rows.size()) + " rows\n";
    for (const auto& r : rows) out += r + "\n";
  }
  sqlite3_close(c);
  return out;
}

void copyLibrary(const fs::path& from, const fs::path& to) {
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(to.string() + s);
  if (fs::exists(from)) fs::copy_file(from, to);
}

/// Files beside `lib` that nothing should leave: creation temp files, -wal/-shm of a file that is not there.
std::vector<std::string> leftovers(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find(".creating-") != std::string::npos || n.find(".tmp") != std::string::npos) out.push_back(n);
    for (const char* s : {"-wal", "-shm"})
      if (n.size() > 4 && n.ends_with(s) && !fs::exists(dir / n.substr(0, n.size() - 4))) out.push_back(n);
  }
  return out;
}

cv::Mat noise(int w, int h, int type, unsigned seed) {
  cv::Mat m(h, w, type);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_16U ? 65535 : 255);
  return m;
}

void writeJpeg(const fs::path& p, unsigned seed) {
  std::vector<std::uint8_t> b;
  cv::imencode(".jpg", noise(96, 64, CV_8UC3, seed), b, {cv::IMWRITE_JPEG_QUALITY, 90});
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// What a few extracted exemplars leave: two media, a capture and shape exemplar each, one
/// with derived records, both with masks.
void makeBase(const fs::path& file) {
  auto lib = db::Library::create(file);
  for (const char* name : {"oil", "ink"}) {
    const auto m = lib.addMedium({0, name, std::string("the ") + name, ""});
    db::Capture c;
    c.medium_id = m;
    c.bytes = db::encodePng(noise(80, 60, CV_8UC3, static_cast<unsigned>(m)));
    c.format = "png";
    c.width = 80;
    c.height = 60;
    c.original_name = std::string(name) + ".png";
    const auto cap = lib.addCapture(c);
    for (int k = 1; k <= 2; ++k) {
      db::Exemplar e;
      e.medium_id = m;
      e.capture_id = cap;
      e.name = std::string(name) + "-0" + std::to_string(k);
      e.annotation.region = {4, 4, 48, 32};
      e.annotation.spine = {{6, 10}, {40, 20}};
      e.annotation.mask = noise(48, 32, CV_8UC1, static_cast<unsigned>(10 * m + k));
      const auto id = lib.addExemplar(e);
      if (k == 1)
        lib.replaceDerived(id, {{"lightness", noise(48, 32, CV_16UC1, 7), ""}, {"vectorization", {}, R"({"samples":[]})"}},
                           db::ExemplarState::Extracted);
    }
  }
}

/// What the derived records of one exemplar look like: images of a few pages each, JSON.
std::vector<db::Derived> someDerived() {
  return {{"crop", {}, R"({"x":4,"y":4,"w":48,"h":32})"},
          {"lightness", noise(160, 120, CV_16UC1, 1), ""},
          {"mask", noise(160, 120, CV_8UC1, 2), ""},
          {"uv", noise(160, 120, CV_16UC3, 3), ""},
          {"vectorization", {}, std::string(R"({"samples":[)") + std::string(20000, ' ') + "]}"}};
}

struct Case {
  std::string name;
  bool base = true;                              ///< starts from makeBase's library (else from nothing)
  std::function<void(const fs::path& dir)> op;   ///< throws when it fails
  std::vector<std::string> files = {"lib.rblib"};  ///< files compared (the library, an export)
  /// Create only: a failure to open the new library once it is in place under its name leaves
  /// it there, complete and empty (another process may be opening it), and says so.
  bool may_leave_new_library = false;
};

struct Mode {
  std::string name;
  unsigned ops;
  int error;
  bool persistent;
};

struct Figures {
  std::int64_t ops = 0, failures = 0, succeeded_anyway = 0, left_new_library = 0;
};

/// The loop: for N = 1, 2, ... the Nth counted operation fails until the operation needs
/// fewer than N. Returns the figures.
Figures faultLoop(const Tmp& t, const Case& c, const Mode& mode) {
  const fs::path base = t.dir / "base.rblib";
  const fs::path work = t.dir / "work";
  Figures f;
  auto fresh = [&] {
    fs::remove_all(work);
    fs::create_directories(work);
    if (c.base) copyLibrary(base, work / "lib.rblib");
  };
  auto state = [&] {
    std::string s;
    for (const auto& name : c.files) s += "== " + name + "\n" + snapshot(work / name);
    return s;
  };
  // Before, and after a run without faults.
  fresh();
  const std::string before = state();
  fault::count(mode.ops);
  c.op(work);
  f.ops = fault::counted();
  fault::disarm();
  const std::string after = state();
  EXPECT_NE(before, after) << c.name << " changed nothing";
  for (std::int64_t n = 1; n <= 2000; ++n) {
    fresh();
    std::string error;
    fault::arm(mode.ops, n, mode.error, mode.persistent);
    try {
      c.op(work);
    } catch (const std::exception& e) {
      error = e.what();
    }
    const std::int64_t injected = fault::injected();
    fault::disarm();
    const std::string now = state();
    const std::string where = c.name + ", " + mode.name + ", N = " + std::to_string(n) + ": ";
    EXPECT_TRUE(leftovers(work).empty()) << where << ::testing::PrintToString(leftovers(work));
    if (injected == 0) {  // it needed fewer than N operations: done
      EXPECT_EQ(error, "") << where;
      EXPECT_TRUE(now == after) << where << "a run without faults differs from the reference";
      break;
    }
    const bool left_new = c.may_leave_new_library && !error.empty() && now == after &&
                          error.find("the new library was created empty") != std::string::npos;
    if (left_new) {
      ++f.left_new_library;
    } else if (!error.empty()) {
      ++f.failures;
      EXPECT_TRUE(now == before) << where << "failed (" << error << ") but the files changed";
      EXPECT_TRUE(error.find("disk") != std::string::npos || error.find("I/O") != std::string::npos ||
                  error.find("open") != std::string::npos || error.find("full") != std::string::npos)
          << where << "unclear error: " << error;
    } else {
      ++f.succeeded_anyway;  // e.g. a failed checkpoint after the commit: the change is there
      EXPECT_TRUE(now == after) << where << "reported success but the files differ from a clean run";
    }
    if (c.base || fs::exists(work / "lib.rblib")) {
      try {
        const auto lib = db::Library::open(work / "lib.rblib");
        const auto problems = lib.check();
        EXPECT_TRUE(problems.empty()) << where << ::testing::PrintToString(problems);
      } catch (const std::exception& e) {
        ADD_FAILURE() << where << "does not open after the failure: " << e.what();
      }
    }
    // A retry (the disk has room again) succeeds and gives what a clean run gives.
    if (!error.empty() && !left_new) {
      fresh();  // the library as it was is what the retry starts from: `now == before` checked that
      try {
        c.op(work);
      } catch (const std::exception& e) {
        ADD_FAILURE() << where << "retry failed: " << e.what();
      }
      EXPECT_TRUE(state() == after) << where << "retry differs from a clean run";
    }
    if (::testing::Test::HasFailure()) break;  // one N's report is enough
  }
  std::cout << "fault loop " << c.name << ", " << mode.name << ": " << f.ops << " operations, " << f.failures
            << " injected failures rolled back, " << f.succeeded_anyway << " committed despite a later fault"
            << (c.may_leave_new_library ? ", " + std::to_string(f.left_new_library) + " left the new library complete and said so" : "")
            << "\n";
  return f;
}

std::vector<Case> cases() {
  std::vector<Case> out;
  out.push_back({"create a library", false, [](const fs::path& d) { db::Library::create(d / "lib.rblib"); }, {"lib.rblib"}, true});
  out.push_back({"import a photo with its role exemplar", true, [](const fs::path& d) {
                   writeJpeg(d / "photo.jpg", 5);
                   auto lib = db::Library::open(d / "lib.rblib");
                   const auto mid = lib.findMedium("ink")->id;
                   rc::ImportOptions o;
                   o.exemplar_role = "shape";
                   o.with_capture = [&](std::int64_t capture) {
                     db::Exemplar e;
                     e.medium_id = mid;
                     e.capture_id = capture;
                     e.name = "photo";
                     e.annotation.region = {0, 0, 96, 64};
                     lib.addExemplar(e);
                   };
                   const auto r = rc::importFile(lib, mid, d / "photo.jpg", o);
                   if (r.status != rc::ImportOutcome::Status::Imported) throw std::runtime_error(r.message);
                 }});
  out.push_back({"store an exemplar's derived records", true, [](const fs::path& d) {
                   auto lib = db::Library::open(d / "lib.rblib");
                   const auto e = lib.findExemplar(lib.findMedium("oil")->id, "oil-02");
                   lib.replaceDerived(e->id, someDerived(), db::ExemplarState::Extracted);
                 }});
  out.push_back({"mark an extracted exemplar failed", true, [](const fs::path& d) {
                   auto lib = db::Library::open(d / "lib.rblib");
                   lib.markFailed(lib.findExemplar(lib.findMedium("oil")->id, "oil-01")->id, "spine: too short");
                 }});
  out.push_back({"rename a medium", true, [](const fs::path& d) {
                   auto lib = db::Library::open(d / "lib.rblib");
                   lib.renameMedium(lib.findMedium("oil")->id, "oil paint");
                 }});
  out.push_back({"delete a medium", true, [](const fs::path& d) {
                   auto lib = db::Library::open(d / "lib.rblib");
                   lib.deleteMedium(lib.findMedium("oil")->id);
                 }});
  out.push_back({"delete an exemplar", true, [](const fs::path& d) {
                   auto lib = db::Library::open(d / "lib.rblib");
                   lib.deleteExemplar(lib.findExemplar(lib.findMedium("ink")->id, "ink-01")->id);
                 }});
  out.push_back({"export a medium", true,
                 [](const fs::path& d) {
                   const auto lib = db::Library::open(d / "lib.rblib", db::OpenMode::ReadOnly);
                   lib.exportMedium(lib.findMedium("oil")->id, d / "oil.rblib");
                 },
                 {"lib.rblib", "oil.rblib"}});
  out.push_back({"import another library", true, [](const fs::path& d) {
                   auto lib = db::Library::open(d / "lib.rblib");
                   lib.importFrom(d.parent_path() / "other.rblib", {true});
                 }});
  return out;
}

const std::vector<Mode> kModes = {
    {"I/O error on the Nth write, sync, truncate or open", fault::kAll, SQLITE_IOERR, false},
    {"disk full from the Nth write on", fault::kWrite, SQLITE_FULL, true},
};

}  // namespace

class FaultLoop : public ::testing::TestWithParam<int> {};

TEST_P(FaultLoop, EveryInjectedFailureLeavesTheLibraryAsItWasAndARetrySucceeds) {
  fault::install();
  Tmp t;
  makeBase(t.dir / "base.rblib");
  {
    auto other = db::Library::create(t.dir / "other.rblib");
    const auto m = other.addMedium({0, "oil", "from elsewhere", ""});
    db::Capture c;
    c.medium_id = m;
    c.bytes = db::encodePng(noise(40, 30, CV_8UC3, 99));
    c.format = "png";
    c.width = 40;
    c.height = 30;
    c.original_name = "elsewhere.png";
    other.addCapture(c);
  }
  const Case c = cases().at(static_cast<std::size_t>(GetParam()));
  for (const Mode& mode : kModes) {
    const Figures f = faultLoop(t, c, mode);
    EXPECT_GT(f.ops, 0) << c.name;
    EXPECT_GT(f.failures, 0) << c.name << ": no injected fault made it fail";
    if (HasFailure()) break;
  }
}

INSTANTIATE_TEST_SUITE_P(WritePaths, FaultLoop, ::testing::Range(0, 9));

#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"

// Extraction on a full disk: every write from the Nth on fails while rb-annotate's
// extractLibrary stores a stroke's records (and then tries to mark it failed). It reports the
// error and the library holds what it held before; with room again a rerun equals a clean one.
TEST(FaultLoopExtraction, ExtractionOnAFullDiskLeavesTheLibraryAsItWas) {
  fault::install();
  Tmp t;
  {
    auto lib = db::Library::create(t.dir / "base.rblib");
    const auto m = lib.addMedium({0, "ink", "", ""});
    cv::Mat photo(90, 160, CV_8UC3, cv::Scalar(228, 236, 242));
    std::vector<cv::Point> pts;
    for (int x = 20; x <= 140; x += 4) pts.emplace_back(x, 45 + static_cast<int>(12 * std::sin(x / 25.0)));
    cv::polylines(photo, pts, false, cv::Scalar(48, 37, 42), 9, cv::LINE_AA);
    cv::GaussianBlur(photo, photo, {0, 0}, 1.0);
    db::Capture c;
    c.medium_id = m;
    c.bytes = db::encodePng(photo);
    c.format = "png";
    c.width = photo.cols;
    c.height = photo.rows;
    c.original_name = "stroke.png";
    db::Exemplar e;
    e.medium_id = m;
    e.capture_id = lib.addCapture(c);
    e.name = "stroke";
    e.annotation.region = {0, 0, photo.cols, photo.rows};
    lib.addExemplar(e);
  }
  std::string clean_state;
  const Case c{"extract a stroke", true, [&](const fs::path& d) {
                 auto lib = db::Library::open(d / "lib.rblib");
                 const auto r = realbrush::annotate::extractLibrary(lib);
                 if (r.failed > 0) throw std::runtime_error(r.outcomes.at(0).reason);
               }};
  const Figures f = faultLoop(t, c, {"disk full from the Nth write on", fault::kWrite, SQLITE_FULL, true});
  EXPECT_GT(f.failures, 0);
  const auto lib = db::Library::open(t.dir / "work" / "lib.rblib", db::OpenMode::ReadOnly);
  EXPECT_EQ(lib.exemplars(lib.media().at(0).id).at(0).state, db::ExemplarState::Extracted)
      << "the clean run should extract the stroke: " << lib.exemplars(lib.media().at(0).id).at(0).failure_reason;
}
