// sgdb train --data DIR[,DIR...] --out MODEL.pt [--config C.json] [--epochs E] [--seed S]
//            [--resume CKPT] [--encoder KIND] [--encoder-path P] [--variant V] [--json]
#include <iostream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/planner_module.h"
#include "cli/registry.h"
#include "cli/results_json.h"
#include "engine/error.h"

#include "planner/goal_reader.h"
#include "planner/planner.h"

namespace sgdb::cli {
namespace {

struct Options {
  std::vector<std::string> data;
  std::string out, config, resume, encoder, encoder_path, variant;
  std::int64_t epochs = -1, seed = -1;
  int threads = 0, members = 1;
  bool json = false, quiet = false, goal_reader = false;
};

std::string commandLine(const Options& o) {
  std::string s = "sgdb train --data ";
  for (std::size_t i = 0; i < o.data.size(); ++i) s += (i ? "," : "") + o.data[i];
  s += " --out " + o.out;
  if (!o.config.empty()) s += " --config " + o.config;
  if (o.epochs > 0) s += fmt::format(" --epochs {}", o.epochs);
  if (o.seed >= 0) s += fmt::format(" --seed {}", o.seed);
  if (!o.resume.empty()) s += " --resume " + o.resume;
  if (!o.encoder.empty()) s += " --encoder " + o.encoder;
  if (!o.encoder_path.empty()) s += " --encoder-path " + o.encoder_path;
  if (!o.variant.empty()) s += " --variant " + o.variant;
  if (o.threads > 0) s += fmt::format(" --threads {}", o.threads);
  return s;
}

void run(const Options& o) {
  if (o.goal_reader) {
    planner::GoalReaderOptions go;
    if (o.epochs > 0) go.epochs = static_cast<int>(o.epochs);
    if (o.seed >= 0) go.seed = static_cast<std::uint64_t>(o.seed);
    go.members = o.members;
    const auto s = planner::GoalReader::train(o.data, o.out, go, o.encoder_path);
    std::cout << fmt::format(
        "goal reader {}: {} tasks, {} mentions; mention accuracy train {:.1f}%, held-out "
        "{:.1f}%; held-out goals read exactly {:.1f}% ({:.1f} s)\n",
        s.out, s.tasks, s.mentions, 100 * s.train_acc, 100 * s.val_acc, 100 * s.val_goal_acc,
        s.seconds);
    return;
  }
  planner::TrainRequest t;
  t.data = o.data;
  t.out = o.out;
  t.config = o.config;
  t.resume = o.resume;
  t.epochs = o.epochs;
  t.seed = o.seed;
  t.encoder = o.encoder;
  t.encoder_path = o.encoder_path;
  t.variant = o.variant;
  t.threads = o.threads;
  t.progress = !o.quiet;
  t.created_by = commandLine(o);
  const planner::TrainSummary summary = planner::runTraining(t);
  if (o.json) std::cout << toJson(summary).dump() << "\n";
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("train", plannerCommandHelp("train"));
  sub->add_option("--data", o->data, "GRID-layout directories or sgdb databases (comma-separated)")
      ->required()
      ->delimiter(',');
  sub->add_option("--out", o->out, "checkpoint to write (MODEL.pt)")->required();
  sub->add_option("--config", o->config, "JSON training config (see planner/train.h)");
  sub->add_option("--epochs", o->epochs, "number of epochs (overrides the config)");
  sub->add_option("--seed", o->seed, "random seed (overrides the config)");
  sub->add_option("--resume", o->resume, "continue training from this checkpoint");
  sub->add_option("--encoder", o->encoder,
                  "text encoder kind: glove (default), hashing, torchscript");
  sub->add_option("--encoder-path", o->encoder_path, "text encoder file");
  sub->add_option("--variant", o->variant,
                  "ablation variant: full, no-gat, no-enhancer, no-gat-no-enhancer");
  sub->add_option("--threads", o->threads, "torch threads (overrides the config)");
  sub->add_flag("--goal-reader", o->goal_reader,
                "train the goal reader (planner/goal_reader.h: the goal read from the words) "
                "instead of the network; --encoder-path is then the GloVe cache");
  sub->add_option("--members", o->members,
                  "with --goal-reader: classifiers trained from seeds S, S+1, ... and averaged")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  sub->add_flag("--json", o->json, "print a JSON summary on stdout at the end");
  sub->add_flag("--quiet", o->quiet, "no progress bar");
  sub->callback([o] { run(*o); });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(train, sgdb::cli::setup)
