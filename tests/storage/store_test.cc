#include <doctest/doctest.h>

#include <random>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "storage/embedding_table.h"
#include "storage/schema.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

using namespace sgdb;
using engine::Code;
using engine::Subtask;
namespace grid = engine::grid;

namespace {

std::string worldText(const engine::World& w) {
  return grid::dumpSceneGraph(w.scene) + grid::dumpRobotGraph(w.robot);
}

// Every row of every table, as text: "nothing changed" means this is equal.
std::string dumpAll(storage::Store& s) {
  std::string out;
  storage::Statement tables(s.connection(),
                            "SELECT name FROM sqlite_schema WHERE type='table' ORDER BY name");
  std::vector<std::string> names;
  while (tables.step()) names.push_back(tables.text(0));
  for (const auto& t : names) {
    storage::Statement st(s.connection(), "SELECT * FROM " + t);
    out += "#" + t + "\n";
    while (st.step()) {
      int n = sqlite3_column_count(st.handle());
      for (int i = 0; i < n; ++i) out += st.text(i) + "|";
      out += "\n";
    }
  }
  return out;
}

struct Fixture {
  testing::TempDir dir;
  std::unique_ptr<storage::Store> db = storage::Store::open((dir / "t.db").string());
  storage::SceneId scene = db->createScene("tiny", testing::tinyBlueprint());
  storage::EpisodeId ep =
      db->createEpisode({.scene = scene, .instruction = "test"}, testing::tinyWorld());
};

}  // namespace

TEST_CASE("a new database has the latest schema and sgdb's application id") {
  testing::TempDir d;
  auto db = storage::Store::open((d / "a.db").string());
  CHECK(db->schemaVersion() == storage::latestSchemaVersion());
  storage::Statement st(db->connection(), "PRAGMA application_id");
  REQUIRE(st.step());
  CHECK(st.integer(0) == storage::kApplicationId);
  storage::Statement jm(db->connection(), "PRAGMA journal_mode");
  REQUIRE(jm.step());
  CHECK(jm.text(0) == "wal");
  storage::Statement fk(db->connection(), "PRAGMA foreign_keys");
  REQUIRE(fk.step());
  CHECK(fk.integer(0) == 1);
}

TEST_CASE("opening a newer, foreign or non-database file is a clear schema error") {
  testing::TempDir d;
  {
    auto db = storage::Store::open((d / "new.db").string());
    db->connection().exec("PRAGMA user_version = 999");
  }
  try {
    storage::Store::open((d / "new.db").string());
    FAIL("expected an error");
  } catch (const engine::Error& e) {
    CHECK(e.code() == Code::kSchema);
    CHECK(std::string(e.what()).find("newer than this sgdb supports") != std::string::npos);
  }
  {
    storage::Connection c((d / "other.db").string(), {});
    c.exec("CREATE TABLE t(x)");
  }
  CHECK_THROWS_WITH_AS(storage::Store::open((d / "other.db").string()),
                       doctest::Contains("not an sgdb database"), engine::Error);
  grid::writeFile(d / "junk.db", std::string(4096, 'x'));
  CHECK_THROWS_WITH_AS(storage::Store::open((d / "junk.db").string()),
                       doctest::Contains("not an sgdb database"), engine::Error);
  storage::Options ro;
  ro.read_only = true;
  CHECK_THROWS_AS(storage::Store::open((d / "missing.db").string(), ro), engine::Error);
}

