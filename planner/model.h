// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// The GRID network (Ni et al., IROS 2024) in LibTorch.
//
//   instruction words --instruct_projector-->  W [B,L,d]
//   robot slots (+instr sentence) --robot GAT x2 + fc--+
//   scene nodes (+instr sentence) --scene GAT x2 + fc--+-> concat --graph_projector--> G [B,4+N,d]
//   (G, W) --feature enhancer: N x bi-directional cross-attention, residual + norm--> (G', W')
//   W' --transformer encoder (4 layers)--> memory;  G' --transformer decoder (4 layers, memory)-->
//   O action head: MLP over concat(O[:, 0..3]) -> 8 logits object head: per scene node MLP over
//   O[:, 4..] -> 1 score; padding -> kMaskedLogit
//
// All tensors are batch-first.  Masks are key-padding masks (true = padding).
// Defaults are the authors' configuration (hparams.cfg of their code).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <torch/torch.h>

#include "planner/featurize.h"

namespace sgdb::planner {

// Score given to padded scene rows by the object head.
inline constexpr float kMaskedLogit = -1e9f;

// Hyperparameters of the network; saved (as JSON) inside every checkpoint.
struct ModelConfig {
  std::int64_t text_dim = 100;  // width of the text encoder's embeddings
  std::int64_t d_model = 32;
  std::int64_t nhead = 4;
  std::int64_t num_encoder_layers = 4;
  std::int64_t num_decoder_layers = 4;
  std::int64_t dim_feedforward = 256;
  double dropout = 0.1;  // transformer + enhancer dropout
  std::int64_t enhancer_layers = 8;
  std::int64_t enhancer_heads = 8;
  std::int64_t gat_hidden = 512;
  std::int64_t gat_out = 256;
  std::int64_t gat_heads = 1;  // heads of each GAT layer (concatenated)
  double gat_dropout = 0.2;
  std::int64_t num_robot_nodes = 4;
  std::int64_t num_actions = 8;
  bool use_gat = true;          // false: node tokens go straight to the projector (ablation)
  bool use_enhancer = true;     // false: no bi-directional cross-attention (ablation)
  bool head_batchnorm = true;   // BatchNorm1d in the heads, as the authors' batched model
  std::int64_t max_words = 40;  // instruction tokens kept
  // How a node becomes a token: 1 = one attribute sentence (the paper); 3 = three
  // sentences concatenated, identity ("red washstand"), place ("in bathroom") and
  // status ("large object can place to"), so an averaging encoder does not dilute
  // the label.  Node tokens are node_fields * text_dim wide.
  std::int64_t node_fields = 1;
  // Add sinusoidal position encodings to the projected instruction words.  The
  // paper's INSTRUCTOR tokens are contextual (they carry word order); GloVe and
  // hashing tokens are not, and without positions the network cannot tell which
  // object the instruction names first.
  bool word_positions = true;
  // Feed each node's own token (with the instruction sentence) to the graph
  // projector beside its GAT output, so neighbour averaging cannot wash out a
  // node's identity (a container with many objects in it).
  bool gat_skip = false;
  // Node tokens carry two mention profiles (FeaturizeOptions::mention_profiles).
  bool mention_profiles = false;
  // With mention_profiles, a third one for the node's room (FeaturizeOptions::room_profile).
  bool room_profile = false;
  // Leave blank scene nodes out of the network's input (FeaturizeOptions::skip_blank).
  // GRID blanks a placed object's old node; a network that sees those blanks learns
  // "a blank exists -> finish", which is wrong as soon as a task has a second goal.
  bool skip_blank = false;
  // Small objects' operations in their node tokens (FeaturizeOptions::small_object_operations).
  bool small_object_operations = true;

  // Width of a node token: node_fields * text_dim (+ 2 or 3 * max_words with profiles).
  std::int64_t nodeWidth() const {
    return node_fields * text_dim + (mention_profiles ? profileCount() * max_words : 0);
  }
  std::int64_t profileCount() const { return room_profile ? 3 : 2; }

  // The paper's ablation variant name: "full", "no-gat", "no-enhancer", "no-gat-no-enhancer".
  std::string variant() const;
  // Sets use_gat/use_enhancer from a variant name; throws Error(kInvalidArgument).
  void setVariant(std::string_view name);

