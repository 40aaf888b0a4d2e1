#include "cli/results_json.h"

#include <fmt/format.h>

namespace sgdb::cli {

namespace {

using json = nlohmann::ordered_json;

json accJson(const planner::Accuracy& a) {
  return {{"samples", a.samples},         {"tasks", a.tasks},
          {"action_acc", a.action_acc},   {"object_acc", a.object_acc},
          {"subtask_acc", a.subtask_acc}, {"task_acc", a.task_acc}};
}

}  // namespace

json toJson(const planner::EvalReport& r) {
  json j = accJson(r.all);
  j["model"] = r.model;
  j["variant"] = r.variant;
  j["samples_per_s"] = r.samples_per_s;
  j["seconds"] = r.seconds;
  j["featurize_seconds"] = r.featurize_seconds;
  json m = json::array();
  for (std::size_t i = 0; i < r.mistakes.size() && i < 100; ++i) m.push_back(r.mistakes[i]);
  j["mistakes"] = m;
  json bl = json::object(), bt = json::object();
  for (auto& [k, a] : r.by_length) bl[std::to_string(k)] = accJson(a);
  for (auto& [k, a] : r.by_type) bt[k] = accJson(a);
  j["by_length"] = bl;
  j["by_type"] = bt;
  json br = json::object();
  for (auto& [k, a] : r.by_reference) br[k] = accJson(a);
  j["by_reference"] = br;
  if (r.step_ms_p50) {
    j["step_ms_p50"] = *r.step_ms_p50;
    j["step_ms_p95"] = r.step_ms_p95.value_or(0);
    j["step_threads"] = 1;
  }
  return j;
}

std::string toText(const planner::EvalReport& r) {
  std::string s = fmt::format(
      "model {} (variant {})\n{} samples, {} tasks: action {:.1f}%  object {:.1f}%  subtask "
      "{:.1f}%  task {:.1f}%\n{:.0f} samples/s (network {:.2f} s, featurisation {:.2f} s)\n",
      r.model, r.variant, r.all.samples, r.all.tasks, 100 * r.all.action_acc,
      100 * r.all.object_acc, 100 * r.all.subtask_acc, 100 * r.all.task_acc, r.samples_per_s,
      r.seconds, r.featurize_seconds);
  s += "by task length:\n";
  for (auto& [k, a] : r.by_length)
    s += fmt::format("  {:2d} subtasks  {:4d} tasks  subtask {:5.1f}%  task {:5.1f}%\n", k, a.tasks,
                     100 * a.subtask_acc, 100 * a.task_acc);
  s += "by task type:\n";
  for (auto& [k, a] : r.by_type)
    s += fmt::format("  {:50s} {:4d} tasks  subtask {:5.1f}%  task {:5.1f}%\n", k, a.tasks,
                     100 * a.subtask_acc, 100 * a.task_acc);
  s += "by how the object is told apart (finish left out):\n";
  for (auto& [k, a] : r.by_reference)
    s += fmt::format("  {:24s} {:6d} samples  object {:5.1f}%  subtask {:5.1f}%\n", k, a.samples,
                     100 * a.object_acc, 100 * a.subtask_acc);
  if (r.step_ms_p50)
    s += fmt::format(
        "one planning step (1 thread, caches warm, {} steps): p50 {:.2f} ms, p95 {:.2f} ms\n",
        r.latency_steps, *r.step_ms_p50, r.step_ms_p95.value_or(0));
  return s;
}

json toJson(const planner::TrainSummary& s) {
  json j;
  j["out"] = s.out;
  j["train_samples"] = s.train_samples;
  j["val_samples"] = s.val_samples;
  j["train_tasks"] = s.train_tasks;
  j["val_tasks"] = s.val_tasks;
  j["encoder"] = s.encoder;
  j["variant"] = s.variant;
  auto& ep = j["epochs"] = json::array();
  for (const auto& e : s.epochs)
    ep.push_back({{"epoch", e.epoch},
                  {"loss", e.loss},
                  {"train_subtask_acc", e.train_subtask_acc},
                  {"val_action_acc", e.val_action_acc},
                  {"val_object_acc", e.val_object_acc},
                  {"val_subtask_acc", e.val_subtask_acc},
                  {"val_task_acc", e.val_task_acc},
                  {"seconds", e.seconds},
                  {"samples_per_s", e.samples_per_s}});
  return j;
}

json toJson(const planner::ClosedLoopReport& r, const std::string& model) {
  json j;
  j["tasks"] = r.all.tasks;
  j["success"] = r.all.success;
  j["success_rate"] = r.all.successRate();
  j["finished"] = r.finished;
  j["steps"] = r.steps;
  j["masked_steps"] = r.masked;
  j["undo_avoided_steps"] = r.undo_avoided;
  j["moved_first_steps"] = r.moved_first;
  j["noop_avoided_steps"] = r.noop_avoided;
  j["revisit_avoided_steps"] = r.revisit_avoided;
  j["masked_rate"] = r.steps ? static_cast<double>(r.masked) / static_cast<double>(r.steps) : 0.0;
  j["mean_task_ms"] = r.mean_task_ms;
  j["p50_task_ms"] = r.p50_task_ms;
  j["max_task_ms"] = r.max_task_ms;
  j["searches"] = r.searches;
  j["expansions"] = r.expansions;
  j["expansions_per_task"] =
      r.all.tasks ? static_cast<double>(r.expansions) / static_cast<double>(r.all.tasks) : 0.0;
  auto& bg = j["by_goals"] = json::object();
  for (const auto& [n, c] : r.by_goals)
    bg[std::to_string(n)] = {{"tasks", c.tasks}, {"success_rate", c.successRate()}};
  auto& bl = j["by_length"] = json::object();
  for (const auto& [len, c] : r.by_length)
    bl[std::to_string(len)] = {{"tasks", c.tasks}, {"success_rate", c.successRate()}};
  auto& bt = j["by_type"] = json::object();
  for (const auto& [t, c] : r.by_type)
    bt[t] = {{"tasks", c.tasks}, {"success_rate", c.successRate()}};
  j["model"] = model;
  return j;
}

std::string toText(const planner::ClosedLoopReport& r, const std::string& model) {
  const double masked_rate =
      r.steps ? static_cast<double>(r.masked) / static_cast<double>(r.steps) : 0.0;
  std::string s = fmt::format(
      "model {}\nclosed loop: {} tasks, success {:.1f}% (finished {}), {} steps, masking changed "
      "{} ({:.1f}%), {:.1f} ms per task\n",
      model, r.all.tasks, 100 * r.all.successRate(), r.finished, r.steps, r.masked,
      100 * masked_rate, r.mean_task_ms);
  s += fmt::format("per task: p50 {:.1f} ms, max {:.1f} ms", r.p50_task_ms, r.max_task_ms);
  if (r.searches)
    s += fmt::format(
        "; search: {} searches, {:.1f} states expanded per task", r.searches,
        r.all.tasks ? static_cast<double>(r.expansions) / static_cast<double>(r.all.tasks) : 0.0);
  s += "\nby goals (objects moved or left in hand):\n";
  for (const auto& [k, c] : r.by_goals)
    s += fmt::format("  {:>3} goals  {:>5} tasks  success {:5.1f}%\n", k, c.tasks,
                     100 * c.successRate());
  s += "by task length:\n";
  for (const auto& [k, c] : r.by_length)
    s += fmt::format("  {:>3} subtasks  {:>5} tasks  success {:5.1f}%\n", k, c.tasks,
                     100 * c.successRate());
  s += "by task type:\n";
  for (const auto& [k, c] : r.by_type)
    s += fmt::format("  {:<52} {:>5} tasks  success {:5.1f}%\n", k, c.tasks, 100 * c.successRate());
  return s;
}

json toJson(const planner::ClosedLoopFailure& f) {
  json j;
  j["dataset"] = f.dataset;
  j["scene"] = f.scene;
  j["task"] = f.task;
  j["type"] = f.type;
  j["instruction"] = f.instruction;
  j["expected"] = f.expected;
  j["planned"] = f.planned;
  j["finished"] = f.finished;
  j["stop"] = f.stop;
  j["why"] = f.why;
  return j;
}

}  // namespace sgdb::cli
