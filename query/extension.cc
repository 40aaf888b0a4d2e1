// The loadable SQLite extension: libsgdb_sqlite.so.
//
//   $ sqlite3 world.db
//   sqlite> .load ./libsgdb_sqlite
//   sqlite> SELECT node, label, room_label FROM scene_at(1, 0) LIMIT 3;
//
// SQLite derives the entry point from the file name: the letters of the base
// name after an initial "lib" and up to the first '.', lower-cased, so
// libsgdb_sqlite.so -> sqlite3_sgdbsqlite_init.  The same function also works
// linked in (sqlite3_auto_extension(sqlite3_sgdbsqlite_init) or a direct call).
//
// The module calls the SQLite C API directly (it links libsqlite3.so.0, as the
// rest of sgdb does), so the host must use that same shared SQLite library -
// true for the Debian sqlite3 shell and for programs linked with -lsqlite3.
// The entry point checks this and refuses to load into a host with its own
// (e.g. statically linked) SQLite copy instead of crashing.
#define SQLITE_CORE 1  // the api table's layout, not its redirecting macros
#include <sqlite3ext.h>

#include <string>

#include "query/extension.h"
#include "query/functions.h"

namespace {

bool sameLibrary(const sqlite3_api_routines* api) {
  // In-process callers pass NULL (sqlite3_auto_extension passes the table).
  if (!api) return true;
  return reinterpret_cast<const void*>(api->libversion_number) ==
         reinterpret_cast<const void*>(&sqlite3_libversion_number);
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int sqlite3_sgdbsqlite_init(
    sqlite3* db, char** err, const sqlite3_api_routines* api) {
  if (!sameLibrary(api)) {
    if (err && api)
      *err = api->mprintf(
          "libsgdb_sqlite: the host program uses a different SQLite library (%s) than the "
          "shared libsqlite3 this extension was built against (%s)",
          api->libversion(), sqlite3_libversion());
    return SQLITE_ERROR;
  }
  std::string msg;
  int rc = sgdb::query::registerFunctionsNoThrow(db, &msg);
  if (rc != SQLITE_OK && err) *err = sqlite3_mprintf("libsgdb_sqlite: %s", msg.c_str());
  return rc;
}
