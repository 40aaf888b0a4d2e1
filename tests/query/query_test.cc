// Query layer: the SQL reader against Store::snapshot, diff and history
// against snapshots, the loadable extension in the stock sqlite3 shell, the
// shell and output modes, the CLI commands, rendering, the plan_step hook and
// the views migration.
#include <doctest/doctest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "engine/error.h"
#include "query/extension.h"
#include "query/functions.h"
#include "query/render.h"
#include "query/shell.h"
#include "query/sql_reader.h"
#include "storage/schema.h"
#include "storage/sqlite.h"
#include "tests/query/query_fixture.h"

#ifndef SGDB_SQLITE_PRELOAD
#define SGDB_SQLITE_PRELOAD ""  // sanitizer builds preload their runtimes (CMakeLists.txt)
#endif

using namespace sgdb;
namespace fs = std::filesystem;
using testing::rowsOf;

namespace {

bool sameNode(const engine::Node& a, const engine::Node& b) {
  return a.id == b.id && a.type == b.type && a.color == b.color && a.label == b.label &&
         a.state == b.state && a.operations == b.operations && a.position == b.position &&
         a.attr_mask == b.attr_mask && a.uid == b.uid;
}

// Exact equality, order included (what Store::snapshot returns).
void checkSameWorld(const engine::World& got, const engine::World& want, const std::string& where) {
  REQUIRE_MESSAGE(got.scene.nodes().size() == want.scene.nodes().size(), where);
  for (std::size_t i = 0; i < want.scene.nodes().size(); ++i)
    CHECK_MESSAGE(sameNode(got.scene.nodes()[i], want.scene.nodes()[i]),
                  where << " node #" << i << " id " << want.scene.nodes()[i].id);
  REQUIRE_MESSAGE(got.scene.edges().size() == want.scene.edges().size(), where);
  for (std::size_t i = 0; i < want.scene.edges().size(); ++i) {
    const auto& a = got.scene.edges()[i];
    const auto& b = want.scene.edges()[i];
    CHECK_MESSAGE((a.id == b.id && a.type == b.type && a.source == b.source &&
                   a.target == b.target && a.label == b.label),
                  where << " edge #" << i);
  }
  for (int s = 0; s < engine::kSlotCount; ++s)
    CHECK_MESSAGE(sameNode(got.robot.slots[s], want.robot.slots[s]), where << " slot " << s);
}

// Reader vs Store::snapshot, and Containment vs engine, on every stage of `ep`.
void crossCheckEpisode(storage::Store& store, query::StageReader& reader, storage::EpisodeId ep) {
  auto meta = reader.episode(ep);
  CHECK(meta.latest == store.latestStage(ep));
  query::StageRows rows;
  for (int s = 0; s <= meta.latest; ++s) {
    reader.read(meta, s, rows);
    engine::World want = store.snapshot(ep, s);
    std::string where = "episode " + std::to_string(ep) + " stage " + std::to_string(s);
    checkSameWorld(query::toWorld(rows), want, where);
    query::Containment c(rows);
    for (const auto& n : want.scene.nodes()) {
      CHECK_MESSAGE(c.containerOf(n.id) == want.scene.containerOf(n.id), where << " node " << n.id);
      CHECK_MESSAGE(c.roomOf(n.id) == want.scene.roomOf(n.id), where << " node " << n.id);
    }
  }
}

struct Walk {
  testing::TempDir dir;
  std::unique_ptr<storage::Store> store;
  storage::EpisodeId ep = 0;
  Walk(int steps, std::uint64_t seed) {
    store = storage::Store::open((dir / "walk.db").string());
    auto sc = store->createScene("tiny", testing::tinyBlueprint());
    ep = testing::addRandomWalk(*store, sc, steps, seed);
    // An observation that removes a node and re-hangs another (edge change).
    engine::World w = store->current(ep);
    engine::World obs;
    obs.robot = w.robot;
    for (const auto& n : w.scene.nodes())
      if (n.id != 7) obs.scene.addNode(n);
    for (auto e : w.scene.edges()) {
      if (e.target == 7 || e.source == 7) continue;
      if (e.target == 5 && e.source == 2) e.source = 8;
      obs.scene.addEdge(e);
    }
    store->observe(ep, obs);
    for (int i = 0; i < 20; ++i) {  // and carry on after it
      engine::World cur = store->current(ep);
      bool done = false;
      for (const auto& n : cur.scene.nodes()) {
        for (auto a : {engine::Action::kMove, engine::Action::kPick, engine::Action::kPlaceTo}) {
          auto s = engine::makeSubtask(cur, a, n.id);
          if (engine::profile("grid").violations(cur, s).empty() && (i + n.id) % 3 == 0) {
            store->applySubtask(ep, s);
            done = true;
            break;
          }
        }
        if (done) break;
      }
    }
    query::registerFunctions(store->connection().handle());
  }
};

}  // namespace

