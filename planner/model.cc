#include "planner/model.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "planner/config_json.h"

namespace sgdb::planner {
namespace {

using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;
namespace F = torch::nn::functional;

torch::Tensor swish(const torch::Tensor& x) { return x * torch::sigmoid(x); }

}  // namespace

// ---- ModelConfig -------------------------------------------------------------------------

std::string ModelConfig::variant() const {
  if (use_gat && use_enhancer) return "full";
  if (!use_gat && use_enhancer) return "no-gat";
  if (use_gat && !use_enhancer) return "no-enhancer";
  return "no-gat-no-enhancer";
}

void ModelConfig::setVariant(std::string_view name) {
  if (name == "full") {
    use_gat = use_enhancer = true;
  } else if (name == "no-gat") {
    use_gat = false, use_enhancer = true;
  } else if (name == "no-enhancer") {
    use_gat = true, use_enhancer = false;
  } else if (name == "no-gat-no-enhancer" || name == "no-both") {
    use_gat = use_enhancer = false;
  } else {
    throw Error(Code::kInvalidArgument,
                fmt::format("unknown model variant '{}' (full, no-gat, no-enhancer, "
                            "no-gat-no-enhancer)",
                            name));
  }
}

// clang-format off
#define SGDB_MODEL_CONFIG_FIELDS(X) \
  X(text_dim) X(d_model) X(nhead) X(num_encoder_layers) X(num_decoder_layers) \
  X(dim_feedforward) X(dropout) X(enhancer_layers) X(enhancer_heads) X(gat_hidden) \
  X(gat_out) X(gat_heads) X(gat_dropout) X(num_robot_nodes) X(num_actions) X(use_gat) \
  X(use_enhancer) X(head_batchnorm) X(max_words) X(node_fields) X(word_positions) \
  X(mention_profiles) X(gat_skip) X(skip_blank) X(small_object_operations) X(room_profile)
// clang-format on

FeaturizeOptions ModelConfig::featurizeOptions() const {
  FeaturizeOptions fo;
  fo.max_words = static_cast<int>(max_words);
  fo.node_fields = static_cast<int>(node_fields);
  fo.mention_profiles = mention_profiles;
  fo.room_profile = room_profile;
  fo.skip_blank = skip_blank;
  fo.small_object_operations = small_object_operations;
  return fo;
}

std::string ModelConfig::toJson() const {
  json j;
#define X(f) j[#f] = f;
  SGDB_MODEL_CONFIG_FIELDS(X)
#undef X
  return j.dump(2);
}

ModelConfig ModelConfig::fromJson(std::string_view text) {
  ModelConfig c;
  internal::readConfigObject(text, "model config", [&c](const std::string& k, const json& v) {
#define X(f)                      \
  if (k == #f) {                  \
    c.f = v.get<decltype(c.f)>(); \
    return true;                  \
  }
    SGDB_MODEL_CONFIG_FIELDS(X)
#undef X
    return false;
  });
  c.validate();
  return c;
}

void ModelConfig::validate() const {
  auto bad = [](const std::string& m) {
    throw Error(Code::kInvalidArgument, "model config: " + m);
  };
  if (text_dim <= 0 || d_model <= 0 || nhead <= 0 || dim_feedforward <= 0 || gat_hidden <= 0 ||
      gat_out <= 0 || gat_heads <= 0 || num_actions <= 0 || max_words <= 0 || enhancer_heads <= 0 ||
      enhancer_layers < 0 || num_encoder_layers < 0 || num_decoder_layers < 0)
    bad("sizes must be positive");
  if (node_fields != 1 && node_fields != 3)
    bad(fmt::format("node_fields must be 1 or 3, not {}", node_fields));
  if (d_model % nhead) bad(fmt::format("d_model {} is not a multiple of nhead {}", d_model, nhead));
  if (use_enhancer && d_model % enhancer_heads)
    bad(fmt::format("d_model {} is not a multiple of enhancer_heads {}", d_model, enhancer_heads));
  if (gat_hidden % gat_heads || gat_out % gat_heads)
    bad(fmt::format("gat_hidden/gat_out are not multiples of gat_heads {}", gat_heads));
  if (num_robot_nodes != 4) bad("num_robot_nodes must be 4 (the robot graph's slots)");
  if (dropout < 0 || dropout >= 1 || gat_dropout < 0 || gat_dropout >= 1)
    bad("dropout must be in [0, 1)");
}

// ---- Attention ---------------------------------------------------------------------------

AttentionImpl::AttentionImpl(const AttentionOptions& o) : options(o) {
  const auto e = o.embed_dim();
  if (e % o.num_heads())
    throw Error(
        Code::kInvalidArgument,
        fmt::format("attention: embed_dim {} not a multiple of num_heads {}", e, o.num_heads()));
  q_proj = register_module("q_proj", torch::nn::Linear(e, e));
  k_proj = register_module("k_proj", torch::nn::Linear(e, e));
  v_proj = register_module("v_proj", torch::nn::Linear(e, e));
  out_proj = register_module("out_proj", torch::nn::Linear(e, e));
}

torch::Tensor AttentionImpl::forward(const torch::Tensor& query, const torch::Tensor& key,
                                     const torch::Tensor& value, const torch::Tensor& key_pad) {
  const auto b = query.size(0), t = query.size(1), s = key.size(1);
  const auto h = options.num_heads(), dh = options.embed_dim() / h;
  auto q = q_proj(query).view({b, t, h, dh}).transpose(1, 2);  // [B,H,T,dh]
  auto k = k_proj(key).view({b, s, h, dh}).transpose(1, 2);
  auto v = v_proj(value).view({b, s, h, dh}).transpose(1, 2);
  auto scores = torch::matmul(q, k.transpose(-2, -1)) * (1.0 / std::sqrt(static_cast<double>(dh)));
  if (key_pad.defined())
    scores =
        scores.masked_fill(key_pad.view({b, 1, 1, s}), -std::numeric_limits<float>::infinity());
  auto attn = torch::softmax(scores, -1);
  if (options.dropout() > 0 && is_training())
    attn = F::dropout(attn, F::DropoutFuncOptions().p(options.dropout()).training(true));
  auto out = torch::matmul(attn, v).transpose(1, 2).reshape({b, t, options.embed_dim()});
  return out_proj(out);
}

// ---- GAT -----------------------------------------------------------------------------------

GATLayerImpl::GATLayerImpl(const GATLayerOptions& o) : options(o) {
  lin = register_module(
      "lin", torch::nn::Linear(torch::nn::LinearOptions(o.in(), o.heads() * o.out()).bias(false)));
  att_src = register_parameter("att_src", torch::empty({o.heads(), o.out()}));
  att_dst = register_parameter("att_dst", torch::empty({o.heads(), o.out()}));
  bias = register_parameter("bias", torch::zeros({outDim()}));
  // Glorot initialisation, as GAT implementations do.
  torch::nn::init::xavier_uniform_(lin->weight);
  torch::nn::init::xavier_uniform_(att_src);
  torch::nn::init::xavier_uniform_(att_dst);
}

std::int64_t GATLayerImpl::outDim() const {
  return options.concat() ? options.heads() * options.out() : options.out();
}

torch::Tensor GATLayerImpl::forward(const torch::Tensor& x, const torch::Tensor& adj) {
  const auto b = x.size(0), n = x.size(1), h = options.heads(), f = options.out();
  auto wx = lin(x).view({b, n, h, f});
  auto a_src = (wx * att_src).sum(-1).transpose(1, 2);  // [B,H,N]
  auto a_dst = (wx * att_dst).sum(-1).transpose(1, 2);
  auto e = F::leaky_relu(a_dst.unsqueeze(-1) + a_src.unsqueeze(-2),
                         F::LeakyReLUFuncOptions().negative_slope(options.negative_slope()));
  e = e.masked_fill(adj.logical_not().unsqueeze(1), -std::numeric_limits<float>::infinity());
  auto alpha = torch::softmax(e, -1);  // [B,H,N,N]
  if (options.dropout() > 0 && is_training())
    alpha = F::dropout(alpha, F::DropoutFuncOptions().p(options.dropout()).training(true));
  auto out = torch::matmul(alpha, wx.transpose(1, 2));  // [B,H,N,F]
  out = options.concat() ? out.transpose(1, 2).reshape({b, n, h * f}) : out.mean(1);
  return out + bias;
}

GraphEncoderImpl::GraphEncoderImpl(const GraphEncoderOptions& o) : options(o) {
  if (o.hidden() % o.heads() || o.out() % o.heads())
    throw Error(Code::kInvalidArgument, "graph encoder: hidden/out not multiples of heads");
  conv1 = register_module(
      "conv1", GATLayer(GATLayerOptions(o.in(), o.hidden() / o.heads()).heads(o.heads())));
  conv2 = register_module(
      "conv2", GATLayer(GATLayerOptions(o.hidden(), o.out() / o.heads()).heads(o.heads())));
  fc = register_module("fc", torch::nn::Linear(o.out(), o.out()));
}

torch::Tensor GraphEncoderImpl::forward(const torch::Tensor& nodes, const torch::Tensor& instr,
                                        const torch::Tensor& adj) {
  auto x = torch::cat(
      {nodes, instr.unsqueeze(1).expand({nodes.size(0), nodes.size(1), instr.size(-1)})}, -1);
  auto drop = F::DropoutFuncOptions().p(options.dropout()).training(is_training());
  x = F::dropout(swish(conv1(x, adj)), drop);
  x = F::dropout(swish(conv2(x, adj)), drop);
  return fc(x);
}

// ---- Feature enhancer --------------------------------------------------------------------------

BiCrossLayerImpl::BiCrossLayerImpl(const BiCrossLayerOptions& o) : options(o) {
  graph_to_words =
      register_module("graph_to_words", Attention(AttentionOptions(o.dim(), o.heads())));
  words_to_graph =
      register_module("words_to_graph", Attention(AttentionOptions(o.dim(), o.heads())));
  norm_graph =
      register_module("norm_graph", torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.dim()})));
  norm_words =
      register_module("norm_words", torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.dim()})));
  drop = register_module("drop", torch::nn::Dropout(o.dropout()));
}

