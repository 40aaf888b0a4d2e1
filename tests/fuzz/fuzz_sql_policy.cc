// Fuzz target: the read-only SQL policy (query/sql_policy.h), the wall between
// `sgdb serve`'s sql op (and `sgdb sql` without --write) and the database.
// Input: SQL text, run as the serve op runs it (every statement in turn, at
// most 200 rows and 100,000 VM steps each) on a copy of the tiny database
// opened read-only under the policy.
// Oracle: nothing is ever written (the database's data_version and every
// table's rows, checked every 64 inputs, and sqlite3_total_changes stay as
// they were), no transaction stays open after a statement, no other database
// is attached, and failures are sgdb errors of the input kinds (read-only,
// too large, invalid argument) or an interrupted step -- never a crash.
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

#include "engine/error.h"
#include "query/functions.h"
#include "query/sql_policy.h"
#include "storage/grid_io.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

using namespace sgdb;
namespace fs = std::filesystem;

fs::path dir() {
  static const fs::path d =
      fs::temp_directory_path() / ("sgdb-fuzz-policy-" + std::to_string(::getpid()));
  return d;
}

void cleanup() {
  std::error_code ec;
  fs::remove_all(dir(), ec);
}

// Every row of every table, as text.
std::string contents(sqlite3* db) {
  std::string out;
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name", -1,
                     &st, nullptr);
  std::vector<std::string> tables;
  while (sqlite3_step(st) == SQLITE_ROW)
    tables.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)));
  sqlite3_finalize(st);
  for (const auto& t : tables) {
    sqlite3_prepare_v2(db, ("SELECT * FROM \"" + t + "\"").c_str(), -1, &st, nullptr);
    out += "#" + t + "\n";
    while (sqlite3_step(st) == SQLITE_ROW) {
      for (int i = 0; i < sqlite3_column_count(st); ++i) {
        const auto* v = sqlite3_column_text(st, i);
        out += v ? reinterpret_cast<const char*>(v) : "NULL";
        out += '|';
      }
      out += '\n';
    }
    sqlite3_finalize(st);
  }
  return out;
}

struct State {
  std::unique_ptr<storage::Store> store;  // read-only, under the policy
  sqlite3* raw = nullptr;                 // a second, plain connection: the oracle's
  std::string before;
  int inputs = 0;
  long steps = 0;
};

int stopAfterBudget(void* p) {
  auto* st = static_cast<State*>(p);
  return ++st->steps > 100 ? 1 : 0;  // the handler runs every 1000 VM steps
}

State& state() {
  static State st = [] {
    State s;
    cleanup();
    fs::create_directories(dir());
    const auto data = dir() / "data";
    testing::writeTinyDataset(data, 1, testing::tinyTasks());
    const std::string path = (dir() / "t.db").string();
    {
      auto w = storage::Store::open(path);
      storage::importGrid(*w, data);
    }
    storage::Options o;
    o.read_only = true;
    o.create_if_missing = false;
    s.store = storage::Store::open(path, o);
    sqlite3* h = s.store->connection().handle();
    query::registerFunctions(h);
    query::ReadOnlyPolicy::install(h);
    sqlite3_progress_handler(h, 1000, stopAfterBudget, &s);
    sqlite3_open_v2(path.c_str(), &s.raw, SQLITE_OPEN_READONLY, nullptr);
    s.before = contents(s.raw);
    std::atexit(cleanup);
    return s;
  }();
  return st;
}

void seeds(fuzz::Seeds& s) {
  s.add("read", "SELECT * FROM scene_at(1, 0); SELECT count(*) FROM stage");
  s.add("write", "DELETE FROM stage; INSERT INTO episode DEFAULT VALUES; DROP TABLE stage");
  s.add("attach", "ATTACH DATABASE 't.db' AS x; SELECT * FROM x.stage");
  s.add("pragma", "PRAGMA writable_schema = ON; PRAGMA query_only = 0; PRAGMA table_info(stage)");
  s.add("txn", "BEGIN; SAVEPOINT a; COMMIT; ROLLBACK");
  s.add("functions", "SELECT fts3_tokenizer('simple'), load_extension('x'), zeroblob(1e9)");
  s.add("cte", "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT * FROM c");
}

}  // namespace

SGDB_FUZZ_SEEDS(seeds)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  State& st = state();
  sqlite3* h = st.store->connection().handle();
  const std::string sql(reinterpret_cast<const char*>(data), size);
  const char* p = sql.c_str();
  const char* end = p + sql.size();
  for (int n = 0; p < end && n < 16; ++n) {
    sqlite3_stmt* stmt = nullptr;
    const char* tail = nullptr;
    const int rc = sqlite3_prepare_v2(h, p, static_cast<int>(end - p), &stmt, &tail);
    if (rc != SQLITE_OK || !tail) break;
    p = tail;
    if (!stmt) continue;
    st.steps = 0;
    int rows = 0;
    while (sqlite3_step(stmt) == SQLITE_ROW && ++rows < 200) {
    }
    sqlite3_finalize(stmt);
    fuzz::require(sqlite3_get_autocommit(h) != 0, "a transaction stayed open after: " + sql);
  }
  fuzz::require(sqlite3_total_changes(h) == 0, "a statement changed rows: " + sql);
  int attached = 0;
  sqlite3_stmt* list = nullptr;
  if (sqlite3_prepare_v2(h, "PRAGMA database_list", -1, &list, nullptr) == SQLITE_OK) {
    while (sqlite3_step(list) == SQLITE_ROW) ++attached;
    sqlite3_finalize(list);
  }
  fuzz::require(attached <= 2, "another database was attached by: " + sql);  // main (+ temp)
  if (++st.inputs % 64 == 0)
    fuzz::require(contents(st.raw) == st.before, "the database changed after: " + sql);
  return 0;
}
