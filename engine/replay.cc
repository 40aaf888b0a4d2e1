#include "engine/replay.h"

#include <fmt/format.h>

#include "engine/error.h"
#include "engine/grid_json.h"

namespace sgdb::engine {

namespace {

bool sameObject(const Node& a, const Node& b) {
  return !a.blank() && a.type == b.type && a.label == b.label && a.color == b.color;
}

// The uid of the unique non-blank scene node that `slot` copies; 0 if none or several.
ObjectUid uniqueMatch(const SceneGraph& g, const Node& slot, bool rooms_only) {
  if (slot.blank()) return 0;
  ObjectUid found = 0;
  int count = 0;
  for (const auto& n : g.nodes()) {
    if (rooms_only && n.type != node_type::kRoom) continue;
    if (sameObject(n, slot)) {
      found = n.uid;
      ++count;
    }
  }
  return count == 1 ? found : 0;
}

void assignSlotUids(World& w, const SceneGraph& blueprint) {
  Node& held = w.robot.slot(Slot::kHeld);
  held.uid = 0;
  if (!held.blank()) {
    // The object in hand is the blueprint object that is blank in this stage.
    for (const auto& b : blueprint.nodes()) {
      const Node* n = w.scene.findNode(b.id);
      if (n && n->blank() && sameObject(b, held)) {
        held.uid = b.uid;
        break;
      }
    }
  }
  Node& near = w.robot.slot(Slot::kNear);
  near.uid = uniqueMatch(w.scene, near, false);
  Node& room = w.robot.slot(Slot::kRoom);
  room.uid = uniqueMatch(w.scene, room, true);
}

}  // namespace

void assignBlueprintUids(SceneGraph& blueprint) {
  for (const auto& n : blueprint.nodes()) {
    Node m = n;
    m.uid = n.blank() ? 0 : blueprintUid(n.id);
    blueprint.replaceNode(m);
  }
}

void assignStageUids(World& w, const SceneGraph& blueprint) {
  for (const auto& n : w.scene.nodes()) {
    const Node* b = blueprint.findNode(n.id);
    Node m = n;
    m.uid = (b && sameObject(*b, n)) ? b->uid : 0;
    w.scene.replaceNode(m);
  }
  assignSlotUids(w, blueprint);
}

void inheritUids(World& observed, const World& predicted, const SceneGraph& blueprint) {
  assignStageUids(observed, blueprint);
  for (const auto& n : observed.scene.nodes()) {
    const Node* p = predicted.scene.findNode(n.id);
    if (p && p->uid != 0 && sameObject(*p, n) && n.uid != p->uid) {
      Node m = n;
      m.uid = p->uid;
      observed.scene.replaceNode(m);
    }
  }
  for (int i = 0; i < kSlotCount; ++i) {
    Node& o = observed.robot.slots[i];
    const Node& p = predicted.robot.slots[i];
    if (p.uid != 0 && o.sameAs(p)) o.uid = p.uid;
  }
}

std::string describeDifference(const World& produced, const World& expected) {
  std::string out;
  auto nodeText = [](const Node& n) {
    return fmt::format("{{type '{}', color '{}', label '{}', state '{}', ops [{}]}}", n.type,
                       n.color, n.label, n.state, fmt::join(n.operations, " "));
  };
  for (int i = 0; i < kSlotCount; ++i) {
    const Node& a = produced.robot.slots[i];
    const Node& b = expected.robot.slots[i];
    if (!a.sameAs(b))
      out += fmt::format("robot slot {}: produced {} expected {}; ", slotName(static_cast<Slot>(i)),
                         nodeText(a), nodeText(b));
  }
  for (const auto& n : produced.scene.nodes()) {
    const Node* m = expected.scene.findNode(n.id);
    if (!m)
      out += fmt::format("scene node {} produced but not expected; ", n.id);
    else if (!n.sameAs(*m))
      out +=
          fmt::format("scene node {}: produced {} expected {}; ", n.id, nodeText(n), nodeText(*m));
  }
  for (const auto& m : expected.scene.nodes())
    if (!produced.scene.hasNode(m.id)) out += fmt::format("scene node {} missing; ", m.id);
  if (out.empty() && !produced.scene.sameAs(expected.scene)) out = "scene edges differ; ";
  if (!out.empty()) out.resize(out.size() - 2);
  return out;
}

ReplayReport checkEffects(const std::filesystem::path& dir, const EffectProfile& p,
                          const std::function<void(std::size_t, std::size_t)>& progress) {
  ReplayReport rep;
  struct Item {
    int scene;
    Task task;
  };
  std::vector<Item> items;
  std::vector<SceneGraph> blueprints;
  std::vector<int> scenes = grid::listScenes(dir);
  for (int sc : scenes) {
    for (auto& t : grid::readTasks(grid::tasksPath(dir, sc))) items.push_back({sc, std::move(t)});
  }
  std::size_t done = 0;
  int cur_scene = -1;
  SceneGraph blueprint;
  for (const auto& it : items) {
    if (it.scene != cur_scene) {
      blueprint = grid::readSceneGraph(grid::blueprintPath(dir, it.scene));
      assignBlueprintUids(blueprint);
      cur_scene = it.scene;
    }
    const Task& t = it.task;
    auto load = [&](int s) {
      World w;
      w.scene = grid::readSceneGraph(grid::stagePath(dir, it.scene, t.id, s, false));
      w.robot = grid::readRobotGraph(grid::stagePath(dir, it.scene, t.id, s, true));
      return w;
    };
    World w = load(0);
    assignStageUids(w, blueprint);
    const int n = static_cast<int>(t.subtasks.size());
    for (int s = 0; s < n; ++s) {
      const Subtask& st = t.subtasks[s];
      auto v = p.violations(w, st);
      if (!v.empty()) {
        ++rep.violations;
        if (rep.violation_samples.size() < 100)
          rep.violation_samples.push_back(fmt::format("scene {} task {} stage {} '{}': {}",
                                                      it.scene, t.id, s, st.str(),
                                                      fmt::join(v, "; ")));
      }
      if (s + 1 >= n) break;  // the last subtask (finish) has no following stage
      ++rep.transitions;
      World expected = load(s + 1);
      try {
        p.applyUnchecked(w, st);
      } catch (const Error& e) {
        if (rep.mismatches.size() < 100)
          rep.mismatches.push_back({it.scene, t.id, s + 1, st.str(), e.what()});
        inheritUids(expected, w, blueprint);
        w = std::move(expected);
        continue;
      }
      std::string diff = describeDifference(w, expected);
      if (diff.empty()) {
        ++rep.matched;
      } else {
        if (rep.mismatches.size() < 100)
          rep.mismatches.push_back({it.scene, t.id, s + 1, st.str(), diff});
        inheritUids(expected, w, blueprint);
        w = std::move(expected);  // continue from the dataset's own stage
      }
    }
    ++rep.tasks;
    ++done;
    if (progress) progress(done, items.size());
  }
  return rep;
}

}  // namespace sgdb::engine
