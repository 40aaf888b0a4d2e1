// Embedding sgdb in a robot program: open a world-model database, load a scene,
// run the planner in a loop with a robot-side executor, then read the recorded
// history back with SQL.
//
//   build/examples/plan_loop/plan_loop SCENE_JSON [DB] [INSTRUCTION]
//   (SCENE_JSON: examples/data/campus/scene.1.scene_graph.json)
//
// It is a project of its own (CMakeLists.txt here), built in the source tree
// and, by tests/install, against an installed sgdb.
//
// The executor here is a stand-in for the real robot: it "executes" each
// subtask and reports success.  A real robot would run the motion, then write
// what it observed with Store::observe() before the next planning step.
#include <cstdio>
#include <string>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "planner/closed_loop.h"
#include "planner/planner.h"
#include "query/functions.h"
#include "storage/sqlite.h"
#include "storage/store.h"

using namespace sgdb;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: plan_loop SCENE_JSON [DB] [INSTRUCTION]\n");
    return 2;
  }
  const std::string scene_path = argv[1];
  const std::string db_path = argc > 2 ? argv[2] : "plan_loop.db";
  const std::string instruction =
      argc > 3 ? argv[3]
               : "Please bring the yellow box on the table in the laboratory to the table in the "
                 "meeting room";
  try {
    auto store = storage::Store::open(db_path);
    // The bundled campus scene; the robot starts near the bench (node 26).
    auto sc = store->findScene("campus");
    if (!sc) sc = store->createScene("campus", engine::grid::readSceneGraph(scene_path));
    auto ep = store->createEpisode({.scene = *sc, .instruction = instruction},
                                   engine::startWorld(store->blueprint(*sc), 26));

    auto planner = planner::Planner::load({.threads = 1});  // the shipped model
    std::printf("model: %s\n", planner->info().path.c_str());
    const auto& profile = engine::profile("grid");
    // Robot-side loop: plan one step, execute it, record it, repeat.  Each step
    // takes the safe decoding of planner::runLoop (planner::StepDecoder): only
    // executable subtasks, none that undoes the previous non-move one, and a
    // place_to in another room becomes the move there.
    planner::StepDecoder decoder(profile);
    decoder.resume(*store, ep);
    for (int step = 0; step < 20; ++step) {
      engine::World now = store->current(ep);
      auto choice = decoder.choose(planner->predict(now, instruction), now);
      if (!choice.subtask) {
        std::printf("no executable subtask\n");
        return 1;
      }
      const engine::Subtask next = *choice.subtask;
      std::printf("robot executes: %s\n", next.str().c_str());
      // ... the real robot moves here ...
      auto r = store->applySubtask(ep, next);  // one transaction
      if (r.finished) break;
      decoder.executed(next, store->current(ep));
    }

    // The recorded history, with sgdb's SQL functions.
    query::registerFunctions(store->connection().handle());
    storage::Statement st(store->connection(),
                          "SELECT stage, cause, coalesce(subtask, '') FROM stage "
                          "WHERE episode_id = ? ORDER BY stage");
    st.bind(1, ep);
    while (st.step())
      std::printf("stage %lld  %-8s %s\n", static_cast<long long>(st.integer(0)),
                  st.text(1).c_str(), st.text(2).c_str());
    storage::Statement where(store->connection(),
                             "SELECT room_label FROM scene_at(?, NULL) WHERE label = 'box' AND "
                             "color = 'yellow'");
    where.bind(1, ep);
    if (where.step()) std::printf("the yellow box is now in: %s\n", where.text(0).c_str());
  } catch (const engine::Error& e) {
    std::fprintf(stderr, "error (%s): %s\n", std::string(engine::codeName(e.code())).c_str(),
                 e.what());
    return 2;
  }
  return 0;
}
