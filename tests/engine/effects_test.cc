#include <doctest/doctest.h>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "tests/fixtures.h"

using namespace sgdb;
using engine::Slot;
using engine::Subtask;

namespace {
const engine::EffectProfile& grid() { return engine::profile("grid"); }

void expectViolation(engine::World w, const std::string& subtask, const std::string& needle,
                     const engine::EffectProfile& p = grid()) {
  CAPTURE(subtask);
  const std::string before_scene = engine::grid::dumpSceneGraph(w.scene);
  const std::string before_robot = engine::grid::dumpRobotGraph(w.robot);
  try {
    engine::apply(w, Subtask::parse(subtask), p);
    FAIL("expected a precondition error");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kPrecondition);
    CAPTURE(e.what());
    CHECK(std::string(e.what()).find(needle) != std::string::npos);
  }
  // Nothing changed.
  CHECK(engine::grid::dumpSceneGraph(w.scene) == before_scene);
  CHECK(engine::grid::dumpRobotGraph(w.robot) == before_robot);
}
}  // namespace

TEST_CASE("move copies the object and its room into the robot graph") {
  auto w = testing::tinyWorld();
  auto cs = engine::apply(w, Subtask::parse("move pen 10"), grid());
  CHECK(w.robot.slot(Slot::kNear).label == "pen");
  CHECK(w.robot.slot(Slot::kNear).id == 1);
  CHECK(w.robot.slot(Slot::kRoom).label == "bedroom");
  CHECK(w.robot.slot(Slot::kNear).uid == w.scene.getNode(10).uid);
  CHECK(cs.nodes.empty());
  CHECK(cs.robot_slots.size() == 2);
}

TEST_CASE("pick blanks the node in place and fills the hand; place_to appends a node") {
  auto w = testing::tinyWorld();
  const auto apple_uid = w.scene.getNode(5).uid;
  engine::apply(w, Subtask::parse("move apple 5"), grid());
  engine::apply(w, Subtask::parse("pick apple 5"), grid());
  CHECK(w.scene.getNode(5).blank());
  CHECK(w.scene.getNode(5).uid == 0);
  CHECK(w.scene.containerOf(5) == 2);  // the in-edge stays
  CHECK(w.robot.slot(Slot::kHeld).label == "apple");
  CHECK(w.robot.slot(Slot::kHeld).uid == apple_uid);
  // Not in an openable container: near keeps type/ops but loses color and label.
  CHECK(w.robot.slot(Slot::kNear).type == "small_object");
  CHECK(w.robot.slot(Slot::kNear).label.empty());
  engine::apply(w, Subtask::parse("move table 8"), grid());
  auto cs = engine::apply(w, Subtask::parse("place_to table 8"), grid());
  const engine::Node& placed = w.scene.getNode(11);
  CHECK(placed.label == "apple");
  CHECK(placed.uid == apple_uid);  // the same physical object
  CHECK(placed.operations.empty());
  CHECK(w.scene.containerOf(11) == 8);
  CHECK(w.scene.edges().back().source == 11);
  CHECK(w.scene.edges().back().target == 8);
  CHECK_FALSE(w.robot.holding());
  CHECK(w.robot.slot(Slot::kNear).label == "table");
  CHECK(cs.edges_added.size() == 1);
  REQUIRE(cs.nodes.size() == 1);
  CHECK_FALSE(cs.nodes[0].before.has_value());
}

TEST_CASE("open and close set the joint state and the near slot") {
  auto w = testing::tinyWorld();
  engine::apply(w, Subtask::parse("move drawer 9"), grid());
  engine::apply(w, Subtask::parse("LongOpen drawer 9"), grid());
  CHECK(w.scene.getNode(9).state == "longitudinal_open");
  CHECK(w.robot.slot(Slot::kNear).state == "longitudinal_open");
  engine::apply(w, Subtask::parse("pick pen 10"), grid());
  // Picked from an openable container: near becomes the container.
  CHECK(w.robot.slot(Slot::kNear).label == "drawer");
  engine::apply(w, Subtask::parse("LongClose drawer 9"), grid());
  CHECK(w.scene.getNode(9).state == "longitudinal_close");
}

