#include "planner/planner.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>

#include "engine/error.h"
#include "planner/candidates.h"
#include "planner/checkpoint.h"
#include "planner/embedding_cache.h"
#include "planner/evaluate.h"
#include "planner/featurize.h"
#include "planner/model.h"
#include "planner/runtime.h"
#include "planner/train.h"

namespace sgdb::planner {
namespace {
using engine::Code;
using engine::Error;
}  // namespace

struct Planner::Impl {
  ModelInfo info;
  CheckpointMeta meta;
  std::shared_ptr<const TextEncoder> encoder;
  std::unique_ptr<EmbeddingCache> cache;
  mutable GridNet net{nullptr};
  FeaturizeOptions fo;
  std::size_t max_nodes = 0;
};

Planner::Planner(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Planner::~Planner() = default;

std::unique_ptr<Planner> Planner::load(const PlannerOptions& opts) {
  auto impl = std::make_unique<Impl>();
  const auto path = resolveModelPath(opts.model, "");
  tuneRuntime(opts.threads);
  impl->max_nodes = opts.max_nodes;
  try {
    impl->net = loadCheckpoint(path, &impl->meta);
  } catch (const c10::Error& e) {
    throw Error(Code::kModel, fmt::format("{}: {}", path.string(), e.what_without_backtrace()));
  }
  EncoderInfo enc = impl->meta.encoder;
  if (!opts.encoder_path.empty()) enc.path = opts.encoder_path;
  impl->encoder = makeEncoder(enc);
  if (opts.embedding_store)
    impl->encoder = std::make_shared<CachedEncoder>(
        impl->encoder, CacheOptions{.max_entries = 0, .store = opts.embedding_store});
  if (!impl->meta.encoder.id.empty() && enc.id != impl->meta.encoder.id)
    throw Error(Code::kModel, fmt::format("{}: trained with text encoder '{}', but '{}' was loaded",
                                          path.string(), impl->meta.encoder.id, enc.id));
  if (enc.dim != impl->meta.model.text_dim)
    throw Error(Code::kModel, fmt::format("{}: the model expects {}-wide embeddings, the encoder "
                                          "gives {}",
                                          path.string(), impl->meta.model.text_dim, enc.dim));
  impl->cache = std::make_unique<EmbeddingCache>(*impl->encoder);
  impl->fo = impl->meta.model.featurizeOptions();
  impl->info.path = path.string();
  impl->info.variant = impl->meta.model.variant();
  impl->info.encoder_id = enc.id;
  impl->info.config_json = impl->meta.model.toJson();
  impl->info.epochs = impl->meta.epoch;
  impl->info.max_words = impl->fo.max_words;
  impl->info.val_subtask_acc = impl->meta.val_subtask_acc;
  return std::unique_ptr<Planner>(new Planner(std::move(impl)));
}

const ModelInfo& Planner::info() const { return impl_->info; }

Features Planner::featurize(const engine::World& world, std::string_view instruction) const {
  const std::string text(instruction);
  SampleFeatures f = impl_->max_nodes > 0 && world.scene.nodes().size() > impl_->max_nodes
                         ? planner::featurize(candidateWorld(world, text, impl_->max_nodes), text,
                                              *impl_->cache, impl_->fo)
                         : planner::featurize(world, text, *impl_->cache, impl_->fo);
  auto floats = [](const torch::Tensor& t) {
    auto c = t.to(torch::kFloat).contiguous();
    return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  };
  Features out;
  out.dim = f.instr.size(0);
  out.token_dim = f.scene.size(1);
  out.words = f.words.size(0);
  out.word_tokens = floats(f.words);
  out.instruction = floats(f.instr);
  out.robot = floats(f.robot);
  out.scene = floats(f.scene);
  auto adj = f.scene_adj.to(torch::kUInt8).contiguous();
  out.scene_adj.assign(adj.data_ptr<std::uint8_t>(), adj.data_ptr<std::uint8_t>() + adj.numel());
  out.node_ids = std::move(f.node_ids);
  return out;
}

Prediction Planner::predict(const engine::World& world, std::string_view instruction) const {
  auto v = predictBatch({{&world, std::string(instruction)}});
  return std::move(v.front());
}

std::vector<Prediction> Planner::predictBatch(
    const std::vector<std::pair<const engine::World*, std::string>>& queries) const {
  std::vector<Prediction> out;
  if (queries.empty()) return out;
  std::vector<SampleFeatures> feats;
  feats.reserve(queries.size());
  for (const auto& [w, text] : queries) {
    if (!w) throw Error(Code::kInvalidArgument, "predictBatch: null world");
    // A scene over the cap is read through its candidates (planner/candidates.h).
    if (impl_->max_nodes > 0 && w->scene.nodes().size() > impl_->max_nodes)
      feats.push_back(planner::featurize(candidateWorld(*w, text, impl_->max_nodes), text,
                                         *impl_->cache, impl_->fo));
    else
      feats.push_back(planner::featurize(*w, text, *impl_->cache, impl_->fo));
  }
  try {
    torch::InferenceMode guard;
    std::vector<const SampleFeatures*> ptrs;
    for (auto& f : feats) ptrs.push_back(&f);
    Batch b = collate(ptrs);
    GridOutput o = impl_->net->forward(b);
    auto act = torch::log_softmax(o.action, 1).contiguous();
    auto obj = torch::log_softmax(o.object, 1).contiguous();
    const auto n_max = obj.size(1);
    for (std::size_t i = 0; i < feats.size(); ++i) {
      Prediction p;
      const float* pa = act.data_ptr<float>() + i * engine::kActionCount;
      std::copy(pa, pa + engine::kActionCount, p.action_scores.begin());
      const float* po = obj.data_ptr<float>() + i * n_max;
      const auto& ids = feats[i].node_ids;
      p.object_scores.reserve(ids.size());
      std::size_t best = 0;
      for (std::size_t r = 0; r < ids.size(); ++r) {
        p.object_scores.emplace_back(ids[r], po[r]);
        if (po[r] > po[best]) best = r;
      }
      const auto a = static_cast<engine::Action>(
          std::max_element(p.action_scores.begin(), p.action_scores.end()) -
          p.action_scores.begin());
      const engine::NodeId id = a == engine::Action::kFinish ? engine::kFloorId : ids[best];
      if (queries[i].first->scene.hasNode(id))
        p.subtask = engine::makeSubtask(*queries[i].first, a, id);
      else
        p.subtask = engine::Subtask{a, "floor", id};
      out.push_back(std::move(p));
    }
  } catch (const c10::Error& e) {
    throw Error(Code::kModel, fmt::format("planning step failed: {}", e.what_without_backtrace()));
  }
  return out;
}

double probabilityOf(const Prediction& p, const engine::Subtask& s) {
  const double a = std::exp(p.action_scores[static_cast<int>(s.action)]);
  if (s.action == engine::Action::kFinish) return a;
  for (const auto& [id, lp] : p.object_scores)
    if (id == s.object) return a * std::exp(lp);
  return 0;
}

std::optional<engine::Subtask> bestFeasible(
    const Prediction& p, const engine::World& world, const engine::EffectProfile& profile,
    int top_actions, int top_objects, const std::function<bool(const engine::Subtask&)>& accept) {
  std::vector<int> actions(engine::kActionCount);
  std::iota(actions.begin(), actions.end(), 0);
  std::stable_sort(actions.begin(), actions.end(),
                   [&](int a, int b) { return p.action_scores[a] > p.action_scores[b]; });
  actions.resize(std::clamp(top_actions, 0, engine::kActionCount));
  std::vector<std::size_t> objs(p.object_scores.size());
  std::iota(objs.begin(), objs.end(), 0);
  std::stable_sort(objs.begin(), objs.end(), [&](std::size_t a, std::size_t b) {
    return p.object_scores[a].second > p.object_scores[b].second;
  });
  objs.resize(
      std::min<std::size_t>(objs.size(), static_cast<std::size_t>(std::max(0, top_objects))));

  std::optional<engine::Subtask> best;
  float best_score = -std::numeric_limits<float>::infinity();
  for (int a : actions) {
    const auto action = static_cast<engine::Action>(a);
    auto consider = [&](engine::NodeId id, float score) {
      if (score <= best_score || !world.scene.hasNode(id)) return;
      engine::Subtask s = engine::makeSubtask(world, action, id);
      if (!profile.violations(world, s).empty()) return;
      if (accept && !accept(s)) return;
      best = s;
      best_score = score;
    };
    if (action == engine::Action::kFinish) {
      consider(engine::kFloorId, p.action_scores[a]);
      continue;
    }
    for (std::size_t r : objs)
      consider(p.object_scores[r].first, p.action_scores[a] + p.object_scores[r].second);
  }
  return best;
}

}  // namespace sgdb::planner

// ---- entry points -----------------------------------------------------------------------

namespace sgdb::planner {

TrainSummary runTraining(const TrainRequest& req) {
  TrainOptions o;
  for (const auto& d : req.data) o.data.emplace_back(d);
  o.out = req.out;
  o.config = req.config;
  o.resume = req.resume;
  o.epochs = req.epochs;
  o.seed = req.seed;
  o.progress = req.progress;
  o.created_by = req.created_by;
  o.adjust = [req](TrainConfig& c) {
    if (!req.encoder.empty()) c.encoder.kind = req.encoder;
    if (!req.encoder_path.empty()) c.encoder.path = req.encoder_path;
    if (!req.variant.empty()) c.model.setVariant(req.variant);
    if (req.threads > 0) c.threads = req.threads;
  };
  TrainResult r;
  try {
    r = train(o);
  } catch (const c10::Error& e) {
    throw Error(Code::kModel, fmt::format("training failed: {}", e.what_without_backtrace()));
  }
  TrainSummary sum;
  sum.out = req.out;
  sum.encoder = r.config.encoder.id;
  sum.variant = r.config.model.variant();
  sum.train_samples = r.train_samples;
  sum.val_samples = r.val_samples;
  sum.train_tasks = r.train_tasks;
  sum.val_tasks = r.val_tasks;
  sum.epochs = r.epochs;
  return sum;
}

EvalReport runEvaluation(const EvalRequest& req) {
  EvalOptions o;
  o.model = req.model;
  o.variant = req.variant;
  o.encoder_path = req.encoder_path;
  for (const auto& d : req.datasets) o.datasets.emplace_back(d);
  o.batch_size = req.batch_size;
  o.threads = req.threads;
  o.progress = req.progress;
  EvalReport r;
  try {
    r = evaluate(o);
  } catch (const c10::Error& e) {
    throw Error(Code::kModel, fmt::format("evaluation failed: {}", e.what_without_backtrace()));
  }
  if (req.latency_steps > 0) {
    const int saved_threads = torch::get_num_threads();
    PlannerOptions po;
    po.model = r.model;
    po.encoder_path = req.encoder_path;
    po.threads = 1;
    auto planner = Planner::load(po);
    auto samples = loadGridSamples(o.datasets);
    const std::size_t k =
        std::min<std::size_t>(samples.size(), static_cast<std::size_t>(req.latency_steps));
    for (std::size_t i = 0; i < k; ++i)
      planner->predict(samples[i].world, samples[i].instruction);  // warm caches
    std::vector<double> ms;
    for (std::size_t i = 0; i < k; ++i) {
      auto t0 = std::chrono::steady_clock::now();
      planner->predict(samples[i].world, samples[i].instruction);
      ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    torch::set_num_threads(saved_threads);
    std::sort(ms.begin(), ms.end());
    if (!ms.empty()) {
      const double p50 = ms[ms.size() / 2], p95 = ms[std::min(ms.size() - 1, ms.size() * 95 / 100)];
      r.step_ms_p50 = p50;
      r.step_ms_p95 = p95;
      r.latency_steps = static_cast<std::int64_t>(ms.size());
    }
  }
  return r;
}

}  // namespace sgdb::planner
