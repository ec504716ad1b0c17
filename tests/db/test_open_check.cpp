// A read-only open does not read the whole file (issue 17: quick_check cost 0.6 s at 168 MB on
// every open): damage is found where it is read, on a writable open, and by check(). And the
// content digest that keys the runtime's index cache.
#include <gtest/gtest.h>

#include <algorithm>

#include "helpers.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;
using rbtest::TempDir;

namespace {

#define EXPECT_HAS(msg, text) EXPECT_NE((msg).find(text), std::string::npos) << "message: " << (msg)

/// A library whose second capture is a ~200 KB PNG, spread over SQLite overflow pages.
std::filesystem::path libraryWithBigCapture(const TempDir& dir, std::int64_t& big, std::vector<std::uint8_t>& bytes) {
  auto path = dir / "a.rblib";
  auto lib = Library::create(path);
  auto s = rbtest::fillSmall(lib);
  Capture c;
  c.medium_id = s.medium;
  c.bytes = bytes = rbtest::photoBytes(".png", 260, 260, 77);
  c.format = "png";
  c.original_name = "big.png";
  big = lib.addCapture(c);
  return path;
}

}  // namespace

TEST(OpenCheck, DamagedPageIsFoundWhereReadNotOnAReadOnlyOpen) {
  TempDir dir;
  std::int64_t big = 0;
  std::vector<std::uint8_t> png;
  const auto path = libraryWithBigCapture(dir, big, png);
  ASSERT_GT(png.size(), 100000u);
  // Break the overflow chain in the middle of the big photo: the page that holds its middle
  // bytes points to a page past the end of the file.
  auto file = rbtest::readFile(path);
  const auto mid = png.begin() + static_cast<long>(png.size() / 2);
  const auto at = std::search(file.begin(), file.end(), mid, mid + 64);
  ASSERT_NE(at, file.end());
  const std::size_t page = static_cast<std::size_t>(at - file.begin()) / 4096 * 4096;
  for (int k = 0; k < 4; ++k) file[page + static_cast<std::size_t>(k)] = k == 0 ? 0x7f : 0xff;
  rbtest::writeFile(path, file);

  // Read-only: opens, reads what is whole, and names the file where the damage is read.
  auto ro = Library::open(path, OpenMode::ReadOnly);
  EXPECT_EQ(ro.media().size(), 1u);
  EXPECT_EQ(ro.exemplars(ro.media()[0].id).size(), 1u);
  EXPECT_NO_THROW(ro.decodeCapture(1));
  EXPECT_HAS(rbtest::errorOf([&] { ro.capture(big, true); }), path.string());
  // check() reads it all and says so (a problem line, or an error, naming the file).
  std::string found;
  try {
    const auto problems = ro.check();
    if (!problems.empty()) found = problems[0];
  } catch (const Error& e) {
    found = e.what();
  }
  EXPECT_HAS(found, path.string());
  EXPECT_HAS(found, "malformed");
  // A writer refuses the damaged file outright.
  EXPECT_HAS(rbtest::errorOf([&] { Library::open(path); }), "damaged file (quick_check");
}

TEST(OpenCheck, ReadOnlyOpenOfAGoodFileReadsFewPages) {
  TempDir dir;
  std::int64_t big = 0;
  std::vector<std::uint8_t> png;
  const auto path = libraryWithBigCapture(dir, big, png);
  // Every page past the schema made unreadable garbage would fail quick_check; a read-only
  // open that touches only the header and the schema still opens. (The capture table's pages
  // hold the big photo: zeroing its last overflow pages breaks only that photo.)
  auto file = rbtest::readFile(path);
  const auto end = png.end() - 64;
  const auto at = std::search(file.begin(), file.end(), end, end + 64);
  ASSERT_NE(at, file.end());
  const std::size_t page = static_cast<std::size_t>(at - file.begin()) / 4096 * 4096;
  std::fill(file.begin() + static_cast<long>(page), file.begin() + static_cast<long>(page) + 4, std::uint8_t{0xee});
  rbtest::writeFile(path, file);
  EXPECT_NO_THROW(Library::open(path, OpenMode::ReadOnly));
  EXPECT_HAS(rbtest::errorOf([&] { Library::open(path, OpenMode::ReadWrite); }), "damaged file");
}

TEST(OpenCheck, DerivedDigestFollowsTheStoredBytes) {
  TempDir dir;
  auto lib = Library::create(dir / "a.rblib");
  auto s = rbtest::fillSmall(lib);
  const cv::Mat img = rbtest::noiseImage(40, 30, CV_16UC1, 3);
  lib.replaceDerived(s.exemplar, {{"lightness", img, ""}, {"vectorization", {}, R"({"a":1})"}}, ExemplarState::Extracted);
  const std::string all = lib.derivedDigest(s.exemplar, {});
  EXPECT_EQ(all.size(), 64u);
  EXPECT_EQ(all, lib.derivedDigest(s.exemplar, {"lightness", "vectorization"}));
  EXPECT_NE(all, lib.derivedDigest(s.exemplar, {"vectorization", "lightness"}));
  EXPECT_NE(all, lib.derivedDigest(s.exemplar, {"lightness"}));
  EXPECT_NE(lib.derivedDigest(s.exemplar, {"lightness"}), lib.derivedDigest(s.exemplar, {"lightness", "missing"}));
  // The same records again: the same digest. One pixel or one JSON byte changed: another.
  lib.replaceDerived(s.exemplar, {{"lightness", img, ""}, {"vectorization", {}, R"({"a":1})"}}, ExemplarState::Extracted);
  EXPECT_EQ(all, lib.derivedDigest(s.exemplar, {}));
  cv::Mat other = img.clone();
  other.at<std::uint16_t>(5, 5) ^= 1;
  lib.replaceDerived(s.exemplar, {{"lightness", other, ""}, {"vectorization", {}, R"({"a":1})"}}, ExemplarState::Extracted);
  const std::string changed = lib.derivedDigest(s.exemplar, {});
  EXPECT_NE(all, changed);
  lib.replaceDerived(s.exemplar, {{"lightness", other, ""}, {"vectorization", {}, R"({"a":2})"}}, ExemplarState::Extracted);
  EXPECT_NE(changed, lib.derivedDigest(s.exemplar, {}));
  // Another exemplar with the same records hashes alike (the key is content, not the id).
  const auto cap = lib.capture(s.capture, false);
  Exemplar e = lib.exemplar(s.exemplar);
  e.id = 0;
  e.name = "oil-02";
  const auto second = lib.addExemplar(e);
  lib.replaceDerived(second, {{"lightness", other, ""}, {"vectorization", {}, R"({"a":2})"}}, ExemplarState::Extracted);
  EXPECT_EQ(lib.derivedDigest(second, {}), lib.derivedDigest(s.exemplar, {}));
  (void)cap;
}
