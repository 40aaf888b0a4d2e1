// sgdb eval [--model MODEL.pt] DATASET_DIR [DATASET_DIR...] [--json] [--variant V]
//           [--batch-size B] [--threads T] [--latency N] [--encoder-path P]
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "engine/error.h"
#include "query/cli.h"

#ifdef SGDB_HAVE_PLANNER
#include "planner/planner.h"
#endif

namespace sgdb::query {
namespace {

struct Options {
  std::string model, variant, encoder_path;
  std::vector<std::string> datasets;
  int batch_size = 32, threads = 2, latency = 0;
  bool json = false;
};

void run(const Options& o) {
#ifdef SGDB_HAVE_PLANNER
  planner::EvalRequest r;
  r.model = o.model;
  r.variant = o.variant;
  r.encoder_path = o.encoder_path;
  r.datasets = o.datasets;
  r.batch_size = o.batch_size;
  r.threads = o.threads;
  r.latency_steps = o.latency;
  auto s = planner::runEvaluation(r);
  std::cout << (o.json ? s.json + "\n" : s.text);
#else
  (void)o;
  throw engine::Error(engine::Code::kInvalidArgument,
                      "this sgdb was built without the planner (SGDB_WITH_PLANNER=OFF)");
#endif
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand(
      "eval",
      "teacher-forced evaluation of a GRID model on GRID-layout directories (the tasks listed in "
      "scene.N.instr.json): action, object, subtask and task accuracy, by task length and type");
  sub->add_option("DATASET_DIR", o->datasets, "GRID-layout directories")->required();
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
  sub->callback([o] { run(*o); });
}

}  // namespace
}  // namespace sgdb::query

SGDB_COMMAND(eval, sgdb::query::setup)
