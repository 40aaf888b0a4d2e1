// sgdb._core: the vocabulary types (engine/types.h) as Python classes, and
// the updater on plain worlds (engine/effects.h).
#include <fmt/format.h>

#include <sstream>

#include "engine/effects.h"
#include "engine/goal.h"
#include "engine/grid_json.h"
#include "engine/types.h"
#include "python/bindings.h"

namespace sgdb::python {
namespace {

using namespace engine;

std::string nodeRepr(const Node& n) {
  if (n.blank()) return fmt::format("Node({}, blank)", n.id);
  std::string s = fmt::format("Node({}, {}, '{}'", n.id, n.type, n.label);
  if (!n.color.empty()) s += fmt::format(", color='{}'", n.color);
  if (!n.state.empty()) s += fmt::format(", state='{}'", n.state);
  return s + ")";
}

std::string actionOf(const Subtask& s) { return std::string(actionName(s.action)); }

Action actionFrom(const std::string& name) {
  auto a = parseAction(name);
  if (!a) throw Error(Code::kInvalidArgument, fmt::format("unknown action '{}'", name));
  return *a;
}

// A subtask given as "ACTION LABEL ID" text or as a Subtask.
Subtask toSubtask(const py::handle& h) {
  if (py::isinstance<py::str>(h)) return Subtask::parse(h.cast<std::string>());
  return h.cast<Subtask>();
}

py::object nodeOrNone(const std::optional<Node>& n) { return n ? py::cast(*n) : py::none(); }

}  // namespace

void bindTypes(py::module_& m) {
  py::class_<Node>(m, "Node",
                   "A scene-graph node (or a robot slot): id, type ('floor', 'room', "
                   "'large_object', 'small_object', 'robot', '' for blank), color, label, "
                   "state, operations, position, and uid (the object's identity across "
                   "stages; GRID re-numbers a placed object).")
      .def(py::init([](NodeId id, std::string type, std::string label, std::string color,
                       std::string state, std::vector<std::string> operations,
                       std::vector<double> position) {
             Node n;
             n.id = id;
             n.type = std::move(type);
             n.label = std::move(label);
             n.color = std::move(color);
             n.state = std::move(state);
             n.operations = std::move(operations);
             n.position = std::move(position);
             return n;
           }),
           py::arg("id"), py::arg("type") = "", py::arg("label") = "", py::arg("color") = "",
           py::arg("state") = "", py::arg("operations") = std::vector<std::string>{},
           py::arg("position") = std::vector<double>{})
      .def_readwrite("id", &Node::id)
      .def_readwrite("type", &Node::type)
      .def_readwrite("color", &Node::color)
      .def_readwrite("label", &Node::label)
      .def_readwrite("state", &Node::state)
      .def_readwrite("operations", &Node::operations)
      .def_readwrite("position", &Node::position)
      .def_readwrite("uid", &Node::uid)
      .def_property_readonly("blank", &Node::blank,
                             "True for GRID's left-behind node of a picked object")
      .def("has_operation", &Node::hasOperation, py::arg("op"))
      .def("same_as", &Node::sameAs, py::arg("other"),
           "Equality as GRID's comparison counts it (uid ignored).")
      .def("__eq__", [](const Node& a, const Node& b) { return a.sameAs(b) && a.uid == b.uid; })
      .def("__repr__", &nodeRepr);

  py::class_<Edge>(m, "Edge", "An edge: id, type ('in' in scene graphs), source, target, label.")
      .def(py::init(
               [](EdgeId id, NodeId source, NodeId target, std::string type, std::string label) {
                 return Edge{id, std::move(type), source, target, std::move(label)};
               }),
           py::arg("id"), py::arg("source"), py::arg("target"), py::arg("type") = "in",
           py::arg("label") = "")
      .def_readwrite("id", &Edge::id)
      .def_readwrite("type", &Edge::type)
      .def_readwrite("source", &Edge::source)
      .def_readwrite("target", &Edge::target)
      .def_readwrite("label", &Edge::label)
      .def("__repr__", [](const Edge& e) {
        return fmt::format("Edge({}: {} {} {})", e.id, e.source, e.type, e.target);
      });

  py::class_<SceneGraph>(m, "SceneGraph",
                         "A scene graph: nodes and edges in file order (a tree of `in` "
                         "edges floor -> rooms -> large -> small objects).")
      .def(py::init<>())
      .def_static(
          "from_json",
          [](const std::string& text, const std::string& where) {
            return grid::parseSceneGraph(text, where);
          },
          py::arg("text"), py::arg("where") = "<json>",
          "Parses a GRID scene-graph file's text; raises BadInputError naming `where`.")
      .def_static(
          "read", [](const std::string& path) { return grid::readSceneGraph(path); },
          py::arg("path"), "Reads a GRID scene-graph file.")
      .def("to_json", &grid::dumpSceneGraph,
           "The GRID file text (the authors' layout, byte for byte).")
      .def_readwrite("version", &SceneGraph::version)
      .def_property_readonly("nodes", &SceneGraph::nodes, "The nodes, in file order (copies).")
      .def_property_readonly("edges", &SceneGraph::edges, "The edges, in file order (copies).")
      .def("has_node", &SceneGraph::hasNode, py::arg("id"))
      .def(
          "find_node",
          [](const SceneGraph& g, NodeId id) -> py::object {
            const Node* n = g.findNode(id);
            return n ? py::cast(*n) : py::none();
          },
          py::arg("id"), "The node with this id, or None.")
      .def(
          "node", [](const SceneGraph& g, NodeId id) { return g.getNode(id); }, py::arg("id"),
          "The node with this id; raises NotFoundError.")
      .def("add_node", &SceneGraph::addNode, py::arg("node"))
      .def("add_edge", &SceneGraph::addEdge, py::arg("edge"))
      .def("replace_node", &SceneGraph::replaceNode, py::arg("node"))
      .def("container_of", &SceneGraph::containerOf, py::arg("id"),
           "The id of the node that contains `id`, or None (floor, unattached).")
      .def("room_of", &SceneGraph::roomOf, py::arg("id"), "The id of the room of `id`, or None.")
      .def("contents_of", &SceneGraph::contentsOf, py::arg("id"), "Ids directly inside `id`.")
      .def("same_as", &SceneGraph::sameAs, py::arg("other"))
      .def("__len__", [](const SceneGraph& g) { return g.nodes().size(); })
      .def("__contains__", &SceneGraph::hasNode)
      .def("__repr__", [](const SceneGraph& g) {
        return fmt::format("SceneGraph({} nodes, {} edges)", g.nodes().size(), g.edges().size());
      });

  py::class_<RobotGraph>(m, "RobotGraph",
                         "The robot graph: four slots (robot, near, held, room), each a "
                         "Node (blank when empty).")
      .def(py::init<>())
      .def_static(
          "from_json",
          [](const std::string& text, const std::string& where) {
            return grid::parseRobotGraph(text, where);
          },
          py::arg("text"), py::arg("where") = "<json>")
      .def_static(
          "read", [](const std::string& path) { return grid::readRobotGraph(path); },
          py::arg("path"))
      .def("to_json", &grid::dumpRobotGraph, "The GRID robot-graph file text.")
      .def_property(
          "robot", [](const RobotGraph& r) { return r.slot(Slot::kRobot); },
          [](RobotGraph& r, const Node& n) { r.slot(Slot::kRobot) = n; })
      .def_property(
          "near", [](const RobotGraph& r) { return r.slot(Slot::kNear); },
          [](RobotGraph& r, const Node& n) { r.slot(Slot::kNear) = n; })
      .def_property(
          "held", [](const RobotGraph& r) { return r.slot(Slot::kHeld); },
          [](RobotGraph& r, const Node& n) { r.slot(Slot::kHeld) = n; })
      .def_property(
          "room", [](const RobotGraph& r) { return r.slot(Slot::kRoom); },
          [](RobotGraph& r, const Node& n) { r.slot(Slot::kRoom) = n; })
      .def_property_readonly("holding", &RobotGraph::holding)
      .def_property_readonly(
          "slots",
          [](const RobotGraph& r) { return std::vector<Node>(r.slots.begin(), r.slots.end()); })
      .def("same_as", &RobotGraph::sameAs, py::arg("other"))
      .def("__repr__", [](const RobotGraph& r) {
        auto show = [](const Node& n) {
          return n.blank() ? std::string("-") : fmt::format("{} {}", n.label, n.id);
        };
        return fmt::format("RobotGraph(near={}, held={}, room={})", show(r.slot(Slot::kNear)),
                           show(r.slot(Slot::kHeld)), show(r.slot(Slot::kRoom)));
      });

  py::class_<World>(m, "World", "The robot graph and the scene graph of one stage.")
      .def(py::init([](const RobotGraph& r, const SceneGraph& s) {
             return World{r, s};
           }),
           py::arg("robot") = RobotGraph{}, py::arg("scene") = SceneGraph{})
      .def_readwrite("robot", &World::robot)
      .def_readwrite("scene", &World::scene)
      .def("copy", [](const World& w) { return w; })
      .def("__repr__", [](const World& w) {
        return fmt::format("World({} nodes, {} edges)", w.scene.nodes().size(),
                           w.scene.edges().size());
      });

  py::class_<Subtask>(m, "Subtask", "One step <action, object>, written 'ACTION LABEL ID'.")
      .def(py::init([](const std::string& action, std::string label, NodeId object) {
             return Subtask{actionFrom(action), std::move(label), object};
           }),
           py::arg("action"), py::arg("label"), py::arg("object"))
      .def_static("parse", &Subtask::parse, py::arg("text"),
                  "Parses 'ACTION LABEL ID'; raises BadInputError naming the text.")
      .def_property("action", &actionOf,
                    [](Subtask& s, const std::string& a) { s.action = actionFrom(a); })
      .def_readwrite("label", &Subtask::label)
      .def_readwrite("object", &Subtask::object)
      .def("__str__", &Subtask::str)
      .def("__repr__", [](const Subtask& s) { return fmt::format("Subtask('{}')", s.str()); })
      .def("__eq__", [](const Subtask& a, const Subtask& b) { return a == b; })
      .def("__hash__", [](const Subtask& s) { return py::hash(py::str(s.str())); });

  py::class_<Task>(m, "Task", "A dataset task: id, type, instruction, ground-truth subtasks.")
      .def_readonly("id", &Task::id)
      .def_readonly("type", &Task::type)
      .def_readonly("instruction", &Task::instruction)
      .def_readonly("subtasks", &Task::subtasks)
      .def("__repr__",
           [](const Task& t) { return fmt::format("Task({}, '{}')", t.id, t.instruction); });

  py::class_<ChangeSet>(m, "ChangeSet",
                        "What changed between two worlds: nodes as (before, after) pairs "
                        "(None before = added, None after = removed), edges added and "
                        "removed, robot slots changed.")
      .def_property_readonly(
          "nodes",
          [](const ChangeSet& c) {
            py::list out;
            for (const auto& n : c.nodes)
              out.append(py::make_tuple(nodeOrNone(n.before), nodeOrNone(n.after)));
            return out;
          })
      .def_readonly("edges_added", &ChangeSet::edges_added)
      .def_readonly("edges_removed", &ChangeSet::edges_removed)
      .def_property_readonly(
          "robot_slots",
          [](const ChangeSet& c) {
            py::list out;
            for (const auto& n : c.robot_slots)
              out.append(py::make_tuple(nodeOrNone(n.before), nodeOrNone(n.after)));
            return out;
          })
      .def("empty", &ChangeSet::empty)
      .def("__bool__", [](const ChangeSet& c) { return !c.empty(); })
      .def("__repr__", [](const ChangeSet& c) {
        return fmt::format("ChangeSet({} nodes, +{} -{} edges, {} robot slots)", c.nodes.size(),
                           c.edges_added.size(), c.edges_removed.size(), c.robot_slots.size());
      });

  m.def("diff", &diffWorlds, py::arg("a"), py::arg("b"),
        "The change from world `a` to world `b` (by node id, edge id and slot).");
  m.def(
      "violations",
      [](const World& w, const py::handle& s, const std::string& profile) {
        return engine::profile(profile).violations(w, toSubtask(s));
      },
      py::arg("world"), py::arg("subtask"), py::arg("profile") = "grid",
      "Every violated precondition of `subtask` in `world`, as sentences (empty: executable).");
  m.def(
      "apply",
      [](World& w, const py::handle& s, bool check, const std::string& profile) {
        return engine::apply(w, toSubtask(s), engine::profile(profile),
                             ApplyOptions{.check_preconditions = check});
      },
      py::arg("world"), py::arg("subtask"), py::arg("check") = true, py::arg("profile") = "grid",
      "Applies `subtask` to `world` in place (no database) and returns the ChangeSet; "
      "raises PreconditionError, leaving `world` unchanged, when a precondition fails.");
  m.def(
      "start_world",
      [](const SceneGraph& blueprint, std::optional<NodeId> near, std::optional<NodeId> holding) {
        return startWorld(blueprint, near, holding);
      },
      py::arg("blueprint"), py::arg("near") = py::none(), py::arg("holding") = py::none(),
      "A stage 0 for a blueprint: the robot near node `near` (and in its room), "
      "optionally holding node `holding`.");
  m.def("parse_tasks", &grid::parseTasks, py::arg("text"), py::arg("where") = "<json>",
        "Parses a GRID scene.N.instr.json file's text into Tasks.");
  m.attr("ACTIONS") = [] {
    py::list a;
    for (int i = 0; i < kActionCount; ++i)
      a.append(std::string(actionName(static_cast<Action>(i))));
    return a;
  }();
}

}  // namespace sgdb::python

