// `sgdb plan` and `sgdb eval --closed-loop`: the search (plan's default) and
// the greedy loop; the loop's flags (cli/loop_flags.h), shared by both
// commands, reach the loop.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <set>
#include <string>

#include "tests/query/query_fixture.h"
#include "tests/test_util.h"

namespace sgdb::testing {
namespace {

using json = nlohmann::json;

const char* kFlags[] = {"--max-steps",  "--no-mask",        "--allow-undo", "--allow-revisit",
                        "--allow-noop", "--place-anywhere", "--no-split"};

// Without the planner there is no `plan` subcommand: `sgdb plan --help` then prints
// the top-level help (and exits 0), which has no INSTRUCTION argument.
bool havePlanner() {
  const auto r = runCommand(std::string(SGDB_CLI) + " plan --help 2>&1");
  return r.status == 0 && r.output.find("INSTRUCTION") != std::string::npos;
}

// `sgdb plan` on the home demo (the paper's simulation demo), planned from the scene
// graph file, with `flags`; stderr joined to stdout.
std::string planHomeCommand(const std::string& flags) {
  const std::string scene =
      std::string(SGDB_SOURCE_DIR) + "/examples/data/home/scene.1.scene_graph.json";
  return std::string(SGDB_CLI) + " plan --scene-graph " + shellQuote(scene) + " --json " + flags +
         " 'Please help me take the teacup from the dining table to the kitchen table' 2>&1";
}

// Its JSON answer.  `status`: plan's exit status (0 finished, 1 stopped before finish).
json planHome(const std::string& flags, int* status = nullptr) {
  auto r = runCommand(planHomeCommand(flags));
  INFO(r.output);
  REQUIRE((r.status == 0 || r.status == 1));
  if (status) *status = r.status;
  return json::parse(r.output);
}

TEST_CASE("sgdb plan on a database file that does not exist: exit 2, no file left behind") {
  if (!havePlanner()) return;
  TempDir tmp;
  const auto db = tmp / "missing.db";
  auto r = runCommand(std::string(SGDB_CLI) + " plan --db " + shellQuote(db.string()) +
                      " --scene home 'Take the teacup to the kitchen table' 2>&1");
  INFO(r.output);
  CHECK(r.status == 2);
  CHECK(r.output.find("missing.db") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(db));
}

TEST_CASE("sgdb plan / eval: the same loop flags, and each one reaches the loop") {
  if (!havePlanner()) {
    MESSAGE("skipped: this sgdb was built without the planner");
    return;
  }
  const auto plan_help = runCommand(std::string(SGDB_CLI) + " plan --help");
  const auto eval_help = runCommand(std::string(SGDB_CLI) + " eval --help");
  for (const std::string f : kFlags) {
    INFO(f);
    CHECK(plan_help.output.find(f) != std::string::npos);
    CHECK(eval_help.output.find(f + " ") != std::string::npos);
  }
  CHECK(eval_help.output.find("closed loop: let a subtask undo") != std::string::npos);

  // --max-steps: the loop stops at the limit with its reason; 0 is refused.
  int status = -1;
  auto two = planHome("--max-steps 2", &status);
  CHECK(status == 1);
  CHECK(two["subtasks"].size() == 2);
  CHECK(two["stop"] == "step limit");
  CHECK(two["finished"] == false);
  auto zero = runCommand(planHomeCommand("--max-steps 0"));
  CHECK(zero.status != 0);
  CHECK(zero.output.find("--max-steps") != std::string::npos);

  // The greedy loop stops at the limit too.
  two = planHome("--greedy --max-steps 2", &status);
  CHECK(status == 1);
  CHECK(two["subtasks"].size() == 2);
  CHECK(two["stop"] == "step limit");

  // The rules are the greedy loop's (the search uses none): with a rule
  // switched off, it never changes a step; without the mask, nothing is masked.
  auto off = planHome("--greedy --allow-undo --allow-revisit --allow-noop --place-anywhere");
  CHECK(off["undo_avoided"] == 0);
  CHECK(off["revisit_avoided"] == 0);
  CHECK(off["noop_avoided"] == 0);
  CHECK(off["moved_first"] == 0);
  CHECK(planHome("--greedy --no-mask")["masked"] == 0);
  // The greedy loop, on the same task, counts its rules (and answers with every count).
  auto on = planHome("--greedy");
  for (const char* k :
       {"masked", "undo_avoided", "revisit_avoided", "noop_avoided", "moved_first"}) {
    INFO(k);
    CHECK(on[k].is_number_integer());
  }
}

TEST_CASE("sgdb plan --search without a goal acts on every object the instruction names") {
  if (!havePlanner()) return;
  const std::string scene =
      std::string(SGDB_SOURCE_DIR) + "/examples/data/home/scene.1.scene_graph.json";
  auto plan = [&](const std::string& flags) {
    auto r = runCommand(std::string(SGDB_CLI) + " plan --scene-graph " + shellQuote(scene) +
                        " --near 20 --json --search " + flags +
                        " 'Take the teacup to the kitchen table' 2>&1");
    INFO(r.output);
    REQUIRE((r.status == 0 || r.status == 1));
    return json::parse(r.output);
  };
  // The default coverage cost: no named object left untouched, the plan ends in finish.
  auto j = plan("--goal-reader none");
  CHECK(j["finished"] == true);
  CHECK(j["untouched"].empty());
  bool teacup = false, table = false;
  for (const auto& s : j["subtasks"]) {
    teacup = teacup || s.get<std::string>().find("teacup") != std::string::npos;
    table = table || s.get<std::string>().find("kitchen table") != std::string::npos;
  }
  CHECK(teacup);
  CHECK(table);
  // The flag reaches the search: a cost out of range is refused.
  auto bad = runCommand(std::string(SGDB_CLI) + " plan --scene-graph " + shellQuote(scene) +
                        " --search --coverage-cost -1 'Take the teacup' 2>&1");
  CHECK(bad.status == 2);
}

TEST_CASE("sgdb plan --search reads the goal from the words, stores it and reaches it") {
  if (!havePlanner()) return;
  const std::string scene =
      std::string(SGDB_SOURCE_DIR) + "/examples/data/home/scene.1.scene_graph.json";
  for (const char* text : {"Take the teacup to the kitchen table",
                           "Please help me take the teacup from the dining table to the kitchen "
                           "table"}) {
    auto r = runCommand(std::string(SGDB_CLI) + " plan --scene-graph " + shellQuote(scene) +
                        " --near 20 --json --search " + shellQuote(text) + " 2>&1");
    INFO(r.output);
    REQUIRE(r.status == 0);
    const json j = json::parse(r.output);
    REQUIRE(j.contains("goal_read"));
    REQUIRE(j["goal_read"]["facts"].size() == 1);
    const auto& f = j["goal_read"]["facts"][0];
    CHECK(f["fact"] == "in");
    CHECK(f["object"] == 3);   // the teacup
    CHECK(f["target"] == 10);  // the kitchen table, not the dining table it comes from
    CHECK(j["goal"]["met"] == true);
    CHECK(j["finished"] == true);
  }
  // No reader: no goal read, none stored.
  auto r = runCommand(std::string(SGDB_CLI) + " plan --scene-graph " + shellQuote(scene) +
                      " --near 20 --json --search --goal-reader none " +
                      shellQuote("Take the teacup to the kitchen table") + " 2>&1");
  INFO(r.output);
  CHECK_FALSE(json::parse(r.output).contains("goal_read"));
}

TEST_CASE("sgdb eval --closed-loop --search: the search plans every task") {
  if (!havePlanner()) return;
  TempDir tmp;
  const std::string dir = shellQuote((tmp / "gen").string());
  auto g = runCommand(std::string(SGDB_CLI) + " generate --out " + dir +
                      " --objects 30 --scenes 1 --tasks-per-scene 6 --seed 5 --quiet 2>&1");
  REQUIRE(g.status == 0);
  for (const char* flags : {"", "--search", "--search --beam 1 --no-dedup --coverage-cost 0"}) {
    auto r = runCommand(std::string(SGDB_CLI) + " eval --closed-loop --quiet --json " + flags +
                        " " + dir + " 2>&1");
    INFO(flags << ": " << r.output);
    REQUIRE(r.status == 0);
    auto j = json::parse(r.output);
    CHECK(j["tasks"] == 6);
    CHECK(j["finished"].get<int>() >= 1);
    // The search executes only what it planned: the safe-decoding mask never acts.
    const bool search = std::string(flags).find("--search") != std::string::npos;
    if (search) CHECK(j["masked_steps"] == 0);
    // Results by goal count; the search's work per task.
    std::int64_t by_goals = 0;
    for (const auto& [k, c] : j["by_goals"].items()) by_goals += c["tasks"].get<std::int64_t>();
    CHECK(by_goals == 6);
    CHECK((j["expansions"].get<std::int64_t>() > 0) == search);
    CHECK(j["searches"].get<std::int64_t>() >= (search ? 6 : 0));
    CHECK(j["p50_task_ms"].get<double>() > 0);
  }
  // Toward each task's own goal (the oracle) the search reaches at least as many as greedy.
  auto oracle =
      runCommand(std::string(SGDB_CLI) +
                 " eval --closed-loop --quiet --json --search --give-goal " + dir + " 2>&1");
  INFO(oracle.output);
  REQUIRE(oracle.status == 0);
  CHECK(json::parse(oracle.output)["success"].get<int>() >= 5);
  // The goal reader's own score on the same tasks.
  auto read = runCommand(std::string(SGDB_CLI) + " eval --read-goals " + dir + " 2>&1");
  INFO(read.output);
  REQUIRE(read.status == 0);
  CHECK(read.output.find("6 tasks, goals read exactly") != std::string::npos);
}

}  // namespace
}  // namespace sgdb::testing

