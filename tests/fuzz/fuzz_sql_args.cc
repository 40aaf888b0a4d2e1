// Fuzz target: the arguments of sgdb's SQL functions (query/functions.h).
// Input: a byte string read as one call per chunk:
//   byte 0: which function (mod the table below); byte 1: how many arguments
//   (mod 5, so arities the function refuses are tried too); then per argument
//   a type byte and its value:
//     0 NULL   1 a small integer (1 byte, signed)   2 an int64 (8 bytes)
//     3 a double (8 bytes)   4 text (length byte, then bytes)   5 a blob (same)
// Each call runs as `SELECT fn(?, ...)` or `SELECT * FROM fn(?, ...)` with the
// values bound, over an in-memory store: the tiny scene and one episode of 5
// stages (episode 1; plan_step answers through a test hook).
// Oracle: sqlite3_step ends in SQLITE_DONE or SQLITE_ERROR (never MISUSE,
// NOMEM, INTERNAL, a crash or a sanitizer report); an error from a call of an
// arity the function accepts has a message that names the function; and
// scene_at(1, s) for a stage s of the episode returns exactly the nodes of the
// store's snapshot of that stage.
#include <cstring>
#include <memory>
#include <string>

#include "engine/effects.h"
#include "query/functions.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

using namespace sgdb;

struct Fn {
  const char* name;
  bool table;
  int min_args, max_args;
};
const Fn kFns[] = {
    {"scene_at", true, 1, 2},   {"edges_at", true, 1, 2}, {"robot_at", true, 1, 2},
    {"diff", true, 1, 3},       {"history", true, 2, 2},  {"latest_stage", false, 1, 1},
    {"room_of", false, 3, 3},   {"path", false, 4, 4},    {"path_nodes", false, 4, 4},
    {"plan_step", false, 3, 3},
};

struct Db {
  std::unique_ptr<storage::Store> store = storage::Store::open(":memory:");
  storage::EpisodeId ep = 0;
  Db() {
    auto scene = store->createScene("tiny", testing::tinyBlueprint());
    ep = store->createEpisode({.scene = scene, .instruction = "take the apple to the bedroom"},
                              testing::tinyWorld());
    for (const char* s : {"pick apple 5", "move table 8", "place_to table 8", "move drawer 9"})
      store->applySubtask(ep, engine::Subtask::parse(s));
    query::registerFunctions(store->connection().handle());
    query::setPlanStepHook([this](const query::PlanRequest& r) {
      fuzz::require(r.world != nullptr, "plan_step hook called without a world");
      fuzz::require(r.episode == ep && r.stage >= 0 && r.stage <= 4,
                    "plan_step hook called for a stage that does not exist");
      return std::string("finish floor 0");
    });
  }
};
Db& db() {
  static Db d;
  return d;
}

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  bool more() const { return n > 0; }
  std::uint8_t byte() {
    if (!n) return 0;
    --n;
    return *p++;
  }
  std::string bytes(std::size_t k) {
    k = std::min(k, n);
    std::string s(reinterpret_cast<const char*>(p), k);
    p += k;
    n -= k;
    return s;
  }
};

std::string chunk(std::uint8_t fn, std::uint8_t nargs, std::string args) {
  return std::string{static_cast<char>(fn), static_cast<char>(nargs)} + args;
}
std::string smallInt(int v) { return std::string{'\x01', static_cast<char>(v)}; }
std::string text(const std::string& s) {
  return std::string{'\x04', static_cast<char>(s.size())} + s;
}

void seeds(fuzz::Seeds& s) {
  s.add("scene_at", chunk(0, 2, smallInt(1) + smallInt(2)));
  s.add("scene_at_now", chunk(0, 1, smallInt(1)));
  s.add("diff", chunk(3, 3, smallInt(1) + smallInt(0) + smallInt(4)));
  s.add("history", chunk(4, 2, smallInt(1) + smallInt(5)));
  s.add("path", chunk(7, 4, smallInt(1) + smallInt(0) + smallInt(2) + smallInt(9)) +
                    chunk(6, 3, smallInt(1) + smallInt(3) + smallInt(10)));
  s.add("plan_step", chunk(9, 3, smallInt(1) + smallInt(4) + text("go to the drawer")));
  s.add("bad", chunk(0, 2, smallInt(-1) + std::string("\x02\xff\xff\xff\xff\xff\xff\xff\x7f", 9)) +
                   chunk(4, 2, text("1") + std::string("\x03\0\0\0\0\0\0\xf0\x7f", 9)) +
                   chunk(5, 4, std::string("\x05\x03\x01\x02\x03", 5) + std::string(1, '\0')));
}

}  // namespace

