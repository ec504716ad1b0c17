// The fault-injecting VFS: every sqlite3_file is wrapped; its io_methods forward to the real
// file's, and the counted ones consult the shared fault state first.
#include "fault_vfs.hpp"

#include <cstring>
#include <mutex>

#include <sqlite3.h>

namespace rbtest::fault {
namespace {

struct State {
  unsigned ops = 0;
  std::int64_t n = 0;  ///< 0: never fail
  int error = SQLITE_IOERR;
  bool persistent = false;
  bool armed = false;
  std::int64_t counted = 0, injected = 0;
};
State g;
std::mutex g_mutex;  // SQLite may call from more than one connection

/// True when this operation is to fail.
bool hit(unsigned op) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (!(g.ops & op)) return false;
  ++g.counted;
  if (!g.armed || g.n <= 0) return false;
  if (g.counted == g.n || (g.persistent && g.counted > g.n)) {
    ++g.injected;
    return true;
  }
  return false;
}

int errorFor(unsigned op) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g.error == SQLITE_FULL) return SQLITE_FULL;
  switch (op) {
    case kWrite: return SQLITE_IOERR_WRITE;
    case kSync: return SQLITE_IOERR_FSYNC;
    case kTruncate: return SQLITE_IOERR_TRUNCATE;
    default: return g.error;
  }
}

struct File {
  sqlite3_file base;   // our methods
  sqlite3_file* real;  // the default VFS's file, allocated right after this struct
};

sqlite3_vfs* g_real = nullptr;
sqlite3_vfs g_vfs;
sqlite3_io_methods g_methods_v1, g_methods_v2, g_methods_v3;

sqlite3_file* real(sqlite3_file* f) { return reinterpret_cast<File*>(f)->real; }

int xClose(sqlite3_file* f) { return real(f)->pMethods->xClose(real(f)); }
int xRead(sqlite3_file* f, void* p, int n, sqlite3_int64 off) { return real(f)->pMethods->xRead(real(f), p, n, off); }
int xWrite(sqlite3_file* f, const void* p, int n, sqlite3_int64 off) {
  if (hit(kWrite)) return errorFor(kWrite);
  return real(f)->pMethods->xWrite(real(f), p, n, off);
}
int xTruncate(sqlite3_file* f, sqlite3_int64 size) {
  if (hit(kTruncate)) return errorFor(kTruncate);
  return real(f)->pMethods->xTruncate(real(f), size);
}
int xSync(sqlite3_file* f, int flags) {
  if (hit(kSync)) return errorFor(kSync);
  (void)f;
  (void)flags;
  return SQLITE_OK;  // counted, not done: the tests simulate no power loss, and fsync is slow
}
int xFileSize(sqlite3_file* f, sqlite3_int64* size) { return real(f)->pMethods->xFileSize(real(f), size); }
int xLock(sqlite3_file* f, int l) { return real(f)->pMethods->xLock(real(f), l); }
int xUnlock(sqlite3_file* f, int l) { return real(f)->pMethods->xUnlock(real(f), l); }
int xCheckReservedLock(sqlite3_file* f, int* out) { return real(f)->pMethods->xCheckReservedLock(real(f), out); }
int xFileControl(sqlite3_file* f, int op, void* arg) { return real(f)->pMethods->xFileControl(real(f), op, arg); }
int xSectorSize(sqlite3_file* f) { return real(f)->pMethods->xSectorSize(real(f)); }
int xDeviceCharacteristics(sqlite3_file* f) { return real(f)->pMethods->xDeviceCharacteristics(real(f)); }
int xShmMap(sqlite3_file* f, int i, int sz, int extend, void volatile** p) {
  return real(f)->pMethods->xShmMap(real(f), i, sz, extend, p);
}
int xShmLock(sqlite3_file* f, int off, int n, int flags) { return real(f)->pMethods->xShmLock(real(f), off, n, flags); }
void xShmBarrier(sqlite3_file* f) { real(f)->pMethods->xShmBarrier(real(f)); }
int xShmUnmap(sqlite3_file* f, int del) { return real(f)->pMethods->xShmUnmap(real(f), del); }
int xFetch(sqlite3_file* f, sqlite3_int64 off, int n, void** p) { return real(f)->pMethods->xFetch(real(f), off, n, p); }
int xUnfetch(sqlite3_file* f, sqlite3_int64 off, void* p) { return real(f)->pMethods->xUnfetch(real(f), off, p); }