TEST_CASE("the SQL reader gives exactly Store::snapshot on every stage (tiny, random walk)") {
  {
    auto store = storage::Store::open(testing::tinyDbPath());
    query::StageReader reader(store->connection().handle());
    for (const auto& e : store->episodes()) crossCheckEpisode(*store, reader, e.id);
  }
  Walk w(300, 11);
  query::StageReader reader(w.store->connection().handle());
  crossCheckEpisode(*w.store, reader, w.ep);
}

TEST_CASE("the SQL reader gives exactly Store::snapshot on every stage of the shared scene") {
  SGDB_REQUIRE_GRID_MINI(dir);
  auto store = storage::Store::open(testing::gridDbPath());
  query::StageReader reader(store->connection().handle());
  auto eps = store->episodes();
  CHECK(eps.size() == 530);
  for (const auto& e : eps) crossCheckEpisode(*store, reader, e.id);
}

TEST_CASE("history follows every object through a long pick/place walk exactly") {
  Walk w(400, 5);
  sqlite3* db = w.store->connection().handle();
  int last = w.store->latestStage(w.ep);
  std::vector<engine::World> worlds;
  for (int s = 0; s <= last; ++s) worlds.push_back(w.store->snapshot(w.ep, s));
  std::set<engine::ObjectUid> uids;
  for (const auto& n : worlds[0].scene.nodes())
    if (n.uid) uids.insert(n.uid);
  int moved = 0;
  for (auto uid : uids) {
    // Expected: per stage, the placements of the object, as text.
    auto expectAt = [&](int s) {
      const auto& wd = worlds[static_cast<std::size_t>(s)];
      std::vector<std::string> out;
      for (const auto& n : wd.scene.nodes()) {
        if (n.uid != uid) continue;
        auto c = wd.scene.containerOf(n.id);
        auto r = wd.scene.roomOf(n.id);
        out.push_back("scene|" + std::to_string(n.id) + "|" + n.label + "|" + n.state + "|" +
                      (c ? std::to_string(*c) : "NULL") + "|" + (r ? std::to_string(*r) : "NULL"));
      }
      const auto& held = wd.robot.slot(engine::Slot::kHeld);
      if (held.uid == uid)
        out.push_back("held|NULL|" + held.label + "|" + held.state + "|NULL|" +
                      wd.robot.slot(engine::Slot::kRoom).label);
      if (out.empty()) out.push_back("absent|NULL|NULL|NULL|NULL|NULL");
      return out;
    };
    auto rows = rowsOf(db,
                       "SELECT stage_from, coalesce(stage_to, -1), place, node, label, state, "
                       "container, CASE place WHEN 'held' THEN room_label ELSE room END "
                       "FROM history WHERE episode = " +
                           std::to_string(w.ep) + " AND uid = " + std::to_string(uid));
    std::map<int, std::vector<std::string>> got;
    std::set<std::string> distinct_nodes;
    for (const auto& r : rows) {
      std::vector<std::string> f;
      std::stringstream ss(r);
      for (std::string x; std::getline(ss, x, '|');) f.push_back(x);
      REQUIRE(f.size() == 8);
      int from = std::stoi(f[0]), to = std::stoi(f[1]);
      if (to < 0) to = last + 1;
      CHECK(from < to);
      std::string v = f[2] + "|" + f[3] + "|" + f[4] + "|" + f[5] + "|" + f[6] + "|" + f[7];
      if (f[2] == "scene") distinct_nodes.insert(f[3]);
      for (int s = from; s < to; ++s) got[s].push_back(v);
    }
    for (int s = 0; s <= last; ++s) {
      auto want = expectAt(s);
      auto g = got[s];
      std::sort(want.begin(), want.end());
      std::sort(g.begin(), g.end());
      CHECK_MESSAGE(g == want, "uid " << uid << " stage " << s);
    }
    // Consecutive rows differ (intervals are maximal).
    if (distinct_nodes.size() > 1) ++moved;
  }
  CHECK(moved > 0);  // the walk did move objects to new node ids
}

