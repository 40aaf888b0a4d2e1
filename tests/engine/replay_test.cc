#include <doctest/doctest.h>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

using namespace sgdb;
namespace grid = engine::grid;

TEST_CASE("check-effects matches every transition of a dataset made by the updater") {
  testing::TempDir d;
  testing::writeTinyDataset(d.path(), 1, testing::tinyTasks());
  auto rep = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(rep.tasks == 2);
  CHECK(rep.transitions == 8);
  CHECK(rep.matched == 8);
  CHECK(rep.violations == 0);
}

TEST_CASE("check-effects reports a stage that does not follow the rules") {
  testing::TempDir d;
  testing::writeTinyDataset(d.path(), 1, testing::tinyTasks());
  // Corrupt stage 2 of task 0: the apple is still there after 'pick apple 5'.
  auto p = grid::stagePath(d.path(), 1, 0, 2, false);
  auto g = grid::readSceneGraph(grid::stagePath(d.path(), 1, 0, 0, false));
  grid::writeFile(p, grid::dumpSceneGraph(g));
  auto rep = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(rep.transitions == 8);
  CHECK(rep.matched == 6);  // 1->2 differs, and 2->3 (from the file's stage) too
  REQUIRE_FALSE(rep.mismatches.empty());
  CHECK(rep.mismatches[0].task == 0);
  CHECK(rep.mismatches[0].stage == 2);
  CHECK(rep.mismatches[0].detail.find("scene node 5") != std::string::npos);
}

TEST_CASE("check-effects counts ground-truth precondition violations instead of failing") {
  testing::TempDir d;
  auto tasks = testing::tinyTasks();
  // place_to with nothing held (a known quirk of the authors' data).
  tasks.push_back(testing::mkTask(2, "move_place_to_finish", "Put it on the table.",
                                  {"move table 8", "place_to table 8", "finish floor 0"}));
  testing::writeTinyDataset(d.path(), 1, {tasks[0], tasks[1]});
  // Task 2 cannot be produced with checks on; write its stages unchecked.
  auto all = tasks;
  grid::writeFile(grid::tasksPath(d.path(), 1), grid::dumpTasks(all));
  engine::World w = testing::tinyWorld();
  for (int s = 0; s < 3; ++s) {
    grid::writeFile(grid::stagePath(d.path(), 1, 2, s, false), grid::dumpSceneGraph(w.scene));
    grid::writeFile(grid::stagePath(d.path(), 1, 2, s, true), grid::dumpRobotGraph(w.robot));
    engine::apply(w, tasks[2].subtasks[s], engine::profile("grid"), {.check_preconditions = false});
  }
  auto rep = engine::checkEffects(d.path(), engine::profile("grid"));
  CHECK(rep.violations == 1);
  CHECK(rep.matched == rep.transitions);
  REQUIRE(rep.violation_samples.size() == 1);
  CHECK(rep.violation_samples[0].find("holds nothing") != std::string::npos);
}

TEST_CASE("check-effects on the shared GRID scene: every transition matches") {
  SGDB_REQUIRE_GRID_MINI(dir);
  auto rep = engine::checkEffects(dir, engine::profile("grid"));
  CHECK(rep.tasks == 530);
  CHECK(rep.transitions == 1977);
  CHECK(rep.matched == rep.transitions);
  MESSAGE("grid-mini: " << rep.matched << "/" << rep.transitions << " matched, " << rep.violations
                        << " violations");
}
