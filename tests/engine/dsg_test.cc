// Spark-DSG JSON interop (engine/dsg_json.h) on the fixture derived from
// Spark-DSG's python/tests/resources/apartment_dsg.json (tests/data/dsg/).
// Expected values are read from the fixture itself with nlohmann-json, or
// written down from the file (docs/dsg.md, tests/data/dsg/README.md).
#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/dsg_json.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "tests/fixtures.h"

using namespace sgdb;
using engine::Code;
namespace dsg = engine::dsg;
namespace grid = engine::grid;
using json = nlohmann::json;

namespace {

std::string dataPath(const char* name) {
  return std::string(SGDB_SOURCE_DIR) + "/tests/data/dsg/" + name;
}
std::string readData(const char* name) { return grid::readFile(dataPath(name)); }

dsg::LabelSpace uhumans2() {
  return dsg::LabelSpace::parse(readData("uhumans2_apartment_labels.json"), "labels");
}

template <class F>
void expectError(F f, Code code, std::initializer_list<const char*> needles) {
  try {
    f();
    FAIL("expected an error");
  } catch (const engine::Error& e) {
    CHECK(e.code() == code);
    const std::string what = e.what();
    for (const char* needle : needles) {
      const std::string n = needle;
      CAPTURE(n);
      CAPTURE(what);
      CHECK(what.find(n) != std::string::npos);
    }
  }
}

constexpr std::uint64_t sym(char c, std::uint64_t i) {
  return (static_cast<std::uint64_t>(c) << 56) | i;
}

// DSG id -> node record of a DSG JSON text.
std::map<std::uint64_t, json> dsgNodes(const std::string& text) {
  std::map<std::uint64_t, json> out;
  const json j = json::parse(text);
  for (const auto& n : j["nodes"]) out[n["id"].get<std::uint64_t>()] = n;
  return out;
}

// The position / box the fixture's legacy record holds, as Node::position.
std::vector<double> expectedPosition(const json& a) {
  std::vector<double> p = a["position"].get<std::vector<double>>();
  const json& b = a["bounding_box"];
  if (b["type"] == "INVALID") return p;
  for (int i = 0; i < 3; ++i) p.push_back(b["world_P_center"][i].get<double>());
  for (int i = 0; i < 3; ++i) p.push_back(b["max"][i].get<double>() - b["min"][i].get<double>());
  return p;
}

}  // namespace

TEST_CASE("label spaces: every accepted form, and bad ones") {
  auto ls = uhumans2();
  CHECK(ls.names.size() == 21);  // Hydra's uhumans2_apartment_label_space.yaml: labels 0..20
  CHECK(ls.name(5) == "chair");
  CHECK(ls.name(11) == "lamp");
  CHECK(ls.name(16) == "table");
  CHECK(ls.label("plant") == 8);  // 8 and 13 are both "plant": the lowest
  CHECK(!ls.name(21));

  auto obj = dsg::LabelSpace::parse(R"({"3": "chair", "7": "lamp"})", "o");
  CHECK(obj.names == std::map<std::int64_t, std::string>{{3, "chair"}, {7, "lamp"}});
  auto arr = dsg::LabelSpace::parse(R"(["wall", "floor", "chair"])", "a");
  CHECK(arr.name(2) == "chair");
  auto pairs = dsg::LabelSpace::parse(R"([[3, "chair"], [7, "lamp"]])", "p");
  CHECK(pairs.names == obj.names);
  auto hydra = dsg::LabelSpace::parse(
      R"([{"label": 3, "name": "chair"}, {"label": 7, "name": "lamp"}])", "h");
  CHECK(hydra.names == obj.names);

  expectError([] { dsg::LabelSpace::parse("{", "l.json"); }, Code::kBadInput,
              {"l.json", "malformed JSON"});
  expectError([] { dsg::LabelSpace::parse(R"({"x": "chair"})", "l.json"); }, Code::kBadInput,
              {"l.json", "entry \"x\"", "label number"});
  expectError([] { dsg::LabelSpace::parse(R"([[3, "a"], [3, "b"]])", "l.json"); }, Code::kBadInput,
              {"entry 1", "label 3 is given twice"});
  expectError([] { dsg::LabelSpace::parse(R"([[-1, "a"]])", "l.json"); }, Code::kBadInput,
              {"entry 0", ">= 0"});
  expectError([] { dsg::LabelSpace::parse(R"({"4": ""})", "l.json"); }, Code::kBadInput,
              {"entry \"4\"", "non-empty"});
  expectError([] { dsg::LabelSpace::parse("42", "l.json"); }, Code::kBadInput,
              {"l.json", "a label space must be"});
}

