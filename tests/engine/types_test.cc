#include <doctest/doctest.h>

#include "engine/error.h"
#include "engine/types.h"
#include "tests/fixtures.h"

using namespace sgdb;
using engine::Action;
using engine::Code;
using engine::Subtask;

TEST_CASE("Subtask::parse reads ACTION LABEL ID with multi-word labels") {
  Subtask s = Subtask::parse("place_to dining table 2");
  CHECK(s.action == Action::kPlaceTo);
  CHECK(s.label == "dining table");
  CHECK(s.object == 2);
  CHECK(s.str() == "place_to dining table 2");
  CHECK(Subtask::parse("  finish floor 0 \n").action == Action::kFinish);
  CHECK(Subtask::parse("RevOpen cabinet 3").action == Action::kRevOpen);
}

TEST_CASE("Subtask::parse rejects bad text with a typed error naming it") {
  for (const char* bad : {"", "move", "move 5", "fly apple 5", "move apple x5", "move apple -1",
                          "pick apple 5.5", "move apple -0", "move apple +5", "move apple 05",
                          "move apple 9223372036854775808", "move apple 99999999999999999999"}) {
    CAPTURE(bad);
    try {
      Subtask::parse(bad);
      FAIL("expected an error");
    } catch (const engine::Error& e) {
      CHECK(e.code() == Code::kBadInput);
      CHECK(std::string(e.what()).find("bad subtask") != std::string::npos);
    }
  }
  try {
    Subtask::parse("fly apple 5");
  } catch (const engine::Error& e) {
    CHECK(std::string(e.what()).find("unknown action 'fly'") != std::string::npos);
  }
  try {
    Subtask::parse("move apple 99999999999999999999");
  } catch (const engine::Error& e) {
    CHECK(std::string(e.what()).find("out of range") != std::string::npos);
  }
}

TEST_CASE("containment follows both edge directions and finds rooms") {
  auto g = testing::tinyBlueprint();
  CHECK(g.containerOf(5) == 2);
  CHECK(g.containerOf(2) == 1);
  CHECK(g.containerOf(1) == 0);
  CHECK_FALSE(g.containerOf(0).has_value());
  CHECK(g.roomOf(10) == 4);
  CHECK(g.roomOf(9) == 4);
  // A placed node's edge points from the node to its container (GRID's reversal).
  g.addNode(testing::mkNode(11, "small_object", "red", "apple", {"pick"}));
  g.addEdge({10, "in", 11, 8, ""});
  CHECK(g.containerOf(11) == 8);
  CHECK(g.roomOf(11) == 4);
  CHECK(g.containerOf(8) == 4);  // the table is still in the bedroom
  auto contents = g.contentsOf(8);
  REQUIRE(contents.size() == 1);
  CHECK(contents[0] == 11);
}

TEST_CASE("normalised comparison ignores operation order and missing attributes") {
  auto a = testing::tinyBlueprint();
  auto b = testing::tinyBlueprint();
  CHECK(a.sameAs(b));
  engine::Node n = b.getNode(3);
  std::reverse(n.operations.begin(), n.operations.end());
  n.operations.push_back("");
  n.attr_mask =
      engine::kAttrColor | engine::kAttrLabel | engine::kAttrOperation | engine::kAttrState;
  b.replaceNode(n);
  CHECK(a.sameAs(b));
  n.color = "red";
  b.replaceNode(n);
  CHECK_FALSE(a.sameAs(b));
}

TEST_CASE("diffWorlds reports added, changed and removed nodes and slots") {
  auto a = testing::tinyWorld();
  auto b = a;
  engine::Node n = b.scene.getNode(5);
  n.color = "green";
  b.scene.replaceNode(n);
  b.scene.addNode(testing::mkNode(11, "small_object", "", "x"));
  b.scene.addEdge({10, "in", 11, 2, ""});
  b.robot.slot(engine::Slot::kNear).label = "other";
  auto cs = engine::diffWorlds(a, b);
  REQUIRE(cs.nodes.size() == 2);
  CHECK(cs.nodes[0].before->id == 5);
  CHECK(cs.nodes[0].after->color == "green");
  CHECK_FALSE(cs.nodes[1].before.has_value());
  CHECK(cs.edges_added.size() == 1);
  CHECK(cs.robot_slots.size() == 1);
  CHECK(engine::diffWorlds(a, a).empty());
}
