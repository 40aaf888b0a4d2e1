// The read-only SQL policy: what `sgdb serve`'s "sql" op and `sgdb sql`
// without --write let a statement do.  One policy object, installed on a
// connection, used by both.
//
//   auto store = openForQuery(path, /*read_only=*/true);
//   query::ReadOnlyPolicy::install(store->connection().handle());
//   ... prepare / step statements ...
//   // a refused statement fails to prepare with SQLITE_AUTH;
//   // ReadOnlyPolicy::lastRefusal() says what was refused and why.
//
// Allowed: SELECT (with WITH RECURSIVE, views, sgdb's functions and
// table-valued functions) reading the main database; PRAGMAs that only read
// (table_info, index_list, user_version, ...; a PRAGMA given a value is a
// write and refused).  Refused: every write (INSERT, UPDATE, DELETE, CREATE,
// DROP, ALTER, REINDEX, ANALYZE), ATTACH and DETACH (no reach into other files
// on the machine), BEGIN / COMMIT / SAVEPOINT (no snapshot pinned across
// requests), PRAGMAs that write or change a safety setting (writable_schema,
// query_only, foreign_keys, journal_mode = ..., ...), load_extension and
// fts3_tokenizer (raw pointers).  The connection also gets
// SQLITE_DBCONFIG_DEFENSIVE, extension loading off, the two-argument
// fts3_tokenizer off and the SQLITE_LIMIT_* of PolicyLimits.
#pragma once

#include <cstdint>
#include <string>

#include "engine/error.h"

struct sqlite3;

namespace sgdb::query {

// SQLite's per-connection limits (sqlite3_limit) under the policy.
struct PolicyLimits {
  int max_value_bytes = 16 << 20;  // SQLITE_LIMIT_LENGTH: a string or blob (zeroblob(1e9))
  int max_sql_bytes = 1 << 20;     // SQLITE_LIMIT_SQL_LENGTH: the statement text
  int max_expr_depth = 200;        // SQLITE_LIMIT_EXPR_DEPTH
  int max_compound_select = 100;   // SQLITE_LIMIT_COMPOUND_SELECT
  int max_function_args = 64;      // SQLITE_LIMIT_FUNCTION_ARG
  int max_variables = 999;         // SQLITE_LIMIT_VARIABLE_NUMBER
  int max_like_pattern = 10000;    // SQLITE_LIMIT_LIKE_PATTERN_LENGTH
};

class ReadOnlyPolicy {
 public:
  // Installs the authorizer, the db_config switches and the limits on `db`.
  // Throws engine::Error(kStorage) when SQLite refuses a setting.
  static void install(sqlite3* db, const PolicyLimits& limits = {});

  // What the policy refused last on this thread ("ATTACH", "PRAGMA
  // writable_schema = ON", "function load_extension()", ...), with the reason;
  // empty when it refused nothing yet.  The authorizer runs while a statement
  // is prepared, in the preparing thread.
  static std::string lastRefusal();

  // The policy's authorizer on a connection that also writes (the Python
  // package's Store.sql runs on the store's own connection), enforced only
  // while enforce(true): installed once, because installing an authorizer
  // expires every prepared statement of the connection.  SQLite consults it
  // when a statement is prepared (or re-prepared after a schema change), so
  // a statement prepared while enforced is held to the policy whenever it
  // runs.  The db_config switches and limits are left as they are.
  // Destroying the Switch removes the authorizer.  Not movable.
  class Switch {
   public:
    explicit Switch(sqlite3* db);
    ~Switch();
    Switch(const Switch&) = delete;
    Switch& operator=(const Switch&) = delete;
    void enforce(bool on) { on_ = on; }
    bool enforcing() const { return on_; }

   private:
    sqlite3* db_;
    bool on_ = false;
  };
};

// The error to report for `e`, thrown by a statement on a connection under the
// policy that failed with SQLite result code `rc`: Error(kReadOnly) naming what
// was refused for SQLITE_AUTH, Error(kTooLarge) naming the limit for
// SQLITE_TOOBIG, else `e`.
engine::Error policyError(sqlite3* db, int rc, const engine::Error& e);

}  // namespace sgdb::query