  std::string toJson() const;
  // How samples are featurised for a model of this configuration.
  FeaturizeOptions featurizeOptions() const;
  // Missing keys keep their defaults; unknown keys or wrong types throw
  // engine::Error(kInvalidArgument) naming the key.
  static ModelConfig fromJson(std::string_view json);
  // Throws engine::Error(kInvalidArgument) on impossible values (d_model % nhead != 0 ...).
  void validate() const;
};

// ---- Attention ---------------------------------------------------------------------

struct AttentionOptions {
  AttentionOptions(std::int64_t embed_dim, std::int64_t num_heads)
      : embed_dim_(embed_dim), num_heads_(num_heads) {}
  TORCH_ARG(std::int64_t, embed_dim);
  TORCH_ARG(std::int64_t, num_heads);
  TORCH_ARG(double, dropout) = 0.0;  // on the attention weights
};

// Multi-head scaled dot-product attention (batch-first).
class AttentionImpl : public torch::nn::Module {
 public:
  explicit AttentionImpl(const AttentionOptions& o);
  // query [B,T,E], key/value [B,S,E], key_pad [B,S] bool (true = ignore) or undefined.
  // REQUIRES: every row of key_pad has a false entry.  Returns [B,T,E].
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& key,
                        const torch::Tensor& value, const torch::Tensor& key_pad = {});
  AttentionOptions options;
  torch::nn::Linear q_proj{nullptr}, k_proj{nullptr}, v_proj{nullptr}, out_proj{nullptr};
};
TORCH_MODULE(Attention);

// ---- GAT -------------------------------------------------------------------------------

struct GATLayerOptions {
  GATLayerOptions(std::int64_t in, std::int64_t out) : in_(in), out_(out) {}
  TORCH_ARG(std::int64_t, in);
  TORCH_ARG(std::int64_t, out);  // per head
  TORCH_ARG(std::int64_t, heads) = 1;
  TORCH_ARG(bool, concat) = true;  // concat heads (else mean)
  TORCH_ARG(double, negative_slope) = 0.2;
  TORCH_ARG(double, dropout) = 0.0;  // on the attention coefficients
};

// Graph attention layer (Velickovic et al.): per head, e_ij = LeakyReLU(a_dst.Wx_i +
// a_src.Wx_j) over the neighbours j of i (adjacency incl. self loops), softmax over j,
// out_i = sum_j alpha_ij W x_j (+ bias).
class GATLayerImpl : public torch::nn::Module {
 public:
  explicit GATLayerImpl(const GATLayerOptions& o);
  // x [B,N,in], adj [B,N,N] bool (adj[b,i,j]: j is a neighbour of i; REQUIRES the
  // diagonal set).  Returns [B,N,out*heads] (concat) or [B,N,out].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& adj);
  std::int64_t outDim() const;
  GATLayerOptions options;
  torch::nn::Linear lin{nullptr};
  torch::Tensor att_src, att_dst, bias;
};
TORCH_MODULE(GATLayer);

struct GraphEncoderOptions {
  GraphEncoderOptions(std::int64_t in, std::int64_t hidden, std::int64_t out)
      : in_(in), hidden_(hidden), out_(out) {}
  TORCH_ARG(std::int64_t, in);  // node width + instruction-sentence width
  TORCH_ARG(std::int64_t, hidden);
  TORCH_ARG(std::int64_t, out);
  TORCH_ARG(std::int64_t, heads) = 1;
  TORCH_ARG(double, dropout) = 0.2;
};

// Two GAT layers with swish + dropout, then a linear layer (the authors' "GCN").
// Each node token is concatenated with the instruction sentence embedding first.
class GraphEncoderImpl : public torch::nn::Module {
 public:
  explicit GraphEncoderImpl(const GraphEncoderOptions& o);
  // nodes [B,N,Dn], instr [B,Di] (Dn + Di == in), adj [B,N,N] bool.  Returns [B,N,out].
  torch::Tensor forward(const torch::Tensor& nodes, const torch::Tensor& instr,
                        const torch::Tensor& adj);
  GraphEncoderOptions options;
  GATLayer conv1{nullptr}, conv2{nullptr};
  torch::nn::Linear fc{nullptr};
};
TORCH_MODULE(GraphEncoder);

// ---- Feature enhancer -----------------------------------------------------------------

struct BiCrossLayerOptions {
  BiCrossLayerOptions(std::int64_t dim, std::int64_t heads) : dim_(dim), heads_(heads) {}
  TORCH_ARG(std::int64_t, dim);
  TORCH_ARG(std::int64_t, heads);
  TORCH_ARG(double, dropout) = 0.1;
};

// Parallel bi-directional cross-attention: graph queries words and words query the
// graph (both from the layer's inputs), each with residual + LayerNorm.
class BiCrossLayerImpl : public torch::nn::Module {
 public:
  explicit BiCrossLayerImpl(const BiCrossLayerOptions& o);
  // graph [B,G,d], words [B,L,d]; graph_pad [B,G], word_pad [B,L].  Returns (graph', words').
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& graph,
                                                  const torch::Tensor& words,
                                                  const torch::Tensor& graph_pad,
                                                  const torch::Tensor& word_pad);
  BiCrossLayerOptions options;
  Attention graph_to_words{nullptr}, words_to_graph{nullptr};
  torch::nn::LayerNorm norm_graph{nullptr}, norm_words{nullptr};
  torch::nn::Dropout drop{nullptr};
};
TORCH_MODULE(BiCrossLayer);