int xOpen(sqlite3_vfs*, sqlite3_filename name, sqlite3_file* f, int flags, int* out_flags) {
  File* w = reinterpret_cast<File*>(f);
  w->base.pMethods = nullptr;  // SQLite calls no xClose when xOpen fails
  w->real = reinterpret_cast<sqlite3_file*>(w + 1);
  if (hit(kOpen)) return SQLITE_CANTOPEN;
  const int rc = g_real->xOpen(g_real, name, w->real, flags, out_flags);
  if (rc != SQLITE_OK || w->real->pMethods == nullptr) {
    // The real file may have methods to close even on failure (it says so by setting them).
    if (w->real->pMethods) w->real->pMethods->xClose(w->real);
    return rc == SQLITE_OK ? SQLITE_CANTOPEN : rc;
  }
  const int v = w->real->pMethods->iVersion;
  w->base.pMethods = v >= 3 ? &g_methods_v3 : v == 2 ? &g_methods_v2 : &g_methods_v1;
  return SQLITE_OK;
}

int xDelete(sqlite3_vfs*, const char* name, int sync) { return g_real->xDelete(g_real, name, sync); }
int xAccess(sqlite3_vfs*, const char* name, int flags, int* out) { return g_real->xAccess(g_real, name, flags, out); }
int xFullPathname(sqlite3_vfs*, const char* name, int n, char* out) { return g_real->xFullPathname(g_real, name, n, out); }
void* xDlOpen(sqlite3_vfs*, const char* name) { return g_real->xDlOpen(g_real, name); }
void xDlError(sqlite3_vfs*, int n, char* msg) { g_real->xDlError(g_real, n, msg); }
void (*xDlSym(sqlite3_vfs*, void* h, const char* sym))(void) { return g_real->xDlSym(g_real, h, sym); }
void xDlClose(sqlite3_vfs*, void* h) { g_real->xDlClose(g_real, h); }
int xRandomness(sqlite3_vfs*, int n, char* out) { return g_real->xRandomness(g_real, n, out); }
int xSleep(sqlite3_vfs*, int us) { return g_real->xSleep(g_real, us); }
int xCurrentTime(sqlite3_vfs*, double* t) { return g_real->xCurrentTime(g_real, t); }
int xGetLastError(sqlite3_vfs*, int n, char* msg) { return g_real->xGetLastError ? g_real->xGetLastError(g_real, n, msg) : 0; }
int xCurrentTimeInt64(sqlite3_vfs*, sqlite3_int64* t) { return g_real->xCurrentTimeInt64(g_real, t); }

void fillMethods(sqlite3_io_methods& m, int version) {
  std::memset(&m, 0, sizeof m);
  m.iVersion = version;
  m.xClose = xClose;
  m.xRead = xRead;
  m.xWrite = xWrite;
  m.xTruncate = xTruncate;
  m.xSync = xSync;
  m.xFileSize = xFileSize;
  m.xLock = xLock;
  m.xUnlock = xUnlock;
  m.xCheckReservedLock = xCheckReservedLock;
  m.xFileControl = xFileControl;
  m.xSectorSize = xSectorSize;
  m.xDeviceCharacteristics = xDeviceCharacteristics;
  if (version >= 2) {
    m.xShmMap = xShmMap;
    m.xShmLock = xShmLock;
    m.xShmBarrier = xShmBarrier;
    m.xShmUnmap = xShmUnmap;
  }
  if (version >= 3) {
    m.xFetch = xFetch;
    m.xUnfetch = xUnfetch;
  }
}

}  // namespace

void install() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_real = sqlite3_vfs_find(nullptr);
    fillMethods(g_methods_v1, 1);
    fillMethods(g_methods_v2, 2);
    fillMethods(g_methods_v3, 3);
    std::memset(&g_vfs, 0, sizeof g_vfs);
    g_vfs.iVersion = 2;
    g_vfs.szOsFile = static_cast<int>(sizeof(File)) + g_real->szOsFile;
    g_vfs.mxPathname = g_real->mxPathname;
    g_vfs.zName = "rbfault";
    g_vfs.xOpen = xOpen;
    g_vfs.xDelete = xDelete;
    g_vfs.xAccess = xAccess;
    g_vfs.xFullPathname = xFullPathname;
    g_vfs.xDlOpen = xDlOpen;
    g_vfs.xDlError = xDlError;
    g_vfs.xDlSym = xDlSym;
    g_vfs.xDlClose = xDlClose;
    g_vfs.xRandomness = xRandomness;
    g_vfs.xSleep = xSleep;
    g_vfs.xCurrentTime = xCurrentTime;
    g_vfs.xGetLastError = xGetLastError;
    g_vfs.xCurrentTimeInt64 = xCurrentTimeInt64;
    sqlite3_vfs_register(&g_vfs, 1);
  });
}

void arm(unsigned ops, std::int64_t n, int error, bool persistent) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g = State{ops, n, error, persistent, true, 0, 0};
}

void count(unsigned ops) { arm(ops, 0, SQLITE_OK, false); }

void disarm() {
  std::lock_guard<std::mutex> lock(g_mutex);
  g.armed = false;
  g.ops = 0;
}

std::int64_t counted() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g.counted;
}

std::int64_t injected() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g.injected;
}

}  // namespace rbtest::fault
