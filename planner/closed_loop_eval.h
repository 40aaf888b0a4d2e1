// Closed-loop evaluation (`sgdb eval --closed-loop`): every task of GRID-layout
// datasets planned from its stage 0 and scored by the goal state it reaches.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "planner/closed_loop.h"

namespace sgdb::planner {

// Whether `got` reaches the goal of `want` (the state the ground-truth subtasks
// reach): every object (by uid) is in the same container object with the same
// state, and the robot holds the same object.  Node ids may differ (GRID
// re-numbers placed objects).  `why`, when given, gets the first difference.
bool sameGoalState(const engine::World& got, const engine::World& want, std::string* why = nullptr);

// A task the closed loop did not bring to its goal.
struct ClosedLoopFailure {
  std::string dataset;
  int scene = 0;
  std::int64_t task = 0;
  std::string type, instruction;
  std::vector<std::string> expected, planned;  // subtasks
  bool finished = false;
  std::string stop;  // stopReasonName
  std::string why;   // the first object whose final state differs from the goal's, when the
                     // loop finished; else the loop's stop detail
};

struct ClosedLoopRequest {
  std::vector<std::string> datasets;  // GRID-layout directories
  LoopOptions loop;
  std::size_t max_tasks = 0;  // 0 = all
  std::function<void(std::size_t, std::size_t)> progress;
  // Called for each task that does not succeed, for auditing (sgdb eval
  // --closed-loop --failures F).
  std::function<void(const ClosedLoopFailure&)> on_failure;
  // Plans each task instead of runLoop(store, ep, planner, instruction, loop)
  // when set (sgdb eval --closed-loop --search: planner::runSearchLoop).
  std::function<LoopResult(storage::Store&, storage::EpisodeId, std::string_view)> runner;
  // Store each task's goal (engine::goalBetween its stage 0 and the state its
  // ground-truth subtasks reach) with its episode first, so a search plans
  // toward it: an oracle goal, the upper bound for a goal read from the words.
  bool give_goal = false;
};

struct ClosedLoopCount {
  std::int64_t tasks = 0, success = 0;
  double successRate() const { return tasks ? static_cast<double>(success) / tasks : 0.0; }
};

struct ClosedLoopReport {
  ClosedLoopCount all;
  std::int64_t finished = 0, steps = 0;
  // Steps where a loop rule changed the network's first choice.
  std::int64_t masked = 0, undo_avoided = 0, moved_first = 0, noop_avoided = 0, revisit_avoided = 0;
  double mean_task_ms = 0, p50_task_ms = 0, max_task_ms = 0;
  // With a search: searches run (1 + re-plans) and states expanded, in all.
  std::int64_t searches = 0, expansions = 0;
  std::map<std::size_t, ClosedLoopCount> by_length;  // ground-truth subtasks
  std::map<std::string, ClosedLoopCount> by_type;    // task type
  // By goals: the objects the ground-truth subtasks move or leave in hand
  // (engine::goalBetween's in and holds facts; a go-to task counts 1).
  std::map<std::size_t, ClosedLoopCount> by_goals;
};

// Closed-loop evaluation: each task of the datasets runs from its stage 0 in
// an in-memory store; it succeeds when the loop finishes in a state that
// satisfies the goal of its ground-truth subtasks.
ClosedLoopReport runClosedLoopEvaluation(const Planner& planner, const ClosedLoopRequest& req);

}  // namespace sgdb::planner
