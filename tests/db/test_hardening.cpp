// Issue 18: a library from someone else must not make us write outside a folder, print
// terminal escapes, trust numbers and text it holds, or miss damage; read-only folders open.
#include <gtest/gtest.h>

#include <chrono>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "helpers.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;
using rbtest::TempDir;
using rbtest::errorOf;

#define EXPECT_HAS(msg, text) EXPECT_NE((msg).find(text), std::string::npos) << "message: " << (msg)

namespace {

std::filesystem::path smallLibrary(const TempDir& dir, const std::string& name = "lib.rblib") {
  auto path = dir / name;
  auto lib = Library::create(path);
  rbtest::fillSmall(lib);
  return path;
}

bool hasProblem(const std::vector<std::string>& problems, const std::string& text) {
  for (const auto& p : problems)
    if (p.find(text) != std::string::npos) return true;
  return false;
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += s + "\n";
  return out;
}

}  // namespace

TEST(Hardening, NamesThatAreNotOnePathComponentAreRefusedOnWrite) {
  TempDir dir;
  auto lib = Library::create(dir / "lib.rblib");
  auto s = rbtest::fillSmall(lib);
  for (const std::string& bad : std::vector<std::string>{"../evil", "a/b", "a\\b", "..", ".", std::string("x\0y", 3), "x\x1b[2Jy", "x\ny"}) {
    EXPECT_NE(errorOf([&] { lib.addMedium({0, bad, "", ""}); }), "<no error>") << bad;
    EXPECT_NE(errorOf([&] { lib.renameMedium(s.medium, bad); }), "<no error>") << bad;
    Exemplar e = lib.exemplar(s.exemplar);
    e.name = bad;
    EXPECT_NE(errorOf([&] { lib.addExemplar(e); }), "<no error>") << bad;
  }
  EXPECT_HAS(errorOf([&] { lib.addMedium({0, "../../x", "", ""}); }), "single path components");
  // Ordinary names, dots inside included, still work.
  EXPECT_NO_THROW(lib.addMedium({0, "oil (2) v1.5..final", "", ""}));
  EXPECT_EQ(lib.media().size(), 2u);
}

TEST(Hardening, SafeFileNamesAndPrintableText) {
  EXPECT_EQ(fileNameFor("oil-01"), "oil-01");
  EXPECT_EQ(fileNameFor("../../etc"), "..%2F..%2Fetc");
  EXPECT_EQ(fileNameFor(".."), "%2E%2E");
  EXPECT_EQ(fileNameFor("a\\b%c"), "a%5Cb%25c");
  EXPECT_EQ(fileNameFor(""), "%00");
  EXPECT_EQ(fileNameFor("x").find('/'), std::string::npos);
  EXPECT_EQ(printable("a\x1b[2Jb\r\n"), "a\\x1b[2Jb\\x0d\\x0a");
  EXPECT_EQ(printable("plain 'oil' (2)"), "plain 'oil' (2)");
  // Beyond 7-bit: C1 controls (U+009B is CSI on some terminals), invalid UTF-8, bidi overrides
  // are escaped byte by byte; well-formed text in any script passes as it is.
  EXPECT_EQ(printable("a\xc2\x9b" "2Jb"), "a\\xc2\\x9b2Jb");
  EXPECT_EQ(printable("x\x9b" "y\xff\xc3"), "x\\x9by\\xff\\xc3");
  EXPECT_EQ(printable("\xe0\x80\xaf"), "\\xe0\\x80\\xaf");  // overlong '/'
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  EXPECT_EQ(printable("ab\xe2\x80\xae" "c"), "ab\\xe2\\x80\\xaec");  // U+202E right-to-left override
  EXPECT_EQ(printable("Öl, 墨, \xf0\x9f\x96\x8c"), "Öl, 墨, \xf0\x9f\x96\x8c");
}