std::pair<torch::Tensor, torch::Tensor> BiCrossLayerImpl::forward(const torch::Tensor& graph,
                                                                  const torch::Tensor& words,
                                                                  const torch::Tensor& graph_pad,
                                                                  const torch::Tensor& word_pad) {
  auto g = graph_to_words(graph, words, words, word_pad);
  auto w = words_to_graph(words, graph, graph, graph_pad);
  return {norm_graph(graph + drop(g)), norm_words(words + drop(w))};
}

FeatureEnhancerImpl::FeatureEnhancerImpl(const FeatureEnhancerOptions& o) : options(o) {
  layers = register_module("layers", torch::nn::ModuleList());
  for (std::int64_t i = 0; i < o.layers(); ++i)
    layers->push_back(BiCrossLayer(BiCrossLayerOptions(o.dim(), o.heads()).dropout(o.dropout())));
}

std::pair<torch::Tensor, torch::Tensor> FeatureEnhancerImpl::forward(
    torch::Tensor graph, torch::Tensor words, const torch::Tensor& graph_pad,
    const torch::Tensor& word_pad) {
  for (const auto& m : *layers)
    std::tie(graph, words) = m->as<BiCrossLayer>()->forward(graph, words, graph_pad, word_pad);
  return {graph, words};
}

