// Tests of the dataset generator (datagen/generator.h).
#include <doctest/doctest.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "datagen/dataset_stats.h"
#include "datagen/generator.h"
#include "datagen/vocabulary.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

using namespace sgdb;
namespace fs = std::filesystem;
namespace grid = engine::grid;

namespace {

datagen::GeneratorOptions smallOptions(const fs::path& out, std::uint64_t seed = 11) {
  datagen::GeneratorOptions o;
  o.out = out;
  o.scene.objects = 30;
  o.scenes = 2;
  o.tasks_per_scene = 40;
  o.seed = seed;
  return o;
}

std::map<std::string, std::string> readTree(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = grid::readFile(e.path());
  return out;
}

std::string errorText(const std::function<void()>& f, engine::Code* code = nullptr) {
  try {
    f();
  } catch (const engine::Error& e) {
    if (code) *code = e.code();
    return e.what();
  }
  return "";
}

std::set<std::string> labelsOf(const fs::path& dir) {
  std::set<std::string> out;
  for (int n : grid::listScenes(dir)) {
    const auto g = grid::readSceneGraph(grid::blueprintPath(dir, n));
    for (const auto& nd : g.nodes())
      if (nd.type == "large_object" || nd.type == "small_object") out.insert(nd.label);
  }
  return out;
}

}  // namespace

TEST_CASE("same seed gives byte-identical datasets; another seed another one") {
  testing::TempDir a, b, c;
  datagen::generateDataset(smallOptions(a.path(), 5));
  datagen::generateDataset(smallOptions(b.path(), 5));
  datagen::generateDataset(smallOptions(c.path(), 6));
  auto ta = readTree(a.path());
  auto tb = readTree(b.path());
  REQUIRE(ta.size() == tb.size());
  CHECK(ta.size() > 100);
  std::size_t differ = 0;
  for (const auto& [name, text] : ta) {
    auto it = tb.find(name);
    REQUIRE(it != tb.end());
    if (it->second != text) ++differ;
  }
  CHECK(differ == 0);
  CHECK(grid::readFile(grid::blueprintPath(a.path(), 0)) !=
        grid::readFile(grid::blueprintPath(c.path(), 0)));
  CHECK(grid::readFile(grid::tasksPath(a.path(), 0)) !=
        grid::readFile(grid::tasksPath(c.path(), 0)));
}

TEST_CASE("the GRID layout: blueprint, instr file and one (rg, sg) pair per subtask") {
  testing::TempDir d;
  auto rep = datagen::generateDataset(smallOptions(d.path()));
  CHECK(rep.scenes == 2);
  CHECK(rep.tasks == 80);
  CHECK(grid::listScenes(d.path()) == std::vector<int>{0, 1});
  std::int64_t subtasks = 0;
  for (int n : {0, 1}) {
    auto bp = grid::readSceneGraph(grid::blueprintPath(d.path(), n));
    int objects = 0;
    for (const auto& nd : bp.nodes()) {
      objects += nd.type == "large_object" || nd.type == "small_object";
      // Openable containers start closed, as in GRID.
      if (nd.hasOperation("revolute_open")) {
        if (nd.type == "large_object") CHECK(nd.state == "revolute_close");
      }
      if (nd.hasOperation("longitudinal_open")) CHECK(nd.state == "longitudinal_close");
    }
    CHECK(objects == 30);
    auto tasks = grid::readTasks(grid::tasksPath(d.path(), n));
    REQUIRE(tasks.size() == 40);
    for (const auto& t : tasks) {
      subtasks += static_cast<std::int64_t>(t.subtasks.size());
      CHECK(t.subtasks.back().str() == "finish floor 0");
      CHECK_FALSE(t.instruction.empty());
      for (std::size_t s = 0; s < t.subtasks.size(); ++s) {
        CHECK(fs::exists(grid::stagePath(d.path(), n, t.id, static_cast<int>(s), false)));
        CHECK(fs::exists(grid::stagePath(d.path(), n, t.id, static_cast<int>(s), true)));
      }
      CHECK_FALSE(fs::exists(
          grid::stagePath(d.path(), n, t.id, static_cast<int>(t.subtasks.size()), false)));
    }
  }
  CHECK(subtasks == rep.subtasks);
}

TEST_CASE("every generated task replays through check-effects: all matched, 0 violations") {
  testing::TempDir d;
  auto o = smallOptions(d.path());
  o.scene.objects = 45;
  auto rep = datagen::generateDataset(o);
  auto chk = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(chk.tasks == rep.tasks);
  CHECK(chk.transitions == rep.subtasks - rep.tasks);
  CHECK(chk.matched == chk.transitions);
  CHECK(chk.violations == 0);
  for (const auto& m : chk.mismatches) MESSAGE(m.task << " " << m.stage << " " << m.detail);
  for (const auto& v : chk.violation_samples) MESSAGE(v);
}

