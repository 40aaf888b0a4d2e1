// `sgdb dataset-split`: split the tasks of a GRID-layout dataset into two
// datasets (e.g. training and held-out test tasks) without copying graphs.
//
//   sgdb dataset-split DATA --out-a TRAIN --out-b TEST --fraction-b 0.2 --seed 7
//
// Every scene's tasks are shuffled with a seeded permutation (the same one on
// every platform) and round(fraction_b * tasks) of them go to B, the rest to A.
// Each output directory gets its own scene.N.instr.json listing only its tasks;
// the blueprint and the scene.N.graphs folder are symbolic links to the
// source (absolute paths), so a split costs a few kilobytes.  Tools that read a
// GRID directory (train, eval, import) read only the tasks listed in instr.json.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli/registry.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/rng.h"

namespace sgdb::cli {
namespace {

namespace fs = std::filesystem;
namespace grid = engine::grid;
using engine::Code;
using engine::Error;

struct SplitArgs {
  std::string data, out_a, out_b;
  double fraction_b = 0.2;
  std::uint64_t seed = 0;
  bool force = false;
};

void prepare(const fs::path& out, bool force) {
  if (fs::exists(out) && !fs::is_empty(out)) {
    if (!force)
      throw Error(
          Code::kInvalidArgument,
          fmt::format("{}: exists and is not empty (use --force to replace it)", out.string()));
    fs::remove_all(out);
  }
  fs::create_directories(out);
}

void runSplit(const SplitArgs& a) {
  if (!(a.fraction_b >= 0 && a.fraction_b <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--fraction-b must be in [0, 1], not {}", a.fraction_b));
  const fs::path src = fs::absolute(a.data);
  const auto scenes = grid::listScenes(src);  // throws for a non-dataset
  // Read everything first: nothing is written for a bad source.
  std::vector<std::vector<engine::Task>> tasks;
  for (int s : scenes) tasks.push_back(grid::readTasks(grid::tasksPath(src, s)));
  const fs::path out_a = fs::absolute(a.out_a), out_b = fs::absolute(a.out_b);
  if (out_a == out_b || out_a == src || out_b == src)
    throw Error(Code::kInvalidArgument, "--out-a, --out-b and DATA must be three directories");
  prepare(out_a, a.force);
  prepare(out_b, a.force);
  std::size_t na = 0, nb = 0;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    const int s = scenes[i];
    const auto& all = tasks[i];
    const auto k = static_cast<std::size_t>(std::llround(a.fraction_b * all.size()));
    auto perm = engine::seededPermutation(all.size(), a.seed + static_cast<std::uint64_t>(s));
    std::vector<bool> to_b(all.size(), false);
    for (std::size_t j = 0; j < k; ++j) to_b[perm[j]] = true;
    std::vector<engine::Task> ta, tb;
    for (std::size_t j = 0; j < all.size(); ++j) (to_b[j] ? tb : ta).push_back(all[j]);
    for (const auto& [out, part] : {std::pair{out_a, &ta}, std::pair{out_b, &tb}}) {
      fs::create_symlink(grid::blueprintPath(src, s), grid::blueprintPath(out, s));
      fs::create_directory_symlink(grid::graphsDir(src, s), grid::graphsDir(out, s));
      grid::writeFile(grid::tasksPath(out, s), grid::dumpTasks(*part));
    }
    na += ta.size();
    nb += tb.size();
  }
  fmt::print("{} scene(s): {} tasks in {}, {} tasks in {}\n", scenes.size(), na, out_a.string(), nb,
             out_b.string());
}

void setupSplit(CLI::App& app) {
  auto a = std::make_shared<SplitArgs>();
  auto* sub = app.add_subcommand(
      "dataset-split",
      "split the tasks of a GRID-layout dataset into two datasets (seeded, per scene); graphs "
      "are linked, not copied");
  sub->add_option("DATA", a->data, "GRID-layout directory")->required();
  sub->add_option("--out-a", a->out_a, "directory for the remaining tasks (e.g. training)")
      ->required();
  sub->add_option("--out-b", a->out_b, "directory for the split-off tasks (e.g. test)")->required();
  sub->add_option("--fraction-b", a->fraction_b, "share of each scene's tasks that go to B")
      ->capture_default_str();
  sub->add_option("--seed", a->seed, "seed of the shuffle")->capture_default_str();
  sub->add_flag("--force", a->force, "replace non-empty output directories");
  sub->callback([a] { runSplit(*a); });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(dataset_split, sgdb::cli::setupSplit)