TEST(Hardening, CheckReportsStoredNamesThatArePaths) {
  TempDir dir;
  auto path = smallLibrary(dir);
  rbtest::rawExec(path, "UPDATE media SET name = '../outside' WHERE id = 1;"
                        "UPDATE exemplars SET name = 'a/' || char(27) || '[2J' WHERE id = 1");
  auto lib = Library::open(path, OpenMode::ReadOnly);
  auto problems = lib.check();
  EXPECT_TRUE(hasProblem(problems, "medium 1 '../outside': name contains '/'")) << joined(problems);
  EXPECT_TRUE(hasProblem(problems, "exemplar 1 'a/\\x1b[2J'")) << joined(problems);
}

TEST(Hardening, ImportRefusesAFileWithPathNames) {
  TempDir dir;
  auto other = smallLibrary(dir, "other.rblib");
  rbtest::rawExec(other, "UPDATE exemplars SET name = '../../x' WHERE id = 1");
  auto lib = Library::create(dir / "lib.rblib");
  EXPECT_HAS(errorOf([&] { lib.importFrom(other); }), "exemplar '../../x'");
  EXPECT_TRUE(lib.media().empty());
}

TEST(Hardening, CheckFindsAFlippedCaptureByte) {
  TempDir dir;
  auto path = smallLibrary(dir);
  ASSERT_TRUE(Library::open(path).check().empty());
  // One byte of the PNG's tEXt/IDAT changed: the SHA-256 stored at import no longer matches.
  rbtest::rawExec(path, "UPDATE captures SET bytes = substr(bytes, 1, 199) || "
                        "CASE WHEN substr(bytes, 200, 1) = x'00' THEN x'01' ELSE x'00' END || substr(bytes, 201) WHERE id = 1");
  auto problems = Library::open(path, OpenMode::ReadOnly).check();
  EXPECT_TRUE(hasProblem(problems, "capture 1 'oil-sheet.png': bytes do not match the stored SHA-256")) << joined(problems);
}

TEST(Hardening, CheckFindsABrokenCheckConstraintOnAReadOnlyOpen) {
  TempDir dir;
  auto path = smallLibrary(dir);
  rbtest::rawExec(path, "PRAGMA ignore_check_constraints = ON; UPDATE captures SET width = -5 WHERE id = 1;"
                        "UPDATE annotations SET region_h = -1 WHERE exemplar_id = 1");
  auto lib = Library::open(path, OpenMode::ReadOnly);
  auto problems = lib.check();
  EXPECT_TRUE(hasProblem(problems, "captures row 1: breaks the CHECK constraint (width < 0 OR height < 0")) << joined(problems);
  EXPECT_TRUE(hasProblem(problems, "annotations row 1: breaks the CHECK constraint")) << joined(problems);
  EXPECT_HAS(errorOf([&] { lib.capture(1, false); }), "capture 1: stored width or height is negative");
  EXPECT_HAS(errorOf([&] { lib.exemplar(1); }), "region has a negative size");
}

TEST(Hardening, NumbersOutOfRangeAreRefusedOnRead) {
  TempDir dir;
  auto path = smallLibrary(dir);
  rbtest::rawExec(path, "UPDATE annotations SET mask_threshold = 9e999 WHERE exemplar_id = 1");
  {
    auto lib = Library::open(path, OpenMode::ReadOnly);
    EXPECT_HAS(errorOf([&] { lib.exemplar(1); }), "exemplar 1 'oil-01': stored mask_threshold inf is not within 0..100");
    EXPECT_TRUE(hasProblem(lib.check(), "mask_threshold"));
  }
  rbtest::rawExec(path, "UPDATE annotations SET mask_threshold = NULL, footprint_density = -1 WHERE exemplar_id = 1");
  auto lib = Library::open(path, OpenMode::ReadOnly);
  EXPECT_HAS(errorOf([&] { lib.exemplar(1); }), "footprint_density");
}

