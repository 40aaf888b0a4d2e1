#include "engine/effects.h"

#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "engine/error.h"

namespace sgdb::engine {

namespace {

constexpr std::string_view kRevOpen = "revolute_open";
constexpr std::string_view kRevClose = "revolute_close";
constexpr std::string_view kLongOpen = "longitudinal_open";
constexpr std::string_view kLongClose = "longitudinal_close";

bool isClosed(const Node& n) { return n.state == kRevClose || n.state == kLongClose; }

std::string nodeLabelForSubtask(const Node& n) { return n.label.empty() ? n.type : n.label; }

// What state an open/close action sets, and the operation it needs.
struct Joint {
  std::string_view op;  // operation the node must offer
  std::string_view new_state;
  std::string_view from_state;  // the state it must be in before
};

Joint jointOf(Action a) {
  switch (a) {
    case Action::kRevOpen:
      return {kRevOpen, kRevOpen, kRevClose};
    case Action::kRevClose:
      return {kRevClose, kRevClose, kRevOpen};
    case Action::kLongOpen:
      return {kLongOpen, kLongOpen, kLongClose};
    case Action::kLongClose:
      return {kLongClose, kLongClose, kLongOpen};
    default:
      return {"", "", ""};
  }
}

// "grid": the preconditions the GRID data itself keeps (known node, not blank,
// operation offered, hand full/empty, joint in the other state, robot near the
// object it picks or opens).  "strict": also refuses to pick from, or place
// into, a closed container (the GRID data does both).
class GridProfile final : public EffectProfile {
 public:
  explicit GridProfile(bool strict) : strict_(strict) {}
  std::string_view name() const override { return strict_ ? "strict" : "grid"; }

  std::vector<std::string> violations(const World& w, const Subtask& s) const override {
    std::vector<std::string> v;
    if (s.action == Action::kFinish) return v;
    const Node* x = w.scene.findNode(s.object);
    if (!x) {
      v.push_back(fmt::format("node {} does not exist in this stage", s.object));
      return v;
    }
    if (x->blank()) {
      v.push_back(fmt::format("node {} is blank in this stage (its object was picked up)", x->id));
      return v;
    }
    if (nodeLabelForSubtask(*x) != s.label)
      v.push_back(fmt::format("node {} is labelled '{}', not '{}'", x->id, nodeLabelForSubtask(*x),
                              s.label));
    const RobotGraph& r = w.robot;
    const Node& near = r.slot(Slot::kNear);
    auto container = w.scene.containerOf(x->id);
    const Node* cont = container ? w.scene.findNode(*container) : nullptr;
    auto nearIs = [&](const Node* n) { return n && near.uid != 0 && n->uid == near.uid; };
    switch (s.action) {
      case Action::kMove:
        if (x->type == node_type::kFloor || x->type == node_type::kRoom)
          v.push_back(
              fmt::format("cannot move to the {} itself; move to an object in it", x->type));
        else if (!w.scene.roomOf(x->id))
          v.push_back(fmt::format("node {} is in no room", x->id));
        break;
      case Action::kPick:
        if (!x->hasOperation("pick"))
          v.push_back(fmt::format("node {} ({}) cannot be picked", x->id, x->label));
        if (r.holding())
          v.push_back(fmt::format("the robot already holds '{}'", r.slot(Slot::kHeld).label));
        if (strict_ && cont && isClosed(*cont))
          v.push_back(fmt::format("its container {} ({}) is closed", cont->id, cont->label));
        if (near.uid != 0 && !nearIs(x) && !nearIs(cont))
          v.push_back(fmt::format("the robot is not near node {} or its container", x->id));
        break;
      case Action::kPlaceTo:
        if (!x->hasOperation("place_to"))
          v.push_back(fmt::format("nothing can be placed on node {} ({})", x->id, x->label));
        if (!r.holding()) v.push_back("the robot holds nothing to place");
        if (strict_ && isClosed(*x))
          v.push_back(fmt::format("node {} ({}) is closed", x->id, x->label));
        break;
      case Action::kRevOpen:
      case Action::kRevClose:
      case Action::kLongOpen:
      case Action::kLongClose: {
        Joint j = jointOf(s.action);
        if (!x->hasOperation(j.op))
          v.push_back(fmt::format("node {} ({}) does not support {}", x->id, x->label, j.op));
        else if (x->state != j.from_state)
          v.push_back(fmt::format("node {} ({}) is '{}', not '{}'", x->id, x->label,
                                  x->state.empty() ? "without state" : x->state, j.from_state));
        if (near.uid != 0 && !nearIs(x))
          v.push_back(fmt::format("the robot is not near node {}", x->id));
        break;
      }
      case Action::kFinish:
        break;
    }
    return v;
  }

