// The catalogue of bad inputs behind docs/bad-inputs.md: each row is an input
// sgdb must refuse, the error code it must give and words its message must
// contain.  Every row is checked here; the VFS-injected faults (disk full at
// each write, I/O errors, failed fsync, read-only file system) are in
// fault_test.cc, crashes in crash_test.cc, arbitrary bytes in tests/fuzz/.
//
// SGDB_PRINT_BAD_INPUTS=1 prints the table (markdown) with the real messages:
//   SGDB_PRINT_BAD_INPUTS=1 build-rel/tests/reliability/test_reliability_bad_inputs
#include <doctest/doctest.h>

#include <cstdlib>
#include <functional>
#include <iostream>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "storage/grid_io.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

using namespace sgdb;
using engine::Code;
namespace grid = engine::grid;
namespace fs = std::filesystem;

namespace {

struct Row {
  std::string area;
  std::string input;
  std::function<void()> run;
  Code code;
  std::vector<std::string> words;  // the message must contain each
};

std::string scene(const std::string& nodes, const std::string& edges) {
  return R"({"version": "1.0", "nodes": [)" + nodes + R"(], "edges": [)" + edges + "]}";
}
const std::string kFloor = R"({"id": 0, "type": "floor", "attributes": {}})";
const std::string kRoom = R"({"id": 1, "type": "room", "attributes": {"label": "hall"}})";
const std::string kEdge01 =
    R"({"id": 0, "type": "in", "source": 0, "target": 1, "attributes": {"label": ""}})";
std::string robot(int nodes) {
  std::string n;
  for (int i = 0; i < nodes; ++i)
    n += (i ? "," : "") + std::string(R"({"id": )") + std::to_string(i) +
         R"(, "type": "", "attributes": {}})";
  return R"({"nodes": [)" + n + R"(], "edges": []})";
}
std::string tasks(const std::string& body) { return R"({"commands": [)" + body + "]}"; }

void parseSg(const std::string& t) { grid::parseSceneGraph(t, "x.sg.json"); }
void parseRg(const std::string& t) { grid::parseRobotGraph(t, "x.rg.json"); }
void parseTk(const std::string& t) { grid::parseTasks(t, "x.instr.json"); }

// A tiny database + dataset to break.
struct Sandbox {
  testing::TempDir dir;
  fs::path data = dir / "data";
  std::unique_ptr<storage::Store> db = storage::Store::open((dir / "w.db").string());
  storage::SceneId sc = db->createScene("tiny", testing::tinyBlueprint());
  storage::EpisodeId ep = db->createEpisode({.scene = sc}, testing::tinyWorld());
  Sandbox() { testing::writeTinyDataset(data, 3, testing::tinyTasks()); }
  void apply(const std::string& s) { db->applySubtask(ep, engine::Subtask::parse(s)); }
  // A copy of the tiny dataset with `edit` applied.
  fs::path dataset(const std::string& name, const std::function<void(const fs::path&)>& edit) {
    fs::path p = dir / name;
    testing::writeTinyDataset(p, 3, testing::tinyTasks());
    edit(p);
    return p;
  }
  void import(const fs::path& p) {
    auto fresh = storage::Store::open((dir / ("import-" + p.filename().string() + ".db")).string());
    storage::importGrid(*fresh, p, {.threads = 1});
  }
};

std::vector<Row> catalogue(Sandbox& w) {
  std::vector<Row> r;
  auto sub = [&](std::string text, std::vector<std::string> words) {
    r.push_back({"subtask text", text.empty() ? "(empty)" : "`" + text + "`",
                 [text] { engine::Subtask::parse(text); }, Code::kBadInput, std::move(words)});
  };
  sub("", {"bad subtask", "expected ACTION LABEL ID"});
  sub("jump apple 5", {"unknown action 'jump'"});
  sub("move apple", {"expected ACTION LABEL ID"});
  sub("move apple five", {"'five' is not a node id"});
  sub("move apple -3", {"'-3' is not a node id"});
  sub("move apple 99999999999999999999", {"is out of range"});
  sub("move apple -0", {"'-0' is not a node id"});

  auto sg = [&](std::string what, std::string text, std::vector<std::string> words) {
    r.push_back(
        {"scene graph JSON", what, [text] { parseSg(text); }, Code::kBadInput, std::move(words)});
  };
  sg("not JSON", "{\"nodes\": [", {"x.sg.json", "malformed JSON at byte"});
  sg("a number too large for a double",
     scene(R"({"id": 0, "type": "floor", "attributes": )"
           R"({"position": [1e3080]}})",
           ""),
     {"x.sg.json", "malformed JSON", "number overflow"});
  sg("not an object", "[]", {"must be a JSON object"});
  sg("no `edges`", R"({"nodes": []})", {"missing field \"edges\""});
  sg("`nodes` not an array", R"({"nodes": 3, "edges": []})", {"\"nodes\" must be an array"});
  sg("node without `id`", scene(R"({"type": "floor"})", ""), {"nodes[0]", "missing field \"id\""});
  sg("node `id` not an integer", scene(R"({"id": "0", "type": "floor"})", ""),
     {"\"id\" must be an integer"});
  sg("node `type` not a string", scene(R"({"id": 0, "type": 1})", ""),
     {"node 0", "\"type\" must be a string"});
  sg("`position` holding a string",
     scene(R"({"id": 0, "type": "floor", "attributes": {"position": ["x"]}})", ""),
     {"\"position\" must hold numbers"});
  sg("`operation` not an array",
     scene(R"({"id": 0, "type": "floor", "attributes": {"operation": "pick"}})", ""),
     {"\"operation\" must be an array"});
  sg("duplicate node id", scene(kFloor + "," + kFloor, ""), {"duplicate node id 0"});
  sg("edge to a missing node",
     scene(kFloor + "," + kRoom,
           R"({"id": 0, "type": "in", "source": 0, "target": 7, "attributes": {}})"),
     {"edge 0 has target 7, which is not a node"});
  sg("node id out of range (negative or > 2^53-1)",
     scene(R"({"id": 9223372036854775807, "type": "floor"})", ""),
     {"node id 9223372036854775807 is out of range (0..9007199254740991)"});
  sg("edge id out of range",
     scene(kFloor + "," + kRoom, R"({"id": -1, "type": "in", "source": 0, "target": 1})"),
     {"edge id -1 is out of range"});
  sg("duplicate edge id", scene(kFloor + "," + kRoom, kEdge01 + "," + kEdge01),
     {"duplicate edge id 0"});

  auto rg = [&](std::string what, std::string text, std::vector<std::string> words) {
    r.push_back(
        {"robot graph JSON", what, [text] { parseRg(text); }, Code::kBadInput, std::move(words)});
  };
  rg("3 nodes", robot(3), {"x.rg.json", "exactly 4 nodes"});
  rg("a node id that is not a slot",
     R"({"nodes": [{"id": 0, "type": ""}, {"id": 1, "type": ""}, {"id": 2, "type": ""}, )"
     R"({"id": 7, "type": ""}], "edges": []})",
     {"node id 7 is not a slot (0..3)"});
  rg("wrong edges", robot(4), {"edges must be exactly: 1 near 0, 0 grasp 2, 0 in 3, 1 in 3"});

  auto tk = [&](std::string what, std::string text, std::vector<std::string> words) {
    r.push_back(
        {"task file JSON", what, [text] { parseTk(text); }, Code::kBadInput, std::move(words)});
  };
  const std::string task0 = R"({"id": 0, "type": "t", "high": "h", "low": ["finish floor 0"]})";
  tk("no `commands`", "{}", {"x.instr.json", "missing field \"commands\""});
  tk("empty `low`", tasks(R"({"id": 0, "type": "t", "high": "h", "low": []})"),
     {"task 0", "\"low\" must be a non-empty array"});
  tk("`low` entry not a string", tasks(R"({"id": 0, "type": "t", "high": "h", "low": [5]})"),
     {"task 0: low[0] must be a string"});
  tk("unknown action in `low`",
     tasks(R"({"id": 0, "type": "t", "high": "h", "low": ["grab cup 7"]})"),
     {"task 0: low[0]", "unknown action 'grab'"});
  tk("duplicate task id", tasks(task0 + "," + task0), {"duplicate task id 0"});
  tk("task without `high`", tasks(R"({"id": 0, "type": "t", "low": ["finish floor 0"]})"),
     {"task 0", "missing field \"high\""});

  auto ds = [&](std::string what, std::function<void()> f, Code c, std::vector<std::string> words) {
    r.push_back({"dataset import / files", what, std::move(f), c, std::move(words)});
  };
  ds("missing file", [&] { grid::readFile(w.dir / "nope.json"); }, Code::kNotFound,
     {"nope.json", "no such file"});
  ds("missing dataset directory", [&] { w.import(w.dir / "nowhere"); }, Code::kNotFound,
     {"nowhere", "no such dataset directory"});
  ds("directory without scenes",
     [&] {
       fs::create_directories(w.dir / "empty");
       w.import(w.dir / "empty");
     },
     Code::kBadInput, {"no scene.N.scene_graph.json found"});
  ds("a scene number that does not fit an int",
     [&] {
       fs::path p = w.dir / "bignum";
       fs::create_directories(p);
       grid::writeFile(p / "scene.99999999999.scene_graph.json", "{}");
       grid::listScenes(p);
     },
     Code::kBadInput, {"scene.99999999999.scene_graph.json", "out of range"});
  ds("stage file missing",
     [&] {
       w.import(w.dataset(
           "nostage", [](const fs::path& p) { fs::remove(grid::stagePath(p, 3, 0, 3, true)); }));
     },
     Code::kBadInput, {"scene.3.instr.0.rg.3.json", "missing", "stages 0..4 must exist"});
  ds("stage file malformed",
     [&] {
       w.import(w.dataset("malformed", [](const fs::path& p) {
         grid::writeFile(grid::stagePath(p, 3, 1, 2, false), "{\"nodes\": [");
       }));
     },
     Code::kBadInput, {"scene.3.instr.1.sg.2.json", "malformed JSON"});
  ds("task file missing",
     [&] {
       w.import(w.dataset("notasks", [](const fs::path& p) { fs::remove(grid::tasksPath(p, 3)); }));
     },
     Code::kBadInput, {"scene.3.instr.json", "missing"});
  ds("`low` names a node absent from its stage",
     [&] {
       w.import(w.dataset("lownode", [](const fs::path& p) {
         auto t = testing::tinyTasks();
         t[1].subtasks[2].object = 70;
         grid::writeFile(grid::tasksPath(p, 3), grid::dumpTasks(t));
       }));
     },
     Code::kBadInput, {"task 1 low[2]", "node 70", "not in stage 2"});
  ds("the same GRID scene imported twice",
     [&] {
       storage::importGrid(*w.db, w.data, {.threads = 1});
       storage::importGrid(*w.db, w.data, {.threads = 1});
     },
     Code::kInvalidArgument, {"scene 3"});
  ds("export of a string that is not UTF-8",
     [&] {
       engine::Task t = testing::tinyTasks()[0];
       t.subtasks[0].label = "caf\xe9";
       grid::dumpTasks({t});
     },
     Code::kBadInput, {"cannot write GRID JSON", "UTF-8"});

  auto st = [&](std::string what, std::function<void()> f, Code c, std::vector<std::string> words) {
    r.push_back({"store", what, std::move(f), c, std::move(words)});
  };
  st("a file that is not a database",
     [&] {
       grid::writeFile(w.dir / "junk.db", std::string(4096, 'x'));
       storage::Store::open((w.dir / "junk.db").string());
     },
     Code::kSchema, {"junk.db", "not an sgdb database"});
  st("a database from a newer sgdb",
     [&] {
       {
         auto d = storage::Store::open((w.dir / "newer.db").string());
         d->connection().exec("PRAGMA user_version = 999");
       }
       storage::Store::open((w.dir / "newer.db").string());
     },
     Code::kSchema, {"newer than this sgdb supports"});
  st("read-only open of a missing file",
     [&] {
       storage::Options o;
       o.read_only = true;
       storage::Store::open((w.dir / "absent.db").string(), o);
     },
     Code::kNotFound, {"absent.db", "cannot open database"});
  st("unknown episode", [&] { w.db->snapshot(99, 0); }, Code::kNotFound, {"no episode 99"});
  st("stage out of range", [&] { w.db->snapshot(w.ep, 7); }, Code::kNotFound,
     {"has stages 0..", "there is no stage 7"});
  st("scene name taken", [&] { w.db->createScene("tiny", testing::tinyBlueprint()); },
     Code::kInvalidArgument, {"a scene named 'tiny' already exists"});
  st("empty scene name", [&] { w.db->createScene("", testing::tinyBlueprint()); },
     Code::kInvalidArgument, {"scene name must not be empty"});
  st("blueprint with a dangling edge",
     [&] {
       auto g = testing::tinyBlueprint();
       g.addEdge({50, "in", 1, 77, ""});
       w.db->createScene("dangling", g);
     },
     Code::kBadInput, {"edge 50 has target 77"});
  st("episode of an unknown scene",
     [&] { w.db->createEpisode({.scene = 42}, testing::tinyWorld()); }, Code::kNotFound,
     {"no scene 42"});
  st("unknown effect profile",
     [&] { w.db->createEpisode({.scene = w.sc, .profile = "magic"}, testing::tinyWorld()); },
     Code::kInvalidArgument, {"unknown effect profile 'magic'"});
  st("task without subtasks", [&] { w.db->addTask(w.sc, engine::Task{}); }, Code::kInvalidArgument,
     {"has no subtasks"});

  auto pre = [&](std::string what, std::vector<std::string> before, std::string s,
                 std::vector<std::string> words) {
    r.push_back({"subtask preconditions (applySubtask)", what + ": `" + s + "`",
                 [before, s] {
                   auto d = storage::Store::open(":memory:");
                   auto sc = d->createScene("t", testing::tinyBlueprint());
                   auto ep = d->createEpisode({.scene = sc}, testing::tinyWorld());
                   for (const auto& b : before) d->applySubtask(ep, engine::Subtask::parse(b));
                   d->applySubtask(ep, engine::Subtask::parse(s));
                 },
                 Code::kPrecondition, std::move(words)});
  };
  pre("unknown node", {}, "move ghost 99", {"cannot move ghost 99", "node 99 does not exist"});
  pre("label does not match", {}, "move banana 5", {"labelled 'apple', not 'banana'"});
  pre("pick what cannot be picked", {}, "pick table 2", {"cannot be picked"});
  pre("pick with a full hand", {"pick apple 5"}, "pick mug 6", {"already holds 'apple'"});
  pre("place with an empty hand", {}, "place_to table 2", {"holds nothing to place"});
  pre("open an open container", {"move cabinet 3", "RevOpen cabinet 3"}, "RevOpen cabinet 3",
      {"is 'revolute_open', not 'revolute_close'"});
  pre("act on a blank (picked) node", {"pick apple 5"}, "move apple 5",
      {"node 5 is blank in this stage"});
  pre("move to a room", {}, "move kitchen 1", {"cannot move to the room itself"});
  pre("pick far from the object", {"move drawer 9"}, "pick apple 5",
      {"not near node 5 or its container"});
  r.push_back({"store",
               "a subtask after finish",
               [&] {
                 auto ep = w.db->createEpisode({.scene = w.sc}, testing::tinyWorld());
                 w.db->applySubtask(ep, engine::Subtask::parse("finish floor 0"));
                 w.db->applySubtask(ep, engine::Subtask::parse("move apple 5"));
               },
               Code::kInvalidArgument,
               {"is finished"}});

  auto db = [&](std::string what, std::function<void()> f, Code c, std::vector<std::string> words) {
    r.push_back(
        {"database state (see also fault_test.cc)", what, std::move(f), c, std::move(words)});
  };
  db("database full (max_page_count)",
     [&] {
       Sandbox x;
       x.db->connection().exec("PRAGMA max_page_count = 1");
       for (int i = 0; i < 2000; ++i) x.apply(i % 2 ? "move apple 5" : "move table 8");
     },
     Code::kFull, {"database or disk is full", "(disk or database full)"});
  db("read-only store (Options.read_only)",
     [&] {
       storage::Options o;
       o.read_only = true;
       auto ro = storage::Store::open(w.db->path(), o);
       ro->applySubtask(w.ep, engine::Subtask::parse("move table 8"));
     },
     Code::kReadOnly, {"attempt to write a readonly database"});
  db("another writer holds the lock past busy_timeout_ms",
     [&] {
       auto holder = storage::Store::open(w.db->path());
       auto txn = holder->beginWrite();
       holder->applySubtask(w.ep, engine::Subtask::parse("move table 8"));
       storage::Options o;
       o.busy_timeout_ms = 20;
       auto other = storage::Store::open(w.db->path(), o);
       other->applySubtask(w.ep, engine::Subtask::parse("move table 8"));
     },
     Code::kBusy, {"database is locked"});
  return r;
}

std::string escapeCell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out;
}

}  // namespace

