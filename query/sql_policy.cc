#include "query/sql_policy.h"

#include <sqlite3.h>

#include <array>
#include <cstring>
#include <string_view>

#include <fmt/format.h>

namespace sgdb::query {
namespace {

using engine::Code;
using engine::Error;

thread_local std::string t_last_refusal;

// PRAGMAs that only read when they are given no value.
constexpr std::array<std::string_view, 16> kReadPragmas = {
    "application_id", "collation_list", "compile_options", "data_version",
    "database_list",  "encoding",       "foreign_keys",    "freelist_count",
    "function_list",  "journal_mode",   "module_list",     "page_count",
    "page_size",      "pragma_list",    "schema_version",  "user_version"};

// PRAGMAs whose argument names a table or index (a read of the schema).
constexpr std::array<std::string_view, 7> kSchemaPragmas = {
    "table_info", "table_xinfo", "table_list",      "index_list",
    "index_info", "index_xinfo", "foreign_key_list"};

// Functions that hand out raw pointers or reach outside the database.
constexpr std::array<std::string_view, 5> kDeniedFunctions = {"load_extension", "fts3_tokenizer",
                                                              "readfile", "writefile", "edit"};

template <std::size_t N>
bool among(const std::array<std::string_view, N>& names, const char* s) {
  if (!s) return false;
  for (auto n : names)  // string literals: NUL-terminated
    if (sqlite3_stricmp(n.data(), s) == 0) return true;
  return false;
}

int refuse(std::string what) {
  t_last_refusal = std::move(what);
  return SQLITE_DENY;
}

const char* orEmpty(const char* s) { return s ? s : ""; }

// The authorizer (sqlite3_set_authorizer): called while a statement is
// prepared, once per action it would take.
int authorize(void*, int action, const char* a1, const char* a2, const char* db, const char*) {
  switch (action) {
    case SQLITE_SELECT:
    case SQLITE_RECURSIVE:
      return SQLITE_OK;
    case SQLITE_READ:
      // Only the main database (and temp, which the policy never lets fill).
      if (db && std::strcmp(db, "main") != 0 && std::strcmp(db, "temp") != 0)
        return refuse(
            fmt::format("a read of database '{}' (only the main database is served)", db));
      return SQLITE_OK;
    case SQLITE_FUNCTION:
      if (among(kDeniedFunctions, a2))
        return refuse(fmt::format("function {}() (it reaches outside the database)", a2));
      return SQLITE_OK;
    case SQLITE_PRAGMA:
      if (among(kSchemaPragmas, a1)) return SQLITE_OK;
      if (among(kReadPragmas, a1) && !a2) return SQLITE_OK;
      return refuse(
          a2 ? fmt::format("PRAGMA {} = {} (a PRAGMA that writes or changes a setting)",
                           orEmpty(a1), a2)
             : fmt::format("PRAGMA {} (not among the PRAGMAs that only read)", orEmpty(a1)));
    case SQLITE_ATTACH:
      return refuse(fmt::format("ATTACH of '{}' (only the main database is served)", orEmpty(a1)));
    case SQLITE_DETACH:
      return refuse("DETACH");
    case SQLITE_TRANSACTION:
      return refuse(
          fmt::format("{} (a transaction would pin a snapshot across requests)", orEmpty(a1)));
    case SQLITE_SAVEPOINT:
      return refuse(fmt::format("SAVEPOINT {} (a transaction would pin a snapshot across requests)",
                                orEmpty(a2)));
    case SQLITE_INSERT:
    case SQLITE_UPDATE:
    case SQLITE_DELETE:
      // SQLite asks about sqlite_master itself while it sets up a virtual
      // table (sgdb's scene_at, pragma_table_info, ...).  A real schema change
      // is refused by its own CREATE / DROP / ALTER action below, and the
      // policy's connections are opened read-only besides.
      if (a1 && sqlite3_stricmp(a1, "sqlite_master") == 0) return SQLITE_OK;
      if (a1 && sqlite3_stricmp(a1, "sqlite_temp_master") == 0)
        return refuse("a statement that changes the schema (of the temp database)");
      if (action == SQLITE_UPDATE)
        return refuse(fmt::format("UPDATE of {} (read-only)", orEmpty(a1)));
      if (action == SQLITE_DELETE)
        return refuse(fmt::format("DELETE from {} (read-only)", orEmpty(a1)));
      return refuse(fmt::format("INSERT into {} (read-only)", orEmpty(a1)));
    default:
      // CREATE / DROP / ALTER / REINDEX / ANALYZE / virtual-table DDL.
      return refuse(
          fmt::format("a statement that changes the schema (action {}, {})", action, orEmpty(a1)));
  }
}

void dbconfig(sqlite3* db, int op, int value, const char* name) {
  int got = -1;
  if (sqlite3_db_config(db, op, value, &got) != SQLITE_OK || got != value)
    throw Error(Code::kStorage, fmt::format("sql policy: SQLite refused {}", name));
}

}  // namespace

void ReadOnlyPolicy::install(sqlite3* db, const PolicyLimits& l) {
  dbconfig(db, SQLITE_DBCONFIG_DEFENSIVE, 1, "SQLITE_DBCONFIG_DEFENSIVE");
  dbconfig(db, SQLITE_DBCONFIG_ENABLE_LOAD_EXTENSION, 0, "SQLITE_DBCONFIG_ENABLE_LOAD_EXTENSION");
  dbconfig(db, SQLITE_DBCONFIG_ENABLE_FTS3_TOKENIZER, 0, "SQLITE_DBCONFIG_ENABLE_FTS3_TOKENIZER");
  sqlite3_limit(db, SQLITE_LIMIT_ATTACHED, 0);
  sqlite3_limit(db, SQLITE_LIMIT_LENGTH, l.max_value_bytes);
  sqlite3_limit(db, SQLITE_LIMIT_SQL_LENGTH, l.max_sql_bytes);
  sqlite3_limit(db, SQLITE_LIMIT_EXPR_DEPTH, l.max_expr_depth);
  sqlite3_limit(db, SQLITE_LIMIT_COMPOUND_SELECT, l.max_compound_select);
  sqlite3_limit(db, SQLITE_LIMIT_FUNCTION_ARG, l.max_function_args);
  sqlite3_limit(db, SQLITE_LIMIT_VARIABLE_NUMBER, l.max_variables);
  sqlite3_limit(db, SQLITE_LIMIT_LIKE_PATTERN_LENGTH, l.max_like_pattern);
  sqlite3_limit(db, SQLITE_LIMIT_TRIGGER_DEPTH, 1);
  if (sqlite3_set_authorizer(db, authorize, nullptr) != SQLITE_OK)
    throw Error(Code::kStorage, "sql policy: cannot install the authorizer");
}

std::string ReadOnlyPolicy::lastRefusal() { return t_last_refusal; }

ReadOnlyPolicy::Switch::Switch(sqlite3* db) : db_(db) {
  auto when_on = [](void* self, int action, const char* a1, const char* a2, const char* d,
                    const char* t) {
    return static_cast<Switch*>(self)->on_ ? authorize(nullptr, action, a1, a2, d, t) : SQLITE_OK;
  };
  if (sqlite3_set_authorizer(db_, when_on, this) != SQLITE_OK)
    throw Error(Code::kStorage, "sql policy: cannot install the authorizer");
}

ReadOnlyPolicy::Switch::~Switch() { sqlite3_set_authorizer(db_, nullptr, nullptr); }

engine::Error policyError(sqlite3* db, int result_code, const engine::Error& e) {
  const int rc = result_code & 0xff;
  // A refused function is SQLITE_ERROR "not authorized to use function: F".
  if (rc == SQLITE_AUTH ||
      (rc == SQLITE_ERROR &&
       std::string_view(e.what()).find("not authorized") != std::string_view::npos)) {
    const std::string why =
        t_last_refusal.empty() ? std::string("a statement the policy refuses") : t_last_refusal;
    return Error(Code::kReadOnly, fmt::format("sql: read-only: {} is not allowed", why));
  }
  if (rc == SQLITE_READONLY)
    return Error(Code::kReadOnly, fmt::format("sql: read-only: the database is opened read-only "
                                              "({})",
                                              e.what()));
  if (rc == SQLITE_TOOBIG)
    return Error(Code::kTooLarge,
                 fmt::format("sql: a string, blob or statement over the limit ({} bytes per value, "
                             "{} bytes of SQL)",
                             sqlite3_limit(db, SQLITE_LIMIT_LENGTH, -1),
                             sqlite3_limit(db, SQLITE_LIMIT_SQL_LENGTH, -1)));
  return e;
}

}  // namespace sgdb::query
