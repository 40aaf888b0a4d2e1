#include "planner/train.h"
#include "planner/runtime.h"

#include "engine/rng.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <unordered_set>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "planner/config_json.h"
#include "planner/evaluate.h"

namespace sgdb::planner {
namespace {

using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

// clang-format off
#define SGDB_TRAIN_CONFIG_FIELDS(X) \
  X(epochs) X(batch_size) X(max_lr) X(div_factor) X(final_div_factor) X(pct_start) \
  X(adamw_weight_decay) X(action_loss_scale) X(object_loss_scale) X(reg_scale) X(l1) X(l2) \
  X(val_fraction) X(seed) X(threads)
// clang-format on

double cosAnneal(double start, double end, double pct) {
  return end + (start - end) / 2.0 * (std::cos(M_PI * pct) + 1);
}

// beta1 of the one-cycle momentum schedule (PyTorch: base 0.85, max 0.95).
double oneCycleBeta1(const TrainConfig& c, std::int64_t step, std::int64_t total) {
  const double up_end = c.pct_start * total - 1;
  if (step <= up_end) return cosAnneal(0.95, 0.85, up_end > 0 ? step / up_end : 1.0);
  const double down = (total - 1) - up_end;
  return cosAnneal(0.85, 0.95, down > 0 ? (step - up_end) / down : 1.0);
}

class ProgressBar {
 public:
  ProgressBar(std::ostream& os, bool on) : os_(os), on_(on) {}
  void update(std::int64_t epoch, std::int64_t epochs, std::int64_t done, std::int64_t total,
              double loss, double rate) {
    if (!on_) return;
    auto now = std::chrono::steady_clock::now();
    if (done < total && now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    const int width = 30;
    const int fill = total ? static_cast<int>(width * done / total) : width;
    os_ << fmt::format("\repoch {}/{} [{}{}] {}/{} loss {:.4f} {:.0f} samples/s   ", epoch, epochs,
                       std::string(fill, '='), std::string(width - fill, ' '), done, total, loss,
                       rate)
        << std::flush;
  }
  void line(const std::string& s) {
    if (on_) os_ << "\r";
    os_ << s << "\n" << std::flush;
  }

 private:
  std::ostream& os_;
  bool on_;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace

// ---- TrainConfig ------------------------------------------------------------------------------

std::string TrainConfig::toJson() const {
  json j;
#define X(f) j[#f] = f;
  SGDB_TRAIN_CONFIG_FIELDS(X)
#undef X
  j["encoder"] = {
      {"kind", encoder.kind}, {"path", encoder.path}, {"hashing_dim", encoder.hashing_dim}};
  j["model"] = json::parse(model.toJson());
  return j.dump(2);
}

TrainConfig TrainConfig::fromJson(std::string_view text) {
  TrainConfig c;
  internal::readConfigObject(text, "train config", [&c](const std::string& k, const json& v) {
#define X(f)                      \
  if (k == #f) {                  \
    c.f = v.get<decltype(c.f)>(); \
    return true;                  \
  }
    SGDB_TRAIN_CONFIG_FIELDS(X)
#undef X
    if (k == "model") {
      c.model = ModelConfig::fromJson(v.dump());
      return true;
    }
    if (k != "encoder") return false;
    internal::readConfigObject(v, "train config: encoder",
                               [&c](const std::string& ek, const json& ev) {
                                 if (ek == "kind")
                                   c.encoder.kind = ev.get<std::string>();
                                 else if (ek == "path")
                                   c.encoder.path = ev.get<std::string>();
                                 else if (ek == "hashing_dim")
                                   c.encoder.hashing_dim = ev.get<int>();
                                 else
                                   return false;
                                 return true;
                               });
    return true;
  });
  c.validate();
  return c;
}

void TrainConfig::validate() const {
  auto bad = [](const std::string& m) {
    throw Error(Code::kInvalidArgument, "train config: " + m);
  };
  if (epochs <= 0) bad("epochs must be > 0");
  if (batch_size < 2) bad("batch_size must be >= 2 (BatchNorm in the heads)");
  if (!(max_lr > 0) || !(div_factor > 0) || !(final_div_factor > 0))
    bad("learning rates must be > 0");
  if (!(pct_start > 0 && pct_start < 1)) bad("pct_start must be in (0, 1)");
  if (val_fraction < 0 || val_fraction >= 1) bad("val_fraction must be in [0, 1)");
  if (threads < 1) bad("threads must be >= 1");
  model.validate();
}

// ---- helpers
// ---------------------------------------------------------------------------------------

std::vector<std::size_t> seededPermutation(std::size_t n, std::uint64_t seed) {
  return engine::seededPermutation(n, seed);
}

std::pair<std::vector<std::int64_t>, std::vector<std::int64_t>> splitTasks(
    std::vector<std::int64_t> keys, double val_fraction, std::uint64_t seed) {
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  auto perm = seededPermutation(keys.size(), seed);
  std::size_t n_val = static_cast<std::size_t>(std::llround(val_fraction * keys.size()));
  if (val_fraction > 0 && n_val == 0 && keys.size() >= 2) n_val = 1;
  if (n_val >= keys.size() && !keys.empty()) n_val = keys.size() - 1;
  std::vector<std::int64_t> tr, va;
  for (std::size_t i = 0; i < perm.size(); ++i) (i < n_val ? va : tr).push_back(keys[perm[i]]);
  std::sort(tr.begin(), tr.end());
  std::sort(va.begin(), va.end());
  return {tr, va};
}

double oneCycleLr(const TrainConfig& c, std::int64_t step, std::int64_t total) {
  const double initial = c.max_lr / c.div_factor;
  const double min_lr = initial / c.final_div_factor;
  const double up_end = c.pct_start * total - 1;
  if (step <= up_end) return cosAnneal(initial, c.max_lr, up_end > 0 ? step / up_end : 1.0);
  const double down = (total - 1) - up_end;
  return cosAnneal(c.max_lr, min_lr, down > 0 ? (step - up_end) / down : 1.0);
}

// ---- train
// -------------------------------------------------------------------------------------------

TrainResult train(const TrainOptions& opt) {
  std::ostream& log = opt.log ? *opt.log : std::cerr;
  ProgressBar bar(log, opt.progress);
  if (opt.data.empty()) throw Error(Code::kInvalidArgument, "train: no --data directory given");
  if (opt.out.empty()) throw Error(Code::kInvalidArgument, "train: no --out file given");

  // Configuration: resumed checkpoint > config file > defaults; then overrides.
  TrainConfig cfg;
  CheckpointMeta resumed;
  if (!opt.resume.empty()) {
    resumed = readCheckpointMeta(opt.resume);
    cfg = TrainConfig::fromJson(resumed.train_config_json);
    cfg.model = resumed.model;
  } else if (!opt.config.empty()) {
    cfg = TrainConfig::fromJson(engine::grid::readFile(opt.config));
  }
  if (opt.epochs > 0) cfg.epochs = opt.epochs;
  if (opt.seed >= 0) cfg.seed = static_cast<std::uint64_t>(opt.seed);
  if (opt.adjust) opt.adjust(cfg);

  auto encoder = makeEncoder(cfg.encoder);
  if (!opt.resume.empty() && !resumed.encoder.id.empty() && resumed.encoder.id != cfg.encoder.id)
    throw Error(Code::kModel, fmt::format("{}: trained with encoder '{}', now '{}'",
                                          opt.resume.string(), resumed.encoder.id, cfg.encoder.id));
  cfg.model.text_dim = cfg.encoder.dim;
  cfg.validate();
  tuneRuntime(cfg.threads);

  TrainResult result;
  result.config = cfg;

  // Data: featurise once (embeddings are frozen).
  auto t_load = std::chrono::steady_clock::now();
  auto all = loadGridSamples(opt.data);
  EmbeddingCache cache(*encoder);
  const FeaturizeOptions fo = cfg.model.featurizeOptions();
  std::vector<std::int64_t> keys;
  for (auto& s : all) keys.push_back(s.task_key);
  auto [train_keys, val_keys] = splitTasks(keys, cfg.val_fraction, cfg.seed);
  std::unordered_set<std::int64_t> val_set(val_keys.begin(), val_keys.end());
  std::vector<SampleFeatures> train_f, val_f;
  std::vector<Sample> val_s;
  std::int64_t skipped = 0;
  for (auto& s : all) {
    auto f = featurize(s.world, s.instruction, cache, fo);
    if (!setTarget(f, s.target)) {
      ++skipped;
      continue;
    }
    if (val_set.count(s.task_key)) {
      val_f.push_back(std::move(f));
      val_s.push_back(std::move(s));
    } else {
      train_f.push_back(std::move(f));
    }
  }
  all.clear();
  if (train_f.size() < 2) throw Error(Code::kBadInput, "train: fewer than 2 training samples");
  result.train_samples = static_cast<std::int64_t>(train_f.size());
  result.val_samples = static_cast<std::int64_t>(val_f.size());
  result.train_tasks = static_cast<std::int64_t>(train_keys.size());
  result.val_tasks = static_cast<std::int64_t>(val_keys.size());
  bar.line(fmt::format(
      "train: {} samples ({} tasks), validation: {} samples ({} tasks), {} skipped "
      "(target not in scene); encoder {} ({} distinct texts); {:.1f} s",
      train_f.size(), train_keys.size(), val_f.size(), val_keys.size(), skipped, cfg.encoder.id,
      cache.size(),
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count()));

  // Model + optimizer.
  torch::manual_seed(cfg.seed);
  GridNet net(cfg.model);
  torch::optim::AdamW optimizer(
      net->parameters(),
      torch::optim::AdamWOptions(cfg.max_lr / cfg.div_factor).weight_decay(cfg.adamw_weight_decay));
  std::int64_t start_epoch = 0, step = 0;
  if (!opt.resume.empty()) {
    loadCheckpointInto(opt.resume, net, &optimizer, nullptr);
    start_epoch = resumed.epoch;
    step = resumed.step;
    bar.line(
        fmt::format("resumed {} at epoch {} (step {})", opt.resume.string(), start_epoch, step));
  }

  const auto bs = static_cast<std::size_t>(cfg.batch_size);
  // Batches of one would break BatchNorm: a lone last sample joins the previous batch.
  auto batchesPerEpoch = [&](std::size_t n) {
    std::size_t k = (n + bs - 1) / bs;
    if (k > 1 && n % bs == 1) --k;
    return k;
  };
  const std::size_t per_epoch = batchesPerEpoch(train_f.size());
  const std::int64_t total_steps = cfg.epochs * static_cast<std::int64_t>(per_epoch);

  CheckpointMeta meta;
  meta.model = cfg.model;
  meta.train_config_json = cfg.toJson();
  meta.encoder = cfg.encoder;
  meta.actions = actionVocabulary();
  meta.created_by = opt.created_by;

  try {
    const std::int64_t last_epoch =
        opt.stop_after > 0 ? std::min(cfg.epochs, opt.stop_after) : cfg.epochs;
    for (std::int64_t epoch = start_epoch; epoch < last_epoch; ++epoch) {
      torch::manual_seed(cfg.seed * 1000003ULL + static_cast<std::uint64_t>(epoch) + 1);
      net->train();
      auto perm =
          seededPermutation(train_f.size(), cfg.seed * 7919ULL + static_cast<std::uint64_t>(epoch));
      auto t0 = std::chrono::steady_clock::now();
      double loss_sum = 0;
      std::int64_t seen = 0, correct = 0;
      for (std::size_t bi = 0; bi < per_epoch; ++bi) {
        const std::size_t begin = bi * bs;
        const std::size_t end = bi + 1 == per_epoch ? train_f.size() : begin + bs;
        std::vector<const SampleFeatures*> ptrs;
        for (std::size_t i = begin; i < end; ++i) ptrs.push_back(&train_f[perm[i]]);
        Batch b = collate(ptrs);

        const double lr = oneCycleLr(cfg, step, total_steps);
        const double beta1 = oneCycleBeta1(cfg, step, total_steps);
        for (auto& g : optimizer.param_groups()) {
          auto& o = static_cast<torch::optim::AdamWOptions&>(g.options());
          o.lr(lr);
          o.betas({beta1, std::get<1>(o.betas())});
        }
        GridOutput out = net->forward(b);
        auto action_loss = torch::nn::functional::cross_entropy(out.action, b.action);
        auto object_loss = torch::nn::functional::cross_entropy(out.object, b.object);
        auto loss = cfg.action_loss_scale * action_loss + cfg.object_loss_scale * object_loss;
        if (cfg.reg_scale > 0 && (cfg.l1 > 0 || cfg.l2 > 0)) {
          torch::Tensor l1 = torch::zeros({}), l2 = torch::zeros({});
          for (const auto& p : net->parameters()) {
            if (cfg.l1 > 0) l1 = l1 + p.abs().sum();
            if (cfg.l2 > 0) l2 = l2 + p.pow(2).sum();
          }
          loss = loss + cfg.reg_scale * (cfg.l1 * l1 + cfg.l2 * l2);
        }
        optimizer.zero_grad();
        loss.backward();
        optimizer.step();
        ++step;

        {
          torch::NoGradGuard ng;
          auto ok = out.action.argmax(1).eq(b.action) &
                    (out.object.argmax(1).eq(b.object) |
                     b.action.eq(static_cast<std::int64_t>(engine::Action::kFinish)));
          correct += ok.sum().item<std::int64_t>();
        }
        const auto n = static_cast<std::int64_t>(end - begin);
        loss_sum += loss.item<double>() * n;
        seen += n;
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        bar.update(epoch + 1, cfg.epochs, seen, static_cast<std::int64_t>(train_f.size()),
                   loss_sum / seen, secs > 0 ? seen / secs : 0);
      }
      EpochStats st;
      st.epoch = epoch + 1;
      st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      st.loss = loss_sum / std::max<std::int64_t>(1, seen);
      st.train_subtask_acc = static_cast<double>(correct) / std::max<std::int64_t>(1, seen);
      st.samples_per_s = st.seconds > 0 ? seen / st.seconds : 0;
      if (!val_f.empty()) {
        auto rep = aggregate(val_s, predictOutcomes(net, val_f, 32));
        st.val_action_acc = rep.all.action_acc;
        st.val_object_acc = rep.all.object_acc;
        st.val_subtask_acc = rep.all.subtask_acc;
        st.val_task_acc = rep.all.task_acc;
      }
      result.epochs.push_back(st);
      meta.epoch = epoch + 1;
      meta.step = step;
      meta.val_subtask_acc = st.val_subtask_acc;
      saveCheckpoint(opt.out, net, &optimizer, meta);
      std::string val =
          val_f.empty()
              ? std::string("no validation")
              : fmt::format("val action {:.1f}% object {:.1f}% subtask {:.1f}% task {:.1f}%",
                            100 * st.val_action_acc, 100 * st.val_object_acc,
                            100 * st.val_subtask_acc, 100 * st.val_task_acc);
      bar.line(fmt::format(
          "epoch {}/{}: loss {:.4f}, train subtask {:.1f}%, {}; {:.1f} s, {:.0f} samples/s",
          epoch + 1, cfg.epochs, st.loss, 100 * st.train_subtask_acc, val, st.seconds,
          st.samples_per_s));
    }
  } catch (const c10::Error& e) {
    throw Error(Code::kModel, fmt::format("training failed: {}", e.what_without_backtrace()));
  }
  return result;
}

}  // namespace sgdb::planner
