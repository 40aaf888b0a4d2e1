// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// Training the GRID network (`sgdb train`).
//
//   TrainOptions o;
//   o.data = {"../shared/datasets/grid-mini"};
//   o.out = "model.pt";
//   TrainResult r = train(o);
//
// Samples are every (task, stage) of the GRID-layout directories with the
// stage's ground-truth subtask.  Tasks (never single stages) are split into
// training and validation sets by a seeded shuffle.  Loss (the authors' code):
//   action_loss_scale * CE(action) + object_loss_scale * CE(object)
//   + reg_scale * (l1 * sum|w| + l2 * sum w^2)
// optimised with AdamW under a one-cycle schedule (cosine, PyTorch's
// OneCycleLR semantics incl. beta1 cycling 0.95 -> 0.85 -> 0.95), stepped once
// per batch.  Reproducible: the same config, data and seed give the same
// weights (single-threaded intra-op reductions aside, see `threads`).
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "planner/checkpoint.h"
#include "planner/model.h"
#include "planner/results.h"

namespace sgdb::planner {

struct TrainConfig {
  std::int64_t epochs = 60;
  std::int64_t batch_size = 32;
  double max_lr = 1e-4;  // one-cycle peak
  double div_factor = 10;
  double final_div_factor = 1e4;
  double pct_start = 0.3;
  double adamw_weight_decay = 0.01;  // AdamW's own decoupled decay (PyTorch default)
  double action_loss_scale = 5;
  double object_loss_scale = 25;
  double reg_scale = 0.1;  // "weight_decay" of the authors' loss
  double l1 = 0.2;
  double l2 = 0.8;
  double val_fraction = 0.2;  // of the tasks
  std::uint64_t seed = 0;
  int threads = 2;      // torch intra-op threads
  EncoderInfo encoder;  // kind/path/hashing_dim used (id/dim filled in by train())
  ModelConfig model;

  std::string toJson() const;
  // {"epochs": .., ..., "encoder": {"kind", "path", "hashing_dim"}, "model": {...}};
  // missing keys keep defaults, unknown keys throw engine::Error(kInvalidArgument).
  static TrainConfig fromJson(std::string_view json);
  void validate() const;
};

struct TrainOptions {
  std::vector<std::filesystem::path> data;  // GRID-layout directories
  std::filesystem::path out;                // checkpoint written after every epoch
  std::filesystem::path config;             // "" = TrainConfig defaults
  std::int64_t epochs = -1;                 // > 0 overrides config
  std::int64_t seed = -1;                   // >= 0 overrides config
  std::filesystem::path resume;             // continue from this checkpoint ("" = fresh)
  std::int64_t stop_after = -1;             // > 0: stop after this many epochs (as if interrupted)
  bool progress = true;                     // progress bar on `log`
  std::ostream* log = nullptr;              // nullptr = std::cerr
  std::string created_by;                   // recorded in the checkpoint
  // Overrides applied after the config file (tests, CLI): may be empty.
  std::function<void(TrainConfig&)> adjust;
};

struct TrainResult {
  TrainConfig config;
  std::int64_t train_samples = 0, val_samples = 0, train_tasks = 0, val_tasks = 0;
  std::vector<EpochStats> epochs;
};

// Throws engine::Error (kNotFound / kBadInput for data, kInvalidArgument for the
// config, kModel for checkpoint problems or LibTorch failures).
TrainResult train(const TrainOptions& opt);

// Deterministic permutation of 0..n-1 (Fisher-Yates over mt19937_64; identical on
// every platform, unlike std::shuffle).
std::vector<std::size_t> seededPermutation(std::size_t n, std::uint64_t seed);

// Splits task keys into (train, validation) by a seeded shuffle; every task
// lands in exactly one side; validation gets round(val_fraction * tasks), at
// least 1 when val_fraction > 0 and there are >= 2 tasks.
std::pair<std::vector<std::int64_t>, std::vector<std::int64_t>> splitTasks(
    std::vector<std::int64_t> task_keys, double val_fraction, std::uint64_t seed);

// The one-cycle learning rate at optimizer step `step` of `total` (PyTorch OneCycleLR, cos).
double oneCycleLr(const TrainConfig& c, std::int64_t step, std::int64_t total);

}  // namespace sgdb::planner