  void applyUnchecked(World& w, const Subtask& s) const override {
    if (s.action == Action::kFinish) return;
    Node* x = w.scene.findNode(s.object);
    if (!x)
      throw Error(Code::kPrecondition,
                  fmt::format("{}: node {} does not exist in this stage", s.str(), s.object));
    RobotGraph& r = w.robot;
    switch (s.action) {
      case Action::kMove: {
        r.slot(Slot::kNear) = slotCopy(*x, Slot::kNear);
        auto room = w.scene.roomOf(x->id);
        r.slot(Slot::kRoom) =
            room ? slotCopy(w.scene.getNode(*room), Slot::kRoom) : slotCopy(Node{}, Slot::kRoom);
        break;
      }
      case Action::kPick: {
        r.slot(Slot::kHeld) = slotCopy(*x, Slot::kHeld);
        auto c = w.scene.containerOf(x->id);
        const Node* cont = c ? w.scene.findNode(*c) : nullptr;
        Node& near = r.slot(Slot::kNear);
        if (cont && !cont->state.empty()) {
          near = slotCopy(*cont, Slot::kNear);
        } else {
          near.color.clear();
          near.label.clear();
          near.uid = 0;
        }
        Node blank;
        blank.id = x->id;
        blank.attr_mask = kAttrColor | kAttrLabel | kAttrOperation | kAttrPosition;
        *x = blank;
        break;
      }
      case Action::kPlaceTo: {
        const Node& held = r.slot(Slot::kHeld);
        Node placed;
        placed.id = w.scene.maxNodeId() + 1;
        placed.type = held.type;
        placed.color = held.color;
        placed.label = held.label;
        placed.attr_mask = kAttrColor | kAttrLabel;
        placed.uid = held.uid;
        Edge e;
        e.id = w.scene.maxEdgeId() + 1;
        e.type = "in";
        e.source = placed.id;
        e.target = x->id;
        Node near = slotCopy(*x, Slot::kNear);  // copy before addNode invalidates x
        w.scene.addNode(std::move(placed));
        w.scene.addEdge(std::move(e));
        r.slot(Slot::kHeld) = slotCopy(Node{}, Slot::kHeld);
        r.slot(Slot::kNear) = std::move(near);
        break;
      }
      case Action::kRevOpen:
      case Action::kRevClose:
      case Action::kLongOpen:
      case Action::kLongClose:
        x->state = std::string(jointOf(s.action).new_state);
        x->attr_mask |= kAttrState;
        r.slot(Slot::kNear) = slotCopy(*x, Slot::kNear);
        break;
      case Action::kFinish:
        break;
    }
  }

