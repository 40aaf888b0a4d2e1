// Embedding the sgdb store: open a database, load a scene, run a task by
// hand through the updater, and replay its history.
//
//   embed_store BLUEPRINT.json [DB]
#include <cstdio>
#include <string>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "storage/store.h"

using namespace sgdb;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s BLUEPRINT.json [DB]\n", argv[0]);
    return 2;
  }
  try {
    auto db = storage::Store::open(argc > 2 ? argv[2] : ":memory:");
    engine::SceneGraph bp = engine::grid::readSceneGraph(argv[1]);
    storage::SceneId scene = db->createScene("home", bp);

    // The robot starts near the first large object.
    engine::NodeId start = 0, cup = -1, table = -1;
    for (const auto& n : bp.nodes()) {
      if (!start && n.type == "large_object") start = n.id;
      if (n.label == "teacup") cup = n.id;
      if (n.label == "kitchen table") table = n.id;
    }
    storage::NewEpisode ne;
    ne.scene = scene;
    ne.instruction = "Please take the teacup to the kitchen table";
    storage::EpisodeId ep = db->createEpisode(ne, engine::startWorld(bp, start));

    engine::World w = db->current(ep);
    for (auto action : {engine::Action::kMove, engine::Action::kPick, engine::Action::kMove,
                        engine::Action::kPlaceTo, engine::Action::kFinish}) {
      engine::NodeId target = (action == engine::Action::kMove && w.robot.holding()) ||
                                      action == engine::Action::kPlaceTo
                                  ? table
                                  : cup;
      engine::Subtask s = engine::makeSubtask(w, action, target);
      auto r = db->applySubtask(ep, s);
      std::printf("%-28s -> stage %d, %zu node change(s)\n", s.str().c_str(), r.stage,
                  r.changes.nodes.size());
      w = db->current(ep);
    }
    // Replay: where was the teacup at each stage?  (Follow its uid.)
    const engine::ObjectUid uid = db->snapshot(ep, 0).scene.getNode(cup).uid;
    for (int s = 0; s <= db->latestStage(ep); ++s) {
      engine::World past = db->snapshot(ep, s);
      std::string where =
          past.robot.slot(engine::Slot::kHeld).uid == uid ? "in the robot's hand" : "?";
      for (const auto& n : past.scene.nodes())
        if (n.uid == uid) where = "on " + past.scene.getNode(*past.scene.containerOf(n.id)).label;
      std::printf("stage %d: teacup %s\n", s, where.c_str());
    }
  } catch (const engine::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
