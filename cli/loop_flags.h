// The closed loop's command-line options, shared by `sgdb plan` and `sgdb eval
// --closed-loop` so both spell, default and document them the same way.
//
//   planner::LoopOptions lo;                 // the defaults: every loop rule on
//   addLoopFlags(*sub, lo, "closed loop: "); // --max-steps, --no-mask, --allow-undo, ...
//
// Each flag writes straight into `lo`.
// REQUIRES: `lo` outlives the parse of `sub` (keep it in the command's options).
#pragma once

#include <memory>
#include <string>
#include <string_view>

namespace CLI {
class App;
}
namespace sgdb::planner {
struct LoopOptions;
struct SearchOptions;
class GoalReader;
}  // namespace sgdb::planner

namespace sgdb::cli {

// Adds to `sub`: --max-steps N, --no-mask, --allow-undo, --allow-revisit,
// --allow-noop, --place-anywhere, --no-split.  `help_prefix` starts each help
// text (e.g. "closed loop: " where the command also has other modes).
void addLoopFlags(CLI::App& sub, planner::LoopOptions& lo, std::string_view help_prefix = "");

// Adds to `sub` the search's budget (planner/search.h): --beam N, --expand N,
// --max-expansions N, writing into `so`.  REQUIRES: `so` outlives the parse.
void addSearchFlags(CLI::App& sub, planner::SearchOptions& so);

// --goal-reader PATH|none (the goal read from the words, planner/goal_reader.h),
// writing into `path`; "" = the shipped reader.
void addGoalReaderFlag(CLI::App& sub, std::string& path);
// The reader `path` names ("" = the shipped one, when installed; "none" =
// none); sets so.goal_reader to it.  Keep the result alive while `so` is used.
std::unique_ptr<planner::GoalReader> useGoalReader(const std::string& path,
                                                   planner::SearchOptions& so);

}  // namespace sgdb::cli
