// Planning as a search over snapshots (issue 18): beam search from a world,
// candidate subtasks from the network's distribution, successor worlds from
// the updater on copies, repeated states pruned, and the goal test run on
// every candidate world.
//
//   engine::GoalTest test(goal, world);          // the goal, when there is one
//   SearchResult r = planner::search(planner, world, text, profile, &test, {});
//   if (r.found) for (auto& s : r.plan) ...      // ends with finish
//
// Cost: the negative log-probability of the subtasks (action x object, the
// network's own scores).  Each level predicts for the whole beam in one
// batch.  With a goal, a plan is found when its world passes the goal test
// (finish is then appended: "finished" means the goal holds in the predicted
// world); the network's finish is not a way out.  Without one, a plan ends
// where the network's finish is the best continuation, as the greedy loop
// ends, but the best of `beam` plans is kept.  Only executable subtasks are
// expanded (the safe-decoding mask): the undo, no-op and move-back rules of
// the greedy loop are what de-duplication does here by itself.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/effects.h"
#include "engine/goal.h"
#include "engine/types.h"
#include "planner/closed_loop.h"
#include "planner/planner.h"
#include "storage/store.h"

namespace sgdb::planner {

class GoalReader;

struct SearchOptions {
  int beam = 8;               // states kept per level
  int expand = 6;             // executable subtasks tried per state (most probable first)
  int top_objects = 16;       // objects considered per action
  int max_depth = 40;         // subtasks at most (finish not counted)
  int max_expansions = 4000;  // states expanded at most (the budget)
  // A level keeps only states ranked within this many nats of its best (and
  // `beam` at most): with a goal, a state a goal part (unmet_cost) behind the
  // best is kept only while its plan is at most 5 nats less probable.  0: the
  // beam alone.  35 was chosen on gen-long (seed 303) and gen-house: the same
  // success as 0 (97.5 %, 98-99 %) with 70 states per gen-long task instead of
  // 86; 25 expands fewer (56) but loses 3 points on gen-house
  // (docs/closed-loop.md).
  double rank_margin = 35.0;
  // runSearchLoop: subtasks executed at most (finish included), as the greedy
  // loop's LoopOptions::max_steps; past it the loop stops ("step limit").
  int max_steps = 40;
  // runSearchLoop: a step whose network probability is below this is listed
  // in LoopResult::doubtful (the search took a step the network doubted).
  double doubtful_below = 0.5;
  bool dedup = true;      // prune a world state seen before (ablation: false)
  bool goal_test = true;  // with a goal, stop on it (ablation: false = the network's finish)
  // The greedy loop's room rule as a cost: a place_to onto an object outside
  // the robot's room (GRID's rules allow it; a robot puts things down where it
  // is) costs this many nats more.
  double far_place_cost = 10.0;
  // With a goal: a state's rank adds this many nats per unmet goal part
  // (engine::GoalTest::unmetCount), and every executable subtask on a node the
  // goal names is a candidate besides the network's `expand` most probable.
  // 30 was chosen on gen-long (seed 303) toward its own goals: 3 let states
  // that move objects no goal names fill the beam (docs/closed-loop.md).
  double unmet_cost = 30.0;
  // Without a goal: a plan costs this many nats more per object the
  // instruction names (planner::namedObjects) that none of its subtasks
  // touched, in its rank and at its finish, and every executable subtask on
  // such an object is a candidate.  0: the network's finish alone ends a plan.
  // 40 was chosen on generated sets (docs/closed-loop.md: with the shipped
  // model gen-house 45 % -> 71 %, gen-unseen-70 69.5 % -> 95.0 %): the network
  // can rank the right next step 20 nats down.
  double coverage_cost = 40.0;
  // runSearchLoop on an episode without a stored goal: the goal read from the
  // words by this reader (planner/goal_reader.h), stored with the episode
  // (source "read from the words") and searched toward; where the search finds
  // no plan to it, the plan is searched without a goal.  Null: no goal.
  const GoalReader* goal_reader = nullptr;
};

// The source a goal read from the words is stored with (Store::setGoal,
// SQL goal_of(episode).source).
inline constexpr const char* kGoalReadSource = "read from the words";

struct SearchResult {
  bool found = false;                 // a plan that ends in finish (with a goal: the goal holds)
  std::vector<engine::Subtask> plan;  // ending with "finish floor 0" when found
  std::vector<double> step_cost;      // per subtask of `plan`: -log p (+ the room cost)
  double cost = 0;                    // its negative log-probability
  int expansions = 0;                 // states whose successors were generated
  int depth = 0;                      // levels searched
  std::vector<std::string> unmet;     // with a goal and nothing found: what the best plan misses
  double ms = 0;
};

// `goal_uids`: the objects the goal's facts name (their uids), whose subtasks
// are always candidates (may be empty).
SearchResult search(const Planner& planner, const engine::World& start,
                    std::string_view instruction, const engine::EffectProfile& profile,
                    const engine::GoalTest* goal, const SearchOptions& opt = {},
                    const std::vector<engine::ObjectUid>& goal_uids = {});

// The closed loop with search: from the episode's latest stage, search a plan
// (toward the episode's stored goal, Store::setGoal, when it has one; else
// toward the goal opt.goal_reader reads from the words, when set), execute
// it step by step with Store::applySubtask, and search again from the new
// stage if a step is refused (at most `max_replans` times).  `finished` means
// the plan reached finish; with a goal, goal_met says whether the goal holds
// in the store's final stage (the search only finishes where it holds in the
// predicted world).  REQUIRES: the episode is not finished.
LoopResult runSearchLoop(storage::Store& store, storage::EpisodeId ep, const Planner& planner,
                         std::string_view instruction, const SearchOptions& opt = {},
                         int max_replans = 3,
                         const std::function<void(const LoopStep&)>& on_step = {});

}  // namespace sgdb::planner
