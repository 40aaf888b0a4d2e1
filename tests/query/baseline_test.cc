// `sgdb baseline prompts / score` (the LLM-as-planner baseline) from the command
// line, scored with hand-written replies.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/fixtures.h"
#include "tests/query/query_fixture.h"
#include "tests/test_util.h"

namespace sgdb::testing {
namespace {

namespace fs = std::filesystem;

std::vector<nlohmann::json> readLines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<nlohmann::json> out;
  for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
  return out;
}

TEST_CASE("sgdb baseline: prompts per stage, tolerant reply parsing, eval's metrics") {
  const std::string sgdb = SGDB_CLI;
  TempDir d;
  writeTinyDataset(d / "data", 1, tinyTasks());
  const std::string data = shellQuote((d / "data").string());
  auto r = runCommand(sgdb + " baseline prompts " + data + " --out " +
                      shellQuote((d / "p.jsonl").string()));
  REQUIRE(r.status == 0);
  auto prompts = readLines(d / "p.jsonl");
  REQUIRE(prompts.size() == 10);  // 5 + 5 stages
  const auto& p0 = prompts[0];
  CHECK(p0["id"] == "scene.1.task.0.stage.0");
  CHECK(p0["expected"] == "move apple 5");
  const std::string text = p0["prompt"];
  for (const char* part :
       {"Output restriction", "ACTION NAME ID", "Scene graph nodes",
        "5: small_object, color red, label apple", "Scene graph edges", "Robot graph", "Example 1.",
        "Example 2.", "Instruction: Put the red apple on the table in the bedroom."})
    CHECK_MESSAGE(text.find(part) != std::string::npos, part);
  // Stage 2 of task 0: the apple is held.
  CHECK(prompts[2]["prompt"].get<std::string>().find("holding red apple,") != std::string::npos);

  // Replies: right with chatter, wrong object, wrong action, unparsable, one missing.
  std::ofstream rep(d / "r.jsonl");
  auto reply = [&](const std::string& id, const std::string& text) {
    rep << nlohmann::json{{"id", id}, {"response", text}}.dump() << "\n";
  };
  reply("scene.1.task.0.stage.0", "Sure! The next subtask is: move apple 5.");
  reply("scene.1.task.0.stage.1", "PICK apple 5");
  reply("scene.1.task.0.stage.2", "move table 2");  // wrong table
  reply("scene.1.task.0.stage.3", "place_to table 8");
  reply("scene.1.task.0.stage.4", "finish floor 0");
  reply("scene.1.task.1.stage.0", "move cabinet 3");
  reply("scene.1.task.1.stage.1", "LongOpen cabinet 3");            // wrong action
  reply("scene.1.task.1.stage.2", "I cannot help with that.");      // unparsable
  reply("scene.1.task.1.stage.3", "Answer: RevClose cabinet (3)");  // right
  rep.close();                                                      // stage 4 missing
  auto s = runCommand(sgdb + " baseline score " + data + " " +
                      shellQuote((d / "r.jsonl").string()) + " --json");
  REQUIRE(s.status == 0);
  auto j = nlohmann::json::parse(s.output);
  CHECK(j["samples"] == 10);
  CHECK(j["tasks"] == 2);
  CHECK(j["missing"] == 1);
  CHECK(j["unparsed"] == 1);
  // Actions right: 0,1,2,3,4 of task 0 and 0,3 of task 1 = 7 of 10.
  CHECK(j["action_acc"].get<double>() == doctest::Approx(0.7));
  // Objects (finish stages excluded): task 0 stages 0,1,3 right of 4; task 1 stages 0,1,3 of 4.
  CHECK(j["object_acc"].get<double>() == doctest::Approx(6.0 / 8));
  CHECK(j["subtask_acc"].get<double>() == doctest::Approx(0.6));
  CHECK(j["task_acc"].get<double>() == doctest::Approx(0.0));

  // A reply file that is not JSON lines is refused with the line number.
  std::ofstream bad(d / "bad.jsonl");
  bad << "{\"id\": \"x\"}\n";
  bad.close();
  auto b = runCommand(sgdb + " baseline score " + data + " " +
                      shellQuote((d / "bad.jsonl").string()) + " 2>&1");
  CHECK(b.status == 2);
  CHECK(b.output.find("bad.jsonl:1") != std::string::npos);
}

}  // namespace
}  // namespace sgdb::testing
