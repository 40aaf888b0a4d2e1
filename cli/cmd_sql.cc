// sgdb sql --db FILE [--mode table|csv|json|list] [--write] "SQL" ["SQL" ...]
//
// Runs SQL with the sgdb functions (scene_at, diff, history, room_of, ...;
// see query/functions.h) and prints each result: a boxed table that fits the
// terminal (default), CSV, or JSON lines.  "-" reads the SQL from stdin.
// Read-only unless --write: the database is opened read-only under the
// read-only policy (query/sql_policy.h: no ATTACH, no transactions, no PRAGMA
// that writes), the same policy as `sgdb serve`'s sql op.
#include <iostream>
#include <iterator>
#include <memory>

#include <CLI/CLI.hpp>

#include "cli/planner_module.h"
#include "cli/registry.h"
#include "engine/error.h"
#include "query/functions.h"
#include "query/shell.h"
#include "query/sql_policy.h"
#include "query/sql_session.h"
#include "storage/sqlite.h"

namespace sgdb::cli {
namespace {

// plan_step (in `sgdb sql` and `sgdb shell`) is answered by the planner
// module (cli/planner_module.h), loaded on the first call.
struct PlanStepHook {
  PlanStepHook() {
    query::setPlanStepHook(
        [](const query::PlanRequest& r) { return plannerServices().plan_step(r); });
  }
};
const PlanStepHook g_plan_step_hook;

struct Options {
  std::string db;
  std::vector<std::string> sql;
  std::string mode = "table";
  int width = -1;
  bool write = false;
  bool readonly = false;  // the default; kept so that old scripts still run
  bool no_headers = false;
};

void run(const Options& o) {
  query::OutputOptions out;
  out.mode = query::parseOutputMode(o.mode);
  out.width = o.width >= 0 ? o.width : query::terminalWidth();
  out.headers = !o.no_headers;
  if (o.write && o.readonly)
    throw engine::Error(engine::Code::kInvalidArgument,
                        "--write and --readonly contradict each other");
  auto store = query::openForQuery(o.db, /*read_only=*/!o.write);
  if (!o.write) query::ReadOnlyPolicy::install(store->connection().handle());
  for (const auto& s : o.sql) {
    if (s == "-") {
      std::string all((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
      query::runSql(store->connection().handle(), all, std::cout, out);
    } else {
      query::runSql(store->connection().handle(), s, std::cout, out);
    }
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand(
      "sql",
      "run SQL (with scene_at, edges_at, robot_at, diff, history, room_of, path, "
      "plan_step and the v_* views) and print the results");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_option("SQL", o->sql, "statements to run (\"-\" reads stdin)")->required();
  sub->add_option("--mode", o->mode, "output: table, csv, json (JSON lines) or list")
      ->capture_default_str();
  sub->add_option("--width", o->width, "table width limit (default: the terminal; 0 = none)");
  sub->add_flag("--write", o->write,
                "allow statements that write (default: read-only, see docs/serve.md#read-only)");
  sub->add_flag("--readonly", o->readonly, "read-only (the default; kept for old scripts)");
  sub->add_flag("--no-headers", o->no_headers, "csv/list: leave out the header row");
  sub->callback([o] { run(*o); });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(sql, sgdb::cli::setup)