TEST_CASE("long-horizon tasks: >= 12 subtasks, >= 3 rooms, valid under check-effects") {
  testing::TempDir d;
  auto o = smallOptions(d.path());
  o.scene.objects = 50;
  o.tasks.long_horizon = true;
  o.tasks_per_scene = 15;
  datagen::generateDataset(o);
  auto chk = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(chk.matched == chk.transitions);
  CHECK(chk.violations == 0);
  std::set<std::string> actions_seen;
  for (int n : grid::listScenes(d.path())) {
    for (const auto& t : grid::readTasks(grid::tasksPath(d.path(), n))) {
      CHECK(t.subtasks.size() >= 13);  // 12 + finish
      std::set<std::string> rooms;
      for (std::size_t s = 0; s < t.subtasks.size(); ++s) {
        auto rg =
            grid::readRobotGraph(grid::stagePath(d.path(), n, t.id, static_cast<int>(s), true));
        if (!rg.slot(engine::Slot::kRoom).label.empty())
          rooms.insert(rg.slot(engine::Slot::kRoom).label);
      }
      CHECK(rooms.size() >= 3);
      std::string expect;
      for (const auto& s : t.subtasks) {
        expect += (expect.empty() ? "" : "_") + std::string(engine::actionName(s.action));
        actions_seen.insert(std::string(engine::actionName(s.action)));
      }
      CHECK(t.type == expect);
    }
  }
  CHECK(actions_seen.count("pick") == 1);
  CHECK(actions_seen.count("place_to") == 1);
}

TEST_CASE("--respect-closure tasks pass the strict profile") {
  testing::TempDir d;
  auto o = smallOptions(d.path());
  o.tasks.respect_closure = true;
  datagen::generateDataset(o);
  auto chk = engine::checkEffects(d.path(), engine::profile("strict"));
  CHECK(chk.matched == chk.transitions);
  CHECK(chk.violations == 0);
}

TEST_CASE("all 17 GRID task types, in GRID's proportions, with GRID's start states") {
  auto scene = testing::generatedScene(70, 3);
  datagen::TaskGenerator gen(scene, {}, 99);
  std::map<std::string, int> count;
  const int n = 1590;  // 3 x GRID's 530
  for (int i = 0; i < n; ++i) {
    auto t = gen.next(i);
    ++count[t.task.type];
    // The type names the program: its actions joined by '_'.
    std::string expect;
    for (const auto& s : t.task.subtasks)
      expect += (expect.empty() ? "" : "_") + std::string(engine::actionName(s.action));
    CHECK(t.task.type == expect);
    REQUIRE(t.stages.size() == t.task.subtasks.size());
    // Start states as in the GRID data.
    const auto& r0 = t.stages[0].robot;
    const std::string& ty = t.task.type;
    const bool first_move = ty.rfind("move_", 0) == 0;
    const bool first_pick = ty.rfind("pick_", 0) == 0;
    const bool holds = ty.find("place_to") != std::string::npos &&
                       (ty.rfind("move_place", 0) == 0 || ty.rfind("place_to", 0) == 0 ||
                        ty.find("Open_place_to") != std::string::npos);
    CHECK(r0.holding() == holds);
    if (first_move) {
      CHECK(r0.slot(engine::Slot::kNear).blank());
      CHECK(r0.slot(engine::Slot::kRoom).type == "room");
      CHECK(r0.slot(engine::Slot::kRoom).label.empty());
    }
    if (first_pick) {
      CHECK(r0.slot(engine::Slot::kNear).type == "small_object");
      CHECK(r0.slot(engine::Slot::kNear).label == t.task.subtasks[0].label);
      CHECK_FALSE(r0.slot(engine::Slot::kRoom).label.empty());
    }
    if (ty.rfind("place_to", 0) == 0) {
      CHECK(r0.slot(engine::Slot::kNear).type == "large_object");
      CHECK(r0.slot(engine::Slot::kNear).label == t.task.subtasks[0].label);
    }
    // pick_place_to_finish / move_pick_place_to_finish: the target is in the object's room.
    if (ty == "pick_place_to_finish" || ty == "move_pick_place_to_finish") {
      const auto& w = t.stages[0].scene;
      engine::NodeId o = t.task.subtasks[ty[0] == 'p' ? 0 : 1].object;
      engine::NodeId tg = t.task.subtasks[ty[0] == 'p' ? 1 : 2].object;
      CHECK(w.roomOf(o) == w.roomOf(tg));
      CHECK(w.containerOf(o) != std::optional<engine::NodeId>(tg));
    }
  }
  REQUIRE(count.size() == 17);
  for (const auto& k : datagen::gridTaskTypes()) {
    const double expect = 3.0 * k.grid_count;
    const int got = count[std::string(k.name)];
    CHECK_MESSAGE(got >= 1, k.name);
    // Generous bounds: the draw is random (but fixed by the seed).
    CHECK_MESSAGE(got >= expect * 0.6 - 3, k.name << ": " << got << " vs " << expect);
    CHECK_MESSAGE(got <= expect * 1.4 + 4, k.name << ": " << got << " vs " << expect);
  }
}