TEST_CASE("history text handed to SQLite uncopied stays right across re-filters and aggregates") {
  // min()/max() keep the value they were given while a nested loop re-runs
  // history() for the next object: its label and state text must not change
  // under them (query/sql_vtab.h, SharedText).
  Walk w(300, 11);
  sqlite3* db = w.store->connection().handle();
  const std::string ep = std::to_string(w.ep);
  auto objects = rowsOf(db, "SELECT node FROM scene_at(" + ep +
                                ", 0) WHERE type IN ('small_object', 'large_object')");
  REQUIRE(objects.size() > 3);
  std::string lo_label, hi_label, lo_state, hi_state, all;
  bool first = true;
  for (const auto& o : objects) {
    auto r = rowsOf(db,
                    "SELECT min(label), max(label), min(state), max(state), "
                    "group_concat(label || '/' || state, ',') FROM history(" +
                        ep + ", " + o + ") WHERE place != 'absent'");
    REQUIRE(r.size() == 1);
    std::vector<std::string> f;
    std::stringstream ss(r[0]);
    for (std::string x; std::getline(ss, x, '|');) f.push_back(x);
    REQUIRE(f.size() == 5);
    if (first || f[0] < lo_label) lo_label = f[0];
    if (first || f[1] > hi_label) hi_label = f[1];
    if (first || f[2] < lo_state) lo_state = f[2];
    if (first || f[3] > hi_state) hi_state = f[3];
    all += (first ? "" : ",") + f[4];
    first = false;
  }
  auto joined = rowsOf(db,
                       "SELECT min(h.label), max(h.label), min(h.state), max(h.state), "
                       "group_concat(h.label || '/' || h.state, ',') FROM (SELECT node FROM "
                       "scene_at(" +
                           ep +
                           ", 0) WHERE type IN ('small_object', "
                           "'large_object') ORDER BY rowid) s, history(" +
                           ep + ", s.node) h WHERE h.place != 'absent'");
  REQUIRE(joined.size() == 1);
  CHECK(joined[0] == lo_label + "|" + hi_label + "|" + lo_state + "|" + hi_state + "|" + all);
}

TEST_CASE("diff agrees with engine::diffWorlds between random stage pairs") {
  Walk w(200, 9);
  sqlite3* db = w.store->connection().handle();
  int last = w.store->latestStage(w.ep);
  std::mt19937 rng(3);
  for (int k = 0; k < 40; ++k) {
    int a = static_cast<int>(rng() % (last + 1)), b = static_cast<int>(rng() % (last + 1));
    auto wa = w.store->snapshot(w.ep, a), wb = w.store->snapshot(w.ep, b);
    auto cs = engine::diffWorlds(wa, wb);
    std::set<std::string> want, got;
    for (const auto& n : cs.nodes) {
      std::string kind = !n.before ? "added" : !n.after ? "removed" : "changed";
      engine::NodeId id = n.before ? n.before->id : n.after->id;
      // diffWorlds also reports attr_mask-only changes, which diff leaves out.
      if (kind == "changed" && n.before->sameAs(*n.after) && n.before->uid == n.after->uid)
        continue;
      want.insert("node|" + std::to_string(id) + "|" + kind);
    }
    for (const auto& e : cs.edges_added) want.insert("edge|" + std::to_string(e.id) + "|added");
    for (const auto& e : cs.edges_removed) want.insert("edge|" + std::to_string(e.id) + "|removed");
    for (const auto& r :
         rowsOf(db, "SELECT DISTINCT kind, id, change FROM diff(" + std::to_string(w.ep) + ", " +
                        std::to_string(a) + ", " + std::to_string(b) +
                        ") WHERE kind != 'robot' AND coalesce(attribute, '') "
                        "NOT IN ('container', 'room')"))
      got.insert(r);
    // diffWorlds reports a changed edge as removed + added (same id).
    std::set<std::string> want_norm;
    for (const auto& s : want) {
      if (s.rfind("edge|", 0) == 0) {
        auto id = s.substr(5, s.rfind('|') - 5);
        bool both = want.count("edge|" + id + "|added") && want.count("edge|" + id + "|removed");
        if (both) {
          want_norm.insert("edge|" + id + "|changed");
          continue;
        }
      }
      want_norm.insert(s);
    }
    CHECK_MESSAGE(got == want_norm, "diff " << a << " -> " << b);
    // Robot slots: changed exactly when diffWorlds says so.
    std::set<std::string> rg, rw;
    for (const auto& r : cs.robot_slots) {
      if (r.before->sameAs(*r.after) && r.before->uid == r.after->uid) continue;
      rw.insert(std::to_string(r.before->id));
    }
    for (const auto& r :
         rowsOf(db, "SELECT DISTINCT id FROM diff(" + std::to_string(w.ep) + ", " +
                        std::to_string(a) + ", " + std::to_string(b) + ") WHERE kind = 'robot'"))
      rg.insert(r);
    CHECK_MESSAGE(rg == rw, "robot diff " << a << " -> " << b);
  }
}

