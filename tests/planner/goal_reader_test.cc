// planner/goal_reader.h: the goal read from the words.  The reference goal
// is checked against the generator's ground truth; the reader is trained here
// on small generated sets (with the real GloVe cache; skipped without it) and
// scored on a set of another seed.
#include <doctest/doctest.h>

#include <fstream>

#include "datagen/generator.h"
#include "engine/dsg_json.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "planner/glove.h"
#include "planner/goal_reader.h"
#include "planner/planner.h"
#include "planner/search.h"
#include "storage/store.h"
#include "tests/test_util.h"

namespace sgdb::planner {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

fs::path generate(const TempDir& d, const std::string& name, std::uint64_t seed, bool long_horizon,
                  int tasks, double leave_open = 0) {
  datagen::GeneratorOptions g;
  g.out = d / name;
  g.scene.objects = 50;
  g.scenes = 2;
  g.tasks_per_scene = tasks;
  g.seed = seed;
  g.tasks.long_horizon = long_horizon;
  g.tasks.leave_open = leave_open;
  datagen::generateDataset(g, {});
  return g.out;
}

// Each task of a dataset: its stage 0 (uids assigned) and subtasks.
template <typename F>
void forEachTask(const fs::path& dir, F&& f) {
  namespace grid = engine::grid;
  for (int sc : grid::listScenes(dir)) {
    auto bp = grid::readSceneGraph(grid::blueprintPath(dir, sc));
    engine::assignBlueprintUids(bp);
    for (const auto& t : grid::readTasks(grid::tasksPath(dir, sc))) {
      engine::World w0;
      w0.scene = grid::readSceneGraph(grid::stagePath(dir, sc, t.id, 0, false));
      w0.robot = grid::readRobotGraph(grid::stagePath(dir, sc, t.id, 0, true));
      engine::assignStageUids(w0, bp);
      f(w0, t);
    }
  }
}

TEST_CASE("referenceGoal: the generator's ground truth reaches it, and it names what moves") {
  TempDir d;
  for (bool long_horizon : {false, true}) {
    const auto dir = generate(d, long_horizon ? "long" : "short", 7, long_horizon, 20);
    int tasks = 0, with_in = 0;
    forEachTask(dir, [&](const engine::World& w0, const engine::Task& t) {
      const engine::Goal g = referenceGoal(w0, t.subtasks);
      engine::World end = w0;
      for (const auto& s : t.subtasks)
        engine::apply(end, s, engine::profile("grid"), {.check_preconditions = false});
      const engine::GoalTest test(g, w0);
      CHECK_MESSAGE(test.satisfied(end), t.instruction << ": " << g.str(w0));
      if (t.subtasks.size() > 2) CHECK_FALSE(test.satisfied(w0));
      ++tasks;
      for (const auto& f : g.facts) with_in += f.kind == engine::FactKind::kIn;
    });
    CHECK(tasks == 40);
    CHECK(with_in > (long_horizon ? 60 : 10));
  }
}

TEST_CASE(
    "referenceGoal: a container opened and left open is a state fact, one closed again none") {
  TempDir d;
  const auto dir = generate(d, "open", 11, false, 40, 0.5);
  int opened = 0, closed_again = 0;
  forEachTask(dir, [&](const engine::World& w0, const engine::Task& t) {
    const engine::Goal g = referenceGoal(w0, t.subtasks);
    const bool leaves_open = t.type == "move_RevOpen_finish" || t.type == "move_LongOpen_finish";
    int states = 0;
    for (const auto& f : g.facts)
      if (f.kind == engine::FactKind::kState) {
        ++states;
        CHECK(f.state == "open");
        CHECK(f.object == t.subtasks.at(1).object);
      }
    INFO(t.instruction);
    CHECK(states == (leaves_open ? 1 : 0));
    opened += leaves_open;
    closed_again += !leaves_open && t.type.find("Open") != std::string::npos;
  });
  CHECK(opened >= 20);
  CHECK(closed_again >= 3);
}

TEST_CASE("GoalReader: trained on one seed, reads the goals of another; saved and loaded") {
  const std::string glove = defaultGlovePath();
  if (!fs::is_regular_file(glove)) {
    MESSAGE("skipped: no GloVe cache at " << glove << " (run ./setup.sh or sgdb glove-convert)");
    return;
  }
  TempDir d;
  const auto a = generate(d, "train-short", 11, false, 100);
  const auto b = generate(d, "train-long", 12, true, 40);
  const auto test = generate(d, "test", 13, false, 40);
  const auto test_long = generate(d, "test-long", 14, true, 20);
  const fs::path out = d / "reader.pt";
  const GoalReaderSummary s = GoalReader::train({a.string(), b.string()}, out.string(), {}, glove);
  CHECK(s.tasks == 280);
  CHECK(s.mentions > s.tasks);
  CHECK(s.train_acc > 0.9);
  auto reader = GoalReader::load(out.string(), glove);
  CHECK(reader->path() == out.string());
  const GoalReaderSummary e = reader->evaluate({test.string()});
  CHECK(e.tasks == 80);
  CHECK(e.val_goal_acc > 0.8);  // goals read exactly on unseen scenes
  CHECK(reader->evaluate({test_long.string()}).val_goal_acc > 0.5);

  // Two members, averaged: saved with both, loaded, at least as good here.
  GoalReaderOptions two;
  two.members = 2;
  const fs::path out2 = d / "reader2.pt";
  GoalReader::train({a.string(), b.string()}, out2.string(), two, glove);
  CHECK(GoalReader::load(out2.string(), glove)->evaluate({test.string()}).val_goal_acc >
        e.val_goal_acc - 0.05);
  two.members = 0;
  try {
    GoalReader::train({a.string()}, (d / "reader0.pt").string(), two, glove);
    FAIL("no members");
  } catch (const engine::Error& err) {
    CHECK(err.code() == engine::Code::kInvalidArgument);
  }

  // A sentence of its own, on a scene of the test set.
  bool checked = false;
  std::string sentence;
  forEachTask(test, [&](const engine::World& w0, const engine::Task&) {
    if (checked) return;
    const engine::Node *small = nullptr, *large = nullptr;
    for (const auto& n : w0.scene.nodes()) {
      auto unique = [&](const engine::Node& x) {
        int k = 0;
        for (const auto& m : w0.scene.nodes()) k += !m.blank() && m.label == x.label;
        return k == 1;
      };
      if (!small && n.type == engine::node_type::kSmall && !n.blank() && unique(n)) small = &n;
      if (!large && n.type == engine::node_type::kLarge && unique(n) &&
          w0.scene.containerOf(small ? small->id : 0) != n.id)
        large = &n;
    }
    REQUIRE(small);
    REQUIRE(large);
    sentence = "Please bring the " + small->label + " to the " + large->label + ".";
    const engine::Goal g = reader->read(sentence, w0);
    REQUIRE(g.facts.size() == 1);
    CHECK(g.facts[0].kind == engine::FactKind::kIn);
    CHECK(g.facts[0].object == small->id);
    CHECK(g.facts[0].target == large->id);
    CHECK(g.others_unchanged);
    checked = true;
  });
  CHECK(checked);

  // The search loop stores the goal it read with the episode.
  auto planner = Planner::load({});
  auto store = storage::Store::open(":memory:");
  const auto bp = engine::grid::readSceneGraph(engine::grid::blueprintPath(test, 0));
  const auto scene = store->createScene("test", bp);
  engine::NodeId near = 0;
  for (const auto& n : store->blueprint(scene).nodes())
    if (n.type == engine::node_type::kLarge) near = n.id;
  const engine::World w0 = engine::startWorld(store->blueprint(scene), near);
  const auto ep = store->createEpisode({.scene = scene}, w0);
  SearchOptions so;
  so.goal_reader = reader.get();
  so.max_expansions = 50;
  runSearchLoop(*store, ep, *planner, sentence, so);
  auto stored = store->goal(ep);
  REQUIRE(stored);
  CHECK(stored->source == "read from the words");
  CHECK_FALSE(stored->goal.empty());
}

TEST_CASE("GoalReader: missing and foreign files give typed errors") {
  TempDir d;
  try {
    GoalReader::load((d / "none.pt").string(), (d / "none.sgv").string());
    FAIL("expected an error");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kNotFound);
    CHECK(std::string(e.what()).find("none.pt") != std::string::npos);
  }
  const std::string glove = defaultGlovePath();
  if (!fs::is_regular_file(glove)) return;
  std::ofstream(d / "junk.pt") << "not a reader";
  try {
    GoalReader::load((d / "junk.pt").string(), glove);
    FAIL("expected an error");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kModel);
  }
}

