// The planner half of the `sgdb` program.  Everything that needs LibTorch
// (the commands plan, train, eval, glove-convert, glove-info and the planner
// benchmarks; the plan ops of `serve`; plan_step in `sql` and `shell`) is
// built into a module of its own, libsgdb_cli_planner.so, which the program
// loads only when a command needs it.  So `sgdb --help`, `sgdb sql` and the
// store commands start in milliseconds, without loading LibTorch.
//
//   if (cli::isPlannerCommand(argv[1])) cli::loadPlannerModule();   // its commands register
//   auto handler = cli::plannerServices().serve_handler(model, 0);  // loads it on first use
//
// Where the module is looked for: $SGDB_PLANNER_MODULE, else beside the
// program (the build tree), else <prefix>/lib/sgdb/ (an install).  A build
// with static libraries links the module's code into the program instead, and
// loading is a no-op.  A build without the planner (SGDB_WITH_PLANNER=OFF) has
// no module: its planner commands fail with "the planner is not available".
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "query/functions.h"
#include "query/serve.h"

namespace sgdb::cli {

// A command of the planner module, known to the program without loading it.
struct PlannerCommand {
  std::string_view name;
  std::string_view help;  // the one-line help; the module's command uses the same text
};
const std::vector<PlannerCommand>& plannerCommands();
bool isPlannerCommand(std::string_view name);
// The one-line help of a planner command.  REQUIRES: isPlannerCommand(name).
std::string plannerCommandHelp(std::string_view name);

// What the rest of the program uses of the planner.
struct PlannerServices {
  // The plan ops of `sgdb serve`: a handler that loads the model (`model`, ""
  // = the shipped one; `max_nodes` 0 = the planner's default) on first use.
  query::PlanHandler (*serve_handler)(const std::string& model, std::size_t max_nodes);
  // plan_step in SQL: the shipped model's most probable executable subtask.
  std::string (*plan_step)(const query::PlanRequest& request);
};

// Loads the module once (its commands register themselves with registry())
// and returns its services.  Throws engine::Error(kModel) naming the path
// when it cannot be loaded.
const PlannerServices& plannerServices();
// Loads the module if it can be; false (and nothing loaded) when it cannot.
bool loadPlannerModule();

}  // namespace sgdb::cli

// The module's entry point (extern "C": looked up by name after dlopen).
extern "C" const sgdb::cli::PlannerServices* sgdb_cli_planner_services();
