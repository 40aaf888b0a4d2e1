// Small hand-made scenes for unit tests (no shared data needed).
#pragma once

#include <cstdint>
#include <string>

#include "datagen/generator.h"
#include "engine/effects.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "engine/rng.h"
#include "engine/types.h"

namespace sgdb::testing {

// A scene of `objects` objects from the project's generator, drawn with its
// own PRNG seeded `seed` (the same arguments give the same scene).
inline engine::SceneGraph generatedScene(int objects, std::uint64_t seed) {
  datagen::SceneOptions so;
  so.objects = objects;
  engine::Rng rng(seed);
  return datagen::generateScene(so, rng);
}

inline engine::Node mkNode(engine::NodeId id, std::string type, std::string color,
                           std::string label, std::vector<std::string> ops = {},
                           std::string state = "") {
  engine::Node n;
  n.id = id;
  n.type = std::move(type);
  n.color = std::move(color);
  n.label = std::move(label);
  n.operations = std::move(ops);
  n.state = std::move(state);
  return n;
}

// floor 0
//   kitchen 1:   white table 2 [apple 5 (red), mug 6 (yellow)], cabinet 3 (revolute, closed) [cup
//   7] bedroom 4:   white table 8, drawer 9 (longitudinal, closed) [pen 10 (blue)]
inline engine::SceneGraph tinyBlueprint() {
  using engine::Edge;
  engine::SceneGraph g;
  g.addNode(mkNode(0, "floor", "", ""));
  g.addNode(mkNode(1, "room", "", "kitchen"));
  g.addNode(mkNode(2, "large_object", "white", "table", {"place_to"}));
  g.addNode(mkNode(3, "large_object", "brown", "cabinet",
                   {"place_to", "revolute_open", "revolute_close"}, "revolute_close"));
  g.addNode(mkNode(4, "room", "", "bedroom"));
  g.addNode(mkNode(5, "small_object", "red", "apple", {"pick"}));
  g.addNode(mkNode(6, "small_object", "yellow", "mug", {"pick", "pour_to"}));
  g.addNode(mkNode(7, "small_object", "green", "cup", {"pick"}));
  g.addNode(mkNode(8, "large_object", "white", "table", {"place_to"}));
  g.addNode(mkNode(9, "large_object", "black", "drawer",
                   {"place_to", "longitudinal_open", "longitudinal_close"}, "longitudinal_close"));
  g.addNode(mkNode(10, "small_object", "blue", "pen", {"pick"}));
  int e = 0;
  auto in = [&](engine::NodeId s, engine::NodeId t) { g.addEdge(Edge{e++, "in", s, t, ""}); };
  in(0, 1);
  in(1, 2);
  in(1, 3);
  in(0, 4);
  in(2, 5);
  in(2, 6);
  in(3, 7);
  in(4, 8);
  in(4, 9);
  in(9, 10);
  engine::assignBlueprintUids(g);
  return g;
}

// Stage 0: the robot in the kitchen, near the white table, hand empty.
inline engine::World tinyWorld() {
  engine::World w;
  w.scene = tinyBlueprint();
  w.robot.slot(engine::Slot::kNear) = engine::slotCopy(w.scene.getNode(2), engine::Slot::kNear);
  w.robot.slot(engine::Slot::kRoom) = engine::slotCopy(w.scene.getNode(1), engine::Slot::kRoom);
  return w;
}

// Writes a GRID-layout dataset of scene `scene_no` with the given tasks,
// producing every stage with the updater.  Returns the number of stage files.
inline int writeTinyDataset(const std::filesystem::path& dir, int scene_no,
                            const std::vector<engine::Task>& tasks) {
  namespace grid = engine::grid;
  std::filesystem::create_directories(grid::graphsDir(dir, scene_no));
  grid::writeFile(grid::blueprintPath(dir, scene_no), grid::dumpSceneGraph(tinyBlueprint()));
  grid::writeFile(grid::tasksPath(dir, scene_no), grid::dumpTasks(tasks));
  const auto& p = engine::profile("grid");
  int files = 0;
  for (const auto& t : tasks) {
    engine::World w = tinyWorld();
    for (std::size_t s = 0; s < t.subtasks.size(); ++s) {
      grid::writeFile(grid::stagePath(dir, scene_no, t.id, static_cast<int>(s), false),
                      grid::dumpSceneGraph(w.scene));
      grid::writeFile(grid::stagePath(dir, scene_no, t.id, static_cast<int>(s), true),
                      grid::dumpRobotGraph(w.robot));
      files += 2;
      engine::apply(w, t.subtasks[s], p);
    }
  }
  return files;
}

inline engine::Task mkTask(std::int64_t id, std::string type, std::string instr,
                           std::vector<std::string> low) {
  engine::Task t;
  t.id = id;
  t.type = std::move(type);
  t.instruction = std::move(instr);
  for (auto& l : low) t.subtasks.push_back(engine::Subtask::parse(l));
  return t;
}

// Two tasks over the tiny scene.
inline std::vector<engine::Task> tinyTasks() {
  return {
      mkTask(
          0, "move_pick_place_to_finish", "Put the red apple on the table in the bedroom.",
          {"move apple 5", "pick apple 5", "move table 8", "place_to table 8", "finish floor 0"}),
      mkTask(1, "move_RevOpen_pick_RevClose_finish", "Take the cup out of the cabinet.",
             {"move cabinet 3", "RevOpen cabinet 3", "pick cup 7", "RevClose cabinet 3",
              "finish floor 0"}),
  };
}

}  // namespace sgdb::testing
