#include "tests/reliability/fault_vfs.h"

#include <atomic>
#include <cstring>
#include <stdexcept>

namespace sgdb::reliability {

namespace {

constexpr std::int64_t kNever = -1;

struct State {
  sqlite3_vfs* real = nullptr;
  sqlite3_vfs vfs{};
  std::atomic<std::int64_t> write_budget{kNever};  // xWrite calls left before failing
  std::atomic<std::int64_t> byte_budget{kNever};   // bytes left before failing
  std::atomic<std::int64_t> sync_budget{kNever};
  std::atomic<int> write_rc{SQLITE_FULL};
  std::atomic<bool> read_only{false};
  std::atomic<std::int64_t> writes{0};
  std::atomic<std::int64_t> failures{0};
  bool active = false;
};
State g;

struct File {
  sqlite3_file base;
  sqlite3_file* real() { return reinterpret_cast<sqlite3_file*>(this + 1); }
};
File* F(sqlite3_file* f) { return reinterpret_cast<File*>(f); }
const sqlite3_io_methods* M(sqlite3_file* f) { return F(f)->real()->pMethods; }

// Takes one unit from a budget; false when it is exhausted.
bool spend(std::atomic<std::int64_t>& budget, std::int64_t n) {
  std::int64_t cur = budget.load();
  while (true) {
    if (cur == kNever) return true;
    if (cur < n) {
      budget.store(0);
      return false;
    }
    if (budget.compare_exchange_weak(cur, cur - n)) return true;
  }
}

int xClose(sqlite3_file* f) {
  int rc = M(f)->xClose(F(f)->real());
  return rc;
}
int xRead(sqlite3_file* f, void* p, int n, sqlite3_int64 off) {
  return M(f)->xRead(F(f)->real(), p, n, off);
}
int xWrite(sqlite3_file* f, const void* p, int n, sqlite3_int64 off) {
  ++g.writes;
  bool ok = spend(g.write_budget, 1);
  ok = spend(g.byte_budget, n) && ok;
  if (!ok) {
    ++g.failures;
    return g.write_rc.load();
  }
  return M(f)->xWrite(F(f)->real(), p, n, off);
}
int xTruncate(sqlite3_file* f, sqlite3_int64 size) { return M(f)->xTruncate(F(f)->real(), size); }
int xSync(sqlite3_file* f, int flags) {
  if (!spend(g.sync_budget, 1)) {
    ++g.failures;
    return SQLITE_IOERR_FSYNC;
  }
  return M(f)->xSync(F(f)->real(), flags);
}
int xFileSize(sqlite3_file* f, sqlite3_int64* size) { return M(f)->xFileSize(F(f)->real(), size); }
int xLock(sqlite3_file* f, int l) { return M(f)->xLock(F(f)->real(), l); }
int xUnlock(sqlite3_file* f, int l) { return M(f)->xUnlock(F(f)->real(), l); }
int xCheckReservedLock(sqlite3_file* f, int* out) {
  return M(f)->xCheckReservedLock(F(f)->real(), out);
}
int xFileControl(sqlite3_file* f, int op, void* arg) {
  return M(f)->xFileControl(F(f)->real(), op, arg);
}
int xSectorSize(sqlite3_file* f) { return M(f)->xSectorSize(F(f)->real()); }
int xDeviceCharacteristics(sqlite3_file* f) { return M(f)->xDeviceCharacteristics(F(f)->real()); }
int xShmMap(sqlite3_file* f, int region, int size, int extend, void volatile** pp) {
  return M(f)->xShmMap(F(f)->real(), region, size, extend, pp);
}
int xShmLock(sqlite3_file* f, int offset, int n, int flags) {
  return M(f)->xShmLock(F(f)->real(), offset, n, flags);
}
void xShmBarrier(sqlite3_file* f) { M(f)->xShmBarrier(F(f)->real()); }
int xShmUnmap(sqlite3_file* f, int del) { return M(f)->xShmUnmap(F(f)->real(), del); }
int xFetch(sqlite3_file* f, sqlite3_int64 off, int n, void** pp) {
  if (M(f)->iVersion < 3) {
    *pp = nullptr;
    return SQLITE_OK;
  }
  return M(f)->xFetch(F(f)->real(), off, n, pp);
}
int xUnfetch(sqlite3_file* f, sqlite3_int64 off, void* p) {
  if (M(f)->iVersion < 3) return SQLITE_OK;
  return M(f)->xUnfetch(F(f)->real(), off, p);
}

const sqlite3_io_methods kMethods = {
    3,
    xClose,
    xRead,
    xWrite,
    xTruncate,
    xSync,
    xFileSize,
    xLock,
    xUnlock,
    xCheckReservedLock,
    xFileControl,
    xSectorSize,
    xDeviceCharacteristics,
    xShmMap,
    xShmLock,
    xShmBarrier,
    xShmUnmap,
    xFetch,
    xUnfetch,
};

int vOpen(sqlite3_vfs*, const char* name, sqlite3_file* f, int flags, int* out_flags) {
  if (g.read_only.load() && (flags & SQLITE_OPEN_MAIN_DB)) {
    flags &= ~(SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    flags |= SQLITE_OPEN_READONLY;
  }
  File* ff = F(f);
  ff->base.pMethods = nullptr;
  int rc = g.real->xOpen(g.real, name, ff->real(), flags, out_flags);
  if (rc == SQLITE_OK) ff->base.pMethods = &kMethods;
  return rc;
}
int vDelete(sqlite3_vfs*, const char* name, int sync) {
  return g.real->xDelete(g.real, name, sync);
}
int vAccess(sqlite3_vfs*, const char* name, int flags, int* out) {
  return g.real->xAccess(g.real, name, flags, out);
}
int vFullPathname(sqlite3_vfs*, const char* name, int n, char* out) {
  return g.real->xFullPathname(g.real, name, n, out);
}
void* vDlOpen(sqlite3_vfs*, const char* name) { return g.real->xDlOpen(g.real, name); }
void vDlError(sqlite3_vfs*, int n, char* msg) { g.real->xDlError(g.real, n, msg); }
void (*vDlSym(sqlite3_vfs*, void* h, const char* sym))(void) {
  return g.real->xDlSym(g.real, h, sym);
}
void vDlClose(sqlite3_vfs*, void* h) { g.real->xDlClose(g.real, h); }
int vRandomness(sqlite3_vfs*, int n, char* out) { return g.real->xRandomness(g.real, n, out); }
int vSleep(sqlite3_vfs*, int us) { return g.real->xSleep(g.real, us); }
int vCurrentTime(sqlite3_vfs*, double* t) { return g.real->xCurrentTime(g.real, t); }
int vGetLastError(sqlite3_vfs*, int n, char* msg) { return g.real->xGetLastError(g.real, n, msg); }
int vCurrentTimeInt64(sqlite3_vfs*, sqlite3_int64* t) {
  return g.real->xCurrentTimeInt64(g.real, t);
}

}  // namespace

FaultVfs::FaultVfs() {
  if (g.active) throw std::logic_error("only one FaultVfs at a time");
  sqlite3_initialize();
  g.real = sqlite3_vfs_find(nullptr);
  if (!g.real) throw std::runtime_error("no default SQLite VFS");
  sqlite3_vfs& v = g.vfs;
  std::memset(&v, 0, sizeof v);
  v.iVersion = 2;
  v.szOsFile = static_cast<int>(sizeof(File)) + g.real->szOsFile;
  v.mxPathname = g.real->mxPathname;
  v.zName = "sgdb-fault";
  v.xOpen = vOpen;
  v.xDelete = vDelete;
  v.xAccess = vAccess;
  v.xFullPathname = vFullPathname;
  v.xDlOpen = vDlOpen;
  v.xDlError = vDlError;
  v.xDlSym = vDlSym;
  v.xDlClose = vDlClose;
  v.xRandomness = vRandomness;
  v.xSleep = vSleep;
  v.xCurrentTime = vCurrentTime;
  v.xGetLastError = vGetLastError;
  v.xCurrentTimeInt64 = vCurrentTimeInt64;
  clear();
  if (sqlite3_vfs_register(&v, /*makeDflt=*/1) != SQLITE_OK)
    throw std::runtime_error("cannot register the fault VFS");
  g.active = true;
}

FaultVfs::~FaultVfs() {
  sqlite3_vfs_unregister(&g.vfs);
  sqlite3_vfs_register(g.real, 1);  // the real one is the default again
  g.active = false;
}

void FaultVfs::failWritesAfter(std::int64_t n, int rc) {
  g.write_rc = rc;
  g.write_budget = n;
}
void FaultVfs::failBytesAfter(std::int64_t bytes, int rc) {
  g.write_rc = rc;
  g.byte_budget = bytes;
}
void FaultVfs::failSyncsAfter(std::int64_t n) { g.sync_budget = n; }
void FaultVfs::setReadOnly(bool on) { g.read_only = on; }
void FaultVfs::clear() {
  g.write_budget = kNever;
  g.byte_budget = kNever;
  g.sync_budget = kNever;
  g.write_rc = SQLITE_FULL;
  g.read_only = false;
}
std::int64_t FaultVfs::writes() const { return g.writes.load(); }
std::int64_t FaultVfs::failures() const { return g.failures.load(); }

}  // namespace sgdb::reliability