namespace sgdb::testing {
namespace {

TEST_CASE(
    "sgdb plan --goal: the goal is checked first, stored, and the result says if it was met") {
  if (!havePlanner()) {
    MESSAGE("skipped: this sgdb was built without the planner");
    return;
  }
  const std::string goal =
      R"('{"facts": [{"fact": "in", "object": 3, "label": "teacup", "target": 10, "target_label": "kitchen table"}]}')";
  int status = -1;
  auto j = planHome("--goal " + goal, &status);
  REQUIRE(j.contains("goal"));
  CHECK(j["goal"]["met"] == true);
  CHECK(j["goal"]["unmet"].empty());
  CHECK(status == 0);
  // One step cannot carry the teacup: not met, exit 1, and it says what.
  j = planHome("--max-steps 1 --goal " + goal, &status);
  CHECK(j["goal"]["met"] == false);
  REQUIRE(j["goal"]["unmet"].size() == 1);
  CHECK(j["goal"]["unmet"][0].get<std::string>().find("teacup") != std::string::npos);
  CHECK(status == 1);
  // A goal naming node 3 as something else is refused before planning.
  auto r = runCommand(
      planHomeCommand(R"(--goal '{"facts": [{"fact": "holds", "object": 3, "label": "apple"}]}')"));
  CHECK(r.status == 2);
  CHECK(r.output.find("not 'apple'") != std::string::npos);
}

}  // namespace
}  // namespace sgdb::testing

