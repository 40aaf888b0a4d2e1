#include <doctest/doctest.h>

#include <string>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

using namespace sgdb;
using engine::Code;
namespace grid = engine::grid;

namespace {
// Runs f, expects Error(code) whose message contains every needle.
template <class F>
void expectError(F f, Code code, std::initializer_list<const char*> needles) {
  try {
    f();
    FAIL("expected an error");
  } catch (const engine::Error& e) {
    CHECK(e.code() == code);
    for (const char* n : needles) {
      CAPTURE(n);
      CAPTURE(e.what());
      CHECK(std::string(e.what()).find(n) != std::string::npos);
    }
  }
}
}  // namespace

TEST_CASE("scene and robot graphs round-trip through the writers") {
  auto w = testing::tinyWorld();
  auto text = grid::dumpSceneGraph(w.scene);
  auto back = grid::parseSceneGraph(text, "mem");
  CHECK(back.sameAs(w.scene));
  CHECK(grid::dumpSceneGraph(back) == text);
  auto rtext = grid::dumpRobotGraph(w.robot);
  auto rback = grid::parseRobotGraph(rtext, "mem");
  CHECK(rback.sameAs(w.robot));
  CHECK(grid::dumpRobotGraph(rback) == rtext);
  auto tasks = testing::tinyTasks();
  auto ttext = grid::dumpTasks(tasks);
  auto tback = grid::parseTasks(ttext, "mem");
  REQUIRE(tback.size() == 2);
  CHECK(tback[1].subtasks[1].str() == "RevOpen cabinet 3");
  CHECK(grid::dumpTasks(tback) == ttext);
}

TEST_CASE("attribute keys missing from the file stay missing on export") {
  const char* text = R"({"version": "1.0", "nodes": [{"id": 0, "type": "floor", "attributes": {}},
      {"id": 1, "type": "small_object", "attributes": {"color": "red", "label": "pen"}}],
      "edges": [{"id": 0, "type": "in", "source": 1, "target": 0, "attributes": {"label": ""}}]})";
  auto g = grid::parseSceneGraph(text, "mem");
  auto out = grid::dumpSceneGraph(g);
  CHECK(out.find("\"operation\"") == std::string::npos);
  CHECK(g.getNode(1).operations.empty());
}

TEST_CASE("bad graph files give typed errors naming the file and the problem") {
  expectError([] { grid::parseSceneGraph("{\"nodes\": [", "f.json"); }, Code::kBadInput,
              {"f.json", "malformed JSON"});
  expectError([] { grid::parseSceneGraph("[]", "f.json"); }, Code::kBadInput, {"f.json", "object"});
  expectError([] { grid::parseSceneGraph(R"({"nodes": [], "edges": 3})", "f.json"); },
              Code::kBadInput, {"\"edges\" must be an array"});
  expectError(
      [] {
        grid::parseSceneGraph(
            R"({"nodes": [{"id": 1, "type": "room"}, {"id": 1, "type": "room"}], "edges": []})",
            "dup.json");
      },
      Code::kBadInput, {"dup.json", "duplicate node id 1"});
  expectError(
      [] {
        grid::parseSceneGraph(R"({"nodes": [{"id": 0, "type": "floor"}],
          "edges": [{"id": 4, "type": "in", "source": 0, "target": 9}]})",
                              "dangling.json");
      },
      Code::kBadInput, {"dangling.json", "edge 4", "target 9"});
  expectError(
      [] {
        grid::parseSceneGraph(R"({"nodes": [{"id": "x", "type": "floor"}], "edges": []})",
                              "t.json");
      },
      Code::kBadInput, {"\"id\" must be an integer"});
  expectError([] { grid::parseRobotGraph(R"({"nodes": [], "edges": []})", "rg.json"); },
              Code::kBadInput, {"rg.json", "exactly 4 nodes"});
  expectError(
      [] {
        grid::parseTasks(
            R"({"commands": [{"id": 0, "type": "t", "high": "h", "low": ["jump x 1"]}]})",
            "i.json");
      },
      Code::kBadInput, {"i.json", "task 0", "low[0]", "unknown action 'jump'"});
  expectError([] { grid::readFile("/nonexistent/x.json"); }, Code::kNotFound,
              {"/nonexistent/x.json"});
}

TEST_CASE("listScenes finds scene blueprints and rejects other directories") {
  testing::TempDir d;
  expectError([&] { grid::listScenes(d.path()); }, Code::kBadInput,
              {"no scene.N.scene_graph.json"});
  expectError([&] { grid::listScenes(d / "missing"); }, Code::kNotFound, {"missing"});
  testing::writeTinyDataset(d.path(), 7, testing::tinyTasks());
  auto s = grid::listScenes(d.path());
  REQUIRE(s.size() == 1);
  CHECK(s[0] == 7);
}

TEST_CASE("the shared GRID scene parses and re-serialises byte for byte") {
  SGDB_REQUIRE_GRID_MINI(dir);
  for (const char* f : {"scene.2.scene_graph.json", "scene.2.graphs/scene.2.instr.7.sg.0.json"}) {
    std::string text = grid::readFile(dir / f);
    CHECK(grid::dumpSceneGraph(grid::parseSceneGraph(text, f)) == text);
  }
  std::string rg = grid::readFile(dir / "scene.2.graphs/scene.2.instr.7.rg.0.json");
  CHECK(grid::dumpRobotGraph(grid::parseRobotGraph(rg, "rg")) == rg);
  std::string tasks = grid::readFile(dir / "scene.2.instr.json");
  CHECK(grid::dumpTasks(grid::parseTasks(tasks, "instr")) == tasks);
}
