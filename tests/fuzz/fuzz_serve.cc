// Fuzz target: the robot bridge's JSON-lines protocol (query/serve.h).  Input:
// request lines, each answered by ServeSession::respond on a database file
// holding the tiny scene ("tiny"; episodes accumulate, the file is remade every
// 256 inputs).  Oracle, per line: respond() returns (it must never throw) one
// line of valid JSON, an object with "id" and a boolean "ok"; a refusal
// carries an error whose code is an input error -- "internal" or "storage"
// would be a bug (an exception of the wrong type, a failed SQLite call).
// Every 64 inputs the database must pass PRAGMA integrity_check.
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <memory>
#include <string>

#include "engine/grid_json.h"
#include "query/serve.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

using namespace sgdb;
using json = nlohmann::json;

std::string dbPath() {
  static const std::string p = (std::filesystem::temp_directory_path() /
                                ("sgdb-fuzz-serve-" + std::to_string(::getpid()) + ".db"))
                                   .string();
  return p;
}

void removeDb() {
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((dbPath() + suffix).c_str());
}

struct State {
  std::unique_ptr<query::ServeSession> session;
  int inputs = 0;
};

void remake(State& st) {
  st.session.reset();
  removeDb();
  {
    auto store = storage::Store::open(dbPath());
    store->createScene("tiny", testing::tinyBlueprint());
  }
  st.session = std::make_unique<query::ServeSession>(dbPath());
}

State& state() {
  static State st = [] {
    State s;
    remake(s);
    std::atexit(removeDb);
    return s;
  }();
  return st;
}

// Request lines, one per JSON value.
std::string lines(std::initializer_list<json> reqs) {
  std::string out;
  for (const auto& r : reqs) out += r.dump() + "\n";
  return out;
}

void seeds(fuzz::Seeds& s) {
  const json scene = json::parse(engine::grid::dumpSceneGraph(testing::tinyWorld().scene));
  const json robot = json::parse(engine::grid::dumpRobotGraph(testing::tinyWorld().robot));
  s.add("ping", lines({{{"id", 1}, {"op", "ping"}}, {{"id", "x"}, {"op", "scenes"}}}));
  s.add("episode",
        lines({{{"id", 1},
                {"op", "open_episode"},
                {"scene", "tiny"},
                {"near", 2},
                {"instruction", "take the apple"}},
               {{"id", 2}, {"op", "apply"}, {"episode", 1}, {"subtask", "pick apple 5"}},
               {{"id", 3}, {"op", "apply"}, {"episode", 1}, {"subtask", "move table 8"}},
               {{"id", 4}, {"op", "apply"}, {"episode", 1}, {"subtask", "place_to table 8"}},
               {{"id", 5}, {"op", "state"}, {"episode", 1}, {"stage", 2}},
               {{"id", 6}, {"op", "apply"}, {"episode", 1}, {"subtask", "finish floor 0"}},
               {{"id", 7}, {"op", "apply"}, {"episode", 1}, {"subtask", "move cup 7"}}}));
  s.add("observe",
        lines({{{"id", 1}, {"op", "open_episode"}, {"scene", 1}, {"near", 3}},
               {{"id", 2},
                {"op", "observe"},
                {"episode", 1},
                {"scene_graph", scene},
                {"robot_graph", robot}},
               {{"id", 3},
                {"op", "observe"},
                {"episode", 1},
                {"robot_graph", {{"nodes", json::array()}, {"edges", json::array()}}}}}));
  s.add("sql",
        lines({{{"id", 1}, {"op", "sql"}, {"query", "SELECT * FROM scene_at(1, 0)"}},
               {{"id", 2}, {"op", "sql"}, {"query", "SELECT * FROM history(1, 5)"}},
               {{"id", 3}, {"op", "sql"}, {"query", "DELETE FROM episode"}},
               {{"id", 4}, {"op", "sql"}, {"query", "SELECT room_of(1, 0, 99), path(1, 0, 2, 9)"}},
               {{"id", 5}, {"op", "sql"}, {"query", "SELEC"}},
               {{"id", 6}, {"op", "sql"}, {"query", "-- nothing"}}}));
  s.add("plan",
        lines({{{"id", 1}, {"op", "plan_step"}, {"episode", 1}},
               {{"id", 2}, {"op", "plan"}, {"episode", 1}, {"max_steps", 0}, {"instruction", 3}}}));
  s.add("bad",
        "{\"id\": [1, {}], \"op\": 7}\n[]\nnull\n{\"op\": \"state\", \"episode\": 1, "
        "\"stage\": 4294967296}\n{\"op\": \"open_episode\", \"scene\": \"tiny\", \"near\": "
        "-1, \"profile\": 2}\n\xff\xfe{\n");
}

}  // namespace

SGDB_FUZZ_SEEDS(seeds)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  State& st = state();
  if (++st.inputs % 256 == 0) remake(st);
  std::string_view text(reinterpret_cast<const char*>(data), size);
  for (std::size_t b = 0; b <= text.size();) {
    std::size_t e = text.find('\n', b);
    if (e == std::string_view::npos) e = text.size();
    std::string_view line = text.substr(b, e - b);
    b = e + 1;
    if (line.empty()) continue;
    std::string out;
    fuzz::guard([&] { out = st.session->respond(line); }, {});
    fuzz::require(out.find('\n') == std::string::npos, "a response spans several lines: " + out);
    json r;
    try {
      r = json::parse(out);
    } catch (const std::exception& ex) {
      fuzz::bug(std::string("response is not JSON (") + ex.what() + "): " + out);
    }
    fuzz::require(r.is_object() && r.contains("id") && r.contains("ok") && r["ok"].is_boolean(),
                  "response lacks id/ok: " + out);
    if (!r["ok"].get<bool>()) {
      fuzz::require(r.contains("error") && r["error"].contains("code") &&
                        r["error"]["code"].is_string() && r["error"]["message"].is_string(),
                    "refusal without a code and message: " + out);
      const std::string code = r["error"]["code"];
      fuzz::require(code != "internal" && code != "storage",
                    "request line " + std::string(line.substr(0, 200)) + " -> " + out);
    }
  }
  if (st.inputs % 64 == 0) {
    auto check = storage::Store::open(dbPath());
    storage::Statement q(check->connection(), "PRAGMA integrity_check");
    fuzz::require(q.step() && q.text(0) == "ok", "integrity_check failed");
  }
  return 0;
}