TEST_CASE("--start-near: tasks GRID starts near nothing start near an unnamed large object") {
  auto scene = testing::generatedScene(40, 4);
  datagen::TaskOptions near_starts;
  near_starts.start_near = 1.0;
  datagen::TaskGenerator gen(scene, near_starts, 17);
  int move_first = 0;
  for (int i = 0; i < 300; ++i) {
    auto t = gen.next(i);
    const engine::World& w0 = t.stages.at(0);
    const auto& near = w0.robot.slot(engine::Slot::kNear);
    INFO(t.task.type);
    REQUIRE_FALSE(near.blank());  // with P = 1 no task starts near nothing
    if (t.task.subtasks.front().action != engine::Action::kMove) continue;
    // GRID starts these near nothing (see the start-state test above).
    ++move_first;
    CHECK(near.type == "large_object");
    engine::NodeId near_id = -1;
    for (const auto& n : w0.scene.nodes())
      if (n.uid == near.uid && !n.blank()) near_id = n.id;
    REQUIRE(near_id >= 0);
    for (const auto& s : t.task.subtasks) CHECK(s.object != near_id);
    auto room = w0.scene.roomOf(near_id);
    REQUIRE(room);
    CHECK(w0.robot.slot(engine::Slot::kRoom).label == w0.scene.getNode(*room).label);
    // The subtasks still replay under the grid profile.
    engine::World w = w0;
    for (const auto& s : t.task.subtasks)
      CHECK_NOTHROW(engine::apply(w, s, engine::profile("grid")));
  }
  CHECK(move_first > 100);
  datagen::TaskOptions bad;
  bad.start_near = 1.5;
  CHECK_THROWS_AS(datagen::TaskGenerator(scene, bad, 1), engine::Error);
}

TEST_CASE("--start-away: deliveries GRID starts near the object start near a large object") {
  auto scene = testing::generatedScene(40, 4);
  datagen::TaskOptions away;
  away.start_away = 1.0;
  away.task_types = {"pick_place_to_finish", "pick_move_place_to_finish",
                     "pick_move_place_to_move_finish", "pick_move_place_to_move_pick_finish"};
  datagen::TaskGenerator gen(scene, away, 23);
  for (int i = 0; i < 120; ++i) {
    auto t = gen.next(i);
    INFO(t.task.type, " ", t.task.instruction);
    const engine::World& w0 = t.stages.at(0);
    const auto& near = w0.robot.slot(engine::Slot::kNear);
    REQUIRE(near.type == "large_object");
    CHECK(w0.robot.slot(engine::Slot::kHeld).blank());
    REQUIRE(t.task.subtasks.size() >= 3);
    // A leading move to the object the task picks next.
    CHECK(t.task.subtasks[0].action == engine::Action::kMove);
    CHECK(t.task.subtasks[1].action == engine::Action::kPick);
    CHECK(t.task.subtasks[0].object == t.task.subtasks[1].object);
    engine::NodeId near_id = -1;
    for (const auto& n : w0.scene.nodes())
      if (n.uid == near.uid && !n.blank()) near_id = n.id;
    REQUIRE(near_id >= 0);
    for (const auto& s : t.task.subtasks) CHECK(s.object != near_id);
    CHECK(w0.scene.containerOf(t.task.subtasks[1].object) !=
          std::optional<engine::NodeId>(near_id));
    engine::World w = w0;
    for (const auto& s : t.task.subtasks)
      CHECK_NOTHROW(engine::apply(w, s, engine::profile("grid")));
  }
  // P = 0 draws nothing: the same tasks as without the option.
  datagen::TaskOptions none;
  datagen::TaskGenerator a(scene, none, 5);
  none.start_away = 0;
  datagen::TaskGenerator b(scene, none, 5);
  for (int i = 0; i < 50; ++i) CHECK(a.next(i).task.instruction == b.next(i).task.instruction);
  datagen::TaskOptions bad;
  bad.start_away = -0.1;
  CHECK_THROWS_AS(datagen::TaskGenerator(scene, bad, 1), engine::Error);
}

TEST_CASE("--look-alikes: large objects that only their room tells apart") {
  auto countLookAlikes = [](const engine::SceneGraph& g) {
    std::map<std::string, std::set<engine::NodeId>> rooms_of;  // "colour label" -> rooms
    int same_room = 0;
    std::set<std::string> seen;
    for (const auto& n : g.nodes()) {
      if (n.type != "large_object") continue;
      auto room = g.roomOf(n.id);
      REQUIRE(room);
      const std::string key = n.color + " " + n.label;
      if (!seen.insert(std::to_string(*room) + "|" + key).second) ++same_room;
      rooms_of[key].insert(*room);
    }
    CHECK(same_room == 0);  // never two look-alikes in one room
    int shared = 0;
    for (const auto& [k, r] : rooms_of) shared += r.size() > 1;
    return shared;
  };
  int plain = 0, alike = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    datagen::SceneOptions so;
    so.objects = 70;
    engine::Rng r1(seed);
    plain += countLookAlikes(datagen::generateScene(so, r1));
    so.look_alikes = 0.3;
    engine::Rng r2(seed);
    auto g = datagen::generateScene(so, r2);
    grid::validateSceneGraph(g, "look-alikes");
    alike += countLookAlikes(g);
  }
  INFO("plain ", plain, ", with look-alikes ", alike);
  CHECK(alike > plain + 12);
  datagen::SceneOptions bad;
  bad.look_alikes = 2;
  engine::Rng r(1);
  CHECK_THROWS_AS(datagen::generateScene(bad, r), engine::Error);
}

