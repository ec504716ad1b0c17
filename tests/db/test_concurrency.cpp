// One file, several users: a writer and a reader at once (two objects, two processes), and a
// writer killed mid-transaction leaving the file consistent with every commit intact.
#include <gtest/gtest.h>

#include <csignal>

#include <sys/wait.h>
#include <unistd.h>

#include "helpers.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;
using rbtest::TempDir;

namespace {
Capture capture(std::int64_t medium, std::uint64_t seed, int side = 32) {
  Capture c;
  c.medium_id = medium;
  c.bytes = rbtest::photoBytes(".png", side, side, seed);
  c.format = "png";
  c.original_name = "c" + std::to_string(seed) + ".png";
  return c;
}
}  // namespace

TEST(Concurrency, WriterAndReaderObjectsOnOneFileBothSucceed) {
  TempDir dir;
  auto path = dir / "a.rblib";
  auto writer = Library::create(path);
  auto m = writer.addMedium({0, "oil", "", ""});
  auto reader = Library::open(path, OpenMode::ReadOnly);
  writer.transaction([&] {
    for (int i = 0; i < 5; ++i) writer.addCapture(capture(m, static_cast<std::uint64_t>(i)));
    // Mid-transaction the reader sees the last commit, not half of this one.
    EXPECT_EQ(reader.stats(m).captures, 0);
    EXPECT_EQ(reader.media().size(), 1u);
  });
  EXPECT_EQ(reader.stats(m).captures, 5);
  // A second writer waits for the first (busy timeout) rather than failing.
  auto writer2 = Library::open(path);
  writer2.addMedium({0, "ink", "", ""});
  EXPECT_EQ(writer.media().size(), 2u);
}

TEST(Concurrency, WriterAndReaderProcessesOnOneFileBothSucceed) {
  TempDir dir;
  auto path = dir / "a.rblib";
  std::int64_t m = 0;
  {
    auto lib = Library::create(path);
    m = lib.addMedium({0, "oil", "", ""});
  }
  constexpr int kWrites = 40;
  pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int rc = 0;
    try {
      auto lib = Library::open(path);
      for (int i = 0; i < kWrites; ++i) lib.addCapture(capture(m, static_cast<std::uint64_t>(1000 + i)));
    } catch (...) {
      rc = 3;
    }
    _exit(rc);
  }
  int reads = 0, last = 0;
  bool monotone = true;
  {
    auto lib = Library::open(path, OpenMode::ReadOnly);
    for (;;) {
      int n = lib.stats(m).captures;
      monotone &= n >= last;
      last = n;
      ++reads;
      int status = 0;
      if (waitpid(child, &status, WNOHANG) == child) {
        ASSERT_TRUE(WIFEXITED(status));
        EXPECT_EQ(WEXITSTATUS(status), 0);
        break;
      }
    }
    EXPECT_EQ(lib.stats(m).captures, kWrites);
  }
  EXPECT_TRUE(monotone);
  EXPECT_GT(reads, 0);
}

TEST(Concurrency, WriterKilledMidTransactionLosesOnlyItsOwnWork) {
  TempDir dir;
  auto path = dir / "a.rblib";
  std::int64_t m = 0;
  {
    auto lib = Library::create(path);
    m = lib.addMedium({0, "oil", "", ""});
    for (int i = 0; i < 10; ++i) lib.addCapture(capture(m, static_cast<std::uint64_t>(i)));
  }
  int pipefd[2];
  ASSERT_EQ(pipe(pipefd), 0);
  pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipefd[0]);
    try {
      auto lib = Library::open(path);
      lib.transaction([&] {
        lib.addMedium({0, "ink", "", ""});
        // Enough data that SQLite spills uncommitted pages into the WAL before the kill.
        for (int i = 0; i < 400; ++i) {
          lib.addCapture(capture(m, static_cast<std::uint64_t>(5000 + i), 96));
          if (i == 300) {
            char c = 'x';
            if (write(pipefd[1], &c, 1) != 1) _exit(4);
          }
        }
        pause();  // killed here, inside the open transaction
      });
    } catch (...) {
    }
    _exit(5);
  }
  close(pipefd[1]);
  char c = 0;
  ASSERT_EQ(read(pipefd[0], &c, 1), 1);
  close(pipefd[0]);
  kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_GT(std::filesystem::file_size(path.string() + "-wal"), 1u << 20) << "the kill should leave a busy WAL";

  auto lib = Library::open(path);  // quick_check runs on open
  EXPECT_TRUE(lib.check().empty());
  EXPECT_EQ(lib.media().size(), 1u);
  EXPECT_FALSE(lib.findMedium("ink"));
  EXPECT_EQ(lib.stats(m).captures, 10);
  for (const auto& cap : lib.captures(m, true)) EXPECT_NO_THROW(lib.decodeCapture(cap.id));
  // And the file takes new writes.
  lib.addMedium({0, "ink", "", ""});
  EXPECT_EQ(lib.media().size(), 2u);
}