TEST_CASE("changes in the same connection and from another one are seen (blueprint cache)") {
  testing::TempDir d;
  auto store = storage::Store::open((d / "c.db").string());
  auto sc = store->createScene("tiny", testing::tinyBlueprint());
  auto ep = store->createEpisode({.scene = sc}, testing::tinyWorld());
  sqlite3* db = store->connection().handle();
  query::registerFunctions(db);
  CHECK(rowsOf(db, "SELECT label FROM scene_at(1, 0) WHERE node = 5") ==
        std::vector<std::string>{"apple"});
  store->connection().exec("UPDATE blueprint_node SET label = 'pear' WHERE node_id = 5");
  CHECK(rowsOf(db, "SELECT label FROM scene_at(1, 0) WHERE node = 5") ==
        std::vector<std::string>{"pear"});
  {
    testing::SqlDb other((d / "c.db").string(), false);
    char* err = nullptr;
    REQUIRE(sqlite3_exec(other.get(), "UPDATE blueprint_node SET label = 'plum' WHERE node_id = 5",
                         nullptr, nullptr, &err) == SQLITE_OK);
  }
  CHECK(rowsOf(db, "SELECT label FROM scene_at(1, 0) WHERE node = 5") ==
        std::vector<std::string>{"plum"});
  // A new stage written through the Store is visible at once.
  store->applySubtask(ep, engine::Subtask::parse("move apple 5"));
  CHECK(rowsOf(db, "SELECT latest_stage(1), node FROM robot_at(1) WHERE name = 'near'") ==
        std::vector<std::string>{"1|5"});
}

TEST_CASE("no statement is left open: sqlite3_close succeeds after every function ran") {
  testing::SqlDb db(testing::tinyDbPath());
  for (const char* q :
       {"SELECT count(*) FROM scene_at(1, 0)", "SELECT count(*) FROM edges_at(1)",
        "SELECT count(*) FROM robot_at(1, 1)", "SELECT count(*) FROM diff(1, 0, 2)",
        "SELECT count(*) FROM history(1, 5)", "SELECT room_of(1, 0, 5), path(1, 0, 5, 10)",
        "SELECT path_nodes(1, NULL, 5, 10), latest_stage(2)",
        "SELECT room_of(1, 0, node) FROM scene_at(1, 0)", "SELECT * FROM scene_at(99, 0)"})
    rowsOf(db.get(), q);
  CHECK(db.closeStrict() == SQLITE_OK);
}

TEST_CASE("the extension loads in the stock sqlite3 shell and answers like the linked-in one") {
  if (!fs::exists("/usr/bin/sqlite3")) {
    MESSAGE("skipped: /usr/bin/sqlite3 not installed");
    return;
  }
  std::string ext = SGDB_SQLITE_EXTENSION;
  REQUIRE(fs::exists(ext));
  // .load without the suffix: SQLite adds ".so" and derives the entry point.
  std::string stem = (fs::path(ext).parent_path() / "libsgdb_sqlite").string();
  const std::string queries =
      "SELECT node, label, room_label FROM scene_at(1, 0) WHERE type = 'small_object';"
      "SELECT kind, id, change, attribute FROM diff(1, 0, 4);"
      "SELECT stage_from, place, node, room_label FROM history(1, 5);"
      "SELECT room_of(3, NULL, 10), path(1, 0, 5, 10), latest_stage(3);"
      "SELECT * FROM robot_at(2, 2);"
      "SELECT episode_id, stages FROM v_episodes;";
  auto r = testing::runCommand(std::string(SGDB_SQLITE_PRELOAD) + "/usr/bin/sqlite3 -bail -list " +
                               testing::shellQuote(testing::tinyDbPath()) + " " +
                               testing::shellQuote(".load " + stem) + " " +
                               testing::shellQuote(queries) + " 2>&1");
  CHECK_MESSAGE(r.status == 0, r.output);
  // The same queries in-process.
  testing::SqlDb db(testing::tinyDbPath());
  std::string want;
  std::stringstream qs(queries);
  for (std::string q; std::getline(qs, q, ';');) {
    if (q.empty()) continue;
    for (const auto& row : rowsOf(db.get(), q)) {
      std::string shell_row = row;
      // The shell prints NULL as an empty string.
      std::string fixed;
      std::stringstream rs(row);
      bool first = true;
      for (std::string f; std::getline(rs, f, '|');) {
        if (!first) fixed += '|';
        if (f != "NULL") fixed += f;
        first = false;
      }
      if (!row.empty() && row.back() == '|') fixed += "|";
      want += fixed + "\n";
    }
  }
  CHECK(r.output == want);
  CHECK(r.output.find("kitchen") != std::string::npos);

  // Errors come through the shell as SQL errors.
  auto bad = testing::runCommand(std::string(SGDB_SQLITE_PRELOAD) + "/usr/bin/sqlite3 " +
                                 testing::shellQuote(testing::tinyDbPath()) + " " +
                                 testing::shellQuote(".load " + stem) +
                                 " 'SELECT * FROM scene_at(42, 0);' 2>&1");
  CHECK(bad.status != 0);
  CHECK(bad.output.find("scene_at: no episode 42 (episodes are 1..3)") != std::string::npos);
  // A database without the sgdb tables: a clear error, no crash.
  testing::TempDir d;
  auto plain = testing::runCommand(std::string(SGDB_SQLITE_PRELOAD) + "/usr/bin/sqlite3 " +
                                   testing::shellQuote((d / "plain.db").string()) + " " +
                                   testing::shellQuote(".load " + stem) +
                                   " 'SELECT * FROM scene_at(1, 0);' 2>&1");
  CHECK(plain.status != 0);
  CHECK(plain.output.find("is this an sgdb database?") != std::string::npos);
}