TEST_CASE("--workplace: scenes from the workplace vocabulary, valid tasks on them") {
  namespace vocab = datagen::vocab;
  auto labelsOfDomain = [](vocab::Domain d, bool rooms) {
    std::set<std::string> out;
    if (rooms) {
      for (const auto& r : vocab::rooms(d)) out.emplace(r.label);
      return out;
    }
    for (const auto& k : vocab::largeKinds(d)) out.emplace(k.label);
    for (const auto& k : vocab::smallKinds(d)) out.emplace(k.label);
    return out;
  };
  const auto work_rooms = labelsOfDomain(vocab::Domain::kWorkplace, true);
  const auto work_objects = labelsOfDomain(vocab::Domain::kWorkplace, false);
  const auto home_rooms = labelsOfDomain(vocab::Domain::kHome, true);
  CHECK(work_rooms.size() == home_rooms.size());  // --rooms' range holds for both
  // A workplace label never is a held-out home label (unseen-vocabulary sets
  // stay unseen when the training set has workplace scenes), and vice versa.
  for (auto d : vocab::domains()) {
    const auto other = d == vocab::Domain::kHome ? vocab::Domain::kWorkplace : vocab::Domain::kHome;
    std::set<std::string> main_other;
    for (const auto& k : vocab::largeKinds(other))
      if (!k.held_out) main_other.emplace(k.label);
    for (const auto& k : vocab::smallKinds(other))
      if (!k.held_out) main_other.emplace(k.label);
    for (const auto& k : vocab::largeKinds(d))
      if (k.held_out) CHECK_MESSAGE(!main_other.count(std::string(k.label)), k.label);
    for (const auto& k : vocab::smallKinds(d))
      if (k.held_out) CHECK_MESSAGE(!main_other.count(std::string(k.label)), k.label);
  }

  int work_scenes = 0, home_scenes = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    datagen::SceneOptions so;
    so.objects = 50;
    engine::Rng r0(seed);
    const auto plain = datagen::generateScene(so, r0);
    so.workplace = 0.5;
    engine::Rng r1(seed);
    const auto g = datagen::generateScene(so, r1);
    grid::validateSceneGraph(g, "workplace");
    std::set<std::string> rooms, objects;
    for (const auto& n : g.nodes()) {
      if (n.type == "room") rooms.insert(n.label);
      if (n.type == "large_object" || n.type == "small_object") objects.insert(n.label);
    }
    const bool work =
        std::includes(work_rooms.begin(), work_rooms.end(), rooms.begin(), rooms.end());
    const bool home =
        std::includes(home_rooms.begin(), home_rooms.end(), rooms.begin(), rooms.end());
    CHECK(work != home);  // one domain per scene
    if (work) {
      ++work_scenes;
      for (const auto& l : objects) CHECK_MESSAGE(work_objects.count(l), l);
    } else {
      ++home_scenes;
    }
  }
  INFO(work_scenes, " workplace and ", home_scenes, " home scenes of 12");
  CHECK(work_scenes >= 3);
  CHECK(home_scenes >= 3);

  // Every task on workplace scenes applies and reaches its goal.
  testing::TempDir d;
  auto o = smallOptions(d.path());
  o.scene.workplace = 1;
  o.tasks_per_scene = 30;
  auto rep = datagen::generateDataset(o);
  CHECK(rep.tasks == 60);
  for (const auto& l : labelsOf(d.path())) CHECK_MESSAGE(work_objects.count(l), l);
  auto chk = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(chk.tasks == rep.tasks);
  CHECK(chk.matched == chk.transitions);
  CHECK(chk.violations == 0);

  datagen::SceneOptions bad;
  bad.workplace = -0.5;
  engine::Rng r(1);
  CHECK(errorText([&] { datagen::generateScene(bad, r); }).find("--workplace") !=
        std::string::npos);
}

TEST_CASE("--no-colors: P = 1 gives scenes without a single colour") {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    datagen::SceneOptions so;
    so.objects = 50;
    engine::Rng r0(seed);
    const auto plain = datagen::generateScene(so, r0);
    int colored = 0;
    for (const auto& n : plain.nodes()) colored += !n.color.empty();
    CHECK(colored > 20);  // the same seed without the option: colours everywhere
    so.no_colors = 1;
    engine::Rng r1(seed);
    const auto g = datagen::generateScene(so, r1);
    grid::validateSceneGraph(g, "no-colors");
    int objects = 0;
    for (const auto& n : g.nodes()) {
      CHECK_MESSAGE(n.color.empty(), n.type << " " << n.label << " is " << n.color);
      objects += n.type == "large_object" || n.type == "small_object";
    }
    CHECK(objects == 50);
  }
  // A share of 0.5: both kinds of scene.
  int colorless = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    datagen::SceneOptions so;
    so.objects = 40;
    so.no_colors = 0.5;
    engine::Rng r(seed);
    const auto g = datagen::generateScene(so, r);
    colorless += std::none_of(g.nodes().begin(), g.nodes().end(),
                              [](const engine::Node& n) { return !n.color.empty(); });
  }
  INFO(colorless, " colourless scenes of 12");
  CHECK(colorless >= 3);
  CHECK(colorless <= 9);
  // Every task on colourless scenes applies and reaches its goal.
  testing::TempDir d;
  auto o = smallOptions(d.path());
  o.scene.no_colors = 1;
  o.tasks_per_scene = 30;
  auto rep = datagen::generateDataset(o);
  CHECK(rep.tasks == 60);
  for (int n : grid::listScenes(d.path())) {
    const auto g = grid::readSceneGraph(grid::blueprintPath(d.path(), n));
    for (const auto& nd : g.nodes()) CHECK(nd.color.empty());
  }
  auto chk = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(chk.tasks == rep.tasks);
  CHECK(chk.matched == chk.transitions);
  CHECK(chk.violations == 0);
}

