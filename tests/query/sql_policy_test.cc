// The read-only SQL policy (query/sql_policy.h) of `sgdb serve` and `sgdb sql`:
// a table of statements that must be refused and of reads that must still work,
// run on a copy of the tiny database with the policy installed.
#include <doctest/doctest.h>

#include <sqlite3.h>

#include <filesystem>
#include <sstream>
#include <string>

#include "engine/error.h"
#include "query/shell.h"
#include "query/sql_policy.h"
#include "query/sql_session.h"
#include "storage/sqlite.h"
#include "tests/query/query_fixture.h"

namespace sgdb::testing {
namespace {

namespace fs = std::filesystem;

struct Refused {
  const char* sql;
  const char* names;  // a word the refusal's message must contain
};

// Every one of these must fail with kReadOnly and change nothing.
const Refused kRefused[] = {
    {"ATTACH DATABASE ':memory:' AS x", "ATTACH"},
    {"BEGIN", "BEGIN"},
    {"BEGIN IMMEDIATE", "BEGIN"},
    {"SAVEPOINT a", "SAVEPOINT"},
    {"PRAGMA writable_schema = ON", "writable_schema"},
    {"PRAGMA query_only = 0", "query_only"},
    {"PRAGMA foreign_keys = OFF", "foreign_keys"},
    {"PRAGMA journal_mode = DELETE", "journal_mode"},
    {"PRAGMA synchronous = OFF", "synchronous"},
    {"PRAGMA cache_size = -1000000", "cache_size"},
    {"PRAGMA mmap_size = 1000000000", "mmap_size"},
    {"PRAGMA wal_checkpoint(TRUNCATE)", "wal_checkpoint"},
    {"PRAGMA integrity_check", "integrity_check"},
    {"SELECT fts3_tokenizer('simple')", "fts3_tokenizer"},
    {"SELECT load_extension('/nonexistent')", "load_extension"},
    {"INSERT INTO stage (episode_id, stage, cause) VALUES (1, 99, 'subtask')", "INSERT"},
    {"UPDATE stage SET cause = 'x'", "UPDATE"},
    {"DELETE FROM stage", "DELETE"},
    {"CREATE TABLE t (x)", "schema"},
    {"CREATE TEMP TABLE t (x)", "schema"},
    {"CREATE VIEW v AS SELECT 1", "schema"},
    {"DROP TABLE stage", "schema"},
    {"ALTER TABLE stage ADD COLUMN y", "schema"},
    {"REINDEX", "schema"},
    {"ANALYZE", "schema"},
    {"VACUUM", "read-only"},
    {"CREATE VIRTUAL TABLE t USING fts4(x)", "schema"},
};

// Reads that the policy must let through.
const char* const kAllowed[] = {
    "SELECT count(*) FROM stage",
    "SELECT * FROM sqlite_master",
    "SELECT * FROM scene_at(1, 0)",
    "SELECT * FROM history(1, 5)",
    "SELECT * FROM v_tasks",
    ("WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c WHERE x < 10) SELECT sum(x) "
     "FROM c"),
    "PRAGMA table_info(stage)",
    "PRAGMA index_list(stage)",
    "PRAGMA user_version",
    "PRAGMA foreign_keys",
    "SELECT * FROM pragma_table_info('stage')",
};

std::string run(sqlite3* db, const std::string& sql) {
  std::ostringstream out;
  query::OutputOptions o;
  o.mode = query::OutputMode::kList;
  query::runSql(db, sql, out, o);
  return out.str();
}

TEST_CASE("the read-only policy refuses writes, ATTACH, transactions and unsafe PRAGMAs") {
  TempDir d;
  fs::copy_file(tinyDbPath(), d / "t.db");
  auto store = query::openForQuery((d / "t.db").string(), /*read_only=*/true);
  sqlite3* db = store->connection().handle();
  query::ReadOnlyPolicy::install(db);
  const std::string before = run(db, "SELECT count(*), sum(stage) FROM stage");
  for (const auto& r : kRefused) {
    const std::string sql = r.sql;
    CAPTURE(sql);
    bool refused = false;
    try {
      run(db, r.sql);
    } catch (const engine::Error& e) {
      refused = true;
      const std::string message = e.what();
      CAPTURE(message);
      CHECK(e.code() == engine::Code::kReadOnly);
      CHECK(std::string(e.what()).find(r.names) != std::string::npos);
    }
    CHECK(refused);
    CHECK(sqlite3_get_autocommit(db) != 0);  // no transaction left open
  }
  for (const char* allowed : kAllowed) {
    const std::string sql = allowed;
    CAPTURE(sql);
    CHECK_NOTHROW(run(db, sql));
  }
  CHECK(run(db, "SELECT count(*), sum(stage) FROM stage") == before);
  // Values over the length limit are "too large", not an allocation failure.
  try {
    run(db, "SELECT zeroblob(500000000)");
    FAIL("zeroblob(500000000) was answered");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kTooLarge);
  }
}

TEST_CASE("sgdb sql is read-only unless --write") {
  const std::string sgdb = SGDB_CLI;
  TempDir d;
  fs::copy_file(tinyDbPath(), d / "t.db");
  const std::string db = shellQuote((d / "t.db").string());
  auto w = runCommand(sgdb + " sql --db " + db + " \"DELETE FROM stage WHERE stage = 4\" 2>&1");
  CHECK(w.status == 2);
  CHECK(w.output.find("read-only") != std::string::npos);
  auto a = runCommand(sgdb + " sql --db " + db + " \"ATTACH DATABASE " +
                      shellQuote((d / "t.db").string()) + " AS x\" 2>&1");
  CHECK(a.status == 2);
  CHECK(a.output.find("ATTACH") != std::string::npos);
  auto ok = runCommand(sgdb + " sql --write --db " + db +
                       " \"CREATE TABLE notes (x); INSERT INTO notes VALUES (1)\" 2>&1");
  CHECK(ok.status == 0);
  auto n = runCommand(sgdb + " sql --mode list --no-headers --db " + db +
                      " \"SELECT count(*) FROM notes\"");
  CHECK(n.output == "1\n");
}

}  // namespace
}  // namespace sgdb::testing
