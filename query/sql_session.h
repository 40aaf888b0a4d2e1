// Opening a database for the SQL commands (`sgdb sql`, `sgdb shell`,
// `sgdb render`): an existing file through storage::Store (which checks and,
// unless read_only, migrates the schema, so the v_* views exist), with the
// sgdb SQL functions registered on its connection.
#pragma once

#include <memory>
#include <string>

#include "storage/store.h"

namespace sgdb::query {

// Throws engine::Error(kNotFound) when the file does not exist, and the
// Store's errors (kSchema for a non-sgdb file or a newer schema).
std::unique_ptr<storage::Store> openForQuery(const std::string& path, bool read_only);

}  // namespace sgdb::query
