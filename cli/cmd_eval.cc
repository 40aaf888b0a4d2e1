// sgdb eval [--model MODEL.pt] DATASET_DIR [DATASET_DIR...] [--json] [--variant V]
//           [--batch-size B] [--threads T] [--latency N] [--encoder-path P]
// sgdb eval --closed-loop DATASET_DIR...          closed-loop success on the datasets' tasks
// sgdb eval --suite FILE... [--replay]            hand-written suites (planner/suite.h)
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/planner_module.h"
#include "cli/progress.h"
#include "cli/registry.h"
#include "cli/results_json.h"
#include "engine/error.h"

#include "cli/loop_flags.h"
#include "planner/closed_loop.h"
#include "planner/closed_loop_eval.h"
#include "planner/goal_reader.h"
#include "planner/planner.h"
#include "planner/search.h"
#include "planner/suite.h"

namespace sgdb::cli {
namespace {

struct Options {
  std::string model, variant, encoder_path;
  std::vector<std::string> datasets;
  int batch_size = 32, threads = 2, latency = 0;
  bool json = false;
  std::string row;  // --markdown-row NAME
  bool closed_loop = false, quiet = false;
  std::size_t max_tasks = 0;
  planner::LoopOptions loop;        // closed loop: --max-steps, --no-mask, ... (addLoopFlags)
  std::string failures;             // closed loop: JSON lines of the tasks that fail
  std::vector<std::string> suites;  // --suite FILE...
  bool replay = false, search = false, give_goal = false;
  planner::SearchOptions search_opt;  // --search: --beam, --expand, --max-expansions
  std::string goal_reader;            // --goal-reader
  bool read_goals = false;            // --read-goals
};

// Closed loop: every task from its stage 0, planned and executed until finish,
// scored by the goal state it reaches (planner::runClosedLoopEvaluation).
void runClosedLoop(const Options& o) {
  planner::PlannerOptions po;
  po.model = o.model;
  po.encoder_path = o.encoder_path;
  po.threads = 1;
  auto p = planner::Planner::load(po);
  if (!o.variant.empty() && p->info().variant != o.variant)
    throw engine::Error(
        engine::Code::kModel,
        fmt::format("{} is variant '{}', not '{}'", p->info().path, p->info().variant, o.variant));
  planner::ClosedLoopRequest r;
  r.datasets = o.datasets;
  r.max_tasks = o.max_tasks;
  r.loop = o.loop;
  r.give_goal = o.give_goal;
  planner::SearchOptions so = o.search_opt;
  so.max_steps = o.loop.max_steps;
  const auto reader = o.search ? useGoalReader(o.goal_reader, so) : nullptr;
  if (o.search)
    r.runner = [&](storage::Store& store, storage::EpisodeId ep, std::string_view text) {
      return planner::runSearchLoop(store, ep, *p, text, so);
    };
  auto bar = std::make_shared<Progress>("closed loop", "tasks", o.quiet);
  r.progress = [bar](std::size_t done, std::size_t total) {
    (*bar)(static_cast<std::int64_t>(done), static_cast<std::int64_t>(total));
  };
  std::ofstream fail_out;
  if (!o.failures.empty()) {
    fail_out.open(o.failures, std::ios::binary | std::ios::trunc);
    if (!fail_out)
      throw engine::Error(
          engine::Code::kStorage,
          fmt::format("--failures {}: cannot open the file for writing", o.failures));
    r.on_failure = [&](const planner::ClosedLoopFailure& f) {
      fail_out << toJson(f).dump() << "\n";
    };
  }
  const planner::ClosedLoopReport rep = planner::runClosedLoopEvaluation(*p, r);
  if (fail_out.is_open()) {
    fail_out.close();
    if (!fail_out)
      throw engine::Error(engine::Code::kStorage,
                          fmt::format("--failures {}: write failed", o.failures));
  }
  if (!o.row.empty()) {
    std::cout << fmt::format("| {} | {} | {:.1f}% | {} | {} of {} |\n", o.row, rep.all.tasks,
                             100 * rep.all.successRate(), rep.finished, rep.masked, rep.steps);
    return;
  }
  if (o.json) {
    std::cout << toJson(rep, p->info().path).dump() << "\n";
    return;
  }
  std::cout << toText(rep, p->info().path);
}

// How well the goal reader reads the datasets' goals (--read-goals).
void runGoalReading(const Options& o) {
  if (o.goal_reader == "none")
    throw engine::Error(engine::Code::kInvalidArgument,
                        "--read-goals scores a goal reader: give --goal-reader PATH, or leave it "
                        "out for the shipped one (not 'none')");
  auto reader = planner::GoalReader::load(o.goal_reader);
  std::ofstream fail_out;
  if (!o.failures.empty()) fail_out.open(o.failures, std::ios::binary | std::ios::trunc);
  const auto s = reader->evaluate(o.datasets, [&](const std::string& text, const std::string& got,
                                                  const std::string& want) {
    if (fail_out)
      fail_out << nlohmann::json{{"instruction", text}, {"read", got}, {"reference", want}}.dump()
               << "\n";
  });
  std::cout << fmt::format(
      "goal reader {}: {} tasks, goals read exactly {:.1f}%; {} mentions, classed right "
      "{:.1f}%\n",
      reader->path(), s.tasks, 100 * s.val_goal_acc, s.mentions, 100 * s.val_acc);
}

// Hand-written suites: every task planned in the closed loop (or, with
// --replay, its reference solution executed) and checked against its goal.
void runSuite(const Options& o) {
  std::vector<std::filesystem::path> files(o.suites.begin(), o.suites.end());
  std::vector<std::string> skipped;
  auto suites = planner::readSuites(files, {}, &skipped);
  for (const auto& s : skipped) fmt::print(stderr, "skipped {}\n", s);
  std::unique_ptr<planner::Planner> p;
  if (!o.replay) {
    planner::PlannerOptions po;
    po.model = o.model;
    po.encoder_path = o.encoder_path;
    po.threads = 1;
    p = planner::Planner::load(po);
  }
  auto bar = std::make_shared<Progress>("suite", "tasks", o.quiet);
  const std::function<void(std::size_t, std::size_t)> progress = [bar](std::size_t done,
                                                                       std::size_t total) {
    (*bar)(static_cast<std::int64_t>(done), static_cast<std::int64_t>(total));
  };
  planner::SuiteMode mode;
  mode.replay = o.replay;
  mode.give_goal = o.give_goal;
  planner::SearchOptions so = o.search_opt;
  so.max_steps = o.loop.max_steps;
  const auto reader = o.search && !o.replay ? useGoalReader(o.goal_reader, so) : nullptr;
  if (o.search) mode.search = so;
  auto rep = planner::runSuites(p.get(), suites, o.loop, mode, progress);
  if (!o.failures.empty()) {
    std::ofstream out(o.failures, std::ios::binary | std::ios::trunc);
    auto j = nlohmann::json::parse(rep.json());
    for (const auto& r : j["results"])
      if (!r["success"].get<bool>()) out << r.dump() << "\n";
    if (!out)
      throw engine::Error(engine::Code::kStorage,
                          fmt::format("--failures {}: cannot write the file", o.failures));
  }
  std::cout << (o.json ? rep.json() + "\n" : rep.text());
  if (o.replay && rep.overall.success != rep.overall.tasks)
    throw engine::Error(engine::Code::kBadInput,
                        fmt::format("{} of {} reference solutions do not reach their goal",
                                    rep.overall.tasks - rep.overall.success, rep.overall.tasks));
}

void run(const Options& o) {
  if (!o.suites.empty()) return runSuite(o);
  if (o.read_goals) return runGoalReading(o);
  if (o.replay) throw engine::Error(engine::Code::kInvalidArgument, "--replay needs --suite");
  if (o.datasets.empty())
    throw engine::Error(engine::Code::kInvalidArgument, "give DATASET_DIR... or --suite FILE...");
  if (o.closed_loop) return runClosedLoop(o);
  if (!o.failures.empty())
    throw engine::Error(engine::Code::kInvalidArgument,
                        "--failures needs --closed-loop (teacher-forced evaluation has no plans)");
  planner::EvalRequest r;
  r.model = o.model;
  r.variant = o.variant;
  r.encoder_path = o.encoder_path;
  r.datasets = o.datasets;
  r.batch_size = o.batch_size;
  r.threads = o.threads;
  r.latency_steps = o.latency;
  auto bar = std::make_shared<Progress>("eval", "samples", o.quiet);
  r.progress = [bar](std::int64_t done, std::int64_t total) { (*bar)(done, total); };
  const planner::EvalReport rep = planner::runEvaluation(r);
  if (!o.row.empty()) {
    const auto& a = rep.all;
    auto pct = [](double v) { return fmt::format("{:.1f}%", 100 * v); };
    std::cout << fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", o.row, a.samples, a.tasks,
                             pct(a.action_acc), pct(a.object_acc), pct(a.subtask_acc),
                             pct(a.task_acc));
    return;
  }
  std::cout << (o.json ? toJson(rep).dump() + "\n" : toText(rep));
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("eval", plannerCommandHelp("eval"));
  sub->add_option("DATASET_DIR", o->datasets,
                  "GRID-layout directories or sgdb databases (imported tasks)");
  sub->add_option("--suite", o->suites,
                  "hand-written suite files (tests/data/ood/*.tasks.json): closed-loop success "
                  "against each task's goal, by suite and by tag")
      ->expected(1, -1);
  sub->add_flag("--search", o->search,
                "with --suite or --closed-loop: plan by search over snapshots (planner/search.h) "
                "instead of the greedy loop");
  sub->add_flag(
      "--give-goal", o->give_goal,
      "with --suite or --closed-loop --search: store each task's goal with its episode "
      "first, so the search plans toward it (an oracle goal: an upper bound for a planner "
      "that reads the goal from the words)");
  addSearchFlags(*sub, o->search_opt);
  addGoalReaderFlag(*sub, o->goal_reader);
  sub->add_flag("--read-goals", o->read_goals,
                "score the goal reader instead: how often the goal it reads from each task's "
                "words is the one its ground-truth subtasks reach (--failures: the misread ones)");
  sub->add_flag("--replay", o->replay,
                "with --suite: execute each task's reference solution instead of planning (a "
                "check of the suite; fails unless every solution reaches its goal)");
  sub->add_option("--model", o->model, "checkpoint (default: the shipped model)");
  sub->add_option("--variant", o->variant,
                  "ablation variant the model must be (full, no-gat, no-enhancer, "
                  "no-gat-no-enhancer); without --model, planner/models/grid-<variant>.pt");
  sub->add_option("--encoder-path", o->encoder_path, "text encoder file (overrides the model's)");
  sub->add_option("--batch-size", o->batch_size, "samples per batch")->capture_default_str();
  sub->add_option("--threads", o->threads, "torch threads")->capture_default_str();
  sub->add_option("--latency", o->latency,
                  "also time N single planning steps (1 thread, caches warm)");
  sub->add_flag("--json", o->json, "print one JSON object");
  sub->add_flag("--closed-loop", o->closed_loop,
                "closed-loop success instead: run every task from stage 0 (predict, mask, apply) "
                "until finish; a task succeeds when its final state meets the goal of its "
                "ground-truth subtasks");
  sub->add_option("--max-tasks", o->max_tasks, "closed loop: at most this many tasks (0 = all)");
  sub->add_option("--failures", o->failures,
                  "closed loop: write each task that fails as one JSON line to this file "
                  "(instruction, expected and planned subtasks, why)");
  addLoopFlags(*sub, o->loop, "closed loop: ");
  sub->add_flag("--quiet", o->quiet, "no progress on stderr");
  sub->add_option("--markdown-row", o->row,
                  "print one Markdown table row: | NAME | samples | tasks | action | object | "
                  "subtask | task |");
  sub->callback([o] { run(*o); });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(eval, sgdb::cli::setup)
