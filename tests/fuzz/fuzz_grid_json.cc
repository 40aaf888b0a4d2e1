// Fuzz target: the GRID JSON readers (engine/grid_json.h) -- parseSceneGraph,
// parseRobotGraph, parseTasks -- on arbitrary bytes.  Each must accept the
// input or throw Error(kBadInput); an accepted graph must survive
// dump -> parse unchanged, and the containment queries the updater relies on
// (containerOf, roomOf, contentsOf) must terminate on it.
#include "engine/grid_json.h"
#include "tests/fixtures.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

using namespace sgdb;
namespace grid = engine::grid;
namespace fs = std::filesystem;

void seeds(fuzz::Seeds& s) {
  s.add("tiny.scene_graph.json", grid::dumpSceneGraph(testing::tinyBlueprint()));
  s.add("tiny.rg.json", grid::dumpRobotGraph(testing::tinyWorld().robot));
  s.add("tiny.instr.json", grid::dumpTasks(testing::tinyTasks()));
  s.add("empty-graph.json", R"({"nodes": [], "edges": []})");
  s.add("empty-tasks.json", R"({"commands": []})");
  s.link(fs::path(SGDB_SOURCE_DIR) / "examples/data/home/scene.1.scene_graph.json");
  s.link(fs::path(SGDB_SOURCE_DIR) / "examples/data/campus/scene.1.scene_graph.json");
  fs::path g = fuzz::gridMini();
  if (g.empty()) return;
  for (int scene : grid::listScenes(g)) {
    s.link(grid::blueprintPath(g, scene));
    // A few stage files of the first tasks (robot graphs and scene graphs).
    for (int task = 0; task < 3; ++task)
      for (int stage = 0; stage < 3; ++stage) {
        s.link(grid::stagePath(g, scene, task, stage, true));
        if (stage == 1) s.link(grid::stagePath(g, scene, task, stage, false));
      }
    // The first tasks of the task file (the whole file is 200+ KB).
    std::vector<engine::Task> tasks;
    fuzz::guard([&] { tasks = grid::readTasks(grid::tasksPath(g, scene)); });
    if (tasks.size() > 4) tasks.resize(4);
    if (!tasks.empty())
      s.add("scene." + std::to_string(scene) + ".instr.head.json", grid::dumpTasks(tasks));
  }
}

void checkScene(const engine::SceneGraph& g) {
  std::string text = grid::dumpSceneGraph(g);
  engine::SceneGraph back = grid::parseSceneGraph(text, "round trip");
  fuzz::require(back.sameAs(g), "scene graph changed in dump -> parse");
  fuzz::require(grid::dumpSceneGraph(back) == text, "scene graph dump is not stable");
  for (const auto& n : g.nodes()) {
    (void)g.containerOf(n.id);
    (void)g.roomOf(n.id);
  }
  if (g.nodes().size() <= 64)
    for (const auto& n : g.nodes()) (void)g.contentsOf(n.id);
}

}  // namespace

SGDB_FUZZ_SEEDS(seeds)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::guard([&] {
    auto g = grid::parseSceneGraph(text, "fuzz.sg.json");
    fuzz::guard([&] { checkScene(g); }, {});
  });
  fuzz::guard([&] {
    auto r = grid::parseRobotGraph(text, "fuzz.rg.json");
    fuzz::guard(
        [&] {
          auto back = grid::parseRobotGraph(grid::dumpRobotGraph(r), "round trip");
          fuzz::require(back.sameAs(r), "robot graph changed in dump -> parse");
        },
        {});
  });
  fuzz::guard([&] {
    auto tasks = grid::parseTasks(text, "fuzz.instr.json");
    fuzz::guard(
        [&] {
          auto back = grid::parseTasks(grid::dumpTasks(tasks), "round trip");
          fuzz::require(back.size() == tasks.size(), "task count changed in dump -> parse");
          for (std::size_t i = 0; i < tasks.size(); ++i) {
            fuzz::require(back[i].id == tasks[i].id && back[i].type == tasks[i].type &&
                              back[i].instruction == tasks[i].instruction,
                          "task changed in dump -> parse");
            fuzz::require(
                back[i].subtasks == tasks[i].subtasks,
                "task " + std::to_string(tasks[i].id) + ": subtasks changed in dump -> parse");
          }
        },
        {});
  });
  return 0;
}
