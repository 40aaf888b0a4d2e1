// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// Featurisation: World + instruction -> tensors for the GRID network.
//
// Every graph node becomes one attribute sentence, encoded by the frozen text
// encoder (sentence embedding only); the instruction is encoded as word
// tokens + a sentence embedding.  Sentences (see nodeSentence/slotSentence):
//
//   floor          "floor"
//   room           "room dining room"
//   large object   "large object orange dining table in dining room can place to"
//   small object   "small object yellow mug in dining table in dining room can pick"
//   with a state   "... state revolute close"
//   blank node     "empty" (a picked object's place in the scene graph)
//   robot slots    "robot", "near <object sentence>", "holding <object sentence>",
//                  "in <room sentence>"; an empty slot: "near nothing",
//                  "holding nothing", "in no room"
//
// Embeddings are memoised by sentence text in an EmbeddingCache, so a
// planning step encodes only the nodes whose sentence changed.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <torch/torch.h>

#include "engine/types.h"
#include "planner/text_encoder.h"

namespace sgdb::planner {

// Attribute sentence of scene node `n` of `g` (containment and room included).
std::string nodeSentence(const engine::SceneGraph& g, const engine::Node& n);
// Attribute sentence of robot slot `s`.
std::string slotSentence(const engine::RobotGraph& r, engine::Slot s);

// The three field sentences of a node token when ModelConfig::node_fields is 3:
// identity, place and status.
//   small object   {"yellow mug", "in dining table in dining room", "small object can pick"}
//   room           {"dining room", "", "room"};  floor {"floor", "", "floor"}
//   blank node     {"", "", "empty"}
//   robot slots    {"robot", "robot", ""}, {<identity>, "near", <status>},
//                  {<identity>, "holding", <status>}, {<room label>, "in room", ""};
//                  an empty slot has identity "nothing" ("no room").
using FieldSentences = std::array<std::string, 3>;
// With small_object_operations false, a small object's status leaves its
// operations out ("small object" rather than "small object can pick"): GRID
// writes a placed object without its operations, so they would tell a network
// which objects were placed during the task.
FieldSentences nodeFields(const engine::SceneGraph& g, const engine::Node& n,
                          bool small_object_operations = true);
FieldSentences slotFields(const engine::RobotGraph& r, engine::Slot s,
                          bool small_object_operations = true);

// Memoising front of a TextEncoder.  Thread-safe.  Not copyable.
class EmbeddingCache {
 public:
  // REQUIRES: `enc` outlives the cache.
  explicit EmbeddingCache(const TextEncoder& enc) : enc_(enc) {}
  EmbeddingCache(const EmbeddingCache&) = delete;
  EmbeddingCache& operator=(const EmbeddingCache&) = delete;

  int dim() const { return enc_.dim(); }
  const TextEncoder& encoder() const { return enc_; }
  // Sentence embedding of `text`, a [dim] float tensor (shared, do not modify).
  torch::Tensor sentence(const std::string& text);
  // Word-token embeddings [tokens, dim] and sentence embedding [dim] of an
  // instruction (at least one token row: an empty text gives one zero row).
  std::pair<torch::Tensor, torch::Tensor> instruction(const std::string& text);

  // Word-token embeddings of `text` scaled to unit length, [T, dim] (T = 0 for a
  // text without tokens).
  torch::Tensor unitWords(const std::string& text);

  // Memo of whole node tokens for featurize(), keyed by the node's sentences and,
  // with mention profiles, the instruction; at most kMaxTokens entries (the memo
  // is emptied when full).  Returns an undefined tensor on a miss.
  static constexpr std::size_t kMaxTokens = 200000;
  torch::Tensor findToken(const std::string& key);
  void putToken(const std::string& key, const torch::Tensor& token);

  std::int64_t hits() const { return hits_; }
  std::int64_t misses() const { return misses_; }
  std::size_t size() const;

