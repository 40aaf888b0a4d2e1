// sgdb check-effects DATASET_DIR [--json] [--profile grid|strict]
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/progress.h"
#include "cli/registry.h"
#include "engine/effects.h"
#include "engine/replay.h"

namespace sgdb::cli {
namespace {

struct Options {
  std::string dataset;
  std::string profile = "grid";
  bool json = false;
  bool verbose = false;
};

void run(const Options& o) {
  Progress bar("check-effects", "tasks", o.json);
  auto rep = engine::checkEffects(
      o.dataset, engine::profile(o.profile), [&bar](std::size_t done, std::size_t total) {
        bar(static_cast<std::int64_t>(done), static_cast<std::int64_t>(total));
      });
  if (o.json) {
    nlohmann::ordered_json j;
    j["transitions"] = rep.transitions;
    j["matched"] = rep.matched;
    j["violations"] = rep.violations;
    j["tasks"] = rep.tasks;
    j["profile"] = o.profile;
    auto& mm = j["mismatches"] = nlohmann::ordered_json::array();
    for (auto& m : rep.mismatches)
      mm.push_back({{"scene", m.scene},
                    {"task", m.task},
                    {"stage", m.stage},
                    {"subtask", m.subtask},
                    {"detail", m.detail}});
    j["violation_samples"] = rep.violation_samples;
    std::cout << j.dump() << "\n";
  } else {
    fmt::print(
        "{} tasks, {} transitions, {} matched ({:.1f}%), {} precondition violations "
        "(profile {})\n",
        rep.tasks, rep.transitions, rep.matched,
        rep.transitions ? 100.0 * rep.matched / rep.transitions : 100.0, rep.violations, o.profile);
    for (auto& m : rep.mismatches)
      fmt::print("  mismatch: scene {} task {} stage {} after '{}': {}\n", m.scene, m.task, m.stage,
                 m.subtask, m.detail);
    std::size_t shown = 0;
    for (auto& v : rep.violation_samples) {
      if (!o.verbose && ++shown > 10) {
        fmt::print("  ... (--verbose lists up to 100)\n");
        break;
      }
      fmt::print("  violation: {}\n", v);
    }
  }
  cli::setExitCode(rep.matched == rep.transitions ? 0 : 1);
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand(
      "check-effects",
      "replay every task's ground-truth subtasks with the updater and compare each stage with "
      "the dataset's file (exit 1 on any mismatch)");
  sub->add_option("DATASET_DIR", o->dataset, "GRID-layout directory")->required();
  sub->add_option("--profile", o->profile, "effect profile: grid or strict")->capture_default_str();
  sub->add_flag("--json", o->json, "print one JSON object");
  sub->add_flag("--verbose", o->verbose, "list up to 100 violations");
  sub->callback([o] { run(*o); });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(check_effects, sgdb::cli::setup)
