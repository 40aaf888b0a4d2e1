// Evaluation suites of hand-written tasks (tests/data/ood/README.md): the
// out-of-distribution yardstick, never used for training.
//
//   auto suites = planner::readSuites({"tests/data/ood/house_a.tasks.json"});
//   SuiteReport r = planner::runSuites(*planner, suites, {});
//   std::cout << r.text();            // by suite, by tag, overall
//
// A suite file names a scene (a GRID scene-graph file, the shared grid-mini
// scene, or a Spark-DSG file with its label space) and its tasks: an
// instruction, where the robot starts (near, holding), the goal as
// engine::Goal JSON over the start world's node ids, tags, and a reference
// solution.  A task succeeds when the closed loop finishes (the network said
// finish) and the goal holds in the final world (engine::GoalTest, others
// unchanged).  With `replay`, the reference solutions are executed instead of
// the planner: a check of the suite itself.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/types.h"
#include "planner/closed_loop.h"
#include "planner/search.h"

namespace sgdb::planner {

struct SuiteTask {
  std::string id;
  std::string instruction;
  engine::NodeId near = 0;
  std::optional<engine::NodeId> holding;
  std::vector<std::string> tags;
  std::string goal_json;  // engine::Goal JSON over the start world's node ids
  std::vector<engine::Subtask> solution;
};

struct Suite {
  std::string path;    // the suite file
  std::string name;    // "house_a"
  std::string source;  // where its scene comes from, for people
  engine::SceneGraph scene;
  std::vector<SuiteTask> tasks;
};

// Reads suite files.  A suite whose scene is the shared grid-mini scene is
// left out (named in *skipped) when $SGDB_GRID_MINI (or `grid_mini`) does not
// hold it.  Throws engine::Error(kBadInput) naming the file, task and field
// that is wrong, kNotFound for a missing file.
std::vector<Suite> readSuites(const std::vector<std::filesystem::path>& files,
                              const std::filesystem::path& grid_mini = {},
                              std::vector<std::string>* skipped = nullptr);

struct SuiteTaskResult {
  std::string suite, id, instruction;
  std::vector<std::string> tags;
  bool success = false;
  bool finished = false;  // the network said finish (or the solution ended with finish)
  std::string stop;
  std::vector<std::string> planned;
  std::vector<std::string> unmet;  // the goal parts not met in the final world
  // What the plan itself says (LoopResult): named objects no step touched, and
  // whether some step's network choice was doubtful.  "Flagged" = either.
  std::vector<std::string> untouched;
  bool doubtful = false;
  std::string goal_read;  // by search: the goal read from the words (engine::Goal::str), if any
  bool flagged() const { return !untouched.empty() || doubtful; }
  double ms = 0;
};

struct SuiteCount {
  std::int64_t tasks = 0, success = 0, finished = 0;
  double rate() const { return tasks ? static_cast<double>(success) / tasks : 0.0; }
};

struct SuiteReport {
  std::string model;  // "" for a replay
  std::vector<SuiteTaskResult> tasks;
  SuiteCount overall;
  std::map<std::string, SuiteCount> by_suite, by_tag;
  // finished but the goal not reached: the plan said it was done and was not.
  std::int64_t false_finish = 0;
  // Of those, the ones the plan flagged itself; and successes it flagged
  // (false alarms).
  std::int64_t false_finish_flagged = 0, success_flagged = 0;
  std::int64_t expansions = 0;  // with a search: states expanded in all
  std::string json() const;     // {"model", "tasks", "success", "success_rate", "false_finish",
                                //  "by_suite": {...}, "by_tag": {...}, "results": [...]}
  std::string text() const;     // the same for people
};

// How runSuites plans: the greedy loop (default), or the search
// (planner/search.h); `give_goal` stores each task's goal with its episode
// first, so that the search plans toward it: an oracle goal, an upper bound
// for a planner that must infer the goal from the words.
struct SuiteMode {
  bool replay = false;                  // the reference solutions, no planner
  std::optional<SearchOptions> search;  // search instead of the greedy loop
  bool give_goal = false;
};

// Runs every task of `suites` in an in-memory store.  `planner` may be null
// only with `replay`.  `progress(done, total)` is called after each task.
SuiteReport runSuites(const Planner* planner, const std::vector<Suite>& suites,
                      const LoopOptions& loop, const SuiteMode& mode = {},
                      const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace sgdb::planner