TEST_CASE("--repeat-rooms: a room type may occur twice in a scene") {
  auto roomLabels = [](const engine::SceneGraph& g) {
    std::vector<std::string> out;
    for (const auto& n : g.nodes())
      if (n.type == "room") out.push_back(n.label);
    return out;
  };
  int with_repeats = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    datagen::SceneOptions so;
    so.objects = 90;
    so.rooms = 10;
    engine::Rng r0(seed);
    const auto plain = roomLabels(datagen::generateScene(so, r0));
    CHECK(plain.size() == 10);
    CHECK(std::set<std::string>(plain.begin(), plain.end()).size() == 10);  // all distinct
    so.repeat_rooms = 1;
    engine::Rng r1(seed);
    const auto g = datagen::generateScene(so, r1);
    grid::validateSceneGraph(g, "repeat-rooms");
    const auto rooms = roomLabels(g);
    CHECK(rooms.size() == 10);
    with_repeats += std::set<std::string>(rooms.begin(), rooms.end()).size() < rooms.size();
  }
  INFO(with_repeats, " of 4 scenes with a repeated room type");
  CHECK(with_repeats >= 3);
  // Tasks on such scenes (no colours either) apply and reach their goals.
  testing::TempDir d;
  auto o = smallOptions(d.path());
  o.scene.objects = 90;
  o.scene.rooms = 10;
  o.scene.repeat_rooms = 1;
  o.scene.no_colors = 1;
  o.tasks_per_scene = 30;
  auto rep = datagen::generateDataset(o);
  CHECK(rep.tasks == 60);
  auto chk = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(chk.tasks == rep.tasks);
  CHECK(chk.matched == chk.transitions);
  CHECK(chk.violations == 0);
}

TEST_CASE("--go-to-small: a share of the go-to tasks moves to a small object, the hand empty") {
  auto scene = testing::generatedScene(40, 4);
  datagen::TaskOptions to;
  to.go_to = 1;
  to.go_to_small = 0.5;
  datagen::TaskGenerator gen(scene, to, 31);
  int small = 0;
  for (int i = 0; i < 100; ++i) {
    auto t = gen.next(i);
    INFO(t.task.instruction);
    REQUIRE(t.task.type == "move_finish");
    const auto& mv = t.task.subtasks[0];
    const engine::Node& dest = t.stages[0].scene.getNode(mv.object);
    if (dest.type != "small_object") continue;
    ++small;
    CHECK_FALSE(t.stages[0].robot.holding());
    // The move replays to the last stage, and the object is named, not its room.
    engine::World w = t.stages[0];
    engine::apply(w, mv, engine::profile("grid"));
    CHECK(w.robot.sameAs(t.stages[1].robot));
    REQUIRE(t.references.size() == 1);
    CHECK_FALSE(t.references[0].is_room);
    CHECK(t.references[0].node == mv.object);
  }
  CHECK(small > 30);
  CHECK(small < 70);
}

TEST_CASE("--leave-open: move to a closed container, open it, finish; said with the container") {
  auto scene = testing::generatedScene(60, 4);
  datagen::TaskOptions to;
  to.leave_open = 1;
  datagen::TaskGenerator gen(scene, to, 5);
  for (int i = 0; i < 60; ++i) {
    auto t = gen.next(i);
    INFO(t.task.instruction);
    REQUIRE(t.task.subtasks.size() == 3);
    const auto& open = t.task.subtasks[1];
    CHECK(t.task.type == "move_" + std::string(engine::actionName(open.action)) + "_finish");
    CHECK(t.task.subtasks[0].object == open.object);
    CHECK(t.stages[0].scene.getNode(open.object).state.find("_close") != std::string::npos);
    CHECK(t.stages.back().scene.getNode(open.object).state.find("_open") != std::string::npos);
    CHECK_FALSE(t.stages[0].robot.holding());
    REQUIRE(t.references.size() == 1);
    CHECK(t.references[0].node == open.object);
  }
}

TEST_CASE("--same-label-target: deliveries to a look-alike of what the object lies on") {
  datagen::SceneOptions so;
  so.objects = 70;
  so.look_alikes = 0.4;
  engine::Rng rng(3);
  const auto scene = datagen::generateScene(so, rng);
  auto sameLabelShare = [&](double p) {
    datagen::TaskOptions to;
    to.same_label_target = p;
    to.task_types = {"pick_move_place_to_finish"};
    datagen::TaskGenerator gen(scene, to, 9);
    int same = 0;
    for (int i = 0; i < 80; ++i) {
      auto t = gen.next(i);
      const auto& w = t.stages[0];
      const auto from = w.scene.containerOf(t.task.subtasks[0].object);
      REQUIRE(from);
      const auto& place = t.task.subtasks.at(2);
      REQUIRE(place.action == engine::Action::kPlaceTo);
      CHECK(place.object != *from);
      same += w.scene.getNode(place.object).label == w.scene.getNode(*from).label;
    }
    return same;
  };
  const int plain = sameLabelShare(0), alike = sameLabelShare(1);
  INFO("plain ", plain, ", same-label ", alike);
  CHECK(alike > plain + 20);
}

