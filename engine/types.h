// Vocabulary of sgdb: ids, scene-graph and robot-graph types, subtasks and
// change sets.  Plain value types; no I/O, no SQLite, no LibTorch.
//
// The model follows the GRID dataset (see docs/grid-format.md):
//   scene graph  = a tree of `in` edges floor -> rooms -> large -> small objects
//   robot graph  = four slots: robot, near, held, room
//   subtask      = <action, object-id> written `ACTION LABEL ID`
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace sgdb::engine {

using NodeId = std::int64_t;
using EdgeId = std::int64_t;
using StageIndex = std::int32_t;
// Stable identity of a physical object across pick/place (GRID re-numbers a
// placed object; its ObjectUid stays).  0 = no object (blank or robot slot empty).
using ObjectUid = std::int64_t;

inline constexpr NodeId kFloorId = 0;

// Node types used by GRID.  Stored as strings so unknown types survive a round trip.
namespace node_type {
inline constexpr std::string_view kBlank = "";
inline constexpr std::string_view kFloor = "floor";
inline constexpr std::string_view kRoom = "room";
inline constexpr std::string_view kLarge = "large_object";
inline constexpr std::string_view kSmall = "small_object";
inline constexpr std::string_view kRobot = "robot";
}  // namespace node_type

// Which attribute keys were present in the source file (for a faithful export).
// A missing attribute reads as empty everywhere else.
enum AttrBits : std::uint8_t {
  kAttrColor = 1,
  kAttrLabel = 2,
  kAttrPosition = 4,
  kAttrOperation = 8,
  kAttrState = 16,
  kAttrAll = 31,
};

struct Node {
  NodeId id = 0;
  std::string type;
  std::string color;
  std::string label;
  std::string state;                    // revolute_open ... or ""
  std::vector<std::string> operations;  // pick place_to revolute_open ...
  std::vector<double> position;
  std::uint8_t attr_mask = kAttrAll;
  ObjectUid uid = 0;  // not part of GRID files; assigned by the store / updater

  bool blank() const { return type.empty(); }
  bool hasOperation(std::string_view op) const;
  // Equality under grid-format.md's normalised comparison (uid and mask ignored).
  bool sameAs(const Node& o) const;
};

struct Edge {
  EdgeId id = 0;
  std::string type;  // "in" in scene graphs
  NodeId source = 0;
  NodeId target = 0;
  std::string label;
};

// A scene graph: nodes and edges in file order, with an id index.
class SceneGraph {
 public:
  std::string version = "1.0";  // the file's "version" ("" = absent)

  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<Edge>& edges() const { return edges_; }

  bool hasNode(NodeId id) const { return index_.count(id) != 0; }
  const Node* findNode(NodeId id) const;  // nullptr when absent
  Node* findNode(NodeId id);
  const Node& getNode(NodeId id) const;  // throws Error(kNotFound)

  // REQUIRES: no node with n.id yet (throws Error(kBadInput) otherwise).
  void addNode(Node n);
  void addEdge(Edge e);
  // Replaces the node with the same id. REQUIRES: hasNode(n.id).
  void replaceNode(const Node& n);
  void clear();

  NodeId maxNodeId() const;  // -1 when empty
  EdgeId maxEdgeId() const;  // -1 when empty

  // The container of `id`: the source of the blueprint-direction `in` edge
  // whose target is id, or the target of a placed edge (source == id).
  // nullopt for the floor or an unattached node.
  std::optional<NodeId> containerOf(NodeId id) const;
  // containerOf for every node that has a container, in one pass over the edges.
  std::unordered_map<NodeId, NodeId> containerMap() const;
  // Follow containers up to the room; nullopt when there is none.
  std::optional<NodeId> roomOf(NodeId id) const;
  // Nodes directly contained by `id`.
  std::vector<NodeId> contentsOf(NodeId id) const;

  // Normalised equality (grid-format.md): node tuples and (source,type,target) edge sets.
  bool sameAs(const SceneGraph& o) const;

 private:
  void rebuildIndex();
  std::vector<Node> nodes_;
  std::vector<Edge> edges_;
  std::unordered_map<NodeId, std::size_t> index_;
};

// The robot graph: always four slots and the same four edges.
enum class Slot : int { kRobot = 0, kNear = 1, kHeld = 2, kRoom = 3 };
inline constexpr int kSlotCount = 4;
std::string_view slotName(Slot s);

struct RobotGraph {
  std::array<Node, kSlotCount> slots;  // slots[i].id == i

  RobotGraph();
  Node& slot(Slot s) { return slots[static_cast<int>(s)]; }
  const Node& slot(Slot s) const { return slots[static_cast<int>(s)]; }
  bool holding() const { return !slot(Slot::kHeld).blank(); }
  bool sameAs(const RobotGraph& o) const;
  // The fixed edges: 1 near 0, 0 grasp 2, 0 in 3, 1 in 3.
  static const std::array<Edge, 4>& fixedEdges();
};

// Robot + scene at one stage.
struct World {
  RobotGraph robot;
  SceneGraph scene;
};

// ---- Subtasks ----------------------------------------------------------------

enum class Action : int {
  kMove = 0,
  kPick,
  kPlaceTo,
  kRevOpen,
  kRevClose,
  kLongOpen,
  kLongClose,
  kFinish,
};
inline constexpr int kActionCount = 8;
std::string_view actionName(Action a);  // "move", "place_to", "RevOpen", ...
std::optional<Action> parseAction(std::string_view s);

struct Subtask {
  Action action = Action::kFinish;
  std::string label;  // the node's label (or type for the floor)
  NodeId object = kFloorId;

  // "ACTION LABEL ID"; label may contain spaces.  Throws Error(kBadInput) with
  // the offending text on anything else.
  static Subtask parse(std::string_view text);
  std::string str() const;
  bool operator==(const Subtask& o) const {
    return action == o.action && object == o.object && label == o.label;
  }
};

struct Task {
  std::int64_t id = 0;  // the dataset's task id (K in scene.N.instr.K)
  std::string type;     // e.g. move_pick_place_to_finish
  std::string instruction;
  std::vector<Subtask> subtasks;  // ground truth ("low")
};

// ---- Change sets ---------------------------------------------------------------

struct NodeChange {
  std::optional<Node> before;  // nullopt = added
  std::optional<Node> after;   // nullopt = removed
};

struct ChangeSet {
  std::vector<NodeChange> nodes;  // scene nodes added / changed / removed
  std::vector<Edge> edges_added;
  std::vector<Edge> edges_removed;
  std::vector<NodeChange> robot_slots;  // robot slots changed (before/after both set)

  bool empty() const {
    return nodes.empty() && edges_added.empty() && edges_removed.empty() && robot_slots.empty();
  }
};

// The change from `a` to `b` (by node id, edge id and slot).
ChangeSet diffWorlds(const World& a, const World& b);

}  // namespace sgdb::engine
