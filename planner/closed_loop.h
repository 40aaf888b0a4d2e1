// The closed loop: predict a subtask, execute it with the updater, record the
// new stage in the store, predict again, until `finish` (torch-free header).
//
//   auto planner = planner::Planner::load({});
//   LoopResult r = planner::runLoop(store, episode, *planner, "Bring the teacup ...");
//   for (auto& s : r.steps) std::cout << s.subtask.str() << "\n";
//
// Safe decoding: with LoopOptions::mask_infeasible (default) every emitted
// subtask passes the episode's effect-profile preconditions: the loop takes
// the most probable executable <action, object> pair (planner::bestFeasible)
// and counts how often that changed the network's first choice.
// A step limit and loop detection (a world state seen before) stop a runaway
// plan with a clear stop reason; the loop never hangs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/types.h"
#include "planner/planner.h"
#include "storage/store.h"

namespace sgdb::planner {

struct LoopOptions {
  int max_steps = 40;           // subtasks at most (finish included)
  bool mask_infeasible = true;  // false: execute the network's raw choice (may be refused)
  int top_objects = 16;         // objects considered per action when masking
  bool detect_loops = true;     // stop when a world state repeats
  // Called after each executed step (for printing as the robot goes).
  std::function<void(const struct LoopStep&)> on_step;
};

struct LoopStep {
  engine::StageIndex stage = 0;   // the stage the subtask was executed at
  engine::Subtask subtask;        // what was executed
  engine::Subtask network_choice; // the network's own first choice
  bool masked = false;            // subtask != network_choice
  double predict_ms = 0;          // network time
  double step_ms = 0;             // predict + mask + apply + store write
};

enum class StopReason { kFinished, kStepLimit, kLoop, kNoFeasible, kRefused };
std::string_view stopReasonName(StopReason r);

struct LoopResult {
  std::vector<LoopStep> steps;
  bool finished = false;
  StopReason reason = StopReason::kFinished;
  std::string detail;        // human-readable reason
  engine::StageIndex final_stage = 0;
  int masked = 0;            // steps where masking changed the network's choice
  double total_ms = 0;
  // {"subtasks": [...], "finished": bool, "stages": N, "stop": "...", "masked": M}
  std::string json() const;
};

// Runs the loop on episode `ep` from its latest stage.  Each executed subtask
// is written by Store::applySubtask (one transaction per step).
// REQUIRES: the episode is not finished.
LoopResult runLoop(storage::Store& store, storage::EpisodeId ep, const Planner& planner,
                   std::string_view instruction, const LoopOptions& opt = {});

// Whether `got` reaches the goal of `want` (the state the ground-truth subtasks
// reach): every object (by uid) is in the same container object with the same
// state, and the robot holds the same object.  Node ids may differ (GRID
// re-numbers placed objects).
bool sameGoalState(const engine::World& got, const engine::World& want, std::string* why = nullptr);

struct ClosedLoopRequest {
  std::vector<std::string> datasets;  // GRID-layout directories
  LoopOptions loop;
  std::size_t max_tasks = 0;  // 0 = all
  std::function<void(std::size_t, std::size_t)> progress;
};

// Closed-loop evaluation: each task of the datasets runs from its stage 0 in
// an in-memory store; it succeeds when the loop finishes in a state that
// satisfies the goal of its ground-truth subtasks.  Returns JSON:
// {"tasks", "success", "success_rate", "finished", "masked_steps", "steps",
//  "by_length": {...}, "by_type": {...}, "mean_task_ms"}.
std::string runClosedLoopEvaluation(const Planner& planner, const ClosedLoopRequest& req);

}  // namespace sgdb::planner