TEST_CASE("every catalogued bad input gives its error code and a message naming the problem") {
  Sandbox w;
  const bool print = std::getenv("SGDB_PRINT_BAD_INPUTS") != nullptr;
  auto rows = catalogue(w);
  if (print) std::cout << "| Area | Bad input | Code | Message (as printed) |\n|---|---|---|---|\n";
  for (auto& row : rows) {
    CAPTURE(row.area);
    CAPTURE(row.input);
    std::string msg;
    Code got = Code::kInternal;
    bool threw = false;
    try {
      row.run();
    } catch (const engine::Error& e) {
      threw = true;
      got = e.code();
      msg = e.what();
    }
    REQUIRE_MESSAGE(threw, "no sgdb error");
    CHECK_MESSAGE(got == row.code, msg);
    for (const auto& word : row.words) CHECK_MESSAGE(msg.find(word) != std::string::npos, msg);
    if (print) {
      std::string shown = msg;
      // Temporary paths vary from run to run.
      auto tmp = w.dir.path().string();
      for (auto p = shown.find(tmp); p != std::string::npos; p = shown.find(tmp))
        shown.replace(p, tmp.size(), "$TMP");
      std::cout << "| " << row.area << " | " << escapeCell(row.input) << " | `"
                << engine::codeName(row.code) << "` | " << escapeCell(shown) << " |\n";
    }
  }
  CHECK(rows.size() > 50);
}
