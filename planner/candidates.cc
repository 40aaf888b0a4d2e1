#include "planner/candidates.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "engine/error.h"

namespace sgdb::planner {
namespace {

using engine::Code;
using engine::Error;
using engine::Node;
using engine::NodeId;

// Lower-case words of letters and digits.
std::vector<std::string> words(std::string_view text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      cur += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!cur.empty()) {
      out.push_back(std::move(cur));
      cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(std::move(cur));
  return out;
}

// 2: every word of the label is in the instruction; 1: a word of three letters
// or more is; 0: none.
int named(const Node& n, const std::unordered_set<std::string>& said) {
  if (n.label.empty()) return 0;
  const auto ws = words(n.label);
  if (ws.empty()) return 0;
  bool all = true, any = false;
  for (const auto& x : ws) {
    const bool in = said.count(x) > 0;
    all = all && in;
    any = any || (in && x.size() >= 3);
  }
  return all ? 2 : any ? 1 : 0;
}

}  // namespace

engine::World candidateWorld(const engine::World& w, std::string_view instruction,
                             std::size_t max_nodes) {
  const auto& nodes = w.scene.nodes();
  if (max_nodes == 0 || nodes.size() <= max_nodes) return w;
  const auto up = w.scene.containerMap();
  std::unordered_set<NodeId> keep;
  keep.reserve(max_nodes * 2);
  // A node and the containers above it (a containment cycle ends the walk).
  auto withContainers = [&](NodeId id) {
    for (std::size_t guard = 0; guard <= nodes.size(); ++guard) {
      if (!keep.insert(id).second && guard > 0) return;
      auto it = up.find(id);
      if (it == up.end()) return;
      id = it->second;
    }
  };
  // 1. floor, rooms, the robot's nodes.
  std::unordered_map<engine::ObjectUid, NodeId> by_uid;
  for (const auto& n : nodes) {
    if (n.uid != 0) by_uid.emplace(n.uid, n.id);
    if (n.type == engine::node_type::kFloor || n.type == engine::node_type::kRoom)
      keep.insert(n.id);
  }
  for (engine::Slot s : {engine::Slot::kNear, engine::Slot::kHeld, engine::Slot::kRoom}) {
    const Node& slot = w.robot.slot(s);
    if (slot.uid == 0) continue;
    if (auto it = by_uid.find(slot.uid); it != by_uid.end()) withContainers(it->second);
  }
  if (keep.size() > max_nodes)
    throw Error(Code::kTooLarge,
                fmt::format("the scene graph has {} nodes, and its floor, rooms and the robot's "
                            "nodes alone are {}; the planner takes at most {} "
                            "(PlannerOptions::max_nodes)",
                            nodes.size(), keep.size(), max_nodes));
  // Room for one more node with its containers (floor, room, large object).
  auto room = [&] { return keep.size() + 4 <= max_nodes; };
  // 2. what the instruction names, best matches first.
  const auto said_words = words(instruction);
  const std::unordered_set<std::string> said(said_words.begin(), said_words.end());
  for (int level : {2, 1})
    for (const auto& n : nodes)
      if (room() && !n.blank() && named(n, said) == level) withContainers(n.id);
  // 3. large objects, then small ones.
  for (std::string_view type : {engine::node_type::kLarge, engine::node_type::kSmall})
    for (const auto& n : nodes) {
      if (!room()) break;
      if (n.type == type) withContainers(n.id);
    }
  engine::World out;
  out.robot = w.robot;
  for (const auto& n : nodes)
    if (keep.count(n.id)) out.scene.addNode(n);
  for (const auto& e : w.scene.edges())
    if (keep.count(e.source) && keep.count(e.target)) out.scene.addEdge(e);
  return out;
}

}  // namespace sgdb::planner