 private:
  bool strict_;
};

}  // namespace

Node slotCopy(const Node& n, Slot slot) {
  Node c = n;
  c.id = static_cast<NodeId>(slot);
  return c;
}

const EffectProfile& profile(std::string_view name) {
  static const GridProfile kGrid(false);
  static const GridProfile kStrict(true);
  if (name == kGrid.name()) return kGrid;
  if (name == kStrict.name()) return kStrict;
  throw Error(Code::kInvalidArgument,
              fmt::format("unknown effect profile '{}' (known: grid, strict)", name));
}

std::vector<std::string> profileNames() { return {"grid", "strict"}; }

namespace {

// A node that is, following containers up, its own container: what applying a
// subtask without its preconditions can make (pick the floor, place a room).
std::optional<NodeId> containmentCycle(const SceneGraph& g) {
  const auto up = g.containerMap();
  std::unordered_map<NodeId, int> state;  // 1 on the current path, 2 done
  for (const auto& [start, c] : up) {
    (void)c;
    std::vector<NodeId> path;
    NodeId cur = start;
    while (true) {
      auto st = state.find(cur);
      if (st != state.end()) {
        if (st->second == 1) return cur;
        break;
      }
      state[cur] = 1;
      path.push_back(cur);
      auto it = up.find(cur);
      if (it == up.end()) break;
      cur = it->second;
    }
    for (NodeId n : path) state[n] = 2;
  }
  return std::nullopt;
}

}  // namespace

void checkFinishArguments(const Subtask& s) {
  if (s.action == Action::kFinish && (s.object != kFloorId || s.label != node_type::kFloor))
    throw Error(Code::kInvalidArgument,
                fmt::format("{}: finish takes no object; it is written \"finish {} {}\"", s.str(),
                            node_type::kFloor, kFloorId));
}

ChangeSet apply(World& w, const Subtask& s, const EffectProfile& p, ApplyOptions opt) {
  checkFinishArguments(s);
  if (opt.check_preconditions) {
    auto v = p.violations(w, s);
    if (!v.empty()) {
      std::string msg = fmt::format("cannot {}: ", s.str());
      for (std::size_t i = 0; i < v.size(); ++i) msg += (i ? "; " : "") + v[i];
      throw Error(Code::kPrecondition, msg);
    }
  }
  World next = w;
  p.applyUnchecked(next, s);
  // Even unchecked, a subtask may not make the scene contain itself.
  if (s.action == Action::kPick || s.action == Action::kPlaceTo)
    if (auto n = containmentCycle(next.scene))
      throw Error(Code::kPrecondition,
                  fmt::format("cannot {}: it would put node {} inside itself (a containment cycle)",
                              s.str(), *n));
  ChangeSet cs = diffWorlds(w, next);
  w = std::move(next);
  return cs;
}

World startWorld(const SceneGraph& blueprint, std::optional<NodeId> near,
                 std::optional<NodeId> holding) {
  World w;
  w.scene = blueprint;
  if (near) {
    const Node* n = w.scene.findNode(*near);
    if (!n || n->blank() || n->type == node_type::kFloor || n->type == node_type::kRoom)
      throw Error(
          Code::kInvalidArgument,
          fmt::format("the robot cannot start near node {}: not an object of the scene", *near));
    auto room = w.scene.roomOf(*near);
    if (!room) throw Error(Code::kInvalidArgument, fmt::format("node {} is in no room", *near));
    w.robot.slot(Slot::kNear) = slotCopy(*n, Slot::kNear);
    w.robot.slot(Slot::kRoom) = slotCopy(w.scene.getNode(*room), Slot::kRoom);
  }
  if (holding) {
    const Node* h = w.scene.findNode(*holding);
    if (!h || !h->hasOperation("pick"))
      throw Error(
          Code::kInvalidArgument,
          fmt::format("the robot cannot start holding node {}: not a pickable object", *holding));
    if (near && *near == *holding)
      throw Error(Code::kInvalidArgument, "the robot cannot start near what it holds");
    w.robot.slot(Slot::kHeld) = slotCopy(*h, Slot::kHeld);
    Node blank;
    blank.id = h->id;
    blank.attr_mask = kAttrColor | kAttrLabel;
    w.scene.replaceNode(blank);
  }
  return w;
}

Subtask makeSubtask(const World& w, Action action, NodeId id) {
  Subtask s;
  s.action = action;
  s.object = id;
  if (action == Action::kFinish) {
    s.object = kFloorId;
    s.label = std::string(node_type::kFloor);
    return s;
  }
  const Node* n = w.scene.findNode(id);
  s.label = n ? nodeLabelForSubtask(*n) : std::string();
  return s;
}

}  // namespace sgdb::engine
