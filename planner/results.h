// What training and teacher-forced evaluation return, as plain structs
// (no LibTorch).  `sgdb train --json` and `sgdb eval --json` print them
// (cli/results_json.h); a C++ caller reads the fields.
//
// Metrics are fractions 0..1:
//   action_acc   predicted action == ground truth, over all samples
//   object_acc   predicted object == ground truth, over samples whose ground-truth
//                action is not `finish` (finish always names the floor; the authors
//                leave those out of the object metric too)
//   subtask_acc  action right and (finish or object right), over all samples
//   task_acc     every stage of the task right, over tasks
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sgdb::planner {

struct Accuracy {
  std::int64_t samples = 0, tasks = 0;
  double action_acc = 0, object_acc = 0, subtask_acc = 0, task_acc = 0;
};

struct EvalReport {
  Accuracy all;
  std::map<int, Accuracy> by_length;        // task length (number of subtasks)
  std::map<std::string, Accuracy> by_type;  // task type
  // By how the sample's object differs from the other objects of its stage:
  // "unique label", "shared label" (look-alikes differ in colour), "shared
  // label and colour" (only the room or what it lies on tells them apart).
  // Finish samples are left out (they name the floor).
  std::map<std::string, Accuracy> by_reference;
  double seconds = 0;  // network time (featurisation excluded)
  double featurize_seconds = 0;
  double samples_per_s = 0;  // samples / seconds
  std::string model;         // checkpoint path
  std::string variant;       // the model's ablation variant
  // Wrong stages, in data order: "DATASET scene S task K stage I: predicted
  // 'move sofa 8', expected 'move box 26'".
  std::vector<std::string> mistakes;
  // With EvalRequest::latency_steps: one planning step (1 thread, caches warm).
  std::optional<double> step_ms_p50, step_ms_p95;
  std::int64_t latency_steps = 0;  // steps timed
};

struct EpochStats {
  std::int64_t epoch = 0;  // 1-based
  double loss = 0;         // mean training loss
  double train_subtask_acc = 0;
  double val_action_acc = -1, val_object_acc = -1, val_subtask_acc = -1, val_task_acc = -1;
  double seconds = 0;
  double samples_per_s = 0;  // training throughput
};

struct TrainSummary {
  std::string out;      // the checkpoint written
  std::string encoder;  // the text encoder's id
  std::string variant;  // the model's ablation variant
  std::int64_t train_samples = 0, val_samples = 0, train_tasks = 0, val_tasks = 0;
  std::vector<EpochStats> epochs;
};

}  // namespace sgdb::planner