TEST_CASE("--go-to: move_finish tasks, one move to a large object, then finish") {
  auto scene = testing::generatedScene(40, 4);
  datagen::TaskOptions to;
  to.go_to = 1;
  datagen::TaskGenerator gen(scene, to, 31);
  int held = 0, near_start = 0, room_refs = 0;
  for (int i = 0; i < 150; ++i) {
    auto t = gen.next(i);
    INFO(t.task.instruction);
    CHECK(t.task.type == "move_finish");
    CHECK_FALSE(t.task.instruction.empty());
    REQUIRE(t.task.subtasks.size() == 2);
    REQUIRE(t.stages.size() == 2);
    const auto& mv = t.task.subtasks[0];
    CHECK(mv.action == engine::Action::kMove);
    CHECK(t.task.subtasks[1].str() == "finish floor 0");
    const engine::Node& dest = t.stages[0].scene.getNode(mv.object);
    CHECK(dest.type == "large_object");
    CHECK(mv.label == dest.label);
    // The last stage (the input of finish): the robot near the destination, in its room.
    const auto& r1 = t.stages.back().robot;
    CHECK(r1.slot(engine::Slot::kNear).uid == dest.uid);
    CHECK(r1.slot(engine::Slot::kNear).label == dest.label);
    auto room = t.stages.back().scene.roomOf(mv.object);
    REQUIRE(room);
    CHECK(r1.slot(engine::Slot::kRoom).label == scene.getNode(*room).label);
    // It does not start there.
    const auto& r0 = t.stages[0].robot;
    CHECK(r0.slot(engine::Slot::kNear).uid != dest.uid);
    held += r0.holding();
    near_start += !r0.slot(engine::Slot::kNear).blank();
    // The move replays under the grid profile to the last stage.
    engine::World w = t.stages[0];
    engine::apply(w, mv, engine::profile("grid"));
    CHECK(w.robot.sameAs(t.stages[1].robot));
    CHECK(w.scene.sameAs(t.stages[1].scene));
    // The one reference names the destination, or its room ("go to the kitchen").
    REQUIRE(t.references.size() == 1);
    const auto& ref = t.references[0];
    if (ref.is_room) {
      CHECK(ref.node == *t.stages[0].scene.roomOf(mv.object));
      ++room_refs;
    } else {
      CHECK(ref.node == mv.object);
    }
  }
  // Some start holding something, some near another large object.
  CHECK(held > 10);
  CHECK(held < 80);
  CHECK(near_start > 30);
  CHECK(near_start < 120);
  // About 30 % name the room only.
  CHECK(room_refs > 20);
  CHECK(room_refs < 75);

  // A share of 0.25 mixes them with GRID's types; 0 gives none.
  for (double share : {0.25, 0.0}) {
    datagen::TaskOptions mix;
    mix.go_to = share;
    datagen::TaskGenerator g(scene, mix, 32);
    int go_to = 0;
    std::set<std::string> types;
    for (int i = 0; i < 400; ++i) {
      const auto t = g.next(i);
      go_to += t.task.type == "move_finish";
      types.insert(t.task.type);
    }
    INFO("share ", share, ": ", go_to, " go-to tasks of 400");
    if (share > 0) {
      CHECK(go_to > 60);
      CHECK(go_to < 140);
      CHECK(types.size() >= 12);
    } else {
      CHECK(go_to == 0);
    }
  }

  // A dataset with go-to tasks replays through check-effects.
  testing::TempDir d;
  auto o = smallOptions(d.path());
  o.tasks.go_to = 0.5;
  o.tasks_per_scene = 30;
  auto rep = datagen::generateDataset(o);
  CHECK(rep.per_type["move_finish"] > 10);
  auto chk = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(chk.tasks == rep.tasks);
  CHECK(chk.matched == chk.transitions);
  CHECK(chk.violations == 0);
}

TEST_CASE("--no-colors, --repeat-rooms, --go-to and --typos must lie in [0, 1]") {
  auto check = [](const char* flag, const std::function<void()>& f) {
    engine::Code code = engine::Code::kInternal;
    const std::string msg = errorText(f, &code);
    INFO(flag, ": '", msg, "'");
    CHECK_FALSE(msg.empty());  // it threw an engine::Error
    CHECK(code == engine::Code::kInvalidArgument);
    CHECK(msg.find(flag) != std::string::npos);
  };
  const auto scene = testing::generatedScene(30, 2);
  for (double bad : {1.5, -0.1, std::numeric_limits<double>::quiet_NaN()}) {
    CAPTURE(bad);
    datagen::SceneOptions nc;
    nc.no_colors = bad;
    check("--no-colors", [&] { datagen::validateSceneOptions(nc); });
    check("--no-colors", [&] {
      engine::Rng r(1);
      datagen::generateScene(nc, r);
    });
    datagen::SceneOptions rr;
    rr.repeat_rooms = bad;
    check("--repeat-rooms", [&] { datagen::validateSceneOptions(rr); });
    datagen::TaskOptions gt;
    gt.go_to = bad;
    check("--go-to", [&] { datagen::validateTaskOptions(gt); });
    check("--go-to", [&] { datagen::TaskGenerator(scene, gt, 1); });
    datagen::TaskOptions ty;
    ty.realiser.typo = bad;
    check("--typos", [&] { datagen::validateTaskOptions(ty); });
    // Through the dataset options as well.
    testing::TempDir d;
    auto o = smallOptions(d.path());
    o.scene.repeat_rooms = bad;
    check("--repeat-rooms", [&] { datagen::validateOptions(o); });
    o.scene.repeat_rooms = 0;
    o.tasks.realiser.typo = bad;
    check("--typos", [&] { datagen::validateOptions(o); });
  }
  // The bounds themselves are fine.
  for (double ok : {0.0, 1.0}) {
    datagen::SceneOptions so;
    so.no_colors = ok;
    so.repeat_rooms = ok;
    CHECK_NOTHROW(datagen::validateSceneOptions(so));
    datagen::TaskOptions to;
    to.go_to = ok;
    to.realiser.typo = ok;
    CHECK_NOTHROW(datagen::validateTaskOptions(to));
  }
}