// ---- Transformer
// ---------------------------------------------------------------------------------

EncoderLayerImpl::EncoderLayerImpl(const FusionOptions& o) {
  const auto d = o.d_model();
  self_attn =
      register_module("self_attn", Attention(AttentionOptions(d, o.nhead()).dropout(o.dropout())));
  ff1 = register_module("ff1", torch::nn::Linear(d, o.dim_feedforward()));
  ff2 = register_module("ff2", torch::nn::Linear(o.dim_feedforward(), d));
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  drop = register_module("drop", torch::nn::Dropout(o.dropout()));
}

torch::Tensor EncoderLayerImpl::forward(const torch::Tensor& x, const torch::Tensor& pad) {
  auto y = norm1(x + drop(self_attn(x, x, x, pad)));
  return norm2(y + drop(ff2(drop(torch::relu(ff1(y))))));
}

DecoderLayerImpl::DecoderLayerImpl(const FusionOptions& o) {
  const auto d = o.d_model();
  self_attn =
      register_module("self_attn", Attention(AttentionOptions(d, o.nhead()).dropout(o.dropout())));
  cross_attn =
      register_module("cross_attn", Attention(AttentionOptions(d, o.nhead()).dropout(o.dropout())));
  ff1 = register_module("ff1", torch::nn::Linear(d, o.dim_feedforward()));
  ff2 = register_module("ff2", torch::nn::Linear(o.dim_feedforward(), d));
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  norm3 = register_module("norm3", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  drop = register_module("drop", torch::nn::Dropout(o.dropout()));
}

torch::Tensor DecoderLayerImpl::forward(const torch::Tensor& x, const torch::Tensor& memory,
                                        const torch::Tensor& x_pad,
                                        const torch::Tensor& memory_pad) {
  auto y = norm1(x + drop(self_attn(x, x, x, x_pad)));
  y = norm2(y + drop(cross_attn(y, memory, memory, memory_pad)));
  return norm3(y + drop(ff2(drop(torch::relu(ff1(y))))));
}

FusionTransformerImpl::FusionTransformerImpl(const FusionOptions& o) : options(o) {
  encoder = register_module("encoder", torch::nn::ModuleList());
  decoder = register_module("decoder", torch::nn::ModuleList());
  for (std::int64_t i = 0; i < o.num_encoder_layers(); ++i) encoder->push_back(EncoderLayer(o));
  for (std::int64_t i = 0; i < o.num_decoder_layers(); ++i) decoder->push_back(DecoderLayer(o));
  encoder_norm = register_module("encoder_norm",
                                 torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.d_model()})));
  decoder_norm = register_module("decoder_norm",
                                 torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.d_model()})));
}

