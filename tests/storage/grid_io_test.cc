#include <doctest/doctest.h>

#include <sys/stat.h>

#include <optional>

#include <filesystem>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "storage/grid_io.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

using namespace sgdb;
using engine::Code;
namespace fs = std::filesystem;
namespace grid = engine::grid;

namespace {

// Compares every JSON file of `a` with the same file of `b` under the
// normalised comparison; returns the number of files compared.
int compareDirs(const fs::path& a, const fs::path& b, int* byte_equal) {
  int n = 0;
  *byte_equal = 0;
  for (const auto& ent : fs::recursive_directory_iterator(a)) {
    if (ent.path().extension() != ".json") continue;
    fs::path rel = fs::relative(ent.path(), a);
    CAPTURE(rel.string());
    REQUIRE(fs::exists(b / rel));
    std::string ta = grid::readFile(ent.path()), tb = grid::readFile(b / rel);
    if (ta == tb) ++*byte_equal;
    std::string name = rel.filename().string();
    if (name.find(".instr.json") != std::string::npos) {
      auto x = grid::parseTasks(ta, "a"), y = grid::parseTasks(tb, "b");
      REQUIRE(x.size() == y.size());
      for (std::size_t i = 0; i < x.size(); ++i) {
        CHECK(x[i].id == y[i].id);
        CHECK(x[i].instruction == y[i].instruction);
        CHECK(x[i].subtasks == y[i].subtasks);
      }
    } else if (name.find(".rg.") != std::string::npos) {
      CHECK(grid::parseRobotGraph(ta, "a").sameAs(grid::parseRobotGraph(tb, "b")));
    } else {
      CHECK(grid::parseSceneGraph(ta, "a").sameAs(grid::parseSceneGraph(tb, "b")));
    }
    ++n;
  }
  return n;
}

void expectImportError(const fs::path& dir, std::initializer_list<const char*> needles,
                       const storage::ImportOptions& opt = {},
                       std::optional<Code> code = std::nullopt) {
  testing::TempDir d;
  auto db = storage::Store::open((d / "x.db").string());
  try {
    storage::importGrid(*db, dir, opt);
    FAIL("expected an import error");
  } catch (const engine::Error& e) {
    if (code)
      CHECK(e.code() == *code);
    else
      CHECK((e.code() == Code::kBadInput || e.code() == Code::kNotFound));
    for (const char* n : needles) {
      CAPTURE(n);
      CAPTURE(e.what());
      CHECK(std::string(e.what()).find(n) != std::string::npos);
    }
  }
  // All or nothing: no scene, task or episode was written.
  CHECK(db->scenes().empty());
  CHECK(db->episodes().empty());
}

}  // namespace

TEST_CASE("import + export of a generated dataset round-trips byte for byte") {
  testing::TempDir d;
  testing::writeTinyDataset(d / "in", 3, testing::tinyTasks());
  auto db = storage::Store::open((d / "x.db").string());
  auto rep = storage::importGrid(*db, d / "in");
  CHECK(rep.scenes == 1);
  CHECK(rep.tasks == 2);
  CHECK(rep.stages == 10);
  storage::exportGrid(*db, d / "out");
  int bytes = 0;
  CHECK(compareDirs(d / "in", d / "out", &bytes) == 22);
  CHECK(bytes == 22);
  // Re-importing the same scene is refused.
  CHECK_THROWS_WITH_AS(storage::importGrid(*db, d / "in"), doctest::Contains("already in"),
                       engine::Error);
}

TEST_CASE("single episode and single stage export") {
  testing::TempDir d;
  testing::writeTinyDataset(d / "in", 3, testing::tinyTasks());
  auto db = storage::Store::open((d / "x.db").string());
  storage::importGrid(*db, d / "in");
  auto eps = db->episodes();
  REQUIRE(eps.size() == 2);
  storage::ExportOptions o;
  o.episode = eps[1].id;
  o.stage = 2;
  auto r = storage::exportGrid(*db, d / "one", o);
  CHECK(r.files == 4);  // blueprint, task file, sg, rg
  auto sg = grid::readSceneGraph(grid::stagePath(d / "one", 3, 1, 2, false));
  auto orig = grid::readSceneGraph(grid::stagePath(d / "in", 3, 1, 2, false));
  CHECK(sg.sameAs(orig));
  o.stage = 9;
  CHECK_THROWS_WITH_AS(storage::exportGrid(*db, d / "bad", o), doctest::Contains("no stage 9"),
                       engine::Error);
}

