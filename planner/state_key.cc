#include "planner/state_key.h"

#include <map>
#include <string>

#include <fmt/format.h>

namespace sgdb::planner {

using engine::World;

std::map<engine::ObjectUid, std::pair<engine::ObjectUid, std::string>> placementMap(
    const World& w) {
  std::map<engine::ObjectUid, std::pair<engine::ObjectUid, std::string>> m;
  for (const auto& n : w.scene.nodes()) {
    if (n.blank() || n.uid == 0) continue;
    auto c = w.scene.containerOf(n.id);
    engine::ObjectUid cu = 0;
    if (c) {
      const engine::Node* cn = w.scene.findNode(*c);
      cu = cn ? cn->uid : 0;
    }
    m[n.uid] = {cu, n.state};
  }
  return m;
}

std::string stateKey(const World& w) {
  std::string k;
  auto node = [&](const engine::Node& n) {
    std::vector<std::string> ops;
    for (const auto& o : n.operations)
      if (!o.empty()) ops.push_back(o);
    std::sort(ops.begin(), ops.end());
    // The uid tells look-alikes apart: a robot slot's id is the slot's.
    k += fmt::format("{}|{}|{}|{}|{}|{}|{};", n.id, n.uid, n.type, n.color, n.label, n.state,
                     fmt::join(ops, ","));
  };
  for (const auto& s : w.robot.slots) node(s);
  k += "#";
  for (const auto& n : w.scene.nodes()) node(n);
  std::vector<std::tuple<engine::NodeId, std::string, engine::NodeId>> edges;
  for (const auto& e : w.scene.edges()) edges.emplace_back(e.source, e.type, e.target);
  std::sort(edges.begin(), edges.end());
  for (const auto& [s, t, d] : edges) k += fmt::format("{}{}{};", s, t, d);
  return k;
}

std::string placementKey(const World& w) {
  std::string k = fmt::format("held {};", w.robot.slot(engine::Slot::kHeld).uid);
  for (const auto& [uid, pl] : placementMap(w))
    k += fmt::format("{}:{}:{};", uid, pl.first, pl.second);
  return k;
}

}  // namespace sgdb::planner