torch::Tensor FusionTransformerImpl::forward(const torch::Tensor& words, const torch::Tensor& graph,
                                             const torch::Tensor& word_pad,
                                             const torch::Tensor& graph_pad) {
  auto memory = words;
  for (const auto& m : *encoder) memory = m->as<EncoderLayer>()->forward(memory, word_pad);
  memory = encoder_norm(memory);
  auto out = graph;
  for (const auto& m : *decoder)
    out = m->as<DecoderLayer>()->forward(out, memory, graph_pad, word_pad);
  return decoder_norm(out);
}

// ---- GridNet
// ------------------------------------------------------------------------------------------

GridNetImpl::GridNetImpl(const ModelConfig& cfg) : cfg_(cfg) {
  cfg.validate();
  const auto d = cfg.d_model, t = cfg.text_dim;
  const auto nw = cfg.nodeWidth();  // node token width
  std::int64_t graph_width = nw + t;
  if (cfg.use_gat) {
    auto go = GraphEncoderOptions(nw + t, cfg.gat_hidden, cfg.gat_out)
                  .heads(cfg.gat_heads)
                  .dropout(cfg.gat_dropout);
    robot_encoder = register_module("robot_encoder", GraphEncoder(go));
    scene_encoder = register_module("scene_encoder", GraphEncoder(go));
    graph_width = cfg.gat_out + (cfg.gat_skip ? nw + t : 0);
  }
  graph_projector = register_module("graph_projector", torch::nn::Linear(graph_width, d));
  instruct_projector = register_module("instruct_projector", torch::nn::Linear(t, d));
  if (cfg.word_positions) {
    // PE[p, 2i] = sin(p / 10000^(2i/d)), PE[p, 2i+1] = cos(...) (Vaswani et al.).
    auto pos = torch::arange(cfg.max_words, torch::kFloat32).unsqueeze(1);
    auto freq = torch::exp(torch::arange(0, d, 2, torch::kFloat32) *
                           (-std::log(10000.0) / static_cast<double>(d)));
    auto pe = torch::zeros({cfg.max_words, d});
    pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, 2)},
                  torch::sin(pos * freq));
    pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(1, torch::indexing::None, 2)},
                  torch::cos(pos * freq).narrow(1, 0, d / 2));
    word_pe = register_buffer("word_pe", pe);
  }
  if (cfg.use_enhancer)
    enhancer = register_module(
        "enhancer",
        FeatureEnhancer(FeatureEnhancerOptions(d, cfg.enhancer_heads, cfg.enhancer_layers)
                            .dropout(cfg.dropout)));
  fusion =
      register_module("fusion", FusionTransformer(FusionOptions(d, cfg.nhead)
                                                      .num_encoder_layers(cfg.num_encoder_layers)
                                                      .num_decoder_layers(cfg.num_decoder_layers)
                                                      .dim_feedforward(cfg.dim_feedforward)
                                                      .dropout(cfg.dropout)));
  // Head widths as in the authors' code.
  const auto r = cfg.num_robot_nodes, a = cfg.num_actions;
  const auto action_hidden =
      static_cast<std::int64_t>(std::sqrt(static_cast<double>(r * d) / a)) * a;
  const auto object_hidden = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::sqrt(d)));
  action_head = torch::nn::Sequential();
  action_head->push_back(torch::nn::Linear(r * d, action_hidden));
  if (cfg.head_batchnorm) action_head->push_back(torch::nn::BatchNorm1d(action_hidden));
  action_head->push_back(torch::nn::LeakyReLU());
  action_head->push_back(torch::nn::Linear(action_hidden, a));
  register_module("action_head", action_head);
  object_head = torch::nn::Sequential();
  object_head->push_back(torch::nn::Linear(d, object_hidden));
  if (cfg.head_batchnorm) object_head->push_back(torch::nn::BatchNorm1d(object_hidden));
  object_head->push_back(torch::nn::LeakyReLU());
  object_head->push_back(torch::nn::Linear(object_hidden, 1));
  register_module("object_head", object_head);
}