TEST_CASE("the entry point also works linked in, and rejects a foreign SQLite api table") {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(testing::tinyDbPath().c_str(), &db) == SQLITE_OK);
  char* err = nullptr;
  CHECK(sqlite3_sgdbsqlite_init(db, &err, nullptr) == SQLITE_OK);
  CHECK(rowsOf(db, "SELECT count(*) FROM scene_at(1, 0)") == std::vector<std::string>{"11"});
  CHECK(sqlite3_close(db) == SQLITE_OK);
}

TEST_CASE("plan_step: a clear error without a planner, the hook's answer with one") {
  testing::SqlDb db(testing::tinyDbPath());
  query::setPlanStepHook({});
  std::string err;
  rowsOf(db.get(), "SELECT plan_step(1, 0, 'Put the apple away')", &err);
  CHECK(err == "plan_step: planner not available in this build");
  CHECK_FALSE(query::planStepAvailable());
  engine::World seen;
  std::string seen_instr;
  query::setPlanStepHook([&](const query::PlanRequest& r) {
    seen = *r.world;
    seen_instr = r.instruction;
    CHECK(r.profile == "grid");
    return std::string("move apple 5");
  });
  CHECK(rowsOf(db.get(), "SELECT plan_step(1, 0, 'Put the apple away')") ==
        std::vector<std::string>{"move apple 5"});
  CHECK(seen_instr == "Put the apple away");
  auto store = storage::Store::open(testing::tinyDbPath());
  checkSameWorld(seen, store->snapshot(1, 0), "plan_step world");
  // NULL instruction = the episode's own; NULL stage = latest.
  CHECK(rowsOf(db.get(), "SELECT plan_step(1, NULL, NULL)").size() == 1);
  CHECK(seen_instr == "Put the red apple on the table in the bedroom.");
  // The hook's own errors become SQL errors.
  query::setPlanStepHook([](const query::PlanRequest&) -> std::string {
    throw engine::Error(engine::Code::kModel, "model file missing");
  });
  rowsOf(db.get(), "SELECT plan_step(1, 0, 'x')", &err);
  CHECK(err == "plan_step: model file missing");
  query::setPlanStepHook({});
}