TEST_CASE("snapshots replay every stage exactly") {
  Fixture f;
  std::vector<std::string> oracle{worldText(testing::tinyWorld())};
  engine::World w = testing::tinyWorld();
  const auto tasks = testing::tinyTasks();
  for (const auto& t : tasks[0].subtasks) {
    auto r = f.db->applySubtask(f.ep, t);
    if (t.action == engine::Action::kFinish) {
      CHECK(r.finished);
      break;
    }
    engine::apply(w, t, engine::profile("grid"));
    oracle.push_back(worldText(w));
    CHECK(r.stage == static_cast<int>(oracle.size()) - 1);
  }
  for (std::size_t s = 0; s < oracle.size(); ++s) {
    CAPTURE(s);
    CHECK(worldText(f.db->snapshot(f.ep, static_cast<int>(s))) == oracle[s]);
  }
  auto info = f.db->episode(f.ep);
  CHECK(info.finished);
  CHECK(info.latest == 4);
  auto stages = f.db->stages(f.ep);
  REQUIRE(stages.size() == 5);
  CHECK(stages[0].cause == storage::StageCause::kInitial);
  CHECK(stages[1].subtask->str() == "pick apple 5");
  CHECK(stages[4].subtask->str() == "finish floor 0");
  CHECK_THROWS_WITH_AS(f.db->applySubtask(f.ep, Subtask::parse("move mug 6")),
                       doctest::Contains("finished"), engine::Error);
}

TEST_CASE("uids follow an object through pick and place") {
  Fixture f;
  const auto uid = f.db->snapshot(f.ep, 0).scene.getNode(5).uid;
  CHECK(uid != 0);
  for (const char* s : {"move apple 5", "pick apple 5", "move table 8", "place_to table 8"})
    f.db->applySubtask(f.ep, Subtask::parse(s));
  auto w = f.db->current(f.ep);
  CHECK(w.scene.getNode(11).uid == uid);
  CHECK(w.scene.getNode(5).uid == 0);
  storage::Statement st(f.db->connection(),
                        "SELECT count(DISTINCT node_id) FROM node_version WHERE uid = ?1");
  st.bind(1, uid);
  REQUIRE(st.step());
  CHECK(st.integer(0) == 1);  // node 11; node 5 keeps blueprint row + a blank version
}

TEST_CASE("a failed subtask leaves the database unchanged") {
  Fixture f;
  f.db->applySubtask(f.ep, Subtask::parse("move apple 5"));
  const std::string before = dumpAll(*f.db);
  for (const char* bad :
       {"place_to table 2", "pick table 2", "move ghost 99", "RevClose cabinet 3"}) {
    CAPTURE(bad);
    try {
      f.db->applySubtask(f.ep, Subtask::parse(bad));
      FAIL("expected a precondition error");
    } catch (const engine::Error& e) {
      CHECK(e.code() == Code::kPrecondition);
    }
    CHECK(dumpAll(*f.db) == before);
  }
  CHECK_THROWS_AS(f.db->applySubtask(999, Subtask::parse("move apple 5")), engine::Error);
  CHECK(dumpAll(*f.db) == before);
}

TEST_CASE("unknown episodes and stages are kNotFound with the valid range") {
  Fixture f;
  try {
    f.db->snapshot(f.ep, 3);
    FAIL("expected an error");
  } catch (const engine::Error& e) {
    CHECK(e.code() == Code::kNotFound);
    CHECK(std::string(e.what()).find("stages 0..0") != std::string::npos);
  }
  CHECK_THROWS_WITH_AS(f.db->snapshot(42, 0), doctest::Contains("no episode 42"), engine::Error);
  CHECK_THROWS_AS(f.db->createEpisode({.scene = 77}, testing::tinyWorld()), engine::Error);
  CHECK_THROWS_WITH_AS(f.db->createScene("tiny", testing::tinyBlueprint()),
                       doctest::Contains("already exists"), engine::Error);
}

TEST_CASE("observations are recorded as stages and planning continues from them") {
  Fixture f;
  auto w = f.db->current(f.ep);
  // A person closes... opens the cabinet.
  engine::Node cab = w.scene.getNode(3);
  cab.state = "revolute_open";
  w.scene.replaceNode(cab);
  auto s = f.db->observe(f.ep, w);
  CHECK(s == 1);
  CHECK(f.db->stages(f.ep)[1].cause == storage::StageCause::kObservation);
  f.db->applySubtask(f.ep, Subtask::parse("move cabinet 3"));
  // Already open: RevOpen now violates its precondition, RevClose works.
  CHECK_THROWS_AS(f.db->applySubtask(f.ep, Subtask::parse("RevOpen cabinet 3")), engine::Error);
  f.db->applySubtask(f.ep, Subtask::parse("RevClose cabinet 3"));
  CHECK(f.db->current(f.ep).scene.getNode(3).state == "revolute_close");
  CHECK(f.db->snapshot(f.ep, 1).scene.getNode(3).state == "revolute_open");
  CHECK(f.db->snapshot(f.ep, 0).scene.getNode(3).state == "revolute_close");
}

