// `sgdb serve`: the JSON-lines robot bridge over stdio and loopback TCP, with a
// reader and a writer connected at the same time.
#include <doctest/doctest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "query/serve.h"
#include "tests/query/query_fixture.h"
#include "tests/test_util.h"

namespace sgdb::testing {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::vector<json> lines(const std::string& out) {
  std::vector<json> v;
  std::istringstream in(out);
  for (std::string l; std::getline(in, l);) v.push_back(json::parse(l));
  return v;
}

std::string homeDb(const TempDir& d) {
  const std::string sgdb = SGDB_CLI;
  const std::string db = (d / "w.db").string();
  auto r = runCommand(
      sgdb + " add-scene --db " + shellQuote(db) + " --name home " +
      shellQuote(std::string(SGDB_SOURCE_DIR) + "/examples/data/home/scene.1.scene_graph.json"));
  REQUIRE(r.status == 0);
  return db;
}

// Runs `sgdb serve --db DB --stdio` on `requests`, one line each; its responses.
std::vector<json> serveStdio(const TempDir& d, const std::string& db,
                             const std::vector<std::string>& requests) {
  {
    std::ofstream req(d / "req.jsonl");
    for (const auto& r : requests) req << r << "\n";
  }
  auto r = runCommand(std::string(SGDB_CLI) + " serve --db " + shellQuote(db) + " --stdio < " +
                      shellQuote((d / "req.jsonl").string()));
  REQUIRE(r.status == 0);
  return lines(r.output);
}

TEST_CASE("sgdb serve --stdio: one response per request, typed errors, read-only SQL") {
  TempDir d;
  const std::string db = homeDb(d);
  auto v = serveStdio(
      d, db,
      {R"({"id": 1, "op": "ping"})",
       R"({"id": 2, "op": "open_episode", "scene": "home", "near": 20, "instruction": "x"})",
       R"({"id": 3, "op": "apply", "episode": 1, "subtask": "move teacup 3"})",
       R"({"id": 4, "op": "apply", "episode": 1, "subtask": "pick sofa 20"})",
       R"({"id": 5, "op": "state", "episode": 1})",
       R"({"id": 6, "op": "sql", "query": "SELECT stage, cause FROM stage WHERE episode_id = 1 ORDER BY stage"})",
       R"({"id": 7, "op": "sql", "query": "DELETE FROM stage"})", "not json",
       R"({"id": 9, "op": "fly"})",
       R"({"id": 10, "op": "observe", "episode": 1, "robot_graph": {"nodes": 3}})"});
  REQUIRE(v.size() == 10);
  CHECK(v[0]["ok"] == true);
  CHECK(v[1]["episode"] == 1);
  CHECK(v[2]["stage"] == 1);
  CHECK(v[3]["ok"] == false);
  CHECK(v[3]["error"]["code"] == "precondition failed");
  CHECK(v[4]["stage"] == 1);
  CHECK(v[4]["robot_graph"]["nodes"].size() == 4);
  CHECK(v[4]["scene_graph"]["nodes"].size() == 41);
  CHECK(v[5]["rows"] == json::parse(R"([[0, "initial"], [1, "subtask"]])"));
  CHECK(v[6]["error"]["code"] == "read-only");
  CHECK(v[7]["id"].is_null());
  CHECK(v[7]["error"]["code"] == "bad input");
  CHECK(v[8]["error"]["message"].get<std::string>().find("unknown op 'fly'") != std::string::npos);
  CHECK(v[9]["error"]["code"] == "bad input");
  // The refused pick and the bad observation wrote nothing.
  auto s = runCommand(std::string(SGDB_CLI) + " sql --db " + shellQuote(db) +
                      " --mode csv \"SELECT count(*) FROM stage WHERE episode_id = 1\"");
  CHECK(s.output.find("2") != std::string::npos);
}

TEST_CASE(
    "sgdb serve --stdio plan_step: the loop's step decoder, its undo memory from the history") {
  TempDir d;
  const std::string db = homeDb(d);
  auto v =
      serveStdio(d, db,
                 {R"({"id": 1, "op": "open_episode", "scene": "home", "near": 20, "instruction": )"
                  R"("Please help me take the teacup from the dining table to the kitchen table"})",
                  R"({"id": 2, "op": "apply", "episode": 1, "subtask": "move teacup 3"})",
                  R"({"id": 3, "op": "apply", "episode": 1, "subtask": "pick teacup 3"})",
                  R"({"id": 4, "op": "plan_step", "episode": 1})",
                  R"({"id": 5, "op": "apply", "episode": 1, "subtask": "move dining table 2"})",
                  R"({"id": 6, "op": "plan_step", "episode": 1})"});
  REQUIRE(v.size() == 6);
  if (v[3]["ok"] == false && v[3]["error"]["message"].get<std::string>().find(
                                 "without the planner") != std::string::npos) {
    MESSAGE("skipped: this sgdb was built without the planner");
    return;
  }
  // Each answer is one step of the loop's decoding, from the recorded history:
  // right after the pick, putting the teacup back on the dining table undoes it
  // and is refused, with or without a move in between.
  for (int i : {3, 5}) {
    INFO("response ", i + 1, ": ", v[i].dump());
    REQUIRE(v[i]["ok"] == true);
    CHECK(v[i]["subtask"] != "place_to dining table 2");
    CHECK(v[i]["undo_avoided"] == (v[i]["network_choice"] == "place_to dining table 2"));
    CHECK(v[i]["masked"] == (v[i]["subtask"] != v[i]["network_choice"]));
    CHECK(v[i]["noop_avoided"].is_boolean());
    CHECK(v[i]["stage"] == (i == 3 ? 2 : 3));
  }
}

TEST_CASE("sgdb serve --stdio plan: by search toward the goal read from the words, or greedy") {
  TempDir d;
  const std::string db = homeDb(d);
  auto v = serveStdio(
      d, db,
      {R"({"id": 1, "op": "open_episode", "scene": "home", "near": 20, "instruction": )"
       R"("Take the teacup to the kitchen table"})",
       R"({"id": 2, "op": "plan", "episode": 1})",
       R"({"id": 3, "op": "sql", "query": "SELECT fact, label, target_label, source FROM goal_of(1) WHERE fact = 'in'"})",
       R"({"id": 4, "op": "open_episode", "scene": "home", "near": 20, "instruction": )"
       R"("Take the teacup to the kitchen table"})",
       R"({"id": 5, "op": "plan", "episode": 2, "greedy": true})"});
  REQUIRE(v.size() == 5);
  if (v[1]["ok"] == false && v[1]["error"]["message"].get<std::string>().find(
                                 "without the planner") != std::string::npos) {
    MESSAGE("skipped: this sgdb was built without the planner");
    return;
  }
  INFO(v[1].dump());
  REQUIRE(v[1]["ok"] == true);
  CHECK(v[1]["searches"].get<int>() >= 1);
  CHECK(v[1]["finished"] == true);
  CHECK(v[1]["goal"]["met"] == true);
  REQUIRE(v[1].contains("goal_read"));
  CHECK(v[1]["goal_read"]["facts"][0]["target"] == 10);  // the kitchen table
  CHECK(v[2]["rows"] ==
        json::parse(R"([["in", "teacup", "kitchen table", "read from the words"]])"));
  // The greedy loop: no search, no goal read.
  INFO(v[4].dump());
  REQUIRE(v[4]["ok"] == true);
  CHECK_FALSE(v[4].contains("searches"));
  CHECK_FALSE(v[4].contains("goal_read"));
}

int connectTo(int port) {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  REQUIRE(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  return fd;
}

json ask(int fd, const std::string& request) {
  std::string out = request + "\n";
  REQUIRE(::write(fd, out.data(), out.size()) == static_cast<ssize_t>(out.size()));
  std::string line;
  char c;
  while (::read(fd, &c, 1) == 1 && c != '\n') line += c;
  return json::parse(line);
}

TEST_CASE("sgdb serve --port: loopback TCP, a reader and a writer at once") {
  TempDir d;
  const std::string db = homeDb(d);
  const fs::path log = d / "serve.log", pid = d / "serve.pid";
  REQUIRE(std::system((std::string(SGDB_CLI) + " serve --db " + shellQuote(db) + " --port 0 2> " +
                       shellQuote(log.string()) + " & echo $! > " + shellQuote(pid.string()))
                          .c_str()) == 0);
  int port = 0;
  for (int i = 0; i < 200 && port == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    std::ifstream in(log);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto at = text.find("127.0.0.1:");
    if (at != std::string::npos) port = std::atoi(text.c_str() + at + 10);
  }
  REQUIRE(port > 0);
  int writer = connectTo(port), reader = connectTo(port);
  auto e = ask(writer, R"({"id": "a", "op": "open_episode", "scene": "home", "near": 20})");
  REQUIRE(e["ok"] == true);
  const auto ep = e["episode"].get<int>();
  const std::string count =
      R"({"op": "sql", "query": "SELECT count(*) FROM stage WHERE episode_id = )" +
      std::to_string(ep) + "\"}";
  CHECK(ask(reader, count)["rows"][0][0] == 1);
  for (const char* s : {"move teacup 3", "pick teacup 3", "move kitchen table 10"}) {
    auto a = ask(writer, json{{"op", "apply"}, {"episode", ep}, {"subtask", s}}.dump());
    CHECK(a["ok"] == true);
    // The reader sees every committed stage while the writer's connection stays open.
    CHECK(ask(reader, count)["rows"][0][0] == a["stage"].get<int>() + 1);
  }
  CHECK(ask(reader, R"({"op": "state", "episode": )" + std::to_string(ep) + "}")["latest"] == 3);
  ::close(writer);
  ::close(reader);
  std::ifstream pin(pid);
  int server = 0;
  pin >> server;
  REQUIRE(server > 0);
  ::kill(server, SIGTERM);
}

TEST_CASE("ServeSession: requests it must refuse, and the plan handler") {
  TempDir d;
  const std::string db = homeDb(d);
  query::PlanCall seen;
  query::ServeSession s(db, [&seen](storage::Store& store, const query::PlanCall& c) {
    seen = c;
    return json{{"stage", store.episode(c.episode).latest}, {"subtask", "finish floor 0"}}.dump();
  });
  query::ServeSession bare(db);
  auto ask = [](query::ServeSession& x, const json& req) {
    return json::parse(x.respond(req.dump()));
  };
  auto code = [&](query::ServeSession& x, const json& req) {
    auto r = ask(x, req);
    CHECK_MESSAGE(r["ok"] == false, req.dump());
    return r["error"]["code"].get<std::string>();
  };
  REQUIRE(ask(s, {{"op", "open_episode"}, {"scene", "home"}, {"near", 20}})["episode"] == 1);
  // Wrong types are the request's fault, never "internal".
  CHECK(code(s, {{"op", "open_episode"}, {"scene", "home"}, {"instruction", 3}}) ==
        "invalid argument");
  CHECK(code(s, {{"op", "open_episode"}, {"scene", "home"}, {"profile", false}}) ==
        "invalid argument");
  // A stage outside the episode (also one that only fits after truncation to 32 bits).
  CHECK(code(s, {{"op", "state"}, {"episode", 1}, {"stage", 4294967296LL}}) == "not found");
  CHECK(code(s, {{"op", "state"}, {"episode", 1}, {"stage", -1}}) == "not found");
  // SQL: nothing to run, two statements, a syntax error, an sgdb function's argument check.
  CHECK(code(s, {{"op", "sql"}, {"query", "-- only a comment"}}) == "invalid argument");
  CHECK(code(s, {{"op", "sql"}, {"query", "SELECT 1; DELETE FROM stage"}}) == "invalid argument");
  CHECK(ask(s, {{"op", "sql"}, {"query", "SELECT 1; -- fine"}})["rows"] == json::parse("[[1]]"));
  CHECK(code(s, {{"op", "sql"}, {"query", "SELEC 1"}}) == "invalid argument");
  auto bad = ask(s, {{"op", "sql"}, {"query", "SELECT * FROM scene_at(99, 0)"}});
  CHECK(bad["error"]["code"] == "invalid argument");
  CHECK(bad["error"]["message"].get<std::string>().find("scene_at") != std::string::npos);
  // Plan ops: validated before the handler; without one, a clear refusal.
  CHECK(code(s, {{"op", "plan"}, {"episode", 1}, {"max_steps", 0}}) == "invalid argument");
  CHECK(code(s, {{"op", "plan_step"}, {"episode", 7}}) == "not found");
  auto p = ask(s, {{"id", 5}, {"op", "plan"}, {"episode", 1}, {"max_steps", 3}});
  CHECK(p["ok"] == true);
  CHECK(p["id"] == 5);
  CHECK(p["subtask"] == "finish floor 0");
  CHECK(seen.loop);
  CHECK(seen.max_steps == 3);
  CHECK(seen.search);  // by search unless the request asks for the greedy loop
  CHECK(seen.instruction.empty());
  CHECK(ask(s, {{"op", "plan"}, {"episode", 1}, {"greedy", true}})["ok"] == true);
  CHECK_FALSE(seen.search);
  CHECK(code(s, {{"op", "plan"}, {"episode", 1}, {"greedy", "yes"}}) == "invalid argument");
  CHECK_FALSE(p.contains("goal"));  // the episode has none
  // A goal with the plan: stored (goal_of), and the answer says it is not met
  // (this handler plans nothing).
  const json goal =
      json::parse(R"({"facts": [{"fact": "in", "object": 3, "label": "teacup", "target": 10}]})");
  auto pg = ask(s, {{"op", "plan"}, {"episode", 1}, {"goal", goal}});
  CHECK(pg["ok"] == true);
  CHECK(pg["goal"]["met"] == false);
  REQUIRE(pg["goal"]["unmet"].size() == 1);
  CHECK(pg["goal"]["unmet"][0].get<std::string>().find("teacup") != std::string::npos);
  auto rows = ask(
      s, {{"op", "sql"}, {"query", "SELECT fact, label, met FROM goal_of(1) ORDER BY fact_index"}});
  CHECK(rows["rows"] == json::parse(R"([["others_unchanged", null, 1], ["in", "teacup", 0]])"));
  // A goal that names node 3 wrongly is refused, and the stored one stays.
  CHECK(code(s,
             {{"op", "plan"},
              {"episode", 1},
              {"goal",
               json::parse(R"({"facts": [{"fact": "holds", "object": 3, "label": "apple"}]})")}}) ==
        "invalid argument");
  CHECK(ask(s, {{"op", "sql"},
                {"query", "SELECT count(*) FROM goal_of(1) WHERE fact = 'in'"}})["rows"] ==
        json::parse("[[1]]"));
  auto none = ask(bare, {{"op", "plan_step"}, {"episode", 1}});
  CHECK(none["error"]["code"] == "invalid argument");
  CHECK(none["error"]["message"].get<std::string>().find("without the planner") !=
        std::string::npos);
  // Invalid UTF-8 is not JSON: a bad-input answer, still one JSON line.
  auto raw = s.respond("{\"id\": \"\xff\", \"op\": \"ping\"}");
  CHECK(raw.find('\n') == std::string::npos);
  CHECK(json::parse(raw)["error"]["code"] == "bad input");
}

TEST_CASE("serve refuses hostile requests with typed errors and goes on") {
  TempDir d;
  const std::string db = homeDb(d);
  query::ServeLimits lim;
  lim.max_line_bytes = 1 << 16;
  lim.max_rows = 1000;
  lim.max_result_bytes = 1 << 16;
  lim.time_budget_ms = 300;
  query::ServeSession s(db, {}, lim);
  auto ask = [&](const std::string& line) { return json::parse(s.respond(line)); };
  auto code = [&](const std::string& line) {
    auto r = ask(line);
    CHECK_MESSAGE(r["ok"] == false, line.substr(0, 200));
    return r["error"]["code"].get<std::string>();
  };
  REQUIRE(ask(R"({"op": "open_episode", "scene": "home", "near": 20})")["episode"] == 1);
  // Nesting: a 50,000-deep id (a stack overflow before) and a deep junk field.
  const std::string deep(50000, '[');
  CHECK(code(R"({"op": "ping", "id": )" + deep + std::string(50000, ']') + "}") == "too large");
  CHECK(code(R"({"op": "observe", "episode": 1, "junk": )" + deep + "}") == "too large");
  CHECK(
      ask(R"({"op": "ping", "id": "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[["})")
          ["ok"] == true);  // brackets inside a string are not nesting
  // A line over the limit.
  CHECK(code(R"({"op": "ping", "pad": ")" + std::string(1 << 17, 'x') + "\"}") == "too large");
  // Ids past int64 are refused with the number as sent, not wrapped.
  auto big = ask(R"({"op": "state", "episode": 9223372036854775808})");
  CHECK(big["error"]["code"] == "invalid argument");
  CHECK(big["error"]["message"].get<std::string>().find("9223372036854775808") !=
        std::string::npos);
  auto max = ask(R"({"op": "state", "episode": 18446744073709551615})");
  CHECK(max["error"]["message"].get<std::string>().find("18446744073709551615") !=
        std::string::npos);
  // Result caps and the time budget.
  const std::string cte = "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x+1 FROM c";
  CHECK(code(R"({"op": "sql", "query": ")" + cte + R"( WHERE x < 30000000) SELECT x FROM c"})") ==
        "too large");
  CHECK(ask(R"({"op": "sql", "query": ")" + cte + R"( WHERE x < 500) SELECT x FROM c"})")["rows"]
            .size() == 500);
  CHECK(code(R"({"op": "sql", "max_rows": 10, "query": ")" + cte +
             R"( WHERE x < 500) SELECT x FROM c"})") == "too large");
  CHECK(code(R"j({"op": "sql", "query": "SELECT zeroblob(500000000)"})j") == "too large");
  CHECK(code(R"j({"op": "sql", "query": "SELECT length(zeroblob(500000000))"})j") == "too large");
  auto t0 = std::chrono::steady_clock::now();
  auto slow = ask(R"({"op": "sql", "query": ")" + cte + R"() SELECT count(*) FROM c"})");
  CHECK(slow["error"]["code"] == "timeout");
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20));
  // Read-only means read-only.
  CHECK(code(R"({"op": "sql", "query": "ATTACH DATABASE ':memory:' AS x"})") == "read-only");
  CHECK(code(R"({"op": "sql", "query": "BEGIN"})") == "read-only");
  CHECK(code(R"({"op": "sql", "query": "PRAGMA writable_schema = ON"})") == "read-only");
  CHECK(ask(R"j({"op": "sql", "query": "SELECT count(*) FROM stage"})j")["rows"] ==
        json::parse("[[1]]"));
  // Still serving.
  CHECK(ask(R"({"op": "ping"})")["ok"] == true);
}

TEST_CASE("serve: a client that stops reading or hangs up ends its connection, not the server") {
  TempDir d;
  const std::string db = homeDb(d);
  const std::string sgdb = SGDB_CLI;
  // stdio: the reader of stdout goes away after the first answer (head -c 1);
  // serve must end quietly, not by SIGPIPE (exit 141).
  {
    std::ofstream req(d / "many.jsonl");
    for (int i = 0; i < 20000; ++i)
      req << R"({"op": "sql", "query": "SELECT * FROM stage"})"
          << "\n";
  }
  const std::string status = (d / "status").string();
  runCommand("(" + sgdb + " serve --db " + shellQuote(db) + " --stdio < " +
             shellQuote((d / "many.jsonl").string()) + "; echo $? > " + shellQuote(status) +
             ") | head -c 1 >/dev/null");
  std::ifstream st(status);
  int exit_status = -1;
  st >> exit_status;
  CHECK(exit_status == 0);
}

}  // namespace
}  // namespace sgdb::testing