TEST_CASE("violated preconditions are typed errors and change nothing") {
  auto w = testing::tinyWorld();
  expectViolation(w, "move ghost 99", "does not exist");
  expectViolation(w, "pick table 2", "cannot be picked");
  expectViolation(w, "place_to table 2", "holds nothing");
  CHECK(grid().violations(w, Subtask::parse("pick mug 6")).empty());  // near its container
  auto far = w;
  engine::apply(far, Subtask::parse("move table 8"), grid());
  expectViolation(far, "pick mug 6", "not near");
  auto near_cab = w;
  engine::apply(near_cab, Subtask::parse("move cabinet 3"), grid());
  expectViolation(near_cab, "RevClose cabinet 3", "not 'revolute_open'");
  expectViolation(near_cab, "LongOpen cabinet 3", "does not support");
  expectViolation(w, "move apple 6", "labelled 'mug'");
  expectViolation(w, "move kitchen 1", "room itself");
  auto holding = w;
  engine::apply(holding, Subtask::parse("move apple 5"), grid());
  engine::apply(holding, Subtask::parse("pick apple 5"), grid());
  expectViolation(holding, "pick apple 5", "blank");
  engine::apply(holding, Subtask::parse("move mug 6"), grid());
  expectViolation(holding, "pick mug 6", "already holds 'apple'");
  // strict: a closed container cannot be picked from.
  auto at_cab = w;
  engine::apply(at_cab, Subtask::parse("move cabinet 3"), grid());
  expectViolation(at_cab, "pick cup 7", "closed", engine::profile("strict"));
  CHECK(grid().violations(at_cab, Subtask::parse("pick cup 7")).empty());
}

TEST_CASE("finish is written one way, and no subtask makes a containment cycle, checked or not") {
  auto w = testing::tinyWorld();
  auto same = [](const engine::World& a, const engine::World& b) {
    return engine::grid::dumpSceneGraph(a.scene) == engine::grid::dumpSceneGraph(b.scene) &&
           engine::grid::dumpRobotGraph(a.robot) == engine::grid::dumpRobotGraph(b.robot);
  };
  for (const char* bad : {"finish floor 1", "finish banana 999", "finish apple 0"}) {
    CAPTURE(bad);
    auto copy = w;
    CHECK_THROWS_AS(engine::apply(copy, Subtask::parse(bad), grid()), engine::Error);
    CHECK_THROWS_AS(
        engine::apply(copy, Subtask::parse(bad), grid(), {.check_preconditions = false}),
        engine::Error);
    CHECK(same(copy, w));
  }
  CHECK_NOTHROW(engine::apply(w, Subtask::parse("finish floor 0"), grid()));
  for (const char* bad : {"pick floor 0", "pick kitchen 1"}) {
    CAPTURE(bad);
    auto copy = w;
    try {
      engine::apply(copy, Subtask::parse(bad), grid(), {.check_preconditions = false});
      // Blanking a room may leave containment acyclic; the floor never does.
      CHECK(std::string(bad) != "pick floor 0");
    } catch (const engine::Error& e) {
      CHECK(e.code() == engine::Code::kPrecondition);
      CHECK(std::string(e.what()).find("cycle") != std::string::npos);
      CHECK(same(copy, w));
    }
  }
}

TEST_CASE("unknown profiles are rejected") {
  CHECK_THROWS_AS(engine::profile("nope"), engine::Error);
  CHECK(engine::profile("strict").name() == "strict");
}

TEST_CASE("makeSubtask writes labels as GRID does") {
  auto w = testing::tinyWorld();
  CHECK(engine::makeSubtask(w, engine::Action::kMove, 2).str() == "move table 2");
  CHECK(engine::makeSubtask(w, engine::Action::kFinish, 5).str() == "finish floor 0");
}