TEST_CASE("bad datasets are refused with the file and the problem, and nothing is written") {
  testing::TempDir d;
  auto make = [&](const std::string& name) {
    fs::path p = d / name;
    testing::writeTinyDataset(p, 3, testing::tinyTasks());
    return p;
  };
  {
    auto p = make("malformed");
    grid::writeFile(grid::stagePath(p, 3, 1, 2, false), "{\"nodes\": [");
    expectImportError(p, {"scene.3.instr.1.sg.2.json", "malformed JSON"});
  }
  {
    auto p = make("missing");
    fs::remove(grid::stagePath(p, 3, 0, 3, true));
    expectImportError(p, {"scene.3.instr.0.rg.3.json", "missing"});
  }
  {
    auto p = make("dangling");
    auto g = grid::readSceneGraph(grid::stagePath(p, 3, 0, 1, false));
    g.addEdge({99, "in", 2, 1234, ""});
    grid::writeFile(grid::stagePath(p, 3, 0, 1, false), grid::dumpSceneGraph(g));
    expectImportError(p, {"scene.3.instr.0.sg.1.json", "edge 99", "target 1234"});
  }
  {
    auto p = make("duplicate");
    std::string t = grid::readFile(grid::blueprintPath(p, 3));
    auto pos = t.find("\"id\": 5");
    REQUIRE(pos != std::string::npos);
    t.replace(pos, 7, "\"id\": 6");
    grid::writeFile(grid::blueprintPath(p, 3), t);
    expectImportError(p, {"scene.3.scene_graph.json", "duplicate node id 6"});
  }
  {
    auto p = make("action");
    auto tasks = testing::tinyTasks();
    std::string t = grid::dumpTasks(tasks);
    auto pos = t.find("\"pick apple 5\"");
    t.replace(pos, 14, "\"grab apple 5\"");
    grid::writeFile(grid::tasksPath(p, 3), t);
    expectImportError(p, {"scene.3.instr.json", "task 0", "unknown action 'grab'"});
  }
  {
    auto p = make("lownode");
    auto tasks = testing::tinyTasks();
    tasks[1].subtasks[2].object = 70;
    grid::writeFile(grid::tasksPath(p, 3), grid::dumpTasks(tasks));
    expectImportError(p, {"task 1 low[2]", "node 70", "not in stage 2"});
  }
  {
    auto p = make("notasks");
    fs::remove(grid::tasksPath(p, 3));
    expectImportError(p, {"scene.3.instr.json", "missing"});
  }
  expectImportError(d / "nowhere", {"nowhere"});
}

TEST_CASE("import reads regular files only, within a size limit, and checks the task lists") {
  testing::TempDir d;
  auto make = [&](const std::string& name) {
    fs::path p = d / name;
    testing::writeTinyDataset(p, 3, testing::tinyTasks());
    return p;
  };
  {
    auto p = make("fifo");  // would block a plain read forever
    const auto f = grid::stagePath(p, 3, 1, 2, false);
    fs::remove(f);
    REQUIRE(::mkfifo(f.c_str(), 0600) == 0);
    expectImportError(p, {"scene.3.instr.1.sg.2.json", "FIFO", "not a regular file"});
  }
  {
    auto p = make("device");  // /dev/zero would never end
    const auto f = grid::stagePath(p, 3, 0, 1, true);
    fs::remove(f);
    fs::create_symlink("/dev/zero", f);
    expectImportError(p, {"scene.3.instr.0.rg.1.json", "character device"});
  }
  {
    auto p = make("directory");
    const auto f = grid::stagePath(p, 3, 0, 2, false);
    fs::remove(f);
    fs::create_directory(f);
    expectImportError(p, {"scene.3.instr.0.sg.2.json", "directory"});
  }
  {
    auto p = make("size");
    storage::ImportOptions small;
    small.max_file_bytes = 200;
    expectImportError(p, {"over the limit of 200 bytes"}, small, Code::kTooLarge);
  }
  {
    auto p = make("after-finish");
    auto tasks = testing::tinyTasks();
    tasks[0].subtasks.insert(tasks[0].subtasks.begin() + 2,
                             engine::Subtask::parse("finish floor 0"));
    grid::writeFile(grid::tasksPath(p, 3), grid::dumpTasks(tasks));
    expectImportError(p, {"task 0 low[2]", "finish is the last subtask"});
  }
  {
    auto p = make("finish-args");
    auto tasks = testing::tinyTasks();
    tasks[1].subtasks.back() = engine::Subtask::parse("finish banana 999");
    grid::writeFile(grid::tasksPath(p, 3), grid::dumpTasks(tasks));
    expectImportError(p, {"task 1 low[4]", "finish floor 0"});
  }
  {
    auto p = make("label");
    auto tasks = testing::tinyTasks();
    tasks[0].subtasks[0].label = "pear";  // node 5 is the apple
    grid::writeFile(grid::tasksPath(p, 3), grid::dumpTasks(tasks));
    expectImportError(p, {"task 0 low[0]", "'pear'", "'apple'"});
  }
  {
    auto p = make("threads");
    storage::ImportOptions many;
    many.threads = 100000;
    expectImportError(p, {"100000 threads"}, many, Code::kInvalidArgument);
  }
}

TEST_CASE("the shared GRID scene: import, exact replay and lossless export") {
  SGDB_REQUIRE_GRID_MINI(dir);
  testing::TempDir d;
  auto dbpath = (d / "grid.db").string();
  storage::ImportReport rep;
  {
    auto db = storage::Store::open(dbpath);
    rep = storage::importGrid(*db, dir);
    CHECK(rep.tasks == 530);
    CHECK(rep.stages == 2507);
    // Replay: a snapshot equals the dataset's file.
    auto eps = db->episodes();
    REQUIRE(eps.size() == 530);
    auto w = db->snapshot(eps[7].id, 2);
    auto sg = grid::readSceneGraph(grid::stagePath(dir, 2, 7, 2, false));
    auto rg = grid::readRobotGraph(grid::stagePath(dir, 2, 7, 2, true));
    CHECK(w.scene.sameAs(sg));
    CHECK(w.robot.sameAs(rg));
    storage::exportGrid(*db, d / "out");
    db->connection();
  }
  {
    // Size: blueprint stored once, stages as deltas (target: <= 2% of the JSON).
    auto db = storage::Store::open(dbpath);
    storage::Statement(db->connection(), "PRAGMA wal_checkpoint(TRUNCATE)").step();
  }
  double ratio = static_cast<double>(fs::file_size(dbpath)) / static_cast<double>(rep.json_bytes);
  MESSAGE("database is " << 100.0 * ratio << "% of the JSON's bytes");
  CHECK(ratio <= 0.02);
  int bytes = 0;
  int n = compareDirs(dir, d / "out", &bytes);
  CHECK(n == 5016);
  MESSAGE(bytes << " of " << n << " files byte-identical after export");
  CHECK(bytes == n);
}
