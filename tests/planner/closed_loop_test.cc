// The closed loop's undo rule (LoopOptions::avoid_undo): what counts as an
// undo, and that ground-truth tasks do not undo their previous step — none of
// the generator's (long-horizon ones included), and of the authors' scene only
// the few that ask to put an object where it already lies — so the rule
// refuses subtasks that make no progress.  Likewise the room rule
// (LoopOptions::place_in_room): no ground-truth task places an object in
// another room than the robot's.
#include <doctest/doctest.h>

#include <set>

#include <fmt/format.h>

#include "datagen/generator.h"
#include "engine/effects.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "planner/closed_loop.h"
#include "planner/instruction.h"
#include "planner/text_encoder.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

namespace sgdb::planner {
namespace {

using engine::Subtask;
using engine::World;

// Replays `subtasks` from `w` as the loop tracks them (StepDecoder's undo
// memory); returns "" or a description of the first subtask that undoes its
// previous non-move one.
std::string firstUndo(World w, const std::vector<Subtask>& subtasks) {
  const auto& grid = engine::profile("grid");
  StepDecoder dec(grid);
  dec.start(w);
  for (std::size_t i = 0; i < subtasks.size(); ++i) {
    const Subtask& s = subtasks[i];
    if (undoes(w, s, grid, dec.undoTarget())) return fmt::format("subtask {} '{}'", i, s.str());
    engine::apply(w, s, grid, {.check_preconditions = false});
    dec.executed(s, w);
  }
  return "";
}

// Replays `subtasks` from `w`; returns "" or the first subtask (finish aside)
// after which the world is exactly as before it, which the no-op rule refuses.
std::string firstNoop(World w, const std::vector<Subtask>& subtasks) {
  const auto& grid = engine::profile("grid");
  for (std::size_t i = 0; i < subtasks.size(); ++i) {
    const Subtask& s = subtasks[i];
    if (s.action == engine::Action::kFinish) break;
    const std::string before = stateKey(w);
    engine::apply(w, s, grid, {.check_preconditions = false});
    if (stateKey(w) == before) return fmt::format("subtask {} '{}'", i, s.str());
  }
  return "";
}

// Replays `subtasks` from `w`; returns "" or the first move that brings back a
// state seen since the last non-move subtask (what avoid_revisit refuses).
std::string firstMoveBack(World w, const std::vector<Subtask>& subtasks) {
  const auto& grid = engine::profile("grid");
  std::set<std::string> leg{stateKey(w)};
  for (std::size_t i = 0; i < subtasks.size(); ++i) {
    const Subtask& s = subtasks[i];
    if (s.action == engine::Action::kFinish) break;
    engine::apply(w, s, grid, {.check_preconditions = false});
    if (s.action != engine::Action::kMove) {
      leg = {stateKey(w)};
      continue;
    }
    if (!leg.insert(stateKey(w)).second) return fmt::format("subtask {} '{}'", i, s.str());
  }
  return "";
}

// Replays `subtasks` from `w`; returns "" or the first place_to onto an object
// in another room than the robot's.
std::string firstFarPlace(World w, const std::vector<Subtask>& subtasks) {
  const auto& grid = engine::profile("grid");
  for (std::size_t i = 0; i < subtasks.size(); ++i) {
    if (placesInOtherRoom(w, subtasks[i]))
      return fmt::format("subtask {} '{}'", i, subtasks[i].str());
    engine::apply(w, subtasks[i], grid, {.check_preconditions = false});
  }
  return "";
}

TEST_CASE("placesInOtherRoom: place_to only where the robot is") {
  datagen::TaskGenerator gen(testing::generatedScene(40, 5), {}, 5);
  int checked = 0;
  for (int i = 0; i < 200 && checked == 0; ++i) {
    auto t = gen.next(i);
    World w = t.stages.at(0);
    const auto& grid = engine::profile("grid");
    for (const auto& s : t.task.subtasks) {
      if (s.action == engine::Action::kPlaceTo && !w.robot.slot(engine::Slot::kRoom).blank()) {
        CHECK_FALSE(placesInOtherRoom(w, s));  // the ground truth places in the robot's room
        const auto here = w.scene.roomOf(s.object);
        REQUIRE(here);
        int other = 0;
        for (const auto& n : w.scene.nodes()) {
          if (!n.hasOperation("place_to") || n.blank()) continue;
          const Subtask p = engine::makeSubtask(w, engine::Action::kPlaceTo, n.id);
          const bool far = w.scene.roomOf(n.id) != here;
          CHECK(placesInOtherRoom(w, p) == far);
          // The loop's substitute: a move to the same object, only for a far one.
          auto go = moveBeforePlace(w, p, grid);
          CHECK(go.has_value() == far);
          if (go) {
            CHECK(go->action == engine::Action::kMove);
            CHECK(go->object == n.id);
          }
          other += far;
        }
        CHECK(other > 0);
        // Other actions are never refused by this rule.
        CHECK_FALSE(placesInOtherRoom(w, engine::makeSubtask(w, engine::Action::kMove, s.object)));
        ++checked;
        break;
      }
      engine::apply(w, s, grid, {.check_preconditions = false});
    }
  }
  CHECK(checked == 1);
}

TEST_CASE("undoes: putting back what was just picked up, closing what was just opened") {
  datagen::TaskGenerator gen(testing::generatedScene(40, 5), {}, 5);
  // Find a small object on a large one and a closed revolute container.
  int checked_pick = 0, checked_open = 0;
  for (int i = 0; i < 200 && (checked_pick == 0 || checked_open == 0); ++i) {
    auto t = gen.next(i);
    World w = t.stages.at(0);
    const auto& grid = engine::profile("grid");
    for (std::size_t k = 0; k < t.task.subtasks.size(); ++k) {
      const Subtask& s = t.task.subtasks[k];
      const std::string before = placementKey(w);
      if (s.action == engine::Action::kPick && checked_pick == 0) {
        auto from = w.scene.containerOf(s.object);
        REQUIRE(from);
        World held = w;
        engine::apply(held, s, grid, {.check_preconditions = false});
        const Subtask back = engine::makeSubtask(held, engine::Action::kPlaceTo, *from);
        CHECK(undoes(held, back, grid, before));
        // Placing it anywhere else is progress; so is moving.
        CHECK_FALSE(
            undoes(held, engine::makeSubtask(held, engine::Action::kMove, *from), grid, before));
        CHECK_FALSE(undoes(held, back, grid, ""));  // no previous step: nothing to undo
        for (const auto& n : held.scene.nodes())
          if (n.id != *from && n.hasOperation("place_to") && !n.blank()) {
            const Subtask other = engine::makeSubtask(held, engine::Action::kPlaceTo, n.id);
            if (!grid.violations(held, other).empty()) continue;
            CHECK_FALSE(undoes(held, other, grid, before));
            break;
          }
        ++checked_pick;
      }
      if (s.action == engine::Action::kRevOpen && checked_open == 0) {
        World opened = w;
        engine::apply(opened, s, grid, {.check_preconditions = false});
        const Subtask shut = engine::makeSubtask(opened, engine::Action::kRevClose, s.object);
        CHECK(undoes(opened, shut, grid, before));
        // Reopening what was just closed is allowed (long ground-truth tasks do it).
        World shut_again = opened;
        const std::string open_key = placementKey(opened);
        engine::apply(shut_again, shut, grid, {.check_preconditions = false});
        CHECK_FALSE(undoes(shut_again, s, grid, open_key));
        ++checked_open;
      }
      engine::apply(w, s, grid, {.check_preconditions = false});
    }
  }
  CHECK(checked_pick == 1);
  CHECK(checked_open == 1);
}

TEST_CASE("StepDecoder: the loop's decoding of one step; its undo memory from the history") {
  using engine::Action;
  const auto& grid = engine::profile("grid");
  auto store = storage::Store::open(":memory:");
  auto sc = store->createScene("tiny", testing::tinyBlueprint());
  auto ep = store->createEpisode({.scene = sc, .instruction = "Bring the mug to the bedroom."},
                                 testing::tinyWorld());
  World w = store->current(ep);
  StepDecoder fresh(grid);  // follows the steps as they are executed
  fresh.start(w);
  CHECK(fresh.undoTarget().empty());
  for (Action a : {Action::kMove, Action::kPick}) {
    const Subtask s = engine::makeSubtask(w, a, 6);  // the mug, on the kitchen table 2
    store->applySubtask(ep, s);
    w = store->current(ep);
    fresh.executed(s, w);
  }
  // The memory is the placement before the pick; the move before it changed none.
  CHECK(fresh.undoTarget() == placementKey(store->snapshot(ep, 1)));

  // A network that would put the mug back where it was picked up.
  Prediction p;
  p.action_scores.fill(-10.f);
  p.action_scores[static_cast<int>(Action::kPlaceTo)] = -0.1f;
  p.action_scores[static_cast<int>(Action::kFinish)] = -5.f;
  p.object_scores = {{2, -0.1f}, {8, -1.f}, {3, -2.f}};
  p.subtask = engine::makeSubtask(w, Action::kPlaceTo, 2);

  // Resumed from the store, a decoder has the same memory as one that followed.
  StepDecoder resumed(grid);
  resumed.resume(*store, ep);
  CHECK(resumed.undoTarget() == fresh.undoTarget());
  auto c = resumed.choose(p, w);
  REQUIRE(c.subtask);
  // The undo is refused; the next best pair, the table in the bedroom, is in
  // another room: the room rule moves there first.
  CHECK(c.undo_avoided);
  CHECK(c.moved_first);
  CHECK(c.subtask->str() == "move table 8");
  CHECK(c.masked());
  CHECK(c.network_choice.str() == "place_to table 2");

  // Without the rules the network's choice stands; finish only when allowed.
  LoopOptions raw;
  raw.avoid_undo = false;
  raw.place_in_room = false;
  StepDecoder plain(grid, raw);
  plain.resume(*store, ep);
  CHECK(plain.undoTarget().empty());
  auto c2 = plain.choose(p, w);
  REQUIRE(c2.subtask);
  CHECK(c2.subtask->str() == "place_to table 2");
  CHECK_FALSE(c2.masked());
  CHECK_FALSE(c2.undo_avoided);
  Prediction pf = p;
  pf.action_scores[static_cast<int>(Action::kFinish)] = 0.f;
  pf.subtask = engine::makeSubtask(w, Action::kFinish, engine::kFloorId);
  CHECK(plain.choose(pf, w).subtask->action == Action::kFinish);
  CHECK(plain.choose(pf, w, /*allow_finish=*/false).subtask->str() == "place_to table 2");
  // Nothing executable among the considered pairs: no subtask.
  Prediction none;
  none.action_scores.fill(-10.f);
  none.action_scores[static_cast<int>(Action::kFinish)] = -1e9f;
  none.object_scores = {{99, 0.f}};
  CHECK_FALSE(plain.choose(none, w, false).subtask.has_value());

  // A move after the pick keeps the memory; an observation after it clears it.
  store->applySubtask(ep, engine::makeSubtask(w, Action::kMove, 8));
  resumed.resume(*store, ep);
  CHECK(resumed.undoTarget() == fresh.undoTarget());
  store->observe(ep, store->current(ep));
  resumed.resume(*store, ep);
  CHECK(resumed.undoTarget().empty());
  // A new episode has nothing to undo.
  auto ep2 = store->createEpisode({.scene = sc}, testing::tinyWorld());
  resumed.resume(*store, ep2);
  CHECK(resumed.undoTarget().empty());
}

TEST_CASE("StepDecoder: the no-op rule and the move-back rule") {
  using engine::Action;
  const auto& grid = engine::profile("grid");
  auto store = storage::Store::open(":memory:");
  auto sc = store->createScene("tiny", testing::tinyBlueprint());
  auto ep = store->createEpisode({.scene = sc}, testing::tinyWorld());
  World w = store->current(ep);
  const Subtask to_mug = engine::makeSubtask(w, Action::kMove, 6);
  store->applySubtask(ep, to_mug);
  w = store->current(ep);
  // A network stuck on "move mug 6" although the robot stands there.
  Prediction p;
  p.action_scores.fill(-10.f);
  p.action_scores[static_cast<int>(Action::kMove)] = -0.1f;
  p.action_scores[static_cast<int>(Action::kPick)] = -1.f;
  p.object_scores = {{6, -0.1f}, {5, -3.f}};
  p.subtask = to_mug;
  StepDecoder dec(grid);
  dec.resume(*store, ep);
  auto c = dec.choose(p, w);
  REQUIRE(c.subtask);
  CHECK(c.noop_avoided);
  CHECK(c.masked());
  CHECK(c.subtask->str() == "pick mug 6");  // the next best pair
  LoopOptions loose;
  loose.avoid_noop = false;
  loose.avoid_revisit = false;  // a move that changes nothing is a move back too
  StepDecoder plain(grid, loose);
  plain.resume(*store, ep);
  auto c2 = plain.choose(p, w);
  CHECK(c2.subtask->str() == "move mug 6");
  CHECK_FALSE(c2.noop_avoided);
  // Going back to where the robot stood before, with nothing done since, is a
  // move back: refused (avoid_revisit), the next best pair taken; allowed
  // without the rule, and after a non-move subtask.
  Prediction back = p;
  back.object_scores = {{2, -0.1f}, {6, -3.f}};
  back.subtask = engine::makeSubtask(w, Action::kMove, 2);
  auto c3 = dec.choose(back, w);
  CHECK(c3.subtask->str() == "pick mug 6");  // after "move mug 6", which changes nothing
  CHECK(c3.revisit_avoided);
  LoopOptions no_back;
  no_back.avoid_revisit = false;
  StepDecoder walker(grid, no_back);
  walker.resume(*store, ep);
  CHECK(walker.choose(back, w).subtask->str() == "move table 2");
  const Subtask pick = engine::makeSubtask(w, Action::kPick, 6);
  store->applySubtask(ep, pick);
  World held = store->current(ep);
  dec.executed(pick, held);
  Prediction back2 = back;
  back2.subtask = engine::makeSubtask(held, Action::kMove, 2);
  CHECK(dec.choose(back2, held).subtask->str() == "move table 2");  // a new leg
  StepDecoder resumed(grid);
  resumed.resume(*store, ep);  // from the history: the same
  CHECK(resumed.choose(back2, held).subtask->str() == "move table 2");
}

TEST_CASE(
    "no ground-truth task undoes its previous step, places in another room, has a step "
    "that changes nothing or moves back: generated, long-horizon included") {
  for (bool long_horizon : {false, true}) {
    const auto bp = testing::generatedScene(long_horizon ? 50 : 40, long_horizon ? 21 : 20);
    datagen::TaskOptions to;
    to.long_horizon = long_horizon;
    datagen::TaskGenerator gen(bp, to, 7);
    const int n = long_horizon ? 120 : 600;
    int undos = 0, far = 0, noops = 0, backs = 0;
    for (int i = 0; i < n; ++i) {
      auto t = gen.next(i);
      auto nop = firstNoop(t.stages.at(0), t.task.subtasks);
      if (!nop.empty()) {
        ++noops;
        MESSAGE(fmt::format("{} task {} ({}) has a step that changes nothing: {}",
                            long_horizon ? "long" : "regular", i, t.task.type, nop));
      }
      auto back = firstMoveBack(t.stages.at(0), t.task.subtasks);
      if (!back.empty()) {
        ++backs;
        MESSAGE(fmt::format("{} task {} ({}) moves back: {}", long_horizon ? "long" : "regular", i,
                            t.task.type, back));
      }
      auto u = firstUndo(t.stages.at(0), t.task.subtasks);
      if (!u.empty()) {
        ++undos;
        MESSAGE(fmt::format("{} task {} ({}): {}", long_horizon ? "long" : "regular", i,
                            t.task.type, u));
      }
      auto f = firstFarPlace(t.stages.at(0), t.task.subtasks);
      if (!f.empty()) {
        ++far;
        MESSAGE(fmt::format("{} task {} ({}) places in another room: {}",
                            long_horizon ? "long" : "regular", i, t.task.type, f));
      }
    }
    CHECK(undos == 0);
    CHECK(far == 0);
    CHECK(noops == 0);
    CHECK(backs == 0);
  }
}

// The authors' data has a few degenerate tasks that ask to carry an object to
// the container it already lies on (5 of grid-mini's 530): their last
// place_to puts it back, which the undo rule refuses.  Nothing else undoes.
TEST_CASE(
    "GRID scene: only put-it-back-where-it-lies tasks undo their previous step; none "
    "places in another room or has a step that changes nothing") {
  SGDB_REQUIRE_GRID_MINI(dir);
  int tasks = 0, undos = 0, noops = 0, backs = 0;
  for (int sc : engine::grid::listScenes(dir)) {
    auto bp = engine::grid::readSceneGraph(engine::grid::blueprintPath(dir, sc));
    engine::assignBlueprintUids(bp);
    for (const auto& t : engine::grid::readTasks(engine::grid::tasksPath(dir, sc))) {
      World w0;
      w0.scene = engine::grid::readSceneGraph(engine::grid::stagePath(dir, sc, t.id, 0, false));
      w0.robot = engine::grid::readRobotGraph(engine::grid::stagePath(dir, sc, t.id, 0, true));
      engine::assignStageUids(w0, bp);
      CHECK(placementKey(w0).size() > 100);  // objects carry uids: the key is not vacuous
      CHECK_MESSAGE(firstFarPlace(w0, t.subtasks).empty(),
                    fmt::format("scene {} task {} places in another room", sc, t.id));
      auto u = firstUndo(w0, t.subtasks);
      auto nop = firstNoop(w0, t.subtasks);
      auto back = firstMoveBack(w0, t.subtasks);
      backs += !back.empty();
      CHECK_MESSAGE(back.empty(), fmt::format("scene {} task {} moves back: {}", sc, t.id, back));
      ++tasks;
      if (!nop.empty()) {
        ++noops;
        MESSAGE(fmt::format("scene {} task {} ({}) has a step that changes nothing: {}", sc, t.id,
                            t.type, nop));
      }
      if (u.empty()) continue;
      ++undos;
      INFO(fmt::format("scene {} task {} ({}): {}", sc, t.id, t.type, u));
      // The undo is the task's last place_to (only moves and finish follow it).
      std::size_t last = t.subtasks.size();
      for (std::size_t i = 0; i < t.subtasks.size(); ++i)
        if (t.subtasks[i].action == engine::Action::kPlaceTo) last = i;
      REQUIRE(last < t.subtasks.size());
      CHECK(u == fmt::format("subtask {} '{}'", last, t.subtasks[last].str()));
      for (std::size_t i = last + 1; i < t.subtasks.size(); ++i)
        CHECK((t.subtasks[i].action == engine::Action::kMove ||
               t.subtasks[i].action == engine::Action::kFinish));
    }
  }
  CHECK(tasks > 100);
  CHECK(undos * 100 <= tasks);  // at most 1 %
  CHECK(noops == 0);
  CHECK(backs == 0);
}

TEST_CASE("stateKey: near one of two look-alikes is not near the other") {
  // Tables 2 and 8 are both white tables: only their uids tell them apart, and
  // a robot slot's id is the slot's.  (Equal keys made the search drop the
  // move to the other look-alike as a return to the start.)
  const World a = testing::tinyWorld();
  World b = a;
  b.robot.slot(engine::Slot::kNear) = engine::slotCopy(b.scene.getNode(8), engine::Slot::kNear);
  CHECK(stateKey(a) != stateKey(b));
  World c = a;
  c.robot.slot(engine::Slot::kNear) = engine::slotCopy(c.scene.getNode(2), engine::Slot::kNear);
  CHECK(stateKey(a) == stateKey(c));
}

TEST_CASE("partsToPlan: a preamble that names no object is dropped, a later such part joined") {
  const auto scene = testing::tinyBlueprint();  // table, cabinet, apple, mug, cup, drawer, pen
  using V = std::vector<std::string>;
  CHECK(partsToPlan(V{"I have some tasks for you.", "Here is the plan.",
                      "Bring the yellow mug to the white table.", "Then take the Apple away."},
                    scene) ==
        V{"Bring the yellow mug to the white table.", "Then take the Apple away."});
  // A clause that names nothing finishes the goal of the part before it.
  CHECK(partsToPlan(V{"Take the pen to the drawer.", "then close it.", "Next, go to the cup."},
                    scene) ==
        V{"Take the pen to the drawer, then close it.", "Next, go to the cup."});
  CHECK(partsToPlan(V{"Take the pen to the drawer.", "Close it."}, scene) ==
        V{"Take the pen to the drawer. Close it."});
  // Whole words only: "cupboard" is not the cup, "pens" not the pen.
  CHECK(partsToPlan(V{"Open the cupboard with the pens.", "Take the cup."}, scene) ==
        V{"Take the cup."});
  // No part names an object: as split.
  CHECK(partsToPlan(V{"Hello.", "Do something."}, scene) == V{"Hello.", "Do something."});
  CHECK(partsToPlan(V{"Take the apple."}, scene) == V{"Take the apple."});
  CHECK(partsToPlan(V{}, scene).empty());
}

TEST_CASE("splitInstruction: whole when it fits, else sentences, then clauses") {
  const std::string short_text = "Take the teacup to the kitchen table. Then come back.";
  CHECK(splitInstruction(short_text, 40) == std::vector<std::string>{short_text});
  // Too long for 12 tokens: one part per sentence; "3.5" does not end one.
  auto parts = splitInstruction(
      "I have errands for you. First, bring the red mug to the white table! "
      "Put the 3.5 kg box on the shelf? Finally, go to the sofa",
      12);
  CHECK(parts == std::vector<std::string>{
                     "I have errands for you.", "First, bring the red mug to the white table!",
                     "Put the 3.5 kg box on the shelf?", "Finally, go to the sofa"});
  // A sentence still too long is cut before its connectives, which start the next part.
  parts = splitInstruction(
      "Please first get to the orange cantaloupe and shift it to the black sofa, next make your "
      "way to the black scissors, then take them to the red counter, and finally journey to the "
      "yellow toolbox.",
      20);
  CHECK(parts == std::vector<std::string>{
                     "Please first get to the orange cantaloupe and shift it to the black sofa.",
                     "next make your way to the black scissors.",
                     "then take them to the red counter.",
                     "and finally journey to the yellow toolbox."});
  // No connective: the long sentence stays whole (the network reads its start).
  const std::string run_on = "Go to the red mug and the blue pen and the green cup and the table";
  CHECK(splitInstruction(run_on, 5) == std::vector<std::string>{run_on});
  CHECK(splitInstruction("", 5) == std::vector<std::string>{""});
}

}  // namespace
}  // namespace sgdb::planner