TEST_CASE("an observation the robot graph cannot stand in is refused and writes nothing") {
  Fixture f;
  const std::string before = dumpAll(*f.db);
  auto empty = f.db->current(f.ep);
  empty.scene = engine::SceneGraph{};
  try {
    f.db->observe(f.ep, empty);
    FAIL("an empty scene graph was accepted");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kBadInput);
    CHECK(std::string(e.what()).find("no nodes") != std::string::npos);
  }
  // The robot is near node 2 (the table); a scene without it cannot be observed.
  auto w = f.db->current(f.ep);
  engine::SceneGraph without;
  for (const auto& n : w.scene.nodes())
    if (n.id != 2) without.addNode(n);
  w.scene = without;
  CHECK_THROWS_AS(f.db->observe(f.ep, w), engine::Error);
  CHECK(dumpAll(*f.db) == before);
}

TEST_CASE("stages(first, last) reads a window of the history") {
  Fixture f;
  for (int i = 0; i < 6; ++i)
    f.db->applySubtask(f.ep, Subtask::parse(i % 2 ? "move table 2" : "move cabinet 3"));
  auto all = f.db->stages(f.ep);
  REQUIRE(all.size() == 7);
  auto win = f.db->stages(f.ep, 4, 100);
  REQUIRE(win.size() == 3);
  CHECK(win.front().stage == 4);
  CHECK(win.back().stage == 6);
  CHECK(win[0].subtask == all[4].subtask);
  CHECK(f.db->stages(f.ep, 5, 2).empty());
}

TEST_CASE("a long random episode replays exactly at every probed stage") {
  Fixture f;
  std::mt19937 rng(7);
  engine::World w = testing::tinyWorld();
  std::vector<std::string> oracle{worldText(w)};
  // Random valid subtasks, written in one batch.
  auto txn = f.db->beginWrite();
  const auto& p = engine::profile("grid");
  for (int i = 0; i < 600; ++i) {
    std::vector<Subtask> options;
    for (const auto& n : w.scene.nodes())
      for (int a = 0; a < engine::kActionCount - 1; ++a) {
        auto s = engine::makeSubtask(w, static_cast<engine::Action>(a), n.id);
        if (p.violations(w, s).empty()) options.push_back(s);
      }
    REQUIRE_FALSE(options.empty());
    auto s = options[rng() % options.size()];
    f.db->applySubtask(f.ep, s);
    engine::apply(w, s, p);
    oracle.push_back(worldText(w));
  }
  txn.commit();
  for (int s : {0, 1, 2, 50, 299, 300, 599, 600}) {
    CAPTURE(s);
    CHECK(worldText(f.db->snapshot(f.ep, s)) == oracle[s]);
  }
}

TEST_CASE("an uncommitted batch rolls back everything") {
  Fixture f;
  const std::string before = dumpAll(*f.db);
  {
    auto txn = f.db->beginWrite();
    f.db->applySubtask(f.ep, Subtask::parse("move apple 5"));
    f.db->createScene("other", testing::tinyBlueprint());
  }
  CHECK(dumpAll(*f.db) == before);
  CHECK(f.db->latestStage(f.ep) == 0);
}

