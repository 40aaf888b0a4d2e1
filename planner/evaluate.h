// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// Teacher-forced evaluation of a GRID model (`sgdb eval`), as in the paper:
// every stage of every task is predicted from its ground-truth input stage.
// Metrics and the report: planner/results.h.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "planner/featurize.h"
#include "planner/model.h"
#include "planner/results.h"

namespace sgdb::planner {

struct EvalOptions {
  std::string model;    // "" = SGDB_DEFAULT_MODEL (or the variant's file, see below)
  std::string variant;  // "" = any; else the model must be this variant; with no model,
                        // planner/models/grid-<variant>.pt next to the default model
  std::vector<std::filesystem::path> datasets;
  std::string encoder_path;  // override the encoder file recorded in the checkpoint
  int batch_size = 32;       // measured fastest on 2 cores (256 thrashes the cache)
  int threads = 2;
  // Called now and then with (done, total): the samples featurised, then
  // predicted (total = twice the samples).
  std::function<void(std::int64_t, std::int64_t)> progress;
};

// Per-sample outcome, for aggregation.
struct SampleOutcome {
  bool action_ok = false, object_ok = false, subtask_ok = false;
  engine::Action predicted_action = engine::Action::kFinish;
  std::int64_t predicted_row = -1;
};

// The by_reference class of a sample (see EvalReport), "" for finish or a
// ground-truth node missing from its stage.
std::string referenceClass(const Sample& s);

// Runs `net` (eval mode, InferenceMode) over pre-featurised samples in batches.
// REQUIRES: every feature has its target set.
// `progress`, when set, gets the number of samples predicted after each batch.
std::vector<SampleOutcome> predictOutcomes(GridNet& net, const std::vector<SampleFeatures>& feats,
                                           int batch_size,
                                           const std::function<void(std::int64_t)>& progress = {});

// Aggregates outcomes of `samples` (parallel to `outcomes`).
EvalReport aggregate(const std::vector<Sample>& samples,
                     const std::vector<SampleOutcome>& outcomes);

// Loads the model and the data sets and evaluates.  Throws engine::Error.
EvalReport evaluate(const EvalOptions& opt);

// The model path EvalOptions / PlannerOptions resolve to.
std::filesystem::path resolveModelPath(const std::string& model, const std::string& variant);

}  // namespace sgdb::planner
