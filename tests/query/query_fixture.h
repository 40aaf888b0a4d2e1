// Databases for the query-layer tests, built once per test process.
//
//  tinyDb():  the tiny scene (tests/fixtures.h) imported from a generated GRID
//             dataset (episodes 1, 2 = its two tasks), plus episode 3 made
//             through the Store API: the cup and the apple picked and placed
//             in the bedroom, then an observed stage where a person moved the
//             pen from the drawer to the kitchen table and took the mug away.
//  gridDb():  the shared GRID scene imported (empty path when it is absent).
#pragma once

#include <sqlite3.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "engine/effects.h"
#include "engine/grid_json.h"
#include "query/functions.h"
#include "storage/grid_io.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

namespace sgdb::testing {

// Episode 3's subtasks (then one observation stage).
inline const std::vector<std::string>& episode3Subtasks() {
  static const std::vector<std::string> k = {
      "move cabinet 3",    "RevOpen cabinet 3", "pick cup 7",   "move table 8",
      "place_to table 8",  "move apple 5",      "pick apple 5", "move drawer 9",
      "LongOpen drawer 9", "place_to drawer 9",
  };
  return k;
}

inline void addEpisode3(storage::Store& db, storage::SceneId scene) {
  auto ep = db.createEpisode({.scene = scene, .instruction = "Tidy up the kitchen."}, tinyWorld());
  for (const auto& s : episode3Subtasks()) db.applySubtask(ep, engine::Subtask::parse(s));
  // Observation: the pen (10) now lies on the kitchen table (2); the mug (6) is gone.
  engine::World w = db.current(ep);
  engine::World obs;
  obs.robot = w.robot;
  obs.scene.version = w.scene.version;
  for (const auto& n : w.scene.nodes())
    if (n.id != 6) obs.scene.addNode(n);
  for (auto e : w.scene.edges()) {
    if (e.target == 6) continue;
    if (e.source == 9 && e.target == 10) e.source = 2;
    obs.scene.addEdge(e);
  }
  db.observe(ep, obs);
}

inline const std::filesystem::path& scratch() {
  static TempDir dir;
  return dir.path();
}

inline std::string tinyDbPath() {
  static std::string path = [] {
    auto data = scratch() / "tiny-data";
    writeTinyDataset(data, 1, tinyTasks());
    std::string p = (scratch() / "tiny.db").string();
    auto db = storage::Store::open(p);
    storage::importGrid(*db, data);
    addEpisode3(*db, *db->findGridScene(1));
    db.reset();
    // For writing .test files: SGDB_QUERY_KEEP=DIR keeps a copy of the database.
    if (const char* keep = std::getenv("SGDB_QUERY_KEEP"))
      std::filesystem::copy_file(p, std::filesystem::path(keep) / "tiny.db",
                                 std::filesystem::copy_options::overwrite_existing);
    return p;
  }();
  return path;
}

inline std::string gridDbPath() {
  static std::string path = []() -> std::string {
    auto dir = gridMini();
    if (dir.empty()) return {};
    std::string p = (scratch() / "grid.db").string();
    auto db = storage::Store::open(p);
    storage::importGrid(*db, dir);
    return p;
  }();
  return path;
}

// A long deterministic walk over the tiny scene with pick/place (the scene
// grows) and open/close: for cross-checks against Store::snapshot.
inline storage::EpisodeId addRandomWalk(storage::Store& db, storage::SceneId scene, int steps,
                                        std::uint64_t seed) {
  auto ep = db.createEpisode({.scene = scene, .instruction = "wander"}, tinyWorld());
  std::mt19937_64 rng(seed);
  engine::World w = db.current(ep);
  const auto& p = engine::profile("grid");
  auto txn = db.beginWrite();
  for (int i = 0; i < steps; ++i) {
    std::vector<engine::Subtask> options;
    for (const auto& node : w.scene.nodes())
      for (int a = 0; a < engine::kActionCount - 1; ++a) {
        auto s = engine::makeSubtask(w, static_cast<engine::Action>(a), node.id);
        if (p.violations(w, s).empty()) options.push_back(s);
      }
    if (options.empty()) break;
    auto s = options[rng() % options.size()];
    db.applySubtask(ep, s);
    engine::apply(w, s, p);
  }
  txn.commit();
  return ep;
}

// An sqlite3 connection with the sgdb functions registered (closed on scope exit).
class SqlDb {
 public:
  explicit SqlDb(const std::string& path, bool register_fns = true) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK)
      throw std::runtime_error("cannot open " + path);
    if (register_fns) query::registerFunctions(db_);
  }
  ~SqlDb() { sqlite3_close_v2(db_); }
  SqlDb(const SqlDb&) = delete;
  SqlDb& operator=(const SqlDb&) = delete;
  sqlite3* get() const { return db_; }
  // Closes with sqlite3_close (not _v2): fails if statements were leaked.
  int closeStrict() {
    int rc = sqlite3_close(db_);
    if (rc == SQLITE_OK) db_ = nullptr;
    return rc;
  }

 private:
  sqlite3* db_ = nullptr;
};

// Result rows as "a|b|c" (NULL as NULL), or the error message as "error: ...".
inline std::vector<std::string> rowsOf(sqlite3* db, const std::string& sql,
                                       std::string* error = nullptr) {
  std::vector<std::string> out;
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    if (error) *error = sqlite3_errmsg(db);
    return out;
  }
  int rc;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(st); ++c) {
      if (c) row += "|";
      if (sqlite3_column_type(st, c) == SQLITE_NULL)
        row += "NULL";
      else
        row += reinterpret_cast<const char*>(sqlite3_column_text(st, c));
    }
    out.push_back(row);
  }
  if (rc != SQLITE_DONE && error) *error = sqlite3_errmsg(db);
  sqlite3_finalize(st);
  return out;
}

// Runs a shell command; returns its exit status and stdout (+stderr when asked).
struct CommandResult {
  int status = -1;
  std::string output;
};
inline CommandResult runCommand(const std::string& cmd) {
  CommandResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline std::string shellQuote(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'')
      o += "'\\''";
    else
      o += c;
  }
  return o + "'";
}

}  // namespace sgdb::testing
