#include "storage/schema.h"

#include <fmt/format.h>

#include "engine/error.h"
#include "storage/schema_sql.h"  // generated: kMigrations[]

namespace sgdb::storage {

using engine::Code;
using engine::Error;

int latestSchemaVersion() { return static_cast<int>(kMigrationCount); }

namespace {
std::int64_t pragmaInt(Connection& c, const char* name) {
  Statement st(c, fmt::format("PRAGMA {}", name));
  return st.step() ? st.integer(0) : 0;
}
}  // namespace

int migrate(Connection& c, bool read_only) {
  const std::int64_t app = pragmaInt(c, "application_id");
  std::int64_t version = pragmaInt(c, "user_version");
  if (app != 0 && app != kApplicationId)
    throw Error(Code::kSchema,
                fmt::format("{}: not an sgdb database (application_id {:#x})", c.path(), app));
  if (app == 0 && version != 0)
    throw Error(Code::kSchema,
                fmt::format("{}: not an sgdb database (user_version {} without sgdb's "
                            "application_id)",
                            c.path(), version));
  if (app == 0 && version == 0) {
    // A brand-new file must be empty; anything else is someone else's database.
    Statement st(c, "SELECT count(*) FROM sqlite_schema");
    if (st.step() && st.integer(0) != 0)
      throw Error(
          Code::kSchema,
          fmt::format("{}: not an sgdb database (it has tables but no sgdb schema)", c.path()));
  }
  if (version > latestSchemaVersion())
    throw Error(Code::kSchema,
                fmt::format("{}: database schema version {} is newer than this sgdb supports "
                            "({}); upgrade sgdb",
                            c.path(), version, latestSchemaVersion()));
  if (version < 0)
    throw Error(Code::kSchema, fmt::format("{}: unknown schema version {}", c.path(), version));
  if (read_only) {
    if (version < latestSchemaVersion())
      throw Error(Code::kSchema,
                  fmt::format("{}: schema version {} needs migrating to {}; open it writable once",
                              c.path(), version, latestSchemaVersion()));
    return static_cast<int>(version);
  }
  for (int v = static_cast<int>(version); v < latestSchemaVersion(); ++v) {
    Transaction txn(c);
    c.exec(kMigrations[v].sql, fmt::format("migration {} ({})", v + 1, kMigrations[v].name));
    c.exec(fmt::format("PRAGMA application_id = {}", kApplicationId));
    c.exec(fmt::format("PRAGMA user_version = {}", v + 1));
    txn.commit();
  }
  return latestSchemaVersion();
}

}  // namespace sgdb::storage