namespace sgdb::python {

void bindGoals(py::module_& m) {
  using namespace engine;
  py::class_<Goal>(m, "Goal",
                   "What a task must reach, as facts over the node ids of a reference world "
                   "(engine/goal.h): in(object, target), holds(object), hand_empty, "
                   "state(object, 'open'|'closed'), near(object), room(room); with "
                   "others_unchanged, every other object stays where it was.")
      .def_static(
          "from_json",
          [](const std::string& text, const World* world) { return Goal::fromJson(text, world); },
          py::arg("text"), py::arg("world") = nullptr,
          "Parses goal JSON ({\"facts\": [...], \"others_unchanged\": true}); with `world`, "
          "every node must exist there and a given label must match.")
      .def(
          "to_json", [](const Goal& g, const World* w) { return g.toJson(w); },
          py::arg("world") = nullptr, "The goal JSON (with `world`: labels beside the ids).")
      .def("describe", &Goal::str, py::arg("world"),
           "One line for people: 'in(pear 45, desk 37); state(dresser 36, closed)'.")
      .def_readwrite("others_unchanged", &Goal::others_unchanged)
      .def_property_readonly("empty", &Goal::empty)
      .def("__len__", [](const Goal& g) { return g.facts.size(); });
  py::class_<GoalTest>(m, "GoalTest",
                       "A goal resolved against its reference world (node ids -> object uids), "
                       "cheap to check on many worlds.")
      .def(py::init<const Goal&, const World&>(), py::arg("goal"), py::arg("reference"))
      .def("satisfied", &GoalTest::satisfied, py::arg("world"))
      .def("unmet_count", &GoalTest::unmetCount, py::arg("world"))
      .def(
          "unmet",
          [](const GoalTest& t, const World& w) {
            std::vector<std::string> out;
            for (const auto& u : t.unmet(w)) out.push_back(u.text);
            return out;
          },
          py::arg("world"),
          "Each unmet part, for people ('pear 45 is on table 12, not on desk 37').");
  m.def("goal_between", &goalBetween, py::arg("reference"), py::arg("final"),
        py::arg("with_near") = false,
        "The goal a final world reaches from `reference` (objects matched by uid).");
}

}  // namespace sgdb::python
