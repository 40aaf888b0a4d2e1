// planner/candidates.h: the part of a scene over the node cap the network reads.
#include <doctest/doctest.h>

#include <string>

#include "engine/effects.h"
#include "engine/error.h"
#include "planner/candidates.h"

namespace sgdb::testing {
namespace {

using engine::Node;
using engine::NodeId;

// floor 0; rooms 1..4; 5 large objects per room; 10 small objects per large one.
engine::SceneGraph house() {
  engine::SceneGraph g;
  engine::EdgeId e = 0;
  auto add = [&](NodeId id, std::string_view type, std::string label, NodeId container) {
    Node n;
    n.id = id;
    n.type = std::string(type);
    n.label = std::move(label);
    n.uid = static_cast<engine::ObjectUid>(id + 1);
    g.addNode(n);
    if (id != 0) g.addEdge({e++, "in", container, id, ""});
  };
  add(0, engine::node_type::kFloor, "", 0);
  NodeId id = 1;
  for (int r = 0; r < 4; ++r) {
    const NodeId room = id++;
    add(room, engine::node_type::kRoom, r == 3 ? "kitchen" : "room", 0);
    for (int l = 0; l < 5; ++l) {
      const NodeId large = id++;
      add(large, engine::node_type::kLarge, r == 3 && l == 4 ? "kitchen table" : "shelf", room);
      for (int s = 0; s < 10; ++s, ++id)
        add(id, engine::node_type::kSmall, r == 2 && l == 3 && s == 7 ? "teacup" : "book", large);
    }
  }
  return g;
}

TEST_CASE("a scene over the cap is cut to rooms, the robot's nodes and what is named") {
  const auto g = house();
  REQUIRE(g.nodes().size() == 225);
  auto w = engine::startWorld(g, 2);  // near the first shelf
  // Under the cap: the world itself.
  CHECK(planner::candidateWorld(w, "anything", 500).scene.nodes().size() == 225);
  const auto cut = planner::candidateWorld(w, "Take the teacup to the kitchen table", 40);
  CHECK(cut.scene.nodes().size() <= 40);
  for (NodeId id : {0, 1, 2}) CHECK(cut.scene.hasNode(id));  // floor, the robot's room and shelf
  NodeId teacup = -1, table = -1;
  for (const auto& n : g.nodes()) {
    if (n.label == "teacup") teacup = n.id;
    if (n.label == "kitchen table") table = n.id;
  }
  CHECK(cut.scene.hasNode(teacup));
  CHECK(cut.scene.hasNode(*g.containerOf(teacup)));  // where it lies, and that shelf's room
  CHECK(cut.scene.hasNode(*g.roomOf(teacup)));
  CHECK(cut.scene.hasNode(table));
  for (const auto& n : g.nodes())
    if (n.type == engine::node_type::kRoom) CHECK(cut.scene.hasNode(n.id));
  // Ids, labels and containment are those of the whole scene.
  CHECK(cut.scene.getNode(teacup).label == "teacup");
  CHECK(*cut.scene.containerOf(teacup) == *g.containerOf(teacup));
  for (const auto& e : cut.scene.edges()) {
    CHECK(cut.scene.hasNode(e.source));
    CHECK(cut.scene.hasNode(e.target));
  }
  // Deterministic.
  const auto again = planner::candidateWorld(w, "Take the teacup to the kitchen table", 40);
  CHECK(again.scene.nodes().size() == cut.scene.nodes().size());
  // Rooms alone over the cap: a clear refusal.
  try {
    planner::candidateWorld(w, "x", 4);
    FAIL("a cap below the rooms was accepted");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kTooLarge);
    CHECK(std::string(e.what()).find("max_nodes") != std::string::npos);
  }
}

}  // namespace
}  // namespace sgdb::testing