TEST_CASE("task types can be restricted") {
  auto scene = testing::generatedScene(30, 4);
  datagen::TaskOptions to;
  to.task_types = {"move_RevOpen_pick_RevClose_finish", "move_pick_finish"};
  datagen::TaskGenerator gen(scene, to, 1);
  std::set<std::string> seen;
  for (int i = 0; i < 60; ++i) seen.insert(gen.next(i).task.type);
  CHECK(seen == std::set<std::string>(to.task_types.begin(), to.task_types.end()));
}

TEST_CASE("scenes from 30 to 500 objects: a tree floor -> rooms -> large -> small") {
  for (int n : {30, 40, 50, 60, 70, 200, 500}) {
    datagen::SceneOptions so;
    so.objects = n;
    engine::Rng rng(static_cast<std::uint64_t>(n));
    auto g = datagen::generateScene(so, rng);
    grid::validateSceneGraph(g, "generated");
    int objects = 0, rooms = 0;
    std::set<std::string> roomLabels;
    for (const auto& nd : g.nodes()) {
      if (nd.id == 0) {
        CHECK(nd.type == "floor");
        continue;
      }
      auto c = g.containerOf(nd.id);
      REQUIRE(c);
      const auto& parent = g.getNode(*c);
      if (nd.type == "room") {
        ++rooms;
        roomLabels.insert(nd.label);
        CHECK(parent.type == "floor");
      } else if (nd.type == "large_object") {
        ++objects;
        CHECK(parent.type == "room");
      } else {
        ++objects;
        CHECK(nd.type == "small_object");
        CHECK(parent.type == "large_object");
      }
    }
    CHECK(objects == n);
    CHECK(rooms == datagen::roomCount(so));
    CHECK(roomLabels.size() == static_cast<std::size_t>(rooms));
    CHECK(g.edges().size() == g.nodes().size() - 1);
    // A few tasks work at every size.
    datagen::TaskGenerator gen(g, {}, 5);
    for (int i = 0; i < 5; ++i) CHECK_FALSE(gen.next(i).task.instruction.empty());
  }
}

TEST_CASE("unseen scenes share no scene or room layout with the training set") {
  testing::TempDir train, unseen, unseen_vocab;
  auto o = smallOptions(train.path(), 21);
  o.tasks_per_scene = 3;
  o.scenes = 4;
  datagen::generateDataset(o);
  // The same seed would reproduce the training scenes: every one must be redrawn.
  auto u = o;
  u.out = unseen.path();
  u.unseen_from = {train.path()};
  auto rep = datagen::generateDataset(u);
  CHECK(rep.layout_rejections >= 4);
  std::set<std::string> train_rooms, train_scenes;
  for (int n : grid::listScenes(train.path())) {
    auto g = grid::readSceneGraph(grid::blueprintPath(train.path(), n));
    for (auto& r : datagen::roomLayouts(g)) train_rooms.insert(r);
    train_scenes.insert(datagen::sceneLayout(g));
  }
  for (int n : grid::listScenes(unseen.path())) {
    auto g = grid::readSceneGraph(grid::blueprintPath(unseen.path(), n));
    CHECK(train_scenes.count(datagen::sceneLayout(g)) == 0);
    for (auto& r : datagen::roomLayouts(g)) CHECK_MESSAGE(train_rooms.count(r) == 0, r);
  }
  // With an unseen vocabulary no object label of the training set occurs.
  auto v = u;
  v.out = unseen_vocab.path();
  v.scene.unseen_vocabulary = true;
  datagen::generateDataset(v);
  auto tl = labelsOf(train.path());
  auto vl = labelsOf(unseen_vocab.path());
  CHECK_FALSE(vl.empty());
  for (const auto& l : vl) CHECK_MESSAGE(tl.count(l) == 0, l);
  auto chk = engine::checkEffects(unseen_vocab.path(), engine::profile("grid"));
  CHECK(chk.matched == chk.transitions);
  CHECK(chk.violations == 0);
}

