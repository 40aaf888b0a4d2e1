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
// With LoopOptions::avoid_undo (default) it also refuses a subtask that undoes
// the previous one (putting back what was just picked up, closing what was just
// opened, picking up what was just put down): the next most probable pair is
// taken instead.  With LoopOptions::place_in_room (default) a place_to onto an
// object in another room than the robot's becomes a move to that object.
// A step limit and loop detection (a world state seen before) stop a runaway
// plan with a clear stop reason; the loop never hangs.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "engine/types.h"
#include "planner/instruction.h"
#include "planner/planner.h"
#include "planner/state_key.h"
#include "storage/store.h"

namespace sgdb::planner {

struct LoopOptions {
  int max_steps = 40;           // subtasks at most (finish included)
  bool mask_infeasible = true;  // false: execute the network's raw choice (may be refused)
  int top_objects = 16;         // objects considered per action when masking
  bool detect_loops = true;     // stop when a world state repeats
  // Refuse a non-move subtask whose result puts every object back where it was
  // before the previous non-move subtask; the next most probable executable
  // pair is taken.  No generated ground-truth task does that; of grid-mini's
  // 530, the 5 that ask to carry an object to where it already lies do
  // (tests/planner/closed_loop_test.cc).  Needs mask_infeasible.
  bool avoid_undo = true;
  // A place_to onto an object in another room than the robot's becomes a move
  // to that object (the place_to can follow at the next step): a robot puts
  // things down where it is.  GRID's stage rules allow the far place_to
  // (place_to has no nearness precondition), but no ground-truth task does it,
  // generated or the authors' (tests/planner/closed_loop_test.cc).
  bool place_in_room = true;
  // Refuse a subtask that changes nothing (the world state after it, robot
  // included, is the one before it: "move X" when the robot already stands
  // at X); the next most probable executable pair is taken instead.  A
  // network stuck on one subtask moves on instead of being stopped by
  // detect_loops.  No ground-truth task has such a step, generated or the
  // authors' (tests/planner/closed_loop_test.cc).  Needs mask_infeasible.
  bool avoid_noop = true;
  // Also refuse a move that brings back a state seen since the last non-move
  // subtask: walking back and forth between the same places with nothing done
  // in between (after the undo rule refused putting an object back where it
  // came from, the network walks back to that place instead).  It would also
  // refuse "go to the sofa and come back", which no GRID task asks: no
  // ground-truth task makes such a move (tests/planner/closed_loop_test.cc).
  // It remembers the newest 32 states of the leg.  Needs mask_infeasible.
  bool avoid_revisit = true;
  // An instruction longer than the network reads (ModelInfo::max_words tokens)
  // is planned a part at a time (splitInstruction): when the network answers
  // finish for a part that is not the last, the loop goes on with the next one;
  // a part that names an object of the scene must execute a subtask before its
  // finish counts; parts that name none are dropped (a leading preamble) or
  // joined to the part before (partsToPlan).  An instruction that fits is
  // planned whole, as before.
  bool split_long = true;
  // A step whose network's own first choice had a lower probability than this
  // is reported as doubtful (LoopResult::doubtful).
  double doubtful_below = 0.5;
  // Called after each executed step (for printing as the robot goes).
  std::function<void(const struct LoopStep&)> on_step;
};

struct LoopStep {
  engine::StageIndex stage = 0;    // the stage the subtask was executed at
  engine::Subtask subtask;         // what was executed
  engine::Subtask network_choice;  // the network's own first choice
  bool masked = false;             // subtask != network_choice
  bool undo_avoided = false;       // the network's best executable pair undid the previous step
  bool moved_first = false;        // a place_to in another room became a move there
  bool noop_avoided = false;       // the best pair changed nothing
  bool revisit_avoided = false;    // the best pair walked back to a state of this leg
  int part = 0;                    // the instruction part planned (0 unless split)
  double confidence = 0;      // the network's probability of `subtask` (planner::probabilityOf)
  double top_confidence = 0;  // ... of its own first choice, network_choice
  double predict_ms = 0;      // network time
  double step_ms = 0;         // predict + mask + apply + store write
};

enum class StopReason { kFinished, kStepLimit, kLoop, kNoFeasible, kRefused };
std::string_view stopReasonName(StopReason r);

// What the robot can check about a plan, besides `finished` (which only means
// "the network said finish"): the objects the instruction names that no step
// touched, and the steps where the network was unsure.
struct LoopResult {
  std::vector<LoopStep> steps;
  bool finished = false;  // the network said finish (not: the instruction is done)
  // Labels of scene objects the instruction names (namedObjects) that no
  // executed step touched: no subtask named the object or an object in or on
  // it.  Non-empty after a finish: the plan likely skipped part of the task.
  std::vector<std::string> untouched;
  // Indices into `steps` whose top_confidence was below
  // LoopOptions::doubtful_below.
  std::vector<int> doubtful;
  // With a search (planner/search.h): searches run (1 + re-plans), states
  // expanded; whether the episode's goal holds at the end (unset: no goal).
  int searches = 0;
  int expansions = 0;
  std::optional<bool> goal_met;
  std::vector<std::string> goal_unmet;
  StopReason reason = StopReason::kFinished;
  std::string detail;  // human-readable reason
  engine::StageIndex final_stage = 0;
  int masked = 0;           // steps where masking changed the network's choice
  int undo_avoided = 0;     // of those, steps where an undoing subtask was refused
  int moved_first = 0;      // of those, steps where a place_to in another room became a move
  int noop_avoided = 0;     // of those, steps where a subtask that changes nothing was refused
  int revisit_avoided = 0;  // of those, steps where a move back (avoid_revisit) was refused
  std::vector<std::string> parts;  // the instruction as planned: one part unless split
  double total_ms = 0;
  // {"subtasks": [...], "finished": bool, "stages": N, "stop": "...", "masked": M,
  //  "undo_avoided": U, "moved_first": F, "noop_avoided": N,
  //  "revisit_avoided": R, "total_ms": T, "confidence": [per step],
  //  "untouched": [...], "doubtful": [step indices], "parts": [...] (only when split)}
  std::string json() const;
};

// The loop's safe decoding for one step, for a caller that executes the
// subtasks itself: a robot-side loop (examples/plan_loop) or serve's plan_step.
// runLoop decodes every step with one.  It keeps what the undo rule needs (the
// placement before the previous non-move subtask), so one StepDecoder follows
// one episode; executed() tells it what was done.
//
//   planner::StepDecoder dec(engine::profile(info.profile));
//   dec.resume(store, ep);                    // or start(world) for a new episode
//   auto c = dec.choose(planner.predict(w, text), w);
//   if (c.subtask) {
//     store.applySubtask(ep, *c.subtask);
//     dec.executed(*c.subtask, store.current(ep));
//   }
//
// Uses LoopOptions' mask_infeasible, top_objects, avoid_undo, place_in_room,
// avoid_noop and avoid_revisit.
// REQUIRES: `profile` outlives the decoder.
class StepDecoder {
 public:
  explicit StepDecoder(const engine::EffectProfile& profile, const LoopOptions& opt = {});

