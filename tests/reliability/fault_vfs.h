// A fault-injecting SQLite VFS for tests: wraps the default VFS and, on
// request, fails writes the way a full disk or a broken device does, or opens
// database files read-only (as a read-only mount or file would, even for root).
//
//   reliability::FaultVfs vfs;             // registered as the default VFS
//   vfs.failWritesAfter(3, SQLITE_FULL);   // the 4th xWrite on fails
//   ... store->applySubtask(...) throws Error(kFull) ...
//   vfs.clear();
//
// Only one FaultVfs may exist at a time; connections must be opened after it
// is constructed and closed before it is destroyed.
#pragma once

#include <sqlite3.h>

#include <cstdint>

namespace sgdb::reliability {

class FaultVfs {
 public:
  FaultVfs();
  ~FaultVfs();
  FaultVfs(const FaultVfs&) = delete;
  FaultVfs& operator=(const FaultVfs&) = delete;

  // After `n` more successful xWrite calls (any file), every xWrite fails
  // with `rc` (SQLITE_FULL, SQLITE_IOERR_WRITE ...) until clear().
  void failWritesAfter(std::int64_t n, int rc = SQLITE_FULL);
  // After `bytes` more bytes written, every xWrite fails with `rc`.
  void failBytesAfter(std::int64_t bytes, int rc = SQLITE_FULL);
  // xSync fails with SQLITE_IOERR_FSYNC after `n` more successful syncs.
  void failSyncsAfter(std::int64_t n);
  // Files opened from now on are opened read-only (SQLITE_OPEN_READONLY).
  void setReadOnly(bool on);
  void clear();

  std::int64_t writes() const;    // xWrite calls seen (successful or not)
  std::int64_t failures() const;  // injected failures so far
};

}  // namespace sgdb::reliability
