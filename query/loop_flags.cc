#include "query/loop_flags.h"

#include <string>

#include <CLI/CLI.hpp>

#include "planner/closed_loop.h"

namespace sgdb::query {

void addLoopFlags(CLI::App& sub, planner::LoopOptions& lo, std::string_view help_prefix) {
  const std::string p(help_prefix);
  sub.add_option("--max-steps", lo.max_steps, p + "step limit (subtasks per task, finish included)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub.add_flag_callback(
      "--no-mask", [&lo] { lo.mask_infeasible = false; },
      p + "execute the network's raw choice (no safe decoding)");
  sub.add_flag_callback(
      "--allow-undo", [&lo] { lo.avoid_undo = false; },
      p + "let a subtask undo the previous one (default: refused, the next best is taken)");
  sub.add_flag_callback(
      "--allow-revisit", [&lo] { lo.avoid_revisit = false; },
      p + "let a move go back to a state seen since the last non-move subtask (default: "
          "refused, the next best is taken)");
  sub.add_flag_callback(
      "--allow-noop", [&lo] { lo.avoid_noop = false; },
      p + "let a subtask that changes nothing be executed (default: refused, the next best is "
          "taken)");
  sub.add_flag_callback(
      "--place-anywhere", [&lo] { lo.place_in_room = false; },
      p + "let place_to target an object in another room than the robot's (default: refused, "
          "the robot moves there first)");
  sub.add_flag_callback(
      "--no-split", [&lo] { lo.split_long = false; },
      p + "feed an instruction longer than the model reads whole (default: a part at a time)");
}

}  // namespace sgdb::query