namespace sgdb::testing {
namespace {

TEST_CASE("sgdb plan: the search is the default, --greedy the loop with its rules") {
  if (!havePlanner()) {
    MESSAGE("skipped: this sgdb was built without the planner");
    return;
  }
  // The same task, the same answer with and without --search: a search
  // toward the goal read from the words, reached, with no rule acting.
  for (const char* flags : {"", "--search",
                            "--allow-undo --allow-revisit --allow-noop "
                            "--place-anywhere"}) {
    INFO(flags);
    int status = -1;
    auto j = planHome(flags, &status);
    CHECK(status == 0);
    CHECK(j["searches"].get<int>() >= 1);
    CHECK(j.contains("goal_read"));
    CHECK(j["goal"]["met"] == true);
    CHECK(j["masked"] == 0);
  }
  // --greedy: the network one step at a time, no search, no goal read.
  auto g = planHome("--greedy");
  CHECK_FALSE(g.contains("searches"));
  CHECK_FALSE(g.contains("goal_read"));
  CHECK(g["subtasks"].back() == "finish floor 0");
  // Both at once is refused.
  auto both = runCommand(planHomeCommand("--greedy --search"));
  CHECK(both.status == 2);
  CHECK(both.output.find("--greedy") != std::string::npos);
}

TEST_CASE("sgdb plan --search: toward the goal it reaches it; out of budget it stops and says so") {
  if (!havePlanner()) {
    MESSAGE("skipped: this sgdb was built without the planner");
    return;
  }
  const std::string goal =
      R"('{"facts": [{"fact": "in", "object": 3, "label": "teacup", "target": 10}]}')";
  int status = -1;
  auto j = planHome("--search --goal " + goal, &status);
  CHECK(j["goal"]["met"] == true);
  CHECK(j["finished"] == true);
  CHECK(j["searches"].get<int>() >= 1);
  CHECK(j["expansions"].get<int>() >= 1);
  CHECK(j["subtasks"].back() == "finish floor 0");
  CHECK(status == 0);
  // Every step of the plan is executable (the store applied it) and the
  // search never walks back into a state it has seen: no subtask repeats.
  std::set<std::string> seen;
  for (const auto& s : j["subtasks"]) CHECK(seen.insert(s.get<std::string>()).second);
  // A budget of one state: no plan; the answer names what is still unmet.
  j = planHome("--search --max-expansions 1 --goal " + goal, &status);
  CHECK(j["finished"] == false);
  CHECK(j["subtasks"].empty());
  CHECK(j["detail"].get<std::string>().find("search budget") != std::string::npos);
  CHECK(j["goal"]["met"] == false);
  CHECK(status == 1);
}

}  // namespace
}  // namespace sgdb::testing