TEST_CASE(
    "namedObjects: whole-word labels, the longest first, rooms left out, first mention order") {
  sgdb::engine::SceneGraph g;
  auto add = [&](sgdb::engine::NodeId id, const char* type, const char* label) {
    sgdb::engine::Node n;
    n.id = id;
    n.type = type;
    n.label = label;
    g.addNode(n);
  };
  add(0, "floor", "");
  add(1, "room", "kitchen");
  add(2, "large_object", "kitchen table");
  add(3, "large_object", "table");
  add(4, "small_object", "mug");
  add(5, "small_object", "mug");  // a repeated label counts once
  using V = std::vector<std::string>;
  CHECK(sgdb::planner::namedObjects("Put the mug on the kitchen table in the kitchen", g) ==
        V{"mug", "kitchen table"});
  CHECK(sgdb::planner::namedObjects("the kitchen table, then the table", g) ==
        V{"kitchen table", "table"});
  CHECK(sgdb::planner::namedObjects("MUG! to the Table.", g) == V{"mug", "table"});
  CHECK(sgdb::planner::namedObjects("two mugs on a tablecloth", g).empty());
  CHECK(sgdb::planner::namedObjects("go to the kitchen", g).empty());
}

TEST_CASE("oneSlip: one letter dropped, added, changed, or two neighbours swapped") {
  using sgdb::planner::oneSlip;
  CHECK(oneSlip("towl", "towel"));    // dropped
  CHECK(oneSlip("towell", "towel"));  // added
  CHECK(oneSlip("towal", "towel"));   // changed
  CHECK(oneSlip("lmap", "lamp"));     // swapped
  CHECK(oneSlip("lamp", "lmap"));
  CHECK_FALSE(oneSlip("lamp", "lamp"));
  CHECK_FALSE(oneSlip("lpma", "lamp"));  // two slips
  CHECK_FALSE(oneSlip("to", "towel"));
  CHECK_FALSE(oneSlip("dubble", "double"));  // two: a change and a swap
}