TEST_CASE("ids: NodeSymbol <-> sgdb id") {
  CHECK(dsg::dsgToSgdbId(sym('O', 11), "x") == 79'000'000'000'011);
  CHECK(dsg::sgdbToDsgId(79'000'000'000'011) == sym('O', 11));
  CHECK(dsg::symbolText(5692549928996306944ull) == "O(0)");  // the fixture's first object
  CHECK(dsg::symbolText(8070450532247928838ull) == "p(6)");
  CHECK(!dsg::sgdbToDsgId(42));
  expectError([] { dsg::dsgToSgdbId(sym('O', 1'000'000'000'000), "f.json"); }, Code::kBadInput,
              {"f.json", "index"});
}

TEST_CASE("the apartment (legacy layout): counts, labels, positions, boxes, containment") {
  const std::string text = readData("apartment_excerpt.json");
  dsg::ImportOptions opt;
  opt.labels = uhumans2();
  auto r = dsg::importDsg(text, "apartment_excerpt.json", opt);
  const auto& g = r.scene;
  const auto& rep = r.report;

  // The excerpt: 7 objects, 1 room, 1 building, 10 places, 3 agents (README.md).
  CHECK(rep.format == "Spark-DSG legacy (no header)");
  CHECK(rep.rooms == 1);
  CHECK(rep.large == 5);  // chairs O(0) O(56) O(61), tables O(24) O(33)
  CHECK(rep.small == 2);  // lamps O(11) O(84)
  CHECK(rep.dropped == std::map<std::string, std::size_t>{{"agents", 3}, {"places", 10}});
  CHECK(rep.edges_read == 21);
  CHECK(rep.unknown_labels.empty());
  CHECK(rep.nearest_room == 0);  // every object reaches R(0) through its places
  CHECK(g.nodes().size() == 1 + 1 + 7);
  CHECK(g.edges().size() == 8);  // one `in` edge per node but the floor

  const engine::Node& floor = g.getNode(0);
  CHECK(floor.type == "floor");
  CHECK(r.ids.at(sym('B', 0)) == 0);

  const engine::NodeId room = 82'000'000'000'000;  // 'R' * 10^12 + 0
  CHECK(r.ids.at(sym('R', 0)) == room);
  CHECK(g.getNode(room).type == "room");
  CHECK(g.getNode(room).label == "room");  // Hydra's R(0) has label 0 and no room label space
  CHECK(g.containerOf(room) == engine::kFloorId);

  const std::map<std::uint64_t, std::pair<const char*, const char*>> want = {
      {0, {"chair", "large_object"}},  {11, {"lamp", "small_object"}},
      {24, {"table", "large_object"}}, {33, {"table", "large_object"}},
      {56, {"chair", "large_object"}}, {61, {"chair", "large_object"}},
      {84, {"lamp", "small_object"}}};
  auto nodes = dsgNodes(text);
  for (const auto& entry : want) {
    // (no structured binding: clang 14 cannot capture one in CAPTURE's lambda)
    const std::uint64_t index = entry.first;
    const auto& lt = entry.second;
    CAPTURE(index);
    const engine::NodeId id = 79'000'000'000'000 + static_cast<engine::NodeId>(index);
    CHECK(r.ids.at(sym('O', index)) == id);
    const engine::Node& n = g.getNode(id);
    CHECK(n.label == lt.first);
    CHECK(n.type == lt.second);
    CHECK(n.color.empty());
    CHECK(n.operations == std::vector<std::string>{n.type == "large_object" ? "place_to" : "pick"});
    CHECK(n.position == expectedPosition(nodes.at(sym('O', index))["attributes"]));
    CHECK(n.position.size() == 9);
    // The lamps hang above the tables (z 3.0 and 2.5 against table tops at 1.4 and 1.7): room.
    CHECK(g.containerOf(id) == room);
  }
  // The building's position became the floor's (its box is INVALID).
  CHECK(floor.position ==
        nodes.at(sym('B', 0))["attributes"]["position"].get<std::vector<double>>());
  CHECK(g.getNode(room).position ==
        nodes.at(sym('R', 0))["attributes"]["position"].get<std::vector<double>>());
  // A spot check against the numbers as printed in the file.
  const auto& chair = g.getNode(79'000'000'000'000).position;
  CHECK(chair[0] == -13.216781616210938);
  CHECK(chair[3] == -13.211346626281738);
  CHECK(chair[6] == doctest::Approx(-12.702244758605957 - -13.72044849395752));

  // What the store checks (storage::Store::createScene).
  CHECK_NOTHROW(grid::validateSceneGraph(g, "mapped"));
  for (const auto& n : g.nodes())
    if (n.id != 0) CHECK(g.roomOf(n.id).has_value());

  auto text_summary = dsg::summary(rep);
  CHECK(text_summary.find("1 room(s), 5 large object(s), 2 small object(s)") != std::string::npos);
  CHECK(text_summary.find("3 agents, 10 places") != std::string::npos);
}