TEST(Hardening, HugeTextIsCappedOnWriteAndRefusedOnReadNamingTheExemplar) {
  TempDir dir;
  auto path = smallLibrary(dir);
  const std::string huge(5u << 20, 'x');
  {
    auto lib = Library::open(path);
    EXPECT_HAS(errorOf([&] { lib.markFailed(1, huge); }), "over the 16384 byte limit");
    EXPECT_HAS(errorOf([&] { lib.addMedium({0, "m", huge, ""}); }), "description");
    Exemplar e = lib.exemplar(1);
    e.name = "oil-02";
    e.annotation.extra_json = "{\"a\":\"" + huge + "\"}";
    EXPECT_HAS(errorOf([&] { lib.addExemplar(e); }), "extra_json");
    EXPECT_EQ(lib.exemplar(1).state, ExemplarState::Annotated);  // unchanged
  }
  rbtest::rawExec(path, "UPDATE exemplars SET state = 'failed', failure_reason = replace(hex(zeroblob(2500000)), '0', 'x') WHERE id = 1;"
                        "UPDATE annotations SET spine = '[' || replace(hex(zeroblob(3000000)), '00', '[1,1],') || '[1,1]]' WHERE exemplar_id = 1");
  const auto t0 = std::chrono::steady_clock::now();
  auto lib = Library::open(path, OpenMode::ReadOnly);
  EXPECT_HAS(errorOf([&] { lib.exemplar(1); }), "exemplar 1 'oil-01': failure_reason: stored text is 5000000 bytes");
  auto problems = lib.check();
  EXPECT_TRUE(hasProblem(problems, "exemplar 1 'oil-01'")) << joined(problems);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, 5.0);
}

