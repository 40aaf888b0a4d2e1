// Teacher-forced evaluation of a GRID model (`sgdb eval`), as in the paper:
// every stage of every task is predicted from its ground-truth input stage.
// INTERNAL header of planner/ (includes LibTorch through model.h).
//
// Metrics (fractions 0..1):
//   action_acc   predicted action == ground truth, over all samples
//   object_acc   predicted object == ground truth, over samples whose ground-truth
//                action is not `finish` (finish always names the floor; the authors
//                leave those out of the object metric too)
//   subtask_acc  action right and (finish or object right), over all samples
//   task_acc     every stage of the task right, over tasks
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "planner/featurize.h"
#include "planner/model.h"

namespace sgdb::planner {

struct Accuracy {
  std::int64_t samples = 0, tasks = 0;
  double action_acc = 0, object_acc = 0, subtask_acc = 0, task_acc = 0;
};

struct EvalReport {
  Accuracy all;
  std::map<int, Accuracy> by_length;        // task length (number of subtasks)
  std::map<std::string, Accuracy> by_type;  // task type
  // By how the sample's object differs from the other objects of its stage
  // (referenceClass): "unique label", "shared label" (look-alikes differ in
  // colour), "shared label and colour" (only the room or what it lies on
  // tells them apart).  Finish samples are left out (they name the floor).
  std::map<std::string, Accuracy> by_reference;
  double seconds = 0;                       // network time (featurisation excluded)
  double featurize_seconds = 0;
  double samples_per_s = 0;    // samples / seconds
  std::string model;           // checkpoint path
  std::string variant;         // the model's ablation variant
  // Wrong stages, in data order: "DATASET scene S task K stage I: predicted
  // 'move sofa 8', expected 'move box 26'" (JSON "mistakes": the first 100).
  std::vector<std::string> mistakes;
  std::string toJson() const;  // {"samples","tasks","action_acc",...,"by_length","by_type",...}
  std::string toText() const;
};

struct EvalOptions {
  std::string model;    // "" = SGDB_DEFAULT_MODEL (or the variant's file, see below)
  std::string variant;  // "" = any; else the model must be this variant; with no model,
                        // planner/models/grid-<variant>.pt next to the default model
  std::vector<std::filesystem::path> datasets;
  std::string encoder_path;  // override the encoder file recorded in the checkpoint
  int batch_size = 32;       // measured fastest on 2 cores (256 thrashes the cache)
  int threads = 2;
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
std::vector<SampleOutcome> predictOutcomes(GridNet& net, const std::vector<SampleFeatures>& feats,
                                           int batch_size);

// Aggregates outcomes of `samples` (parallel to `outcomes`).
EvalReport aggregate(const std::vector<Sample>& samples,
                     const std::vector<SampleOutcome>& outcomes);

// Loads the model and the data sets and evaluates.  Throws engine::Error.
EvalReport evaluate(const EvalOptions& opt);

// The model path EvalOptions / PlannerOptions resolve to.
std::filesystem::path resolveModelPath(const std::string& model, const std::string& variant);

}  // namespace sgdb::planner
