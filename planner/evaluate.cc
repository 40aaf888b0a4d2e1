#include "planner/evaluate.h"

#include "planner/data_dir.h"
#include "planner/runtime.h"

#include <fmt/format.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <set>

#include "engine/error.h"
#include "planner/checkpoint.h"
#include "planner/train.h"

namespace sgdb::planner {
namespace {

using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;

struct Tally {
  std::int64_t samples = 0, action_ok = 0, object_n = 0, object_ok = 0, subtask_ok = 0;
  std::map<std::int64_t, bool> tasks;  // task key -> all stages right so far
  void add(const Sample& s, const SampleOutcome& o) {
    ++samples;
    action_ok += o.action_ok;
    if (s.target.action != engine::Action::kFinish) {
      ++object_n;
      object_ok += o.object_ok;
    }
    subtask_ok += o.subtask_ok;
    auto it = tasks.emplace(s.task_key, true).first;
    it->second = it->second && o.subtask_ok;
  }
  Accuracy result() const {
    Accuracy a;
    a.samples = samples;
    a.tasks = static_cast<std::int64_t>(tasks.size());
    auto frac = [](std::int64_t k, std::int64_t n) { return n ? static_cast<double>(k) / n : 0.0; };
    a.action_acc = frac(action_ok, samples);
    a.object_acc = frac(object_ok, object_n);
    a.subtask_acc = frac(subtask_ok, samples);
    std::int64_t ok = 0;
    for (auto& [k, v] : tasks) ok += v;
    a.task_acc = frac(ok, a.tasks);
    return a;
  }
};

}  // namespace

std::vector<SampleOutcome> predictOutcomes(GridNet& net, const std::vector<SampleFeatures>& feats,
                                           int batch_size,
                                           const std::function<void(std::int64_t)>& progress) {
  std::vector<SampleOutcome> out(feats.size());
  const bool was_training = net->is_training();
  net->eval();
  try {
    torch::InferenceMode guard;
    const std::size_t bs = static_cast<std::size_t>(std::max(1, batch_size));
    for (std::size_t start = 0; start < feats.size(); start += bs) {
      const std::size_t end = std::min(feats.size(), start + bs);
      std::vector<const SampleFeatures*> ptrs;
      for (std::size_t i = start; i < end; ++i) ptrs.push_back(&feats[i]);
      Batch b = collate(ptrs);
      GridOutput o = net->forward(b);
      auto act = o.action.argmax(1).contiguous();
      auto obj = o.object.argmax(1).contiguous();
      const auto* pa = act.data_ptr<std::int64_t>();
      const auto* po = obj.data_ptr<std::int64_t>();
      for (std::size_t i = start; i < end; ++i) {
        auto& r = out[i];
        const auto& f = feats[i];
        r.predicted_action = static_cast<engine::Action>(pa[i - start]);
        r.predicted_row = po[i - start];
        r.action_ok = pa[i - start] == f.action;
        r.object_ok = po[i - start] == f.object;
        const bool finish = f.action == static_cast<std::int64_t>(engine::Action::kFinish);
        r.subtask_ok = r.action_ok && (finish || r.object_ok);
      }
      if (progress) progress(static_cast<std::int64_t>(end));
    }
  } catch (const c10::Error& e) {
    if (was_training) net->train();
    throw Error(Code::kModel, fmt::format("evaluation failed: {}", e.what_without_backtrace()));
  }
  if (was_training) net->train();
  return out;
}

std::string referenceClass(const Sample& s) {
  if (s.target.action == engine::Action::kFinish) return {};
  const engine::Node* t = s.world.scene.findNode(s.target.object);
  if (!t || t->blank()) return {};
  bool label = false, colour = false;
  for (const auto& n : s.world.scene.nodes()) {
    if (n.id == t->id || n.blank() || n.label != t->label) continue;
    if (n.type != engine::node_type::kLarge && n.type != engine::node_type::kSmall) continue;
    label = true;
    colour = colour || n.color == t->color;
  }
  return colour ? "shared label and colour" : label ? "shared label" : "unique label";
}

EvalReport aggregate(const std::vector<Sample>& samples,
                     const std::vector<SampleOutcome>& outcomes) {
  Tally all;
  std::map<int, Tally> by_len;
  std::map<std::string, Tally> by_type, by_ref;
  for (std::size_t i = 0; i < samples.size() && i < outcomes.size(); ++i) {
    all.add(samples[i], outcomes[i]);
    by_len[samples[i].task_length].add(samples[i], outcomes[i]);
    by_type[samples[i].task_type].add(samples[i], outcomes[i]);
    const std::string ref = referenceClass(samples[i]);
    if (!ref.empty()) by_ref[ref].add(samples[i], outcomes[i]);
  }
  EvalReport r;
  for (std::size_t i = 0; i < samples.size() && i < outcomes.size(); ++i) {
    const auto& s = samples[i];
    const auto& o = outcomes[i];
    if (o.subtask_ok) continue;
    const auto& nodes = s.world.scene.nodes();
    std::string predicted = std::string(engine::actionName(o.predicted_action));
    if (o.predicted_row >= 0 && o.predicted_row < static_cast<std::int64_t>(nodes.size())) {
      const auto& n = nodes[o.predicted_row];
      predicted += fmt::format(" {} {}", n.label.empty() ? n.type : n.label, n.id);
    }
    r.mistakes.push_back(fmt::format("{} scene {} task {} stage {}: predicted '{}', expected '{}'",
                                     s.dataset, s.scene, s.task, s.stage, predicted,
                                     s.target.str()));
  }
  r.all = all.result();
  for (auto& [k, t] : by_len) r.by_length[k] = t.result();
  for (auto& [k, t] : by_type) r.by_type[k] = t.result();
  for (auto& [k, t] : by_ref) r.by_reference[k] = t.result();
  return r;
}

std::filesystem::path resolveModelPath(const std::string& model, const std::string& variant) {
  if (!model.empty()) return model;
  const std::filesystem::path dir = dataFiles().models;
  if (variant.empty() || variant == "full") return dir / "grid-default.pt";
  return dir / fmt::format("grid-{}.pt", variant);
}

EvalReport evaluate(const EvalOptions& opt) {
  if (opt.datasets.empty()) throw Error(Code::kInvalidArgument, "eval: no dataset directory given");
  tuneRuntime(opt.threads);
  const auto path = resolveModelPath(opt.model, opt.variant);
  CheckpointMeta meta;
  GridNet net = loadCheckpoint(path, &meta);
  if (!opt.variant.empty()) {
    ModelConfig want;
    want.setVariant(opt.variant);
    if (want.variant() != meta.model.variant())
      throw Error(Code::kInvalidArgument,
                  fmt::format("{}: the model is variant '{}', not '{}'", path.string(),
                              meta.model.variant(), want.variant()));
  }
  EncoderInfo enc_info = meta.encoder;
  if (!opt.encoder_path.empty()) enc_info.path = opt.encoder_path;
  const std::string trained_id = meta.encoder.id;
  auto encoder = makeEncoder(enc_info);
  if (!trained_id.empty() && enc_info.id != trained_id)
    throw Error(Code::kModel, fmt::format("{}: trained with text encoder '{}', but '{}' was loaded",
                                          path.string(), trained_id, enc_info.id));
  EmbeddingCache cache(*encoder);
  auto samples = loadGridSamples(opt.datasets);
  auto t0 = std::chrono::steady_clock::now();
  std::vector<SampleFeatures> feats;
  const FeaturizeOptions fo = meta.model.featurizeOptions();
  const auto n = static_cast<std::int64_t>(samples.size());
  for (auto& s : samples) {
    if (opt.progress && feats.size() % 64 == 0)
      opt.progress(static_cast<std::int64_t>(feats.size()), 2 * n);
    auto f = featurize(s.world, s.instruction, cache, fo);
    if (!setTarget(f, s.target)) {
      // The ground truth names no node of the stage: counts as a wrong prediction.
      f.action = static_cast<std::int64_t>(s.target.action);
      f.object = -2;
    }
    feats.push_back(std::move(f));
  }
  auto t1 = std::chrono::steady_clock::now();
  std::function<void(std::int64_t)> predicted;
  if (opt.progress) predicted = [&](std::int64_t done) { opt.progress(n + done, 2 * n); };
  auto outcomes = predictOutcomes(net, feats, opt.batch_size, predicted);
  auto t2 = std::chrono::steady_clock::now();
  EvalReport r = aggregate(samples, outcomes);
  r.model = path.string();
  r.variant = meta.model.variant();
  r.featurize_seconds = std::chrono::duration<double>(t1 - t0).count();
  r.seconds = std::chrono::duration<double>(t2 - t1).count();
  r.samples_per_s = r.seconds > 0 ? static_cast<double>(samples.size()) / r.seconds : 0;
  return r;
}

}  // namespace sgdb::planner