GridOutput GridNetImpl::forward(const Batch& batch) {
  const auto b = batch.words.size(0), n = batch.scene.size(1), r = cfg_.num_robot_nodes;
  const auto nw = cfg_.nodeWidth();
  if (batch.words.size(-1) != cfg_.text_dim || batch.scene.size(-1) != nw ||
      batch.robot.size(-1) != nw || batch.robot.size(1) != r)
    throw Error(Code::kInvalidArgument,
                fmt::format("GridNet: batch words are {} wide, node tokens {} wide, with {} robot "
                            "nodes; the model expects {}, {} and {}",
                            batch.words.size(-1), batch.scene.size(-1), batch.robot.size(1),
                            cfg_.text_dim, nw, r));
  torch::Tensor robot, scene;
  auto raw = [&](const torch::Tensor& nodes) {
    return torch::cat({nodes, batch.instr.unsqueeze(1).expand({b, nodes.size(1), cfg_.text_dim})},
                      -1);
  };
  if (cfg_.use_gat) {
    robot = robot_encoder(batch.robot, batch.instr, batch.robot_adj);
    scene = scene_encoder(batch.scene, batch.instr, batch.scene_adj);
    if (cfg_.gat_skip) {
      robot = torch::cat({robot, raw(batch.robot)}, -1);
      scene = torch::cat({scene, raw(batch.scene)}, -1);
    }
  } else {
    robot = raw(batch.robot);
    scene = raw(batch.scene);
  }
  auto graph = graph_projector(torch::cat({robot, scene}, 1));  // [B, 4+N, d]
  auto graph_pad = torch::cat({torch::zeros({b, r}, torch::kBool), batch.scene_pad}, 1);
  auto words = instruct_projector(batch.words);
  if (cfg_.word_positions) {
    const auto l = words.size(1);
    if (l > cfg_.max_words)
      throw Error(Code::kInvalidArgument,
                  fmt::format("GridNet: {} instruction tokens; the model takes at most {}", l,
                              cfg_.max_words));
    words = words + word_pe.narrow(0, 0, l).unsqueeze(0);
  }
  if (cfg_.use_enhancer) std::tie(graph, words) = enhancer(graph, words, graph_pad, batch.word_pad);
  auto out = fusion(words, graph, batch.word_pad, graph_pad);

  GridOutput o;
  o.action = action_head->forward(out.narrow(1, 0, r).reshape({b, r * cfg_.d_model}));
  // Object head on the real scene rows only (BatchNorm statistics must not see padding).
  auto flat = out.narrow(1, r, n).reshape({b * n, cfg_.d_model});
  auto valid = batch.scene_pad.logical_not().reshape({b * n}).nonzero().squeeze(1);
  auto scores = object_head->forward(flat.index_select(0, valid)).squeeze(1);
  o.object =
      torch::full({b * n}, kMaskedLogit, scores.options()).index_put_({valid}, scores).view({b, n});
  return o;
}

std::vector<std::string> trainableParts(const GridNetImpl& net) {
  std::vector<std::string> out;
  for (const auto& item : net.named_children()) out.push_back(item.key());
  return out;
}

}  // namespace sgdb::planner
