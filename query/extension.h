// The entry point of the sgdb SQLite extension (query/extension.cc), for
// programs that link it in instead of loading libsgdb_sqlite.so:
//
//   sqlite3_auto_extension(reinterpret_cast<void (*)()>(sqlite3_sgdbsqlite_init));
//   // or, per connection:  sqlite3_sgdbsqlite_init(db, &err, nullptr);
//
// Registers what query::registerFunctions registers.  `api` may be NULL in
// process; a table from a different SQLite library is refused (SQLITE_ERROR).
#pragma once

#include <sqlite3.h>

extern "C" int sqlite3_sgdbsqlite_init(sqlite3* db, char** err, const sqlite3_api_routines* api);
