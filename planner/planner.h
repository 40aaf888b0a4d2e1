// The GRID planner: public, torch-free facade.
//
//   PlannerOptions o;                      // o.model = "" -> the shipped default model
//   auto planner = Planner::load(o);       // throws engine::Error(kNotFound / kModel)
//   Prediction p = planner->predict(world, "Bring the yellow mug to the kitchen table");
//   auto s = bestFeasible(p, world, engine::profile("grid"));   // masks infeasible pairs
//
// A Planner is immutable after load() apart from its embedding cache, and
// predict() may be called from several threads at once.  Not copyable.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/effects.h"
#include "engine/types.h"
#include "planner/results.h"

namespace sgdb::planner {

class EmbeddingStore;  // planner/embedding_cache.h

struct PlannerOptions {
  // Checkpoint written by `sgdb train`; "" = the shipped default model
  // (SGDB_DEFAULT_MODEL, planner/models/grid-default.pt).
  std::string model;
  // Text-encoder file overriding the one recorded in the checkpoint (e.g. the
  // GloVe cache); "" = as recorded / the encoder kind's default.
  std::string encoder_path;
  // torch intra-op threads; 0 = leave LibTorch's setting alone.  One planning
  // step is fastest with 1 thread on small scenes.
  int threads = 0;
  // Persistent cache of text encodings, e.g. a SqliteEmbeddingStore over the
  // episode's database: node sentences and instructions encoded once per encoder
  // are read back in later runs (worth it for costly encoders such as a TorchScript
  // INSTRUCTOR; GloVe encodes in ~2 us).  nullptr = memory cache only.
  std::shared_ptr<EmbeddingStore> embedding_store;
  // Most scene nodes the network reads.  A larger scene is read through its
  // candidates (planner/candidates.h: rooms, the robot's nodes, what the
  // instruction names, then furniture), so memory stays bounded whatever the
  // scene's size (the network's attention is dense: 1,000 nodes plan in about
  // 0.1 s, 4,000 in several seconds and about 1 GB; the generator's largest
  // scenes have 517).
  // 0 = no cap (memory grows with the square of the node count).
  std::size_t max_nodes = 1000;
};

struct Prediction {
  engine::Subtask subtask;  // argmax action with argmax object (floor 0 for finish)
  // Log-probabilities of the actions, indexed by engine::Action.
  std::array<float, engine::kActionCount> action_scores{};
  // (scene node id, log-probability) for every scene node, in graph order.
  std::vector<std::pair<engine::NodeId, float>> object_scores;
};

struct ModelInfo {
  std::string path;
  std::string variant;      // "full", "no-gat", "no-enhancer", "no-gat-no-enhancer"
  std::string encoder_id;   // text encoder the model was trained with
  std::string config_json;  // the model's hyperparameters
  std::int64_t epochs = 0;
  double val_subtask_acc = -1;
  int max_words = 40;  // instruction tokens the network reads (the rest is cut off)
};

// One (world, instruction) as the network reads it, as flat row-major float
// arrays (for users who train their own models: the Python package turns them
// into NumPy arrays).  N = scene nodes read (blank nodes may be left out, and a
// scene over PlannerOptions::max_nodes is read through its candidates).
struct Features {
  std::int64_t dim = 0;                  // D: the text encoder's dimension
  std::int64_t token_dim = 0;            // width of a node token (node fields x D, plus profiles)
  std::int64_t words = 0;                // L: instruction tokens read (>= 1)
  std::vector<float> word_tokens;        // [L, D]
  std::vector<float> instruction;        // [D] sentence embedding
  std::vector<float> robot;              // [4, token_dim]: robot, near, held, room
  std::vector<float> scene;              // [N, token_dim]
  std::vector<std::uint8_t> scene_adj;   // [N, N]: symmetric `in` edges + self loops
  std::vector<engine::NodeId> node_ids;  // scene row -> node id
};

class Planner {
 public:
  // Loads a checkpoint and its text encoder.  Throws engine::Error: kNotFound
  // (no such model file; the message names the path), kModel (not a checkpoint,
  // unsupported format version, encoder mismatch), or the encoder's errors.
  static std::unique_ptr<Planner> load(const PlannerOptions& opts);
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  // One planning step.  REQUIRES: world.scene has at least one node.  Node
  // sentences and the instruction are encoded once and cached.  Throws
  // engine::Error(kInvalidArgument) for an empty scene, kModel for LibTorch failures.
  Prediction predict(const engine::World& world, std::string_view instruction) const;
  // Several steps in one batch (same semantics, faster per step).
  std::vector<Prediction> predictBatch(
      const std::vector<std::pair<const engine::World*, std::string>>& queries) const;

  // The network's input for (world, instruction), as predict() builds it.
  Features featurize(const engine::World& world, std::string_view instruction) const;

  const ModelInfo& info() const;

 private:
  struct Impl;
  explicit Planner(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The probability the network gives subtask `s` in prediction `p`: P(action)
// x P(object) (finish: P(action) alone); 0 for an object it did not score.
double probabilityOf(const Prediction& p, const engine::Subtask& s);

// The most probable (action, object) pair that `profile` finds executable in
// `world` (no violations), scoring a pair by action + object log-probability
// (finish is scored by its action alone and names floor 0).  Considers the
// `top_actions` best actions and `top_objects` best objects.  nullopt when no
// considered pair is executable.  `accept`, when set, vetoes further pairs
// (the closed loop uses it to refuse subtasks that undo the previous one).
std::optional<engine::Subtask> bestFeasible(
    const Prediction& p, const engine::World& world, const engine::EffectProfile& profile,
    int top_actions = engine::kActionCount, int top_objects = 16,
    const std::function<bool(const engine::Subtask&)>& accept = {});

// ---- Training and evaluation entry points (behind `sgdb train` / `sgdb eval`) ----

struct TrainRequest {
  std::vector<std::string> data;  // GRID-layout directories
  std::string out;                // checkpoint written after every epoch
  std::string config;             // JSON training config ("" = defaults, see planner/train.h)
  std::string resume;             // checkpoint to continue from ("" = fresh)
  std::string encoder;            // encoder kind override ("" = config's, default "glove")
  std::string encoder_path;       // encoder file override
  std::string variant;            // ablation variant override ("" = config's)
  std::int64_t epochs = -1;       // > 0 overrides the config
  std::int64_t seed = -1;         // >= 0 overrides the config
  int threads = 0;                // > 0 overrides the config
  bool progress = true;           // progress bar and per-epoch lines on stderr
  std::string created_by;         // recorded in the checkpoint (e.g. the command line)
};

// Trains; returns the sizes of the split and every epoch's figures.
// Throws engine::Error.
TrainSummary runTraining(const TrainRequest& req);

struct EvalRequest {
  std::string model;    // "" = the shipped default model (or the variant's file)
  std::string variant;  // "" = any; else required variant ("full", "no-gat", ...)
  std::string encoder_path;
  std::vector<std::string> datasets;
  int batch_size = 32;  // measured fastest on 2 cores (256 thrashes the cache)
  int threads = 2;
  int latency_steps = 0;  // > 0: also time this many single planning steps (1 thread)
  // Called now and then with (done, total) work units (samples featurised, then predicted).
  std::function<void(std::int64_t, std::int64_t)> progress;
};

// Teacher-forced evaluation of the tasks listed in the datasets' scene.N.instr.json.
// Throws engine::Error.
EvalReport runEvaluation(const EvalRequest& req);

}  // namespace sgdb::planner