namespace {
/// Runs fn in a child process as an unprivileged user when we are root (root ignores folder
/// permissions), else directly in a child; returns the child's exit status (0 = passed).
int inChildWithoutRoot(const std::function<int()>& fn) {
  pid_t pid = ::fork();
  if (pid == 0) {
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(90);
    ::_exit(fn());
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100;
}
}  // namespace

TEST(Hardening, LibraryInAReadOnlyFolderOpensReadOnly) {
  TempDir dir;
  const auto folder = dir / "shared";
  std::filesystem::create_directories(folder);
  const auto path = folder / "lib.rblib";
  { auto lib = Library::create(path); rbtest::fillSmall(lib); }
  ASSERT_FALSE(std::filesystem::exists(path.string() + "-wal"));
  ASSERT_FALSE(std::filesystem::exists(path.string() + "-shm"));
  ::chmod(dir.path().c_str(), 0755);
  ::chmod(folder.c_str(), 0555);
  ::chmod(path.c_str(), 0444);
  const int rc = inChildWithoutRoot([&] {
    try {
      auto lib = Library::open(path, OpenMode::ReadOnly);
      if (lib.media().size() != 1) return 2;
      if (lib.exemplar(1).name != "oil-01") return 3;
      if (!lib.check().empty()) return 4;
      if (std::filesystem::exists(path.string() + "-shm")) return 5;
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
  });
  ::chmod(folder.c_str(), 0755);
  EXPECT_EQ(rc, 0);
}

TEST(Hardening, ReadOnlyFolderWithUnfoldedWalSaysWhatToDo) {
  TempDir dir;
  const auto folder = dir / "shared";
  std::filesystem::create_directories(folder);
  const auto path = folder / "lib.rblib";
  { auto lib = Library::create(path); rbtest::fillSmall(lib); }
  rbtest::writeFile(path.string() + "-wal", std::vector<std::uint8_t>(4096, 1));
  ::chmod(dir.path().c_str(), 0755);
  ::chmod(folder.c_str(), 0555);
  const int rc = inChildWithoutRoot([&] {
    try {
      Library::open(path, OpenMode::ReadOnly);
      return 1;
    } catch (const Error& e) {
      return std::string(e.what()).find("holds changes not yet in the file") != std::string::npos ? 0 : 2;
    }
  });
  ::chmod(folder.c_str(), 0755);
  EXPECT_EQ(rc, 0);
}

TEST(Hardening, CreateRemovesCreationFilesOfKilledProcesses) {
  TempDir dir;
  pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const auto stale = dir / ("lib.rblib.creating-" + std::to_string(dead));
  rbtest::writeFile(stale, {1, 2, 3});
  rbtest::writeFile(stale.string() + "-wal", {1});
  const auto live = dir / ("lib.rblib.creating-" + std::to_string(::getppid()));  // a running process
  rbtest::writeFile(live, {1});
  auto lib = Library::create(dir / "lib.rblib");
  EXPECT_FALSE(std::filesystem::exists(stale));
  EXPECT_FALSE(std::filesystem::exists(stale.string() + "-wal"));
  EXPECT_TRUE(std::filesystem::exists(live));
}

// --- image bombs: decode work checked from the header, before anything is allocated ---------

namespace {
std::vector<std::uint8_t> jpegOf(int w, int h, std::uint64_t seed, bool progressive = false) {
  std::vector<std::uint8_t> out;
  std::vector<int> params{cv::IMWRITE_JPEG_QUALITY, 90};
  if (progressive) params.insert(params.end(), {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  cv::imencode(".jpg", rbtest::noiseImage(w, h, CV_8UC3, seed), out, params);
  return out;
}
/// Sets the SOF frame header's dimensions (a header claiming more than the data holds).
void setJpegSize(std::vector<std::uint8_t>& b, int w, int h) {
  for (std::size_t i = 2; i + 9 < b.size(); ++i)
    if (b[i] == 0xFF && (b[i + 1] == 0xC0 || b[i + 1] == 0xC2)) {
      b[i + 5] = static_cast<std::uint8_t>(h >> 8), b[i + 6] = static_cast<std::uint8_t>(h & 255);
      b[i + 7] = static_cast<std::uint8_t>(w >> 8), b[i + 8] = static_cast<std::uint8_t>(w & 255);
      return;
    }
}
void put16le(std::vector<std::uint8_t>& b, std::uint32_t v) { b.push_back(v & 255), b.push_back((v >> 8) & 255); }
void put32le(std::vector<std::uint8_t>& b, std::uint32_t v) { put16le(b, v & 0xffff), put16le(b, v >> 16); }
}  // namespace

TEST(Hardening, JpegClaimingFarMorePixelsThanItsBytesHoldIsRefused) {
  auto b = jpegOf(16, 16, 1);
  setJpegSize(b, 16000, 7500);
  ASSERT_LT(b.size(), 2000u);
  const std::string msg = errorOf([&] { decodeImage(b, BlobLimits{}, "capture 3 'bomb.jpg'"); });
  EXPECT_HAS(msg, "capture 3 'bomb.jpg': jpeg 16000x7500 claims pixels per byte of file");
  EXPECT_HAS(msg, "over the limit of 4096");
}

TEST(Hardening, JpegWithTooManyScansIsRefused) {
  auto b = jpegOf(64, 64, 2, true);
  // 100 more start-of-scan markers (as a progressive file of thousands of scans has), in a COM segment.
  std::vector<std::uint8_t> com{0xFF, 0xFE, 0x00, 0x00};
  for (int i = 0; i < 100; ++i) com.insert(com.end(), {0xFF, 0xDA});
  com[2] = static_cast<std::uint8_t>((com.size() - 2) >> 8), com[3] = static_cast<std::uint8_t>((com.size() - 2) & 255);
  b.insert(b.begin() + 2, com.begin(), com.end());
  EXPECT_HAS(errorOf([&] { checkDecodeWork(b, BlobLimits{}, "x.jpg"); }), "has scans");
  EXPECT_NO_THROW(checkDecodeWork(jpegOf(64, 64, 2, true), BlobLimits{}, "ok.jpg"));  // an ordinary progressive file
}

TEST(Hardening, TruncatedJpegWithAnEndMarkerAppendedIsRefused) {
  auto b = jpegOf(256, 256, 3);
  ASSERT_NO_THROW(decodeImage(b, BlobLimits{}, "whole.jpg"));
  b.resize(b.size() * 6 / 10);
  b.insert(b.end(), {0xFF, 0xD9});
  EXPECT_HAS(errorOf([&] { decodeImage(b, BlobLimits{}, "cut.jpg"); }), "cut.jpg: jpeg is truncated or corrupt (libjpeg:");
}

TEST(Hardening, TiffWithAHugeTileIsRefused) {
  std::vector<std::uint8_t> b{'I', 'I', 42, 0};
  put32le(b, 8);
  const std::vector<std::pair<int, std::uint32_t>> tags{{256, 100}, {257, 100}, {258, 8}, {277, 3}, {322, 16384}, {323, 16384}};
  put16le(b, static_cast<std::uint32_t>(tags.size()));
  for (const auto& [tag, v] : tags) {
    put16le(b, static_cast<std::uint32_t>(tag));
    put16le(b, 4);  // LONG
    put32le(b, 1);
    put32le(b, v);
  }
  put32le(b, 0);
  EXPECT_HAS(errorOf([&] { checkDecodeWork(b, BlobLimits{}, "tile.tif"); }), "tile.tif: tiff 100x100 has tiles of 16384x16384");
}

TEST(Hardening, SixteenBitPngDecodingPastTheByteLimitIsRefused) {
  std::vector<std::uint8_t> b{0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  for (std::uint32_t v : {16384u, 7300u})
    for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s));
  b.insert(b.end(), {16, 2, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_HAS(errorOf([&] { checkDecodeWork(b, BlobLimits{}, "deep.png"); }), "deep.png: png 16384x7300 decodes to bytes (717619200)");
}

// One row failing the read checks (a reason past the limit, a mask blob that is not a PNG)
// throws from the strict listing, but the listing with an `unreadable` list leaves out that
// row alone and names it, so its medium still lists (and paints with) the rest.
TEST(Hardening, ListingSkipsAndNamesAnUnreadableExemplarKeepingTheRest) {
  TempDir dir;
  auto path = dir / "lib.rblib";
  {
    auto lib = Library::create(path);
    auto s = rbtest::fillSmall(lib);
    Exemplar e = lib.exemplar(s.exemplar);
    for (const char* name : {"oil-02", "oil-03", "oil-04"}) {
      e.name = name;
      lib.addExemplar(e);
    }
  }
  rbtest::rawExec(path, "UPDATE exemplars SET state = 'failed', failure_reason = replace(hex(zeroblob(20000)), '0', 'x') "
                        "WHERE name = 'oil-02';"
                        "UPDATE annotations SET mask = x'00112233' WHERE exemplar_id = (SELECT id FROM exemplars WHERE name = 'oil-04')");
  auto lib = Library::open(path, OpenMode::ReadOnly);
  const auto medium = lib.media().at(0).id;
  EXPECT_HAS(errorOf([&] { lib.exemplars(medium); }), "exemplar 2 'oil-02': failure_reason");
  std::vector<std::string> unreadable;
  const auto rows = lib.exemplars(medium, std::nullopt, unreadable);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].name, "oil-01");
  EXPECT_EQ(rows[1].name, "oil-03");
  ASSERT_EQ(unreadable.size(), 2u) << joined(unreadable);
  EXPECT_HAS(unreadable[0], "exemplar 2 'oil-02': failure_reason: stored text is 40000 bytes");
  EXPECT_HAS(unreadable[1], "exemplar 4 'oil-04': mask");
  // With a role filter the same rows are named, and nothing else is.
  unreadable.clear();
  EXPECT_EQ(lib.exemplars(medium, Role::Shape, unreadable).size(), 2u);
  EXPECT_EQ(unreadable.size(), 2u);
  unreadable.clear();
  EXPECT_TRUE(lib.exemplars(medium, Role::Smear, unreadable).empty());
  EXPECT_TRUE(unreadable.empty());
}