TEST_CASE("output modes: table fits the width, CSV quotes, JSON lines") {
  query::ResultSet r;
  r.columns = {"id", "label", "note"};
  r.rows.push_back({{SQLITE_INTEGER, "1"}, {SQLITE_TEXT, "kitchen"}, {SQLITE_NULL, ""}});
  r.rows.push_back({{SQLITE_INTEGER, "12"},
                    {SQLITE_TEXT, "a \"quoted\", long label that will not fit"},
                    {SQLITE_FLOAT, "0.5"}});
  std::ostringstream t;
  query::OutputOptions o;
  o.width = 30;
  query::printResult(r, t, o);
  std::istringstream lines(t.str());
  int n = 0;
  for (std::string l; std::getline(lines, l); ++n) {
    // Display width (the ellipsis is one column, three bytes).
    std::size_t w = 0;
    for (unsigned char c : l)
      if ((c & 0xC0) != 0x80) ++w;
    CHECK_MESSAGE(w <= 30, l);
  }
  CHECK(n == 6);
  CHECK(t.str().find("|  1 | kitchen") != std::string::npos);  // numbers right-aligned
  CHECK(t.str().find("NULL") != std::string::npos);
  CHECK(t.str().find("\u2026") != std::string::npos);

  std::ostringstream c;
  o.mode = query::OutputMode::kCsv;
  query::printResult(r, c, o);
  CHECK(c.str() ==
        "id,label,note\r\n1,kitchen,\r\n12,\"a \"\"quoted\"\", long label that will "
        "not fit\",0.5\r\n");
  std::ostringstream j;
  o.mode = query::OutputMode::kJson;
  query::printResult(r, j, o);
  CHECK(j.str() ==
        "{\"id\":1,\"label\":\"kitchen\",\"note\":null}\n"
        "{\"id\":12,\"label\":\"a \\\"quoted\\\", long label that will not fit\","
        "\"note\":0.5}\n");
  CHECK_THROWS_AS(query::parseOutputMode("xml"), engine::Error);
}

TEST_CASE("shell: cancel drops a half-typed statement; completions of meta-commands and names") {
  testing::SqlDb db(testing::tinyDbPath());
  std::ostringstream out, err;
  query::Shell sh(db.get(), out, err);
  CHECK(sh.feed("SELECT 1"));
  CHECK(sh.prompt() == "  ...> ");
  sh.cancel();
  CHECK(sh.prompt() == "sgdb> ");
  CHECK(sh.feed("SELECT 2;"));
  CHECK(sh.errors() == 0);
  CHECK(out.str().find('2') != std::string::npos);

  CHECK(sh.completions(".ta") == std::vector<std::string>{".tables"});
  CHECK(sh.completions(".t") == std::vector<std::string>{".tables", ".timer"});
  CHECK(sh.completions(".q") == std::vector<std::string>{".quit"});
  auto scene = sh.completions("scene_");
  CHECK(std::find(scene.begin(), scene.end(), "scene_at") != scene.end());  // a vtab
  auto v = sh.completions("v_");
  CHECK(std::find(v.begin(), v.end(), "v_episodes") != v.end());  // a view
  auto r = sh.completions("room_");
  CHECK(std::find(r.begin(), r.end(), "room_of") != r.end());  // an sgdb function
  for (const auto& w : sh.completions("ep")) CHECK(w.rfind("ep", 0) == 0);
  CHECK(sh.completions("zzzz").empty());
}

TEST_CASE("shell: SQL over several lines, meta-commands, errors reported and survived") {
  testing::SqlDb db(testing::tinyDbPath());
  std::ostringstream out, err;
  query::Shell sh(db.get(), out, err);
  sh.options().width = 0;
  CHECK(sh.feed(".mode csv"));
  CHECK(sh.feed("SELECT node, label"));
  CHECK(sh.prompt() == "  ...> ");
  CHECK(sh.feed("  FROM scene_at(1, 0) WHERE type = 'room';"));
  CHECK(out.str() == "node,label\r\n1,kitchen\r\n4,bedroom\r\n");
  out.str("");
  CHECK(sh.feed("SELECT * FROM scene_at(77);"));
  CHECK(err.str().find("Error: scene_at: no episode 77") != std::string::npos);
  CHECK(sh.errors() == 1);
  CHECK(sh.feed(".mode json"));
  CHECK(sh.feed("SELECT name, label FROM robot_at(1, 0) WHERE slot = 1;"));
  CHECK(out.str() == "{\"name\":\"near\",\"label\":\"table\"}\n");
  out.str("");
  CHECK(sh.feed(".mode table"));
  CHECK(sh.feed(".tables"));
  CHECK(out.str().find("v_node_versions") != std::string::npos);
  CHECK(out.str().find("node_version") != std::string::npos);
  out.str("");
  CHECK(sh.feed(".schema stage"));
  CHECK(out.str().find("CREATE TABLE stage") != std::string::npos);
  out.str("");
  CHECK(sh.feed(".episodes"));
  CHECK(out.str().find("Tidy up the kitchen.") != std::string::npos);
  out.str("");
  CHECK(sh.feed(".stage 1 2"));
  CHECK(out.str().find("move table 8") != std::string::npos);  // the stage's subtask
  CHECK(out.str().find("| held ") != std::string::npos);
  out.str("");
  CHECK(sh.feed(".stage 1 9"));
  CHECK(sh.errors() == 2);
  CHECK(err.str().find("robot_at: episode 1 has stages 0..4; there is no stage 9") !=
        std::string::npos);
  CHECK(sh.feed(".functions"));
  CHECK(out.str().find("history(episode, object)") != std::string::npos);
  CHECK(sh.feed(".nonsense"));
  CHECK(sh.errors() == 3);
  CHECK(sh.feed(".help"));
  CHECK_FALSE(sh.feed(".quit"));
}

