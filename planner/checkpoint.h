// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// GRID checkpoints: weights + optimizer state + configuration in one file.
//
// Format (format_version 1): a torch::serialize archive (the TorchScript zip
// container written by torch::save / OutputArchive, loadable from C++ without
// Python) with the entries
//
//   "sgdb_format"          string  "sgdb-grid-checkpoint"
//   "sgdb_format_version"  int     1
//   "sgdb_meta"            string  JSON: {"model_config": {...}, "train_config": {...},
//                                   "encoder": {"kind", "id", "dim", "path"},
//                                   "actions": ["move", ...], "epoch", "step",
//                                   "val_subtask_acc", "created_by"}
//   "model"                archive GridNet parameters and buffers (Module::save)
//   "optimizer"            archive AdamW state (only in training checkpoints)
//
// A reader refuses another format name or a newer format version
// (engine::Error(kModel)), and a checkpoint whose action vocabulary differs
// from engine's Action enum.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "planner/model.h"

namespace sgdb::planner {

inline constexpr const char* kCheckpointFormat = "sgdb-grid-checkpoint";
inline constexpr int kCheckpointFormatVersion = 1;

struct EncoderInfo {
  std::string kind = "glove";  // makeEncoder kind (GloVe: setup converts data/glove-100d.sgv)
  std::string id;              // TextEncoder::id() at training time
  int dim = 0;
  std::string path;  // as given at training time ("" = the kind's default)
  int hashing_dim = 100;
};

// Builds the encoder named by `info` and fills info.id and info.dim
// (planner/encoder_factory.cc, beside makeEncoder).  Throws as makeEncoder.
std::unique_ptr<TextEncoder> makeEncoder(EncoderInfo& info);

struct CheckpointMeta {
  int format_version = kCheckpointFormatVersion;
  ModelConfig model;
  std::string train_config_json = "{}";  // TrainConfig::toJson() (opaque here)
  EncoderInfo encoder;
  std::vector<std::string> actions;  // action vocabulary, index = logit row
  std::int64_t epoch = 0;            // epochs completed
  std::int64_t step = 0;             // optimizer steps taken
  double val_subtask_acc = -1;       // -1 = not measured
  std::string created_by;            // e.g. "sgdb train --data ..."
};

// The action vocabulary of this build (engine::actionName of every Action).
std::vector<std::string> actionVocabulary();

// Writes atomically (temporary file + rename).  `optimizer` may be null.
// Throws engine::Error(kModel) naming the file on failure.
void saveCheckpoint(const std::filesystem::path& path, GridNet& net,
                    torch::optim::Optimizer* optimizer, const CheckpointMeta& meta);

// Reads only the metadata.  Throws engine::Error(kNotFound) for a missing file,
// kModel for anything that is not a readable checkpoint of a known version.
CheckpointMeta readCheckpointMeta(const std::filesystem::path& path);

// Builds the network from the stored config and loads its weights (eval mode).
// When `optimizer` is given, its state is restored too (REQUIRES: it was built
// over net->parameters() of the returned net, so call loadCheckpointInto instead).
GridNet loadCheckpoint(const std::filesystem::path& path, CheckpointMeta* meta = nullptr);

// Loads weights (and optimizer state when `optimizer` is non-null and the
// file has one) into an existing network built with the same config.
void loadCheckpointInto(const std::filesystem::path& path, GridNet& net,
                        torch::optim::Optimizer* optimizer, CheckpointMeta* meta = nullptr);

}  // namespace sgdb::planner