TEST_CASE("the apartment in the 1.1.3 layout maps to the same scene, labels from its metadata") {
  dsg::ImportOptions with_labels;
  with_labels.labels = uhumans2();
  auto legacy = dsg::importDsg(readData("apartment_excerpt.json"), "legacy", with_labels);
  auto current = dsg::importDsg(readData("apartment_v1.1.3.json"), "v113");  // no label file
  CHECK(current.report.format == "Spark-DSG 1.1.3");
  CHECK(current.scene.sameAs(legacy.scene));
  CHECK(current.ids == legacy.ids);
  CHECK(current.report.dropped == legacy.report.dropped);

  // Without any label space the labels are "label N", and counted.
  auto bare = dsg::importDsg(readData("apartment_excerpt.json"), "legacy");
  CHECK(bare.report.unknown_labels ==
        std::map<std::int64_t, std::size_t>{{5, 3}, {11, 2}, {16, 2}});
  CHECK(bare.scene.getNode(79'000'000'000'011).label == "label 11");
  CHECK(bare.report.large == 0);  // "label 5" is no furniture class
}

TEST_CASE("round trips: DSG -> sgdb -> DSG keeps ids, positions, boxes, labels") {
  const std::string text = readData("apartment_excerpt.json");
  dsg::ImportOptions opt;
  opt.labels = uhumans2();
  auto r = dsg::importDsg(text, "apartment", opt);
  dsg::ExportOptions eo;
  eo.labels = uhumans2();
  const std::string out = dsg::exportDsg(r.scene, eo);

  auto src = dsgNodes(text);
  auto dst = dsgNodes(out);
  CHECK(dst.size() == 9);  // floor (as B(0)), R(0), 7 objects
  for (const auto& id_pair : r.ids) {
    const std::uint64_t dsg_id = id_pair.first;
    CAPTURE(dsg::symbolText(dsg_id));
    REQUIRE(dst.count(dsg_id) == 1);
    const json& a = src.at(dsg_id)["attributes"];
    const json& b = dst.at(dsg_id)["attributes"];
    CHECK(dst.at(dsg_id)["layer"] == src.at(dsg_id)["layer"]);
    CHECK(b["position"] == a["position"]);
    if (src.at(dsg_id)["layer"] != 5) CHECK(b["semantic_label"] == a["semantic_label"]);
    CHECK(b["bounding_box"]["type"] == a["bounding_box"]["type"]);
    if (a["bounding_box"]["type"] != "INVALID") {
      CHECK(b["bounding_box"]["world_P_center"] == a["bounding_box"]["world_P_center"]);
      for (int i = 0; i < 3; ++i)
        CHECK(b["bounding_box"]["dimensions"][i].get<double>() ==
              a["bounding_box"]["max"][i].get<double>() -
                  a["bounding_box"]["min"][i].get<double>());
    }
  }
  // Containment as edges: R(0) holds the 7 objects, B(0) holds R(0).
  auto edges = json::parse(out)["edges"];
  CHECK(edges.size() == 8);
  for (const auto& e : edges)
    if (e["target"] != sym('R', 0)) CHECK(e["source"] == sym('R', 0));

  // sgdb -> DSG -> sgdb: the same scene, also without options on the way back
  // (the label space travels in the file's metadata).
  auto back = dsg::importDsg(out, "exported");
  CHECK(back.scene.sameAs(r.scene));
  CHECK(back.report.format == "Spark-DSG 1.1.3");
  // And the exported file exports to itself.
  CHECK(dsg::exportDsg(back.scene, eo) == out);
}