struct FeatureEnhancerOptions {
  FeatureEnhancerOptions(std::int64_t dim, std::int64_t heads, std::int64_t layers)
      : dim_(dim), heads_(heads), layers_(layers) {}
  TORCH_ARG(std::int64_t, dim);
  TORCH_ARG(std::int64_t, heads);
  TORCH_ARG(std::int64_t, layers);
  TORCH_ARG(double, dropout) = 0.1;
};

class FeatureEnhancerImpl : public torch::nn::Module {
 public:
  explicit FeatureEnhancerImpl(const FeatureEnhancerOptions& o);
  std::pair<torch::Tensor, torch::Tensor> forward(torch::Tensor graph, torch::Tensor words,
                                                  const torch::Tensor& graph_pad,
                                                  const torch::Tensor& word_pad);
  FeatureEnhancerOptions options;
  torch::nn::ModuleList layers{nullptr};
};
TORCH_MODULE(FeatureEnhancer);

// ---- Transformer (post-norm, ReLU, as torch.nn.Transformer; batch-first) ---------------

struct FusionOptions {
  FusionOptions(std::int64_t d_model, std::int64_t nhead) : d_model_(d_model), nhead_(nhead) {}
  TORCH_ARG(std::int64_t, d_model);
  TORCH_ARG(std::int64_t, nhead);
  TORCH_ARG(std::int64_t, num_encoder_layers) = 4;
  TORCH_ARG(std::int64_t, num_decoder_layers) = 4;
  TORCH_ARG(std::int64_t, dim_feedforward) = 256;
  TORCH_ARG(double, dropout) = 0.1;
};

class EncoderLayerImpl : public torch::nn::Module {
 public:
  explicit EncoderLayerImpl(const FusionOptions& o);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& pad);
  Attention self_attn{nullptr};
  torch::nn::Linear ff1{nullptr}, ff2{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  torch::nn::Dropout drop{nullptr};
};
TORCH_MODULE(EncoderLayer);

class DecoderLayerImpl : public torch::nn::Module {
 public:
  explicit DecoderLayerImpl(const FusionOptions& o);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& memory,
                        const torch::Tensor& x_pad, const torch::Tensor& memory_pad);
  Attention self_attn{nullptr}, cross_attn{nullptr};
  torch::nn::Linear ff1{nullptr}, ff2{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr}, norm3{nullptr};
  torch::nn::Dropout drop{nullptr};
};
TORCH_MODULE(DecoderLayer);

// Encoder over the instruction tokens, decoder over the graph queries.
class FusionTransformerImpl : public torch::nn::Module {
 public:
  explicit FusionTransformerImpl(const FusionOptions& o);
  // words [B,L,d] (src), graph [B,G,d] (tgt).  Returns [B,G,d].
  torch::Tensor forward(const torch::Tensor& words, const torch::Tensor& graph,
                        const torch::Tensor& word_pad, const torch::Tensor& graph_pad);
  FusionOptions options;
  torch::nn::ModuleList encoder{nullptr}, decoder{nullptr};
  torch::nn::LayerNorm encoder_norm{nullptr}, decoder_norm{nullptr};
};
TORCH_MODULE(FusionTransformer);

// ---- The whole network ---------------------------------------------------------------------

struct GridOutput {
  torch::Tensor action;  // [B, num_actions] logits
  torch::Tensor object;  // [B, N] logits; padded rows = kMaskedLogit
};

class GridNetImpl : public torch::nn::Module {
 public:
  // Throws engine::Error(kInvalidArgument) for an invalid config.
  explicit GridNetImpl(const ModelConfig& cfg);
  GridOutput forward(const Batch& batch);
  const ModelConfig& config() const { return cfg_; }

  // Submodules (null when switched off by the config).
  GraphEncoder robot_encoder{nullptr}, scene_encoder{nullptr};
  torch::nn::Linear graph_projector{nullptr}, instruct_projector{nullptr};
  FeatureEnhancer enhancer{nullptr};
  FusionTransformer fusion{nullptr};
  torch::nn::Sequential action_head{nullptr}, object_head{nullptr};
  torch::Tensor word_pe;  // [max_words, d_model] buffer (undefined without word_positions)

 private:
  ModelConfig cfg_;
};
TORCH_MODULE(GridNet);

// Names of the trainable parts (for the gradient checks): "robot_encoder",
// "scene_encoder", "graph_projector", "instruct_projector", "enhancer", "fusion",
// "action_head", "object_head" (those present in the config).
std::vector<std::string> trainableParts(const GridNetImpl& net);

}  // namespace sgdb::planner