TEST_CASE("the shipped GoalReader tells repeated labels apart by size, nearness and place") {
  if (!fs::is_regular_file(GoalReader::defaultPath()) || !fs::is_regular_file(defaultGlovePath())) {
    MESSAGE("skipped: no shipped goal reader or GloVe cache (run ./setup.sh)");
    return;
  }
  auto reader = GoalReader::load();
  // The real uHumans2 apartment (Hydra): two tables, three chairs, two lamps,
  // every label repeated; only the boxes tell them apart.  Table 24 is the
  // small one, 33 the big one; lamp 11 stands by the small table, lamp 84 in
  // the far corner.
  const std::string dir = std::string(SGDB_SOURCE_DIR) + "/tests/data/dsg/";
  engine::dsg::ImportOptions o;
  o.labels = engine::dsg::LabelSpace::parse(
      engine::grid::readFile(dir + "uhumans2_apartment_labels.json"), "labels");
  engine::World w;
  w.scene =
      engine::dsg::importDsg(engine::grid::readFile(dir + "apartment_v1.1.3.json"), "apartment", o)
          .scene;
  auto facts = [&](const char* text) {
    INFO(text);
    return reader->read(text, w).str(w);
  };
  CHECK(facts("Fetch the lamp by the small table.") == "holds(lamp 79000000000011)");
  CHECK(facts("Go to the lamp by the small table.") == "near(lamp 79000000000011)");
  CHECK(facts("Put the corner lamp on the small table.") ==
        "in(lamp 79000000000084, table 79000000000024)");
  CHECK(facts("Go to the big table.") == "near(table 79000000000033)");
  // Two chairs stand at the big table (56, 61; chair 0 by the small one): the
  // size word picks among them.
  CHECK(facts("Put the corner lamp on the larger chair at the big table.") ==
        "in(lamp 79000000000084, chair 79000000000056)");
  CHECK(facts("Go to the smaller chair at the big table.") == "near(chair 79000000000061)");
  // "Isn't near" (is n't): the other lamp.
  CHECK(facts("Fetch the lamp that isn't near the small table.") == "holds(lamp 79000000000084)");
  // A label said again with another size word is another table: the destination.
  CHECK(facts("Put the lamp from the small table on the big table.") ==
        "in(lamp 79000000000011, table 79000000000033)");
  // "Both lamps": every lamp goes there.
  CHECK(facts("Bring both lamps to the big table.") ==
        "in(lamp 79000000000011, table 79000000000033); in(lamp 79000000000084, table "
        "79000000000033)");
  // A list, the verb said once; "that table" is the one named before, "the
  // other lamp" the one not named.
  CHECK(facts("Put the lamp next to the small table on the chair by that table, and the other "
              "lamp on the big table.") ==
        "in(lamp 79000000000011, chair 79000000000000); in(lamp 79000000000084, table "
        "79000000000033)");
}

}  // namespace
}  // namespace sgdb::planner