TEST_CASE("round trip of a GRID scene: ids, colours, states, operations kept") {
  auto g = testing::tinyBlueprint();
  engine::Node unnamed = g.nodes().back();  // an empty label: semantic label 0, kept
  unnamed.label = "";
  g.replaceNode(unnamed);
  std::string out = dsg::exportDsg(g);
  auto back = dsg::importDsg(out, "tiny");
  CHECK(back.scene.sameAs(g));
  for (const auto& n : g.nodes()) {
    CAPTURE(n.id);
    const auto* m = back.scene.findNode(n.id);
    REQUIRE(m);
    CHECK(back.scene.containerOf(n.id) == g.containerOf(n.id));
  }
  // Without the sgdb metadata: a plain DSG, ids become R(id) / O(id).
  dsg::ExportOptions plain;
  plain.sgdb_metadata = false;
  auto p = dsg::importDsg(dsg::exportDsg(g, plain), "plain");
  CHECK(p.scene.nodes().size() == g.nodes().size());
  CHECK(p.scene.hasNode(82'000'000'000'001));  // room 1 -> R(1)
}

TEST_CASE("rooms through places, the nearest room, boxes holding small objects, options") {
  // Two rooms R(1) (x = 0) and R(2) (x = 10); a table in R(2) through place
  // p(1); a cup on the table; a mug with no edge near R(1); a lamp far above
  // the table.
  const char* text = R"({
    "SPARK_DSG_header": {"project_name": "main", "version": {"major": 1, "minor": 1, "patch": 3}},
    "directed": false, "multigraph": false,
    "layer_keys": [{"layer": 2, "partition": 0}, {"layer": 3, "partition": 0},
                   {"layer": 4, "partition": 0}, {"layer": 5, "partition": 0}],
    "nodes": [
      {"id": 5908722711110090753, "layer": 4, "partition": 0,
       "attributes": {"type": "RoomNodeAttributes", "position": [0, 0, 1], "name": "kitchen"}},
      {"id": 5908722711110090754, "layer": 4, "partition": 0,
       "attributes": {"type": "RoomNodeAttributes", "position": [10, 0, 1], "semantic_label": 1}},
      {"id": 8070450532247928833, "layer": 3, "partition": 0, "attributes": {"position": [9, 0, 1]}},
      {"id": 8070450532247928834, "layer": 3, "partition": 0, "attributes": {"position": [9, 1, 1]}},
      {"id": 5692549928996306945, "layer": 2, "partition": 0,
       "attributes": {"type": "ObjectNodeAttributes", "position": [9, 1, 0.4], "semantic_label": 3,
                      "color": {"r": 255, "g": 0, "b": 16, "a": 255},
                      "bounding_box": {"type": "AABB", "dimensions": [2, 1, 0.8],
                                       "world_P_center": [9, 1, 0.4],
                                       "world_R_center": {"w": 1, "x": 0, "y": 0, "z": 0}}}},
      {"id": 5692549928996306946, "layer": 2, "partition": 0,
       "attributes": {"position": [9.5, 1.2, 0.9], "semantic_label": 4}},
      {"id": 5692549928996306947, "layer": 2, "partition": 0,
       "attributes": {"position": [1, 0, 1], "semantic_label": 4}},
      {"id": 5692549928996306948, "layer": 2, "partition": 0,
       "attributes": {"position": [9, 1, 2.5], "semantic_label": 5, "name": "my lamp"}}
    ],
    "edges": [
      {"source": 5908722711110090754, "target": 8070450532247928833, "info": {}},
      {"source": 8070450532247928833, "target": 8070450532247928834, "info": {}},
      {"source": 8070450532247928834, "target": 5692549928996306945, "info": {}},
      {"source": 8070450532247928834, "target": 5692549928996306946, "info": {}},
      {"source": 8070450532247928834, "target": 5692549928996306948, "info": {}}
    ],
    "metadata": {"labelspaces": {"_l2p0": [[3, "table"], [4, "cup"]], "_l4p0": {"1": "bedroom"}}}
  })";
  auto r = dsg::importDsg(text, "two_rooms.json");
  const auto& g = r.scene;
  const engine::NodeId r1 = 82'000'000'000'001, r2 = 82'000'000'000'002;
  const engine::NodeId table = 79'000'000'000'001, cup = 79'000'000'000'002,
                       mug = 79'000'000'000'003, lamp = 79'000'000'000'004;
  CHECK(g.getNode(r1).label == "kitchen");  // the DSG name
  CHECK(g.getNode(r2).label == "bedroom");  // the file's room label space
  CHECK(g.getNode(table).type == "large_object");
  CHECK(g.containerOf(table) == r2);   // R(2) - p(1) - p(2) - O(1)
  CHECK(g.containerOf(cup) == table);  // on the table's box
  CHECK(g.containerOf(mug) == r1);     // no edge: the nearest room
  CHECK(g.getNode(lamp).label == "my lamp");
  CHECK(g.containerOf(lamp) == r2);  // 2.1 m above the table top: not on it
  CHECK(r.report.nearest_room == 1);
  CHECK(r.report.dropped.at("places") == 2);
  CHECK(g.getNode(table).color.empty());  // colour only on request
  CHECK(g.getNode(table).position.size() == 9);
  CHECK(g.getNode(cup).position == std::vector<double>{9.5, 1.2, 0.9});

  dsg::ImportOptions opt;
  opt.keep_color = true;
  opt.on_height = 2.5;
  opt.large_labels = {"cup"};
  auto o = dsg::importDsg(text, "two_rooms.json", opt);
  CHECK(o.scene.getNode(table).color == "#ff0010");
  CHECK(o.scene.getNode(table).type == "small_object");
  CHECK(o.scene.getNode(cup).type == "large_object");
  CHECK(o.scene.getNode(mug).type == "large_object");

  dsg::ImportOptions vol;
  vol.large_labels = {};
  vol.large_min_volume = 1.5;  // the table's box is 1.6 m^3
  auto v = dsg::importDsg(text, "two_rooms.json", vol);
  CHECK(v.scene.getNode(table).type == "large_object");
  CHECK(v.scene.getNode(cup).type == "small_object");
  CHECK(v.scene.containerOf(cup) == table);
}

