// Schema creation and forward migrations (schema/NNN_*.sql, embedded at build time).
//
// The database's `PRAGMA user_version` is the number of migrations applied;
// `PRAGMA application_id` marks the file as an sgdb database.  Opening a file
// whose user_version is newer than this build knows, or that belongs to
// another application, is Error(kSchema).
#pragma once

#include "storage/sqlite.h"

namespace sgdb::storage {

inline constexpr int kApplicationId = 0x73676462;  // 'sgdb'

// The newest schema version this build knows (= number of migrations).
int latestSchemaVersion();

// Brings the database up to latestSchemaVersion(), each migration in its own
// transaction.  A read-only connection is only checked.  Returns the version.
int migrate(Connection& c, bool read_only);

}  // namespace sgdb::storage