TEST_CASE(
    "findLabels: whole words, longest first; one slip, or the last word alone, as people "
    "write them") {
  using sgdb::planner::findLabels;
  using sgdb::planner::tokenize;
  const std::vector<std::vector<std::string>> labels{
      tokenize("kitchen counter"), tokenize("table"),      tokenize("kitchen table"),
      tokenize("plate"),           tokenize("double bed"), tokenize("cutlery drawer"),
      tokenize("desk drawer")};
  const std::set<std::string> vocabulary{"place", "the", "on", "to", "counter", "put"};
  const auto known = [&](const std::string& w) { return vocabulary.count(w) > 0; };
  auto found = [&](const char* text) {
    std::vector<std::string> out;
    const auto toks = tokenize(text);
    for (const auto& m : findLabels(toks, labels, known)) {
      std::string s;
      for (std::size_t i = m.begin; i < m.end; ++i) s += (s.empty() ? "" : " ") + toks[i];
      out.push_back(std::to_string(m.label) + ":" + s);
    }
    return out;
  };
  using V = std::vector<std::string>;
  CHECK(found("Put the plate on the kitchen table") == V{"3:plate", "2:kitchen table"});
  CHECK(found("the table, then the kitchen table") == V{"1:table", "2:kitchen table"});
  // One slip in a word of 4+ letters that is no known word.
  CHECK(found("Carry the quilt to the doble bed") == V{"4:doble bed"});
  CHECK(found("put the plaet on the tabel") == V{"3:plaet", "1:tabel"});
  CHECK(found("place it on the table") == V{"1:table"});  // "place" is a word, not "plate"
  // The last word alone where it stands for one label: "counter", not "drawer" (two labels).
  CHECK(found("set it on the counter") == V{"0:counter"});
  CHECK(found("close the drawer") == V{});
  // An exact mention is never taken by a slip or a last word.
  CHECK(found("the kitchen counter and the counter") == V{"0:kitchen counter", "0:counter"});
  // A plural names the label ("the two tables", "both plates").
  CHECK(found("both plates go on the kitchen tables") == V{"3:plates", "2:kitchen tables"});
  CHECK(found("the tablets") == V{});
}