TEST_CASE("objects only: a room is made up; rotated boxes keep their rotation") {
  const char* text = R"({"nodes": [
      {"id": 5692549928996306945, "layer": 2,
       "attributes": {"position": [1, 2, 3], "semantic_label": 0,
                      "bounding_box": {"type": "OBB", "dimensions": [1, 2, 3],
                                       "world_P_center": [1, 2, 3],
                                       "world_R_center": {"w": 0.5, "x": 0.5, "y": 0.5, "z": 0.5}}}}],
    "edges": []})";
  auto r = dsg::importDsg(text, "objects.json");
  CHECK(r.report.made_room);
  CHECK(r.scene.nodes().size() == 3);
  const auto& p = r.scene.getNode(79'000'000'000'001).position;
  CHECK(p == std::vector<double>{1, 2, 3, 1, 2, 3, 1, 2, 3, 0.5, 0.5, 0.5, 0.5});
  auto out = dsgNodes(dsg::exportDsg(r.scene));
  const json& b = out.at(sym('O', 1))["attributes"]["bounding_box"];
  CHECK(b["type"] == "OBB");
  CHECK(b["world_R_center"]["w"] == 0.5);
}

TEST_CASE("bad DSG input: each an Error(kBadInput) naming the file and the node") {
  const std::string good = readData("apartment_excerpt.json");
  auto with = [&](auto edit) {
    json j = json::parse(good);
    edit(j);
    return j.dump();
  };
  auto imp = [](const std::string& t) { return [t] { dsg::importDsg(t, "bad.json"); }; };

  expectError(imp("not json"), Code::kBadInput, {"bad.json", "malformed JSON"});
  expectError(imp("[1, 2]"), Code::kBadInput, {"bad.json", "must be a JSON object"});
  expectError(imp(with([](json& j) { j.erase("nodes"); })), Code::kBadInput,
              {"bad.json", "missing \"nodes\""});
  expectError(imp(with([](json& j) { j.erase("edges"); })), Code::kBadInput,
              {"bad.json", "missing \"edges\""});
  expectError(imp(with([](json& j) { j["nodes"][0]["layer"] = 7; })), Code::kBadInput,
              {"bad.json", "node O(0) (5692549928996306944)", "unknown layer 7"});
  expectError(imp(with([](json& j) { j["nodes"].push_back(j["nodes"][0]); })), Code::kBadInput,
              {"bad.json", "duplicate node id O(0)"});
  expectError(imp(with([](json& j) { j["edges"][0]["target"] = sym('O', 999); })), Code::kBadInput,
              {"bad.json", "edges[0]", "target O(999)", "is not a node"});
  expectError(imp(with([](json& j) { j["edges"][0]["source"] = -3; })), Code::kBadInput,
              {"bad.json", "edges[0]", "\"source\" must be a node id"});
  expectError(imp(with([](json& j) { j["nodes"][0]["attributes"]["position"] = "here"; })),
              Code::kBadInput, {"bad.json", "node O(0)", "\"position\" must be an array of 3"});
  expectError(imp(with([](json& j) { j["nodes"][0]["id"] = "O0"; })), Code::kBadInput,
              {"bad.json", "nodes[0]", "\"id\" must be an integer"});
  expectError(imp(with([](json& j) { j["nodes"][0].erase("attributes"); })), Code::kBadInput,
              {"bad.json", "node O(0)", "missing \"attributes\""});
  expectError(
      imp(with([](json& j) { j["nodes"][0]["attributes"]["bounding_box"]["type"] = "SPHERE"; })),
      Code::kBadInput, {"bad.json", "node O(0)", "unknown bounding_box type \"SPHERE\""});
  expectError(imp(with([](json& j) { j["nodes"][0]["attributes"]["semantic_label"] = -2; })),
              Code::kBadInput, {"bad.json", "node O(0)", "semantic_label"});
  expectError(imp(with([](json& j) { j["edges"][0]["target"] = j["edges"][0]["source"]; })),
              Code::kBadInput, {"bad.json", "edges[0]", "to itself"});
  expectError(imp(with([](json& j) {
                j["metadata"] = {{"labelspaces", {{"_l2p0", 5}}}};
              })),
              Code::kBadInput, {"bad.json: metadata.labelspaces._l2p0", "a label space must be"});
  // A raw id 0 that is not the building: it would be the floor's.
  expectError(imp(R"({"nodes": [{"id": 0, "layer": 2, "attributes": {}}], "edges": []})"),
              Code::kBadInput, {"bad.json", "node 0 (0)", "taken by the floor"});
  expectError(
      imp(R"({"nodes": [{"id": 1, "layer": 2, "attributes": {"metadata": {"sgdb": {"id": -1}}}}], "edges": []})"),
      Code::kBadInput, {"bad.json", "metadata.sgdb", "\"id\""});
}

TEST_CASE("export refuses what it cannot write") {
  engine::SceneGraph g;
  engine::Node f;
  f.id = 0;
  f.type = "floor";
  g.addNode(f);
  engine::Node o;
  o.id = 5;
  o.type = "small_object";
  o.label = "cup";
  o.position = {1, 2};
  g.addNode(o);
  expectError([&] { dsg::exportDsg(g); }, Code::kBadInput, {"node 5", "2 numbers"});
  engine::SceneGraph h;
  h.addNode(f);
  engine::Node a = o, b = o;
  a.position = {};
  b.position = {};
  b.id = 79'000'000'000'005;  // decodes to O(5), as node 5 does
  h.addNode(a);
  h.addNode(b);
  expectError([&] { dsg::exportDsg(h); }, Code::kBadInput, {"would both be O(5)"});
}
