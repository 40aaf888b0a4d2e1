// `sgdb import-dsg` / `sgdb export-dsg` (cli/cmd_dsg.cc) on the Spark-DSG
// apartment fixture (tests/data/dsg/).
#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/grid_json.h"
#include "tests/query/query_fixture.h"
#include "tests/test_util.h"

namespace sgdb::testing {
namespace {

using json = nlohmann::json;

std::string data(const char* name) {
  return shellQuote(std::string(SGDB_SOURCE_DIR) + "/tests/data/dsg/" + name);
}
std::string cli(const std::string& args) { return std::string(SGDB_CLI) + " " + args + " 2>&1"; }

TEST_CASE("sgdb import-dsg / export-dsg on the apartment") {
  TempDir tmp;
  const std::string db = shellQuote((tmp / "apt.db").string());
  const std::string labels = "--labels " + data("uhumans2_apartment_labels.json");

  // A file that does not map: an error naming it and the node, no database made.
  const std::string bad = (tmp / "bad.json").string();
  engine::grid::writeFile(bad,
                          R"({"nodes": [{"id": 1, "layer": 9, "attributes": {}}], "edges": []})");
  auto b = runCommand(cli("import-dsg --db " + db + " " + shellQuote(bad)));
  INFO(b.output);
  CHECK(b.status == 2);
  CHECK(b.output.find("bad input") != std::string::npos);
  CHECK(b.output.find("bad.json: node 1 (1): unknown layer 9") != std::string::npos);
  CHECK(!std::filesystem::exists(tmp / "apt.db"));

  auto r = runCommand(cli("import-dsg --db " + db + " --name apartment " + labels + " " +
                          data("apartment_excerpt.json")));
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(r.output.find("Spark-DSG legacy (no header)") != std::string::npos);
  CHECK(r.output.find("mapped: 1 room(s), 5 large object(s), 2 small object(s)") !=
        std::string::npos);
  CHECK(r.output.find("dropped (not mapped): 3 agents, 10 places") != std::string::npos);
  CHECK(r.output.find("scene 1 'apartment': 9 nodes, 8 edges") != std::string::npos);

  // The name is taken: refused, the stored scene unchanged.
  auto again = runCommand(
      cli("import-dsg --db " + db + " --name apartment " + data("apartment_v1.1.3.json")));
  CHECK(again.status == 2);
  CHECK(again.output.find("already exists") != std::string::npos);

  // The 1.1.3 file under another name, --ids, --large-labels.
  auto ids = runCommand(cli("import-dsg --db " + db + " --name v113 --ids --large-labels table " +
                            data("apartment_v1.1.3.json")));
  INFO(ids.output);
  REQUIRE(ids.status == 0);
  CHECK(ids.output.find("2 large object(s), 5 small object(s)") != std::string::npos);
  CHECK(ids.output.find("O(11) 5692549928996306955 -> 79000000000011") != std::string::npos);

  // Export the scene: the fixture's objects come back with their ids and labels.
  const std::string out = (tmp / "out.json").string();
  auto e = runCommand(
      cli("export-dsg --db " + db + " --scene apartment " + labels + " --out " + shellQuote(out)));
  INFO(e.output);
  REQUIRE(e.status == 0);
  json j = json::parse(engine::grid::readFile(out));
  CHECK(j["SPARK_DSG_header"]["version"]["minor"] == 1);
  CHECK(j["nodes"].size() == 9);
  int chairs = 0;
  for (const auto& n : j["nodes"])
    if (n["layer"] == 2 && n["attributes"]["semantic_label"] == 5) ++chairs;
  CHECK(chairs == 3);

  // An episode's stage exports too; argument errors are typed.
  auto ep = runCommand(cli("new-episode --db " + db + " --scene apartment"));
  REQUIRE(ep.status == 0);
  auto s = runCommand(cli("export-dsg --db " + db + " --episode 1 --stage 0 --out " +
                          shellQuote((tmp / "s0.json").string())));
  INFO(s.output);
  CHECK(s.status == 0);
  CHECK(json::parse(engine::grid::readFile(tmp / "s0.json"))["nodes"].size() == 9);
  auto both = runCommand(
      cli("export-dsg --db " + db + " --scene apartment --episode 1 --out " + shellQuote(out)));
  CHECK(both.status == 2);
  CHECK(both.output.find("give one of --scene or --episode") != std::string::npos);
  auto none = runCommand(cli("export-dsg --db " + db + " --scene nosuch --out " + shellQuote(out)));
  CHECK(none.status == 2);
  CHECK(none.output.find("no scene 'nosuch'") != std::string::npos);
  auto badlabels =
      runCommand(cli("import-dsg --db " + db + " --name x --labels " +
                     data("apartment_excerpt.json") + " " + data("apartment_excerpt.json")));
  CHECK(badlabels.status == 2);
  CHECK(badlabels.output.find("apartment_excerpt.json: entry \"directed\": the key must be a "
                              "label number") != std::string::npos);
}

}  // namespace
}  // namespace sgdb::testing
