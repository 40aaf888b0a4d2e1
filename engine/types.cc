#include "engine/types.h"

#include <algorithm>
#include <charconv>
#include <limits>
#include <set>
#include <tuple>

#include <fmt/format.h>

#include "engine/containment.h"
#include "engine/error.h"

namespace sgdb::engine {

std::string_view codeName(Code c) {
  switch (c) {
    case Code::kInvalidArgument:
      return "invalid argument";
    case Code::kNotFound:
      return "not found";
    case Code::kBadInput:
      return "bad input";
    case Code::kPrecondition:
      return "precondition failed";
    case Code::kSchema:
      return "schema";
    case Code::kStorage:
      return "storage";
    case Code::kReadOnly:
      return "read-only";
    case Code::kFull:
      return "full";
    case Code::kBusy:
      return "busy";
    case Code::kModel:
      return "model";
    case Code::kTooLarge:
      return "too large";
    case Code::kTimeout:
      return "timeout";
    case Code::kInternal:
      return "internal";
  }
  return "unknown";
}

namespace {

std::vector<std::string> normOps(const std::vector<std::string>& ops) {
  std::vector<std::string> out;
  for (const auto& o : ops)
    if (!o.empty()) out.push_back(o);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

bool Node::hasOperation(std::string_view op) const {
  return std::find(operations.begin(), operations.end(), op) != operations.end();
}

bool Node::sameAs(const Node& o) const {
  return id == o.id && type == o.type && color == o.color && label == o.label && state == o.state &&
         position == o.position && normOps(operations) == normOps(o.operations);
}

const Node* SceneGraph::findNode(NodeId id) const {
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : &nodes_[it->second];
}

Node* SceneGraph::findNode(NodeId id) {
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : &nodes_[it->second];
}

const Node& SceneGraph::getNode(NodeId id) const {
  const Node* n = findNode(id);
  if (!n) throw Error(Code::kNotFound, fmt::format("scene graph has no node {}", id));
  return *n;
}

void SceneGraph::addNode(Node n) {
  if (hasNode(n.id)) throw Error(Code::kBadInput, fmt::format("duplicate node id {}", n.id));
  index_.emplace(n.id, nodes_.size());
  nodes_.push_back(std::move(n));
}

void SceneGraph::addEdge(Edge e) { edges_.push_back(std::move(e)); }

void SceneGraph::replaceNode(const Node& n) {
  Node* cur = findNode(n.id);
  if (!cur) throw Error(Code::kNotFound, fmt::format("scene graph has no node {}", n.id));
  *cur = n;
}

void SceneGraph::clear() {
  nodes_.clear();
  edges_.clear();
  index_.clear();
}

void SceneGraph::rebuildIndex() {
  index_.clear();
  for (std::size_t i = 0; i < nodes_.size(); ++i) index_.emplace(nodes_[i].id, i);
}

NodeId SceneGraph::maxNodeId() const {
  NodeId m = -1;
  for (const auto& n : nodes_) m = std::max(m, n.id);
  return m;
}

EdgeId SceneGraph::maxEdgeId() const {
  EdgeId m = -1;
  for (const auto& e : edges_) m = std::max(m, e.id);
  return m;
}

namespace {

// The other end's type for containment::Pick (nullptr when it is not in `g`).
struct TypeRef {
  std::string_view view;
  const std::string_view* of(const SceneGraph& g, NodeId id) {
    const Node* n = g.findNode(id);
    if (!n) return nullptr;
    view = n->type;
    return &view;
  }
};

}  // namespace

std::optional<NodeId> SceneGraph::containerOf(NodeId id) const {
  const Node* self = findNode(id);
  if (!self) return std::nullopt;
  containment::Pick pick(containment::rank(self->type));
  TypeRef t;
  for (const auto& e : edges_) {
    if (e.type != "in") continue;
    if (e.target == id)
      pick.consider(e.source, true, t.of(*this, e.source));
    else if (e.source == id)
      pick.consider(e.target, false, t.of(*this, e.target));
  }
  return pick.result();
}

std::unordered_map<NodeId, NodeId> SceneGraph::containerMap() const {
  std::unordered_map<NodeId, containment::Pick> picks;
  auto pickFor = [&](NodeId id) -> containment::Pick* {
    auto it = picks.find(id);
    if (it != picks.end()) return &it->second;
    const Node* self = findNode(id);
    if (!self) return nullptr;
    return &picks.emplace(id, containment::Pick(containment::rank(self->type))).first->second;
  };
  TypeRef t;
  for (const auto& e : edges_) {
    if (e.type != "in") continue;
    if (auto* p = pickFor(e.target)) p->consider(e.source, true, t.of(*this, e.source));
    if (e.source != e.target)
      if (auto* p = pickFor(e.source)) p->consider(e.target, false, t.of(*this, e.target));
  }
  std::unordered_map<NodeId, NodeId> out;
  out.reserve(picks.size());
  for (const auto& [id, p] : picks)
    if (auto c = p.result()) out.emplace(id, *c);
  return out;
}

std::optional<NodeId> SceneGraph::roomOf(NodeId id) const {
  const auto typeOf = [this](NodeId n) -> std::optional<std::string_view> {
    const Node* node = findNode(n);
    return node ? std::optional<std::string_view>(node->type) : std::nullopt;
  };
  return containment::roomOf(id, nodes_.size(), typeOf,
                             [this](NodeId n) { return containerOf(n); });
}

std::vector<NodeId> SceneGraph::contentsOf(NodeId id) const {
  std::vector<NodeId> out;
  for (const auto& e : edges_) {
    if (e.type != "in") continue;
    NodeId other = e.source == id ? e.target : (e.target == id ? e.source : -1);
    if (other < 0 || other == id) continue;
    auto c = containerOf(other);
    if (c && *c == id) out.push_back(other);
  }
  return out;
}

bool SceneGraph::sameAs(const SceneGraph& o) const {
  if (nodes_.size() != o.nodes_.size()) return false;
  for (const auto& n : nodes_) {
    const Node* m = o.findNode(n.id);
    if (!m || !n.sameAs(*m)) return false;
  }
  using Key = std::tuple<NodeId, std::string, NodeId>;
  std::set<Key> a, b;
  for (const auto& e : edges_) a.emplace(e.source, e.type, e.target);
  for (const auto& e : o.edges_) b.emplace(e.source, e.type, e.target);
  return a == b;
}

std::string_view slotName(Slot s) {
  switch (s) {
    case Slot::kRobot:
      return "robot";
    case Slot::kNear:
      return "near";
    case Slot::kHeld:
      return "held";
    case Slot::kRoom:
      return "room";
  }
  return "?";
}

RobotGraph::RobotGraph() {
  for (int i = 0; i < kSlotCount; ++i) slots[i].id = i;
  slots[0].type = std::string(node_type::kRobot);
}

bool RobotGraph::sameAs(const RobotGraph& o) const {
  for (int i = 0; i < kSlotCount; ++i)
    if (!slots[i].sameAs(o.slots[i])) return false;
  return true;
}

const std::array<Edge, 4>& RobotGraph::fixedEdges() {
  static const std::array<Edge, 4> kEdges = {{
      {0, "near", 1, 0, ""},
      {1, "grasp", 0, 2, ""},
      {2, "in", 0, 3, ""},
      {3, "in", 1, 3, ""},
  }};
  return kEdges;
}

// ---- Subtasks ----------------------------------------------------------------

namespace {
constexpr std::array<std::string_view, kActionCount> kActionNames = {
    "move", "pick", "place_to", "RevOpen", "RevClose", "LongOpen", "LongClose", "finish"};
}

std::string_view actionName(Action a) { return kActionNames[static_cast<int>(a)]; }

std::optional<Action> parseAction(std::string_view s) {
  for (int i = 0; i < kActionCount; ++i)
    if (kActionNames[i] == s) return static_cast<Action>(i);
  return std::nullopt;
}

Subtask Subtask::parse(std::string_view text) {
  auto fail = [&](std::string_view why) {
    return Error(Code::kBadInput, fmt::format("bad subtask \"{}\": {}", text, why));
  };
  auto trim = [](std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() &&
           (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n'))
      s.remove_suffix(1);
    return s;
  };
  std::string_view t = trim(text);
  auto sp = t.find(' ');
  if (sp == std::string_view::npos) throw fail("expected ACTION LABEL ID");
  std::string_view act = t.substr(0, sp);
  auto a = parseAction(act);
  if (!a)
    throw fail(
        fmt::format("unknown action '{}' (expected one of move pick place_to RevOpen "
                    "RevClose LongOpen LongClose finish)",
                    act));
  std::string_view rest = trim(t.substr(sp + 1));
  auto last = rest.rfind(' ');
  if (last == std::string_view::npos) throw fail("expected ACTION LABEL ID");
  std::string_view label = trim(rest.substr(0, last));
  std::string_view idtxt = rest.substr(last + 1);
  // A node id is decimal digits only: no sign ("-0" is not node 0), no
  // leading zeros, and no wrap-around past the id type's range.
  NodeId id = 0;
  if (idtxt.empty() || idtxt.find_first_not_of("0123456789") != std::string_view::npos ||
      (idtxt.size() > 1 && idtxt.front() == '0'))
    throw fail(fmt::format("'{}' is not a node id (decimal digits, no sign)", idtxt));
  auto [p, ec] = std::from_chars(idtxt.data(), idtxt.data() + idtxt.size(), id);
  if (ec == std::errc::result_out_of_range)
    throw fail(fmt::format("node id {} is out of range (at most {})", idtxt,
                           std::numeric_limits<NodeId>::max()));
  if (ec != std::errc() || p != idtxt.data() + idtxt.size())
    throw fail(fmt::format("'{}' is not a node id", idtxt));
  if (label.empty()) throw fail("missing label");
  Subtask s;
  s.action = *a;
  s.label = std::string(label);
  s.object = id;
  return s;
}

std::string Subtask::str() const {
  return fmt::format("{} {} {}", actionName(action), label, object);
}

// ---- Change sets ---------------------------------------------------------------

ChangeSet diffWorlds(const World& a, const World& b) {
  ChangeSet cs;
  for (const auto& n : a.scene.nodes()) {
    const Node* m = b.scene.findNode(n.id);
    if (!m)
      cs.nodes.push_back({n, std::nullopt});
    else if (!n.sameAs(*m) || n.uid != m->uid || n.attr_mask != m->attr_mask)
      cs.nodes.push_back({n, *m});
  }
  for (const auto& m : b.scene.nodes())
    if (!a.scene.hasNode(m.id)) cs.nodes.push_back({std::nullopt, m});
  auto key = [](const Edge& e) { return std::tuple(e.id, e.type, e.source, e.target, e.label); };
  std::set<decltype(key(Edge{}))> ea, eb;
  for (const auto& e : a.scene.edges()) ea.insert(key(e));
  for (const auto& e : b.scene.edges()) eb.insert(key(e));
  for (const auto& e : a.scene.edges())
    if (!eb.count(key(e))) cs.edges_removed.push_back(e);
  for (const auto& e : b.scene.edges())
    if (!ea.count(key(e))) cs.edges_added.push_back(e);
  for (int i = 0; i < kSlotCount; ++i) {
    const Node& x = a.robot.slots[i];
    const Node& y = b.robot.slots[i];
    if (!x.sameAs(y) || x.uid != y.uid || x.attr_mask != y.attr_mask)
      cs.robot_slots.push_back({x, y});
  }
  return cs;
}

}  // namespace sgdb::engine
