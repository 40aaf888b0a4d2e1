// The `sgdb` command line.
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/replay.h"

using namespace sgdb;

int main(int argc, char** argv) {
  CLI::App app{"sgdb: scene-graph database with a planning query engine"};
  app.require_subcommand(1);

  std::string dataset, profile_name = "grid";
  bool as_json = false;
  auto* ce = app.add_subcommand("check-effects", "replay ground-truth subtasks and compare stages");
  ce->add_option("DATASET_DIR", dataset, "GRID-layout directory")->required();
  ce->add_option("--profile", profile_name, "effect profile")->capture_default_str();
  ce->add_flag("--json", as_json, "print JSON");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*ce) {
      auto rep = engine::checkEffects(dataset, engine::profile(profile_name));
      if (as_json) {
        nlohmann::ordered_json j;
        j["transitions"] = rep.transitions;
        j["matched"] = rep.matched;
        j["violations"] = rep.violations;
        j["tasks"] = rep.tasks;
        std::cout << j.dump() << "\n";
      } else {
        fmt::print("{} tasks, {} transitions, {} matched, {} violations\n", rep.tasks,
                   rep.transitions, rep.matched, rep.violations);
        for (auto& m : rep.mismatches)
          fmt::print("  mismatch scene {} task {} stage {} after '{}': {}\n", m.scene, m.task,
                     m.stage, m.subtask, m.detail);
        for (auto& v : rep.violation_samples) fmt::print("  violation {}\n", v);
      }
      return rep.matched == rep.transitions ? 0 : 1;
    }
  } catch (const engine::Error& e) {
    fmt::print(stderr, "sgdb: error ({}): {}\n", engine::codeName(e.code()), e.what());
    return 2;
  }
  return 0;
}
