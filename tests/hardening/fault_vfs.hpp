// A fault-injecting SQLite VFS for tests (issue 18), in the style of SQLite's own I/O-error
// tests: a shim over the default VFS that counts the write-side operations (xWrite, xSync,
// xTruncate, xOpen) of every file SQLite opens and fails the Nth with a chosen error, once or,
// like a full disk, that one and every one after it.
#pragma once

#include <cstdint>

namespace rbtest::fault {

enum Op : unsigned { kWrite = 1, kSync = 2, kTruncate = 4, kOpen = 8, kAll = 15 };

/// Registers the shim as SQLite's default VFS (once; every later sqlite3_open uses it).
void install();
/// Fails the `n`th (1-based) counted operation of the kinds in `ops` with `error`
/// (SQLITE_IOERR_WRITE, SQLITE_FULL, ...; xOpen fails with SQLITE_CANTOPEN); with `persistent`
/// every counted operation after it fails too. Resets the counters.
void arm(unsigned ops, std::int64_t n, int error, bool persistent);
/// Counts operations of the kinds in `ops` without failing any (n = 0). Resets the counters.
void count(unsigned ops);
/// Stops failing (counters kept).
void disarm();
/// Counted operations since the last arm/count.
std::int64_t counted();
/// Operations failed since the last arm/count.
std::int64_t injected();

}  // namespace rbtest::fault
