// The CLI's printing of training and evaluation results (planner/results.h):
// `sgdb train --json`, `sgdb eval [--json]`.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "planner/closed_loop_eval.h"
#include "planner/results.h"

namespace sgdb::cli {

// {"samples","tasks","action_acc","object_acc","subtask_acc","task_acc","model","variant",
//  "samples_per_s","seconds","featurize_seconds","mistakes" (the first 100),"by_length",
//  "by_type","by_reference"[,"step_ms_p50","step_ms_p95","step_threads"]}
nlohmann::ordered_json toJson(const planner::EvalReport& r);
// The same for people.
std::string toText(const planner::EvalReport& r);
// {"out","train_samples","val_samples","train_tasks","val_tasks","encoder","variant",
//  "epochs": [{"epoch","loss","train_subtask_acc","val_action_acc",...,"samples_per_s"}]}
nlohmann::ordered_json toJson(const planner::TrainSummary& s);

// {"tasks","success","success_rate","finished","steps","masked_steps","undo_avoided_steps",
//  "moved_first_steps","noop_avoided_steps","revisit_avoided_steps","masked_rate",
//  "mean_task_ms","by_length","by_type","model"}
nlohmann::ordered_json toJson(const planner::ClosedLoopReport& r, const std::string& model);
std::string toText(const planner::ClosedLoopReport& r, const std::string& model);
// One line of --failures: {"dataset","scene","task","type","instruction","expected",
//  "planned","finished","stop","why"}
nlohmann::ordered_json toJson(const planner::ClosedLoopFailure& f);

}  // namespace sgdb::cli