TEST_CASE("unseen scenes can be drawn against the real GRID scene") {
  SGDB_REQUIRE_GRID_MINI(mini);
  testing::TempDir d;
  auto o = smallOptions(d.path());
  o.scene.objects = 70;
  o.scenes = 1;
  o.tasks_per_scene = 5;
  o.unseen_from = {mini};
  datagen::generateDataset(o);
  auto g = grid::readSceneGraph(grid::blueprintPath(mini, 2));
  auto mine = grid::readSceneGraph(grid::blueprintPath(d.path(), 0));
  auto rl = datagen::roomLayouts(g);
  for (const auto& r : datagen::roomLayouts(mine))
    CHECK(std::find(rl.begin(), rl.end(), r) == rl.end());
}

TEST_CASE("tasks can be drawn on the real GRID blueprint") {
  SGDB_REQUIRE_GRID_MINI(mini);
  auto bp = grid::readSceneGraph(grid::blueprintPath(mini, 2));
  datagen::TaskGenerator gen(bp, {}, 8);
  std::set<std::string> types;
  for (int i = 0; i < 300; ++i) {
    auto t = gen.next(i);
    types.insert(t.task.type);
    // Replaying the subtasks from stage 0 reproduces every stage.
    engine::World w = t.stages[0];
    for (std::size_t s = 0; s + 1 < t.task.subtasks.size(); ++s) {
      engine::apply(w, t.task.subtasks[s], engine::profile("grid"));
      CHECK(w.scene.sameAs(t.stages[s + 1].scene));
      CHECK(w.robot.sameAs(t.stages[s + 1].robot));
    }
  }
  CHECK(types.size() >= 15);
}

TEST_CASE("bad arguments give clear errors") {
  testing::TempDir d;
  engine::Code code{};
  auto o = smallOptions(d.path());

  auto tooSmall = o;
  tooSmall.scene.objects = 10;
  tooSmall.scene.rooms = 5;
  auto msg = errorText([&] { datagen::generateDataset(tooSmall); }, &code);
  CHECK(code == engine::Code::kInvalidArgument);
  CHECK(msg.find("too small for 5 rooms") != std::string::npos);
  CHECK(msg.find("at least 20") != std::string::npos);

  auto tiny = o;
  tiny.scene.objects = 5;
  tiny.scene.rooms = 0;
  CHECK(errorText([&] { datagen::generateDataset(tiny); }).find("--objects 5") !=
        std::string::npos);

  auto badType = o;
  badType.tasks.task_types = {"move_pick_finish", "fly_to_moon"};
  msg = errorText([&] { datagen::generateDataset(badType); }, &code);
  CHECK(code == engine::Code::kInvalidArgument);
  CHECK(msg.find("unknown task type 'fly_to_moon'") != std::string::npos);
  CHECK(msg.find("move_pick_place_to_finish") != std::string::npos);

  auto noOut = o;
  noOut.out.clear();
  msg = errorText([&] { datagen::generateDataset(noOut); }, &code);
  CHECK(code == engine::Code::kInvalidArgument);
  CHECK(msg.find("--out is required") != std::string::npos);

  auto lh = o;
  lh.tasks.long_horizon = true;
  lh.scene.rooms = 2;
  msg = errorText([&] { datagen::generateDataset(lh); }, &code);
  CHECK(code == engine::Code::kInvalidArgument);
  CHECK(msg.find("at least 3 rooms") != std::string::npos);

  auto unseen = o;
  unseen.unseen_from = {d.path() / "missing"};
  msg = errorText([&] { datagen::generateDataset(unseen); }, &code);
  CHECK(code == engine::Code::kInvalidArgument);
  CHECK(msg.find("no such directory") != std::string::npos);

  auto zero = o;
  zero.tasks_per_scene = 0;
  CHECK(errorText([&] { datagen::generateDataset(zero); }).find("--tasks-per-scene 0") !=
        std::string::npos);

  // An existing dataset is not overwritten without force.
  auto ok = o;
  ok.tasks_per_scene = 2;
  datagen::generateDataset(ok);
  msg = errorText([&] { datagen::generateDataset(ok); }, &code);
  CHECK(code == engine::Code::kInvalidArgument);
  CHECK(msg.find("--force") != std::string::npos);
  ok.force = true;
  ok.scenes = 1;
  datagen::generateDataset(ok);
  CHECK(grid::listScenes(d.path()) == std::vector<int>{0});
}

TEST_CASE("dataset statistics count what the files hold") {
  testing::TempDir d;
  auto o = smallOptions(d.path());
  auto rep = datagen::generateDataset(o);
  auto st = datagen::datasetStats(d.path());
  CHECK(st.scenes == 2);
  CHECK(st.tasks == rep.tasks);
  CHECK(st.subtasks == rep.subtasks);
  CHECK(st.per_action == rep.per_action);
  CHECK(st.per_type == rep.per_type);
  CHECK(st.per_action.at("finish") == rep.tasks);
  CHECK(st.min_objects == 30);
  CHECK(st.max_objects == 30);
  CHECK(st.distinct_instructions > rep.tasks / 2);
  CHECK(st.word_types > 50);
  CHECK(st.mean_words > 5);
}

TEST_CASE("dataset statistics of the shared GRID scene") {
  SGDB_REQUIRE_GRID_MINI(mini);
  auto st = datagen::datasetStats(mini);
  CHECK(st.tasks == 530);
  CHECK(st.subtasks == 2507);
  CHECK(st.per_type.size() == 17);
  CHECK(st.distinct_instructions == 520);
  MESSAGE("grid-mini: " << st.word_types << " word types, " << st.mean_words << " words/instr");
}