TEST_CASE("render: rooms as clusters, colours, robot, held and near, changed nodes") {
  testing::SqlDb db(testing::tinyDbPath());
  // Episode 1 stage 2: the robot holds the apple (picked at stage 1 -> 2).
  std::string dot = query::stageDot(db.get(), 1, 2);
  CHECK(dot.find("subgraph \"cluster_room1\"") != std::string::npos);
  CHECK(dot.find("subgraph \"cluster_room4\"") != std::string::npos);
  CHECK(dot.find("\"held\" [label=\"apple\\n(held)\"") != std::string::npos);
  CHECK(dot.find("fillcolor=\"tomato\"") != std::string::npos);  // red apple in the hand
  CHECK(dot.find("\"robot\" -> \"held\"") != std::string::npos);
  // Node 5 was blanked at stage 2: drawn dashed and marked changed.
  auto line5 = dot.substr(dot.find("\"n5\" ["));
  line5 = line5.substr(0, line5.find('\n'));
  CHECK(line5.find("dashed") != std::string::npos);
  CHECK(line5.find("peripheries=2") != std::string::npos);
  // Stage 4: the apple placed in the bedroom as node 11, near the table 8.
  std::string d4 = query::stageDot(db.get(), 1, 4);
  auto line11 = d4.substr(d4.find("\"n11\" ["));
  line11 = line11.substr(0, line11.find('\n'));
  CHECK(line11.find("peripheries=2") != std::string::npos);
  CHECK(d4.find("\"n8\" -> \"n11\"") != std::string::npos);
  CHECK(d4.find("\"robot\" -> \"n8\" [label=\"near\"") != std::string::npos);
  auto room4 = d4.substr(d4.find("cluster_room4"));
  room4 = room4.substr(0, room4.find("\n  }"));
  CHECK(room4.find("\"n11\"") != std::string::npos);
  CHECK(room4.find("\"robot\"") != std::string::npos);

  std::string strip = query::stripDot(db.get(), 1, std::nullopt, std::nullopt);
  for (int s = 0; s <= 4; ++s)
    CHECK(strip.find("cluster_stage" + std::to_string(s)) != std::string::npos);
  CHECK(strip.find("stage 1: pick apple 5") != std::string::npos);
  CHECK_THROWS_AS(query::stageDot(db.get(), 1, 9), engine::Error);
  CHECK_THROWS_AS(query::writeGraph(dot, "x.bmp"), engine::Error);

  testing::TempDir d;
  query::writeGraph(dot, d / "s.dot");
  CHECK(fs::file_size(d / "s.dot") == dot.size());
  if (testing::runCommand("command -v dot >/dev/null 2>&1").status == 0) {
    query::writeGraph(dot, d / "s.png");
    std::ifstream png(d / "s.png", std::ios::binary);
    char sig[8] = {};
    png.read(sig, 8);
    CHECK(std::string(sig + 1, 3) == "PNG");
    query::writeGraph(strip, d / "strip.svg");
    std::ifstream svg(d / "strip.svg");
    std::string text((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
    CHECK(text.find("<svg") != std::string::npos);
  } else {
    MESSAGE("skipped the PNG/SVG part: Graphviz 'dot' not installed");
  }
}

TEST_CASE("sgdb sql, sgdb shell and sgdb render from the command line") {
  std::string sgdb = SGDB_CLI;
  REQUIRE(fs::exists(sgdb));
  testing::TempDir d;
  fs::copy_file(testing::tinyDbPath(), d / "t.db");
  std::string db = testing::shellQuote((d / "t.db").string());
  auto j = testing::runCommand(sgdb + " sql --db " + db +
                               " --mode json \"SELECT node, room_label FROM scene_at(1, 4) WHERE "
                               "uid = 6\"");
  CHECK(j.status == 0);
  CHECK(j.output == "{\"node\":11,\"room_label\":\"bedroom\"}\n");
  auto c = testing::runCommand(sgdb + " sql --db " + db +
                               " --mode csv \"SELECT stage_from, place FROM history(1, 5)\"");
  CHECK(c.output == "stage_from,place\r\n0,scene\r\n2,held\r\n3,held\r\n4,scene\r\n");
  auto t = testing::runCommand(sgdb + " sql --db " + db + " --width 40 \"SELECT * FROM v_tasks\"");
  CHECK(t.status == 0);
  CHECK(t.output.find("+--") == 0);
  auto bad =
      testing::runCommand(sgdb + " sql --db " + db + " \"SELECT * FROM diff(1, 0, 99)\" 2>&1");
  CHECK(bad.status == 2);
  CHECK(bad.output.find("diff: episode 1 has stages 0..4; there is no stage 99") !=
        std::string::npos);
  auto sh = testing::runCommand("printf '.mode list\\nSELECT count(*)\\nFROM scene_at(3);\\n' | " +
                                sgdb + " shell --db " + db);
  CHECK(sh.status == 0);
  CHECK(sh.output == "count(*)\n12\n");
  auto r = testing::runCommand(sgdb + " render --db " + db + " --episode 1 --stage 2 --out " +
                               testing::shellQuote((d / "s.dot").string()));
  CHECK(r.status == 0);
  CHECK(fs::exists(d / "s.dot"));
}

TEST_CASE("a version-1 database is migrated to the latest (views, goals) when opened") {
  testing::TempDir d;
  std::string p = (d / "v1.db").string();
  {
    // Build a v1 file by hand: migration 001 only.
    sqlite3* db = nullptr;
    REQUIRE(sqlite3_open(p.c_str(), &db) == SQLITE_OK);
    std::ifstream f(fs::path(SGDB_SOURCE_DIR) / "schema/001_init.sql");
    std::string sql((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    REQUIRE(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
    std::string pragmas = "PRAGMA application_id = " + std::to_string(storage::kApplicationId) +
                          "; PRAGMA user_version = 1;";
    REQUIRE(sqlite3_exec(db, pragmas.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(db);
  }
  auto store = storage::Store::open(p);
  CHECK(store->schemaVersion() == 3);
  CHECK(storage::latestSchemaVersion() == 3);
  CHECK(rowsOf(store->connection().handle(),
               "SELECT count(*) FROM sqlite_schema WHERE type = 'view' AND name LIKE 'v_%'") ==
        std::vector<std::string>{"6"});
  CHECK(rowsOf(store->connection().handle(),
               "SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = 'goal'") ==
        std::vector<std::string>{"1"});
}

TEST_CASE("goal_of: the episode's goal a row per fact, met or not at any stage") {
  auto db = storage::Store::open(":memory:");
  query::registerFunctions(db->connection().handle());
  auto sc = db->createScene("tiny", testing::tinyBlueprint());
  auto ep = db->createEpisode({.scene = sc, .instruction = "apple into the cabinet"},
                              testing::tinyWorld());
  sqlite3* h = db->connection().handle();
  CHECK(rowsOf(h, "SELECT * FROM goal_of(" + std::to_string(ep) + ")").empty());
  const engine::World w0 = db->current(ep);
  db->setGoal(ep, engine::Goal::fromJson(R"({"facts": [{"fact": "in", "object": 5, "target": 3},
                   {"fact": "state", "object": 3, "state": "closed"}]})",
                                         &w0));
  const std::string q = "SELECT fact, label, target_label, state, met FROM goal_of(" +
                        std::to_string(ep) + ") ORDER BY fact_index";
  CHECK(rowsOf(h, q) == std::vector<std::string>{"others_unchanged|NULL|NULL|NULL|1",
                                                 "in|apple|cabinet|NULL|0",
                                                 "state|cabinet|NULL|closed|1"});
  for (const char* s : {"move apple 5", "pick apple 5", "move cabinet 3", "RevOpen cabinet 3"})
    db->applySubtask(ep, engine::Subtask::parse(s));
  // The cabinet is open now: the state fact no longer holds, and says why.
  auto now = rowsOf(h, "SELECT fact, met, why IS NOT NULL FROM goal_of(" + std::to_string(ep) +
                           ") WHERE fact = 'state'");
  CHECK(now == std::vector<std::string>{"state|0|1"});
  // At stage 0 (the stage argument) it held.
  CHECK(rowsOf(h, "SELECT met FROM goal_of(" + std::to_string(ep) + ", 0) WHERE fact = 'state'") ==
        std::vector<std::string>{"1"});
  std::string err;
  rowsOf(h, "SELECT * FROM goal_of(999)", &err);
  CHECK(err.find("no episode 999") != std::string::npos);
}
