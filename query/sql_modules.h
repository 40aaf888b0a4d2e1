// Internal to query/: not installed (public headers: cmake/SgdbInstall.cmake).
// The registration function of each SQL object (query/vtab_*.cc,
// query/sql_scalar.cc).  Each returns an SQLite result code.  Users call
// query::registerFunctions (query/functions.h) instead.
#pragma once

#include <sqlite3.h>

namespace sgdb::query {

int registerSceneAt(sqlite3* db);
int registerEdgesAt(sqlite3* db);
int registerRobotAt(sqlite3* db);
int registerGoalOf(sqlite3* db);
int registerDiff(sqlite3* db);
int registerHistory(sqlite3* db);
int registerScalars(sqlite3* db);

}  // namespace sgdb::query
