#include "query/sql_session.h"

#include <filesystem>

#include <fmt/format.h>

#include "engine/error.h"
#include "query/functions.h"
#include "storage/sqlite.h"

namespace sgdb::query {

std::unique_ptr<storage::Store> openForQuery(const std::string& path, bool read_only) {
  std::error_code ec;
  if (path != ":memory:" && !std::filesystem::exists(path, ec))
    throw engine::Error(engine::Code::kNotFound,
                        fmt::format("{}: no such database (create one with sgdb import)", path));
  storage::Options o;
  o.read_only = read_only;
  o.create_if_missing = false;
  auto store = storage::Store::open(path, o);
  registerFunctions(store->connection().handle());
  return store;
}

}  // namespace sgdb::query
