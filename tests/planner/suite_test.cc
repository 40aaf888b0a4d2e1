// planner/suite.h: reading suite files and checking tasks against their goals
// (replay of the reference solutions; the planner's own run is measured by
// `sgdb eval --suite`, not asserted).
#include <doctest/doctest.h>

#include <fstream>

#include "engine/error.h"
#include "planner/suite.h"
#include "tests/test_util.h"

namespace sgdb::planner {
namespace {

using testing::TempDir;

// A suite on the bundled home scene: the teacup (3) from the dining table (2)
// to the kitchen table (10), the robot starting near the dining table.
std::string homeSuite(const std::string& goal, const std::string& solution) {
  return R"({"name": "home", "source": "test",
  "scene": {"grid": ")" +
         std::string(SGDB_SOURCE_DIR) + R"(/examples/data/home/scene.1.scene_graph.json"},
  "tasks": [{"id": "t1", "instruction": "Take the teacup to the kitchen table", "near": 2,
             "tags": ["label-only"], "goal": )" +
         goal + R"(, "solution": )" + solution + "}]}";
}

std::filesystem::path write(const TempDir& d, const std::string& name, const std::string& text) {
  auto p = d / name;
  std::ofstream(p) << text;
  return p;
}

const char* kGoal =
    R"({"facts": [{"fact": "in", "object": 3, "label": "teacup", "target": 10,
         "target_label": "kitchen table"}]})";
const char* kSolution =
    R"(["move teacup 3", "pick teacup 3", "move kitchen table 10", "place_to kitchen table 10",
        "finish floor 0"])";

}  // namespace

TEST_CASE("a suite's reference solution reaches its goal; a wrong one does not") {
  TempDir d;
  auto good = readSuites({write(d, "good.json", homeSuite(kGoal, kSolution))});
  REQUIRE(good.size() == 1);
  REQUIRE(good[0].tasks.size() == 1);
  CHECK(good[0].tasks[0].solution.size() == 5);
  auto r = runSuites(nullptr, good, {}, {.replay = true});
  CHECK(r.overall.tasks == 1);
  CHECK(r.overall.success == 1);
  CHECK(r.by_tag["label-only"].success == 1);
  CHECK(r.false_finish == 0);

  // Stops at the dining table: finished, but the goal is not met.
  auto short_sol = readSuites(
      {write(d, "short.json",
             homeSuite(kGoal, R"(["move teacup 3", "pick teacup 3", "place_to dining table 2",
                           "finish floor 0"])"))});
  auto r2 = runSuites(nullptr, short_sol, {}, {.replay = true});
  CHECK(r2.overall.success == 0);
  CHECK(r2.false_finish == 1);
  REQUIRE(r2.tasks[0].unmet.size() >= 1);
  CHECK(r2.tasks[0].unmet[0].find("teacup") != std::string::npos);

  // Others unchanged: moving the fork too breaks the goal.
  auto extra = readSuites(
      {write(d, "extra.json",
             homeSuite(kGoal, R"(["move teacup 3", "pick teacup 3", "move kitchen table 10",
                           "place_to kitchen table 10", "move fork 4", "pick fork 4",
                           "move kitchen table 10", "place_to kitchen table 10",
                           "finish floor 0"])"))});
  CHECK(runSuites(nullptr, extra, {}, {.replay = true}).overall.success == 0);
}

TEST_CASE("bad suite files are refused naming the file and the task") {
  TempDir d;
  auto refused = [&](const std::string& text, const std::string& needle) {
    auto p = write(d, "bad.json", text);
    try {
      auto s = readSuites({p});
      runSuites(nullptr, s, {}, {.replay = true});
      FAIL("accepted: " << text);
    } catch (const engine::Error& e) {
      CHECK(e.code() == engine::Code::kBadInput);
      CHECK_MESSAGE(std::string(e.what()).find(needle) != std::string::npos, e.what());
    }
  };
  refused("{not json", "not JSON");
  refused(R"({"name": "x", "scene": {"grid": ")" + std::string(SGDB_SOURCE_DIR) +
              R"(/examples/data/home/scene.1.scene_graph.json"}, "tasks": 3})",
          "'tasks'");
  refused(homeSuite(R"({"facts": [{"fact": "in", "object": 3, "label": "apple", "target": 10}]})",
                    kSolution),
          "task t1: goal");
  refused(homeSuite(kGoal, R"(["fly teacup 3"])"), "task t1");
  refused(R"({"name": "x", "scene": {"nope": 1}, "tasks": []})", "grid, grid_mini");
}

TEST_CASE("a grid-mini suite is skipped, not failed, where the shared scene is absent") {
  TempDir d;
  auto p =
      write(d, "gm.json",
            R"({"name": "gm", "scene": {"grid_mini": "scene.2.scene_graph.json"}, "tasks": []})");
  std::vector<std::string> skipped;
  auto s = readSuites({p}, d.path() / "no-such-dir", &skipped);
  CHECK(s.empty());
  CHECK(skipped.size() == 1);
}

}  // namespace sgdb::planner