TEST_CASE("a stage 0 built from a file without uids stores only what differs") {
  testing::TempDir d;
  auto db = storage::Store::open((d / "u.db").string());
  engine::SceneGraph bp = testing::tinyBlueprint();
  auto sc = db->createScene("tiny", bp);
  // The blueprint as a file would give it: no uids.
  engine::SceneGraph plain = grid::parseSceneGraph(grid::dumpSceneGraph(bp), "mem");
  auto ep = db->createEpisode({.scene = sc}, engine::startWorld(plain, 3, 6));
  storage::Statement st(db->connection(),
                        "SELECT count(*) FROM node_version WHERE episode_id = ?1");
  st.bind(1, ep);
  REQUIRE(st.step());
  CHECK(st.integer(0) == 1);  // only the held mug, blanked
  auto w = db->snapshot(ep, 0);
  CHECK(w.scene.getNode(5).uid == bp.getNode(5).uid);
  CHECK(w.robot.slot(engine::Slot::kHeld).uid == bp.getNode(6).uid);
  CHECK(w.robot.slot(engine::Slot::kNear).uid == bp.getNode(3).uid);
  // Two white tables: a copy of one cannot be told apart, so it stays unknown.
  auto ep2 = db->createEpisode({.scene = sc}, engine::startWorld(plain, 2));
  CHECK(db->snapshot(ep2, 0).robot.slot(engine::Slot::kNear).uid == 0);
}

TEST_CASE("the embedding table keys blobs by encoder id and text hash, across reopen") {
  testing::TempDir d;
  const std::string path = (d / "e.db").string();
  const std::uint64_t big = 0xfedcba9876543210ull;  // beyond int64: stored by bit pattern
  {
    auto db = storage::Store::open(path);
    storage::EmbeddingTable t(*db);
    CHECK_FALSE(t.get("enc-a", big).has_value());
    t.put("enc-a", big, std::string("x\0y", 3), 100);
    t.put("enc-b", big, "other", 100);
    t.put("enc-a", big, std::string("x\0z", 3), 100);  // replaces
    CHECK(t.count() == 2);
  }
  auto db = storage::Store::open(path);
  storage::EmbeddingTable t(*db);
  CHECK(*t.get("enc-a", big) == std::string("x\0z", 3));
  CHECK(*t.get("enc-b", big) == "other");
  CHECK_FALSE(t.get("enc-a", 1).has_value());
  CHECK(t.count("enc-a") == 1);
}

TEST_CASE(
    "an episode's goal is stored, checked against its reference stage, replaced and cleared") {
  Fixture f;
  CHECK_FALSE(f.db->goal(f.ep).has_value());
  // The apple (5, on the white table 2) into the cabinet (3), the cabinet closed.
  const auto g = engine::Goal::fromJson(
      R"({"facts": [{"fact": "in", "object": 5, "target": 3},
                    {"fact": "state", "object": 3, "state": "closed"}]})");
  f.db->setGoal(f.ep, g);
  auto got = f.db->goal(f.ep);
  REQUIRE(got.has_value());
  CHECK(got->stage == 0);
  CHECK(got->source == "caller");
  REQUIRE(got->goal.facts.size() == 2);
  CHECK(got->goal.facts[0] == g.facts[0]);
  CHECK(got->goal.facts[1] == g.facts[1]);

  // It survives reopening the file, and a later stage may be the reference.
  f.db->applySubtask(f.ep, Subtask::parse("move apple 5"));
  f.db->setGoal(f.ep, engine::Goal::fromJson(R"({"facts": [{"fact": "holds", "object": 5}]})"),
                std::nullopt, "test");
  const auto path = f.db->path();
  f.db.reset();
  f.db = storage::Store::open(path);
  got = f.db->goal(f.ep);
  REQUIRE(got.has_value());
  CHECK(got->stage == 1);
  CHECK(got->source == "test");
  CHECK(got->goal.facts.size() == 1);

  // Refused, nothing written: a node the reference stage lacks, a stage that
  // does not exist, an unknown episode.
  const auto missing = engine::Goal::fromJson(R"({"facts": [{"fact": "near", "object": 99}]})");
  CHECK_THROWS_AS(f.db->setGoal(f.ep, missing), engine::Error);
  CHECK_THROWS_AS(f.db->setGoal(f.ep, g, 7), engine::Error);
  CHECK(f.db->goal(f.ep)->source == "test");
  try {
    f.db->goal(12345);
    FAIL("no error for an unknown episode");
  } catch (const engine::Error& e) {
    CHECK(e.code() == Code::kNotFound);
  }
  f.db->clearGoal(f.ep);
  CHECK_FALSE(f.db->goal(f.ep).has_value());
}