namespace sgdb::planner {
namespace {

TEST_CASE("the shipped GoalReader on people's wording: rooms, slips, a last word, two objects") {
  if (!fs::is_regular_file(GoalReader::defaultPath()) || !fs::is_regular_file(defaultGlovePath())) {
    MESSAGE("skipped: no shipped goal reader or GloVe cache (run ./setup.sh)");
    return;
  }
  auto reader = GoalReader::load();
  engine::World w;
  w.scene = engine::grid::readSceneGraph(std::string(SGDB_SOURCE_DIR) +
                                         "/examples/data/home/scene.1.scene_graph.json");
  auto facts = [&](const char* text) {
    INFO(text);
    const engine::Goal g = reader->read(text, w);
    return g.str(w);
  };
  // A room go-to: the room fact (the kitchen is node 9).
  CHECK(facts("Head into the kitchen.") == "room(kitchen 9)");
  // One typing slip in a label ("teacupp" is no word): still the teacup.
  CHECK(facts("Take the teacupp to the kitchen table.") == "in(teacup 3, kitchen table 10)");
  // One verb over two objects: both go to the sofa.
  CHECK(facts("Move the fork and the banana to the sofa.") ==
        "in(fork 4, sofa 20); in(banana 5, sofa 20)");
  // A container opened and left open; a go-to to a small object.
  CHECK(facts("Open the fridge and leave it open.") == "state(fridge 13, open)");
  CHECK(facts("Go to the teacup.") == "near(teacup 3)");
  // A delivery whose verb the words leave likelier a fetch: the destination
  // named makes it a delivery.
  CHECK(facts("Teacup onto the kitchen table, please.") == "in(teacup 3, kitchen table 10)");
  // "from X" is where the object is, not where it goes.
  CHECK(facts("Please take the teacup from the dining table to the kitchen table") ==
        "in(teacup 3, kitchen table 10)");
}

}  // namespace
}  // namespace sgdb::planner