  // A new episode at world `w`: no previous step to undo.
  void start(const engine::World& w);
  // Takes the undo memory from the recorded history of episode `ep`: the
  // placement before its latest non-move subtask, unless an observation was
  // written after that subtask (then there is nothing to undo); and, for
  // avoid_revisit, the states of the stages since then.
  void resume(const storage::Store& store, storage::EpisodeId ep);

  struct Choice {
    std::optional<engine::Subtask> subtask;  // nullopt: nothing executable was found
    engine::Subtask network_choice;          // the network's own first choice
    bool undo_avoided = false;               // the best executable pair undid the previous step
    bool moved_first = false;                // a place_to in another room became a move there
    bool noop_avoided = false;               // the best pair changed nothing
    bool revisit_avoided = false;            // the best pair was a move back (avoid_revisit)
    bool masked() const { return !subtask || !(*subtask == network_choice); }
  };
  // The subtask to execute at world `w` for prediction `p`.  With
  // `allow_finish` false, finish is not taken (the loop's rule for a part of a
  // split instruction that has done nothing yet).  Without mask_infeasible the
  // network's raw choice is returned.
  Choice choose(const Prediction& p, const engine::World& w, bool allow_finish = true) const;

  // Records that `s` was executed and produced world `after`.
  void executed(const engine::Subtask& s, const engine::World& after);

  // The placement (placementKey) the undo rule refuses to go back to; "" = none.
  const std::string& undoTarget() const { return before_previous_; }

 private:
  const engine::EffectProfile& profile_;
  LoopOptions opt_;
  std::string before_previous_;  // placement before the previous non-move subtask
  std::string placement_now_;    // placement now (before the next non-move subtask)
  // The states since the last non-move subtask (avoid_revisit), the newest
  // kLegMemory of them: what resume() reads back costs the same at stage 10
  // and at stage 100,000, however long the robot has been moving about.
  static constexpr std::size_t kLegMemory = 32;
  std::deque<std::string> leg_;
  void remember(std::string state);

  // The choice without the no-op rule, among pairs `veto` does not refuse;
  // `source` is the network's pair a room-rule move replaced.
  std::optional<engine::Subtask> decode(const Prediction& p, const engine::World& w,
                                        bool allow_finish, const std::vector<engine::Subtask>& veto,
                                        Choice& c, std::optional<engine::Subtask>& source) const;
};

// Sets r.goal_met and r.goal_unmet from the episode's stored goal
// (Store::goal) at its latest stage; leaves them unset when it has none.
// Both loops (runLoop, runSearchLoop) end with it.
void reportGoal(const storage::Store& store, storage::EpisodeId ep, LoopResult& r);

// Runs the loop on episode `ep` from its latest stage.  Each executed subtask
// is written by Store::applySubtask (one transaction per step).
// REQUIRES: the episode is not finished.
LoopResult runLoop(storage::Store& store, storage::EpisodeId ep, const Planner& planner,
                   std::string_view instruction, const LoopOptions& opt = {});

// Whether applying `s` to `w` puts the world back in the placement `before`
// (a placementKey).  False for move and finish, which place nothing, and for
// opening (ground-truth long tasks close a container and reopen it).
bool undoes(const engine::World& w, const engine::Subtask& s, const engine::EffectProfile& profile,
            const std::string& before);

// Whether `s` is a place_to onto an object outside the robot's room (false
// when the robot is in no room, and for every other action).
bool placesInOtherRoom(const engine::World& w, const engine::Subtask& s);

// The room rule for one step: the move to the target of `s` when `s` is a
// place_to in another room and that move passes `profile`; nullopt otherwise.
std::optional<engine::Subtask> moveBeforePlace(const engine::World& w, const engine::Subtask& s,
                                               const engine::EffectProfile& profile);

}  // namespace sgdb::planner
