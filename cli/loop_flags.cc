#include "cli/loop_flags.h"

#include <string>

#include <CLI/CLI.hpp>

#include "planner/closed_loop.h"
#include "planner/goal_reader.h"
#include "planner/search.h"

namespace sgdb::cli {

void addSearchFlags(CLI::App& sub, planner::SearchOptions& so) {
  sub.add_option("--beam", so.beam, "search: states kept per level")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  sub.add_option("--expand", so.expand, "search: subtasks tried per state")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  sub.add_option("--max-expansions", so.max_expansions, "search: the budget in states")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  sub.add_option("--rank-margin", so.rank_margin,
                 "search: nats behind a level's best state past which a state is dropped (0: "
                 "the beam alone)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  sub.add_option("--coverage-cost", so.coverage_cost,
                 "search without a goal: nats per object the instruction names that the plan "
                 "never touches (0: the network's finish alone ends a plan)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  sub.add_option("--unmet-cost", so.unmet_cost,
                 "search with a goal: nats per goal part not met yet (and per object moved "
                 "that no goal asks for) in a state's rank")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  sub.add_option("--max-depth", so.max_depth, "search: subtasks per plan at most")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  // Ablations (docs/closed-loop.md).
  sub.add_flag_callback(
      "--no-dedup", [&so] { so.dedup = false; },
      "search ablation: keep states seen before instead of pruning them");
  sub.add_flag_callback(
      "--no-goal-test", [&so] { so.goal_test = false; },
      "search ablation: ignore the goal; the network's finish ends a plan");
}

void addGoalReaderFlag(CLI::App& sub, std::string& path) {
  sub.add_option("--goal-reader", path,
                 "search: the goal read from the words for an episode without one (a "
                 "planner/goal_reader.h file; none: search without a goal; default: the shipped "
                 "reader)");
}

std::unique_ptr<planner::GoalReader> useGoalReader(const std::string& path,
                                                   planner::SearchOptions& so) {
  auto r = planner::GoalReader::choose(path);
  so.goal_reader = r.get();
  return r;
}

void addLoopFlags(CLI::App& sub, planner::LoopOptions& lo, std::string_view help_prefix) {
  const std::string p(help_prefix);
  sub.add_option("--max-steps", lo.max_steps, p + "step limit (subtasks per task, finish included)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  // Each flag switches one rule of the loop off (they are all on by default).
  struct Off {
    const char* name;
    bool planner::LoopOptions::*rule;
    const char* help;
  };
  static constexpr Off kOff[] = {
      {"--no-mask", &planner::LoopOptions::mask_infeasible,
       "execute the network's raw choice (no safe decoding)"},
      {"--allow-undo", &planner::LoopOptions::avoid_undo,
       "let a subtask undo the previous one (default: refused, the next best is taken)"},
      {"--allow-revisit", &planner::LoopOptions::avoid_revisit,
       "let a move go back to a state seen since the last non-move subtask (default: refused, "
       "the next best is taken)"},
      {"--allow-noop", &planner::LoopOptions::avoid_noop,
       "let a subtask that changes nothing be executed (default: refused, the next best is "
       "taken)"},
      {"--place-anywhere", &planner::LoopOptions::place_in_room,
       "let place_to target an object in another room than the robot's (default: refused, the "
       "robot moves there first)"},
      {"--no-split", &planner::LoopOptions::split_long,
       "feed an instruction longer than the model reads whole (default: a part at a time)"},
  };
  for (const Off& f : kOff)
    sub.add_flag_callback(
        f.name, [&lo, rule = f.rule] { lo.*rule = false; }, p + f.help);
}

}  // namespace sgdb::cli