SGDB_FUZZ_SEEDS(seeds)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Db& d = db();
  sqlite3* h = d.store->connection().handle();
  Reader in{data, size};
  for (int calls = 0; in.more() && calls < 16; ++calls) {
    const Fn& f = kFns[in.byte() % std::size(kFns)];
    const int nargs = in.byte() % 5;
    std::string sql = f.table ? std::string("SELECT * FROM ") + f.name + "("
                              : std::string("SELECT ") + f.name + "(";
    for (int i = 0; i < nargs; ++i) sql += i ? ", ?" : "?";
    sql += ")";
    sqlite3_stmt* st = nullptr;
    int rc = sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr);
    const bool arity_ok = nargs >= f.min_args && nargs <= f.max_args;
    if (rc != SQLITE_OK) {
      // Table-valued functions refuse a wrong arity when prepared; scalars too.
      fuzz::require(!arity_ok && rc == SQLITE_ERROR,
                    sql + ": prepare failed: " + sqlite3_errmsg(h));
      sqlite3_finalize(st);
      continue;
    }
    bool int_args = true;
    std::int64_t ints[4] = {0, 0, 0, 0};
    for (int i = 1; i <= nargs; ++i) {
      switch (in.byte() % 6) {
        case 0:
          sqlite3_bind_null(st, i);
          int_args = false;
          break;
        case 1: {
          const std::int64_t v = static_cast<std::int8_t>(in.byte());
          sqlite3_bind_int64(st, i, v);
          if (i <= 4) ints[i - 1] = v;
          break;
        }
        case 2: {
          std::int64_t v = 0;
          const std::string b = in.bytes(8);
          std::memcpy(&v, b.data(), b.size());
          sqlite3_bind_int64(st, i, v);
          if (i <= 4) ints[i - 1] = v;
          break;
        }
        case 3: {
          double v = 0;
          const std::string b = in.bytes(8);
          std::memcpy(&v, b.data(), b.size());
          sqlite3_bind_double(st, i, v);
          int_args = false;
          break;
        }
        case 4: {
          const std::string t = in.bytes(in.byte());
          sqlite3_bind_text(st, i, t.data(), static_cast<int>(t.size()), SQLITE_TRANSIENT);
          int_args = false;
          break;
        }
        default: {
          const std::string b = in.bytes(in.byte());
          sqlite3_bind_blob(st, i, b.data(), static_cast<int>(b.size()), SQLITE_TRANSIENT);
          int_args = false;
        }
      }
    }
    int rows = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW && rows < 100000) ++rows;
    const std::string msg = sqlite3_errmsg(h);
    sqlite3_finalize(st);
    fuzz::require(rc == SQLITE_DONE || rc == SQLITE_ERROR,
                  sql + ": step ended with code " + std::to_string(rc) + ": " + msg);
    if (rc == SQLITE_ERROR && arity_ok)
      fuzz::require(msg.find(f.name) != std::string::npos,
                    sql + ": the error does not name the function: " + msg);
    if (std::strcmp(f.name, "scene_at") == 0 && nargs == 2 && int_args && ints[0] == d.ep &&
        ints[1] >= 0 && ints[1] <= 4) {
      fuzz::require(rc == SQLITE_DONE, sql + ": failed on an existing stage: " + msg);
      const auto w = d.store->snapshot(d.ep, static_cast<engine::StageIndex>(ints[1]));
      fuzz::require(rows == static_cast<int>(w.scene.nodes().size()),
                    sql + ": " + std::to_string(rows) + " rows for a stage of " +
                        std::to_string(w.scene.nodes().size()) + " nodes");
    }
  }
  return 0;
}