 private:
  const TextEncoder& enc_;
  mutable std::mutex mu_;
  std::unordered_map<std::string, torch::Tensor> sentences_;
  std::unordered_map<std::string, std::pair<torch::Tensor, torch::Tensor>> instructions_;
  std::unordered_map<std::string, torch::Tensor> unit_words_;
  std::unordered_map<std::string, torch::Tensor> tokens_;
  std::int64_t hits_ = 0, misses_ = 0;
};

// One (world, instruction) as unbatched CPU tensors.  D = encoder dim.
struct SampleFeatures {
  torch::Tensor words;                   // [L, D] instruction word tokens (L >= 1, L <= max_words)
  torch::Tensor instr;                   // [D] instruction sentence embedding
  torch::Tensor robot;                   // [4, F*D] robot slots robot/near/held/room
  torch::Tensor scene;                   // [N, F*D] scene nodes in graph order (F = node_fields)
  torch::Tensor scene_adj;               // [N, N] bool: symmetric `in` edges + self loops
  std::vector<engine::NodeId> node_ids;  // scene row -> node id
  std::int64_t action = -1;              // target action index (-1 = unknown)
  std::int64_t object = -1;              // target scene row (-1 = unknown)
};

struct FeaturizeOptions {
  int max_words = 40;   // instruction tokens kept (the authors' max_sequence_length)
  int node_fields = 1;  // 1: one attribute sentence per node; 3: nodeFields/slotFields
  // Append two mention profiles of max_words floats to every node token, one for
  // the node's label and one for its color: at instruction word p, the mean over
  // the k words of the label of cos(label word j, instruction word p - k + 1 + j),
  // i.e. how well the phrase ending at p says the label; 0 past the end.
  bool mention_profiles = false;
  // With mention_profiles: a third profile of max_words floats, for the label of
  // the room the node is in (a room node: its own label; robot slots: zeros), so
  // "the table in the office" can be matched word by word against the room as
  // the label is ("table") and the colour are.
  bool room_profile = false;
  // Leave blank scene nodes (GRID's left-behind node of a placed object, which
  // says nothing about the world) out of SampleFeatures::scene.
  bool skip_blank = false;
  // nodeFields' small_object_operations (node_fields 3 only).
  bool small_object_operations = true;
};

// REQUIRES: w.scene has at least one node.  Throws engine::Error(kInvalidArgument)
// for an empty scene.
SampleFeatures featurize(const engine::World& w, std::string_view instruction,
                         EmbeddingCache& cache, const FeaturizeOptions& opt = {});

// Sets s.action / s.object from a ground-truth subtask.  Returns false (and
// leaves them -1) when the subtask's object is not a node of the scene.
bool setTarget(SampleFeatures& s, const engine::Subtask& target);

// A padded batch.  Masks follow PyTorch's key_padding_mask convention:
// true = padding.
struct Batch {
  torch::Tensor words;      // [B, L, D]
  torch::Tensor word_pad;   // [B, L] bool
  torch::Tensor instr;      // [B, D]
  torch::Tensor robot;      // [B, 4, F*D]
  torch::Tensor robot_adj;  // [B, 4, 4] bool (the fixed robot-graph edges, symmetric, self loops)
  torch::Tensor scene;      // [B, N, F*D]
  torch::Tensor scene_pad;  // [B, N] bool
  torch::Tensor scene_adj;  // [B, N, N] bool (padding rows: self loop only)
  torch::Tensor action;     // [B] int64 targets (-1 unknown)
  torch::Tensor object;     // [B] int64 target rows (-1 unknown)
  std::int64_t size() const { return words.size(0); }
};

// REQUIRES: !samples.empty().
Batch collate(const std::vector<const SampleFeatures*>& samples);

// The fixed robot-graph adjacency [4, 4] (edges 1-0, 0-2, 0-3, 1-3, self loops).
torch::Tensor robotAdjacency();

// ---- Data sets --------------------------------------------------------------

// One training / evaluation sample: stage `stage` of a task with its
// ground-truth subtask.
struct Sample {
  std::string dataset;  // directory it came from
  int scene = 0;
  std::int64_t task = 0;
  int stage = 0;
  std::string task_type;
  int task_length = 0;  // number of subtasks of the task
  std::string instruction;
  engine::World world;
  engine::Subtask target;
  std::int64_t task_key = 0;  // unique per (dataset, scene, task) within one load
};

// Reads every (task, stage) of every scene of the GRID-layout directories.
// Only tasks listed in scene.N.instr.json are read.  An entry that is a file is
// an sgdb database: its tasks with an imported episode (`sgdb import`) are read
// stage by stage from the store.  Throws engine::Error (kNotFound / kBadInput /
// kSchema) naming the file.
std::vector<Sample> loadGridSamples(const std::vector<std::filesystem::path>& dirs);

}  // namespace sgdb::planner
