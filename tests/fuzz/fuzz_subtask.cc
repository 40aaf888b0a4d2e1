// Fuzz target: the subtask parser, engine::Subtask::parse ("ACTION LABEL ID").
// It must accept the text or throw Error(kBadInput); an accepted subtask must
// print (str) to text that parses back to the same subtask.
#include <set>

#include "engine/grid_json.h"
#include "engine/types.h"
#include "tests/fixtures.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

using namespace sgdb;
namespace grid = engine::grid;

void seeds(fuzz::Seeds& s) {
  std::set<std::string> lines;
  for (const auto& t : testing::tinyTasks())
    for (const auto& st : t.subtasks) lines.insert(st.str());
  for (const char* l : {"move  pear  45", "pick pear 9223372036854775807", "finish floor 0",
                        "place_to desk with drawers 37\r\n", "LongOpen drawer -1", "move 5"})
    lines.insert(l);
  if (auto g = fuzz::gridMini(); !g.empty()) {
    for (int scene : grid::listScenes(g)) {
      std::vector<engine::Task> tasks;
      fuzz::guard([&] { tasks = grid::readTasks(grid::tasksPath(g, scene)); });
      for (const auto& t : tasks)
        for (const auto& st : t.subtasks)
          if (lines.size() < 300) lines.insert(st.str());
    }
  }
  int i = 0;
  for (const auto& l : lines) s.add("subtask" + std::to_string(i++), l);
}

}  // namespace

SGDB_FUZZ_SEEDS(seeds)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::guard([&] {
    engine::Subtask s = engine::Subtask::parse(text);
    fuzz::require(!s.label.empty(), "parsed a subtask with an empty label");
    fuzz::require(s.object >= 0, "parsed a negative node id");
    fuzz::require(engine::parseAction(engine::actionName(s.action)) == s.action,
                  "action name does not parse back");
    std::string printed = s.str();
    engine::Subtask back;
    fuzz::guard([&] { back = engine::Subtask::parse(printed); }, {});
    fuzz::require(back == s, "\"" + printed + "\" parses to a different subtask");
    // A task file holding it (what export writes) must read back the same.
    engine::Task t;
    t.id = 1;
    t.type = "fuzz";
    t.subtasks = {s};
    fuzz::guard([&] {
      auto tasks = grid::parseTasks(grid::dumpTasks({t}), "round trip");
      fuzz::require(tasks.size() == 1 && tasks[0].subtasks == t.subtasks,
                    "a task file with \"" + printed + "\" reads back differently");
    });
  });
  return 0;
}
