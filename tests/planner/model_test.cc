// The GRID network: shapes and masks of every module, ablation variants,
// gradients reaching every trainable part, config JSON, checkpoint round trip.
#include <doctest/doctest.h>

#include <torch/torch.h>

#include <map>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "planner/checkpoint.h"
#include "planner/model.h"
#include "tests/test_util.h"

namespace sgdb::planner {
namespace {

// A small config so the tests run in milliseconds.
ModelConfig smallConfig(std::int64_t text_dim = 12) {
  ModelConfig c;
  c.text_dim = text_dim;
  c.d_model = 16;
  c.nhead = 4;
  c.num_encoder_layers = 2;
  c.num_decoder_layers = 2;
  c.dim_feedforward = 32;
  c.enhancer_layers = 2;
  c.enhancer_heads = 4;
  c.gat_hidden = 24;
  c.gat_out = 20;
  return c;
}

// A random sample with n scene nodes (a chain of `in` edges) and l words.
SampleFeatures randomSample(std::int64_t n, std::int64_t l, std::int64_t d, std::int64_t action,
                            std::int64_t object) {
  SampleFeatures s;
  s.words = torch::randn({l, d});
  s.instr = torch::randn({d});
  s.robot = torch::randn({4, d});
  s.scene = torch::randn({n, d});
  s.scene_adj = torch::eye(n, torch::kBool);
  for (std::int64_t i = 1; i < n; ++i) {
    s.scene_adj[i][i - 1] = true;
    s.scene_adj[i - 1][i] = true;
  }
  for (std::int64_t i = 0; i < n; ++i) s.node_ids.push_back(i);
  s.action = action;
  s.object = object;
  return s;
}

bool close(const torch::Tensor& a, const torch::Tensor& b, double tol = 1e-5) {
  return a.sizes() == b.sizes() && torch::allclose(a, b, tol, tol);
}

TEST_CASE("Attention: shapes and key padding") {
  torch::manual_seed(1);
  Attention att(AttentionOptions(16, 4));
  att->eval();
  auto q = torch::randn({2, 3, 16}), k = torch::randn({2, 5, 16});
  auto pad = torch::zeros({2, 5}, torch::kBool);
  pad[0][3] = true;
  pad[0][4] = true;
  auto out = att(q, k, k, pad);
  CHECK(out.sizes() == torch::IntArrayRef({2, 3, 16}));
  // Changing padded keys does not change the output.
  auto k2 = k.clone();
  k2[0][3] = torch::randn({16}) * 10;
  k2[0][4] = torch::randn({16}) * 10;
  CHECK(close(att(q, k2, k2, pad)[0], out[0]));
  // Without the mask it does.
  CHECK_FALSE(close(att(q, k2, k2, torch::Tensor())[0], att(q, k, k, torch::Tensor())[0]));
  CHECK_THROWS_AS(Attention(AttentionOptions(10, 4)), engine::Error);
}

TEST_CASE("GATLayer: shapes, neighbourhood masking, heads") {
  torch::manual_seed(2);
  GATLayer gat(GATLayerOptions(6, 5).heads(2));
  CHECK(gat->outDim() == 10);
  auto x = torch::randn({1, 4, 6});
  // 0-1 connected, 2 and 3 isolated (self loops only).
  auto adj = torch::eye(4, torch::kBool).unsqueeze(0);
  adj[0][0][1] = true;
  adj[0][1][0] = true;
  auto out = gat(x, adj);
  CHECK(out.sizes() == torch::IntArrayRef({1, 4, 10}));
  // An isolated node only sees itself: out = W x + bias.
  auto self = gat->lin(x[0][2]) + gat->bias;
  CHECK(close(out[0][2], self));
  // Changing a non-neighbour leaves a node unchanged; changing a neighbour does not.
  auto x2 = x.clone();
  x2[0][3] = torch::randn({6}) * 5;
  auto out2 = gat(x2, adj);
  CHECK(close(out2[0][0], out[0][0]));
  CHECK(close(out2[0][2], out[0][2]));
  auto x3 = x.clone();
  x3[0][1] = torch::randn({6}) * 5;
  CHECK_FALSE(close(gat(x3, adj)[0][0], out[0][0]));
  // Mean of heads when concat is off.
  GATLayer mean(GATLayerOptions(6, 5).heads(3).concat(false));
  CHECK(mean(x, adj).sizes() == torch::IntArrayRef({1, 4, 5}));
}

TEST_CASE("GraphEncoder: node tokens concatenated with the instruction") {
  torch::manual_seed(3);
  GraphEncoder enc(GraphEncoderOptions(8 + 8, 24, 20));
  enc->eval();
  auto nodes = torch::randn({3, 7, 8}), instr = torch::randn({3, 8});
  auto adj = torch::eye(7, torch::kBool).unsqueeze(0).repeat({3, 1, 1});
  auto out = enc(nodes, instr, adj);
  CHECK(out.sizes() == torch::IntArrayRef({3, 7, 20}));
  // The instruction matters.
  CHECK_FALSE(close(enc(nodes, torch::randn({3, 8}), adj), out));
}

TEST_CASE("FeatureEnhancer and FusionTransformer: shapes and padding") {
  torch::manual_seed(4);
  FeatureEnhancer fe(FeatureEnhancerOptions(16, 8, 3));
  fe->eval();
  CHECK(fe->layers->size() == 3);
  auto g = torch::randn({2, 6, 16}), w = torch::randn({2, 4, 16});
  auto gpad = torch::zeros({2, 6}, torch::kBool), wpad = torch::zeros({2, 4}, torch::kBool);
  gpad[1][5] = true;
  wpad[1][3] = true;
  auto [g1, w1] = fe(g, w, gpad, wpad);
  CHECK(g1.sizes() == g.sizes());
  CHECK(w1.sizes() == w.sizes());
  auto w2 = w.clone();
  w2[1][3] = torch::randn({16}) * 10;
  auto g2 = torch::randn({16}) * 10;
  auto gg = g.clone();
  gg[1][5] = g2;
  auto [g3, w3] = fe(gg, w2, gpad, wpad);
  // Real positions do not see padded ones.
  CHECK(close(g3[1].narrow(0, 0, 5), g1[1].narrow(0, 0, 5)));
  CHECK(close(w3[1].narrow(0, 0, 3), w1[1].narrow(0, 0, 3)));

  FusionTransformer ft(
      FusionOptions(16, 4).num_encoder_layers(2).num_decoder_layers(3).dim_feedforward(32));
  ft->eval();
  CHECK(ft->encoder->size() == 2);
  CHECK(ft->decoder->size() == 3);
  auto o = ft(w, g, wpad, gpad);
  CHECK(o.sizes() == g.sizes());
  CHECK(close(ft(w2, gg, wpad, gpad)[1].narrow(0, 0, 5), o[1].narrow(0, 0, 5)));
}

TEST_CASE("GridNet: output shapes, object padding, batch independence") {
  torch::manual_seed(5);
  auto cfg = smallConfig();
  GridNet net(cfg);
  net->eval();
  auto a = randomSample(9, 5, cfg.text_dim, 1, 3);
  auto b = randomSample(6, 3, cfg.text_dim, 7, 0);
  Batch batch = collate({&a, &b});
  CHECK(batch.scene.sizes() == torch::IntArrayRef({2, 9, cfg.text_dim}));
  CHECK(batch.word_pad.sizes() == torch::IntArrayRef({2, 5}));
  CHECK(batch.scene_pad[1].sum().item<int>() == 3);
  CHECK(batch.word_pad[1].sum().item<int>() == 2);
  CHECK(batch.robot_adj.sizes() == torch::IntArrayRef({2, 4, 4}));
  auto out = net->forward(batch);
  CHECK(out.action.sizes() == torch::IntArrayRef({2, 8}));
  CHECK(out.object.sizes() == torch::IntArrayRef({2, 9}));
  for (int i = 6; i < 9; ++i) CHECK(out.object[1][i].item<float>() == kMaskedLogit);
  CHECK(out.object[1].narrow(0, 0, 6).gt(kMaskedLogit / 2).all().item<bool>());
  // Sample b alone gives the same scores as inside the padded batch.
  auto alone = net->forward(collate({&b}));
  CHECK(close(alone.action[0], out.action[1], 1e-4));
  CHECK(close(alone.object[0], out.object[1].narrow(0, 0, 6), 1e-4));
}

TEST_CASE("GridNet: ablation variants") {
  torch::manual_seed(6);
  for (const char* v : {"full", "no-gat", "no-enhancer", "no-gat-no-enhancer"}) {
    CAPTURE(v);
    auto cfg = smallConfig();
    cfg.setVariant(v);
    CHECK(cfg.variant() == v);
    GridNet net(cfg);
    net->eval();
    CHECK(static_cast<bool>(net->robot_encoder) == cfg.use_gat);
    CHECK(static_cast<bool>(net->scene_encoder) == cfg.use_gat);
    CHECK(static_cast<bool>(net->enhancer) == cfg.use_enhancer);
    auto s = randomSample(5, 4, cfg.text_dim, 0, 1);
    auto out = net->forward(collate({&s}));
    CHECK(out.action.sizes() == torch::IntArrayRef({1, 8}));
    CHECK(out.object.sizes() == torch::IntArrayRef({1, 5}));
  }
  ModelConfig c;
  CHECK_THROWS_AS(c.setVariant("no-such"), engine::Error);
}

TEST_CASE("GridNet: field tokens, mention profiles, GAT skip and word positions") {
  torch::manual_seed(8);
  auto cfg = smallConfig();
  cfg.node_fields = 3;
  cfg.mention_profiles = true;
  cfg.max_words = 6;
  cfg.gat_skip = true;
  const auto nw = cfg.nodeWidth();
  CHECK(nw == 3 * cfg.text_dim + 12);
  auto with_room = cfg;
  with_room.room_profile = true;
  CHECK(with_room.nodeWidth() == 3 * cfg.text_dim + 18);
  CHECK(ModelConfig::fromJson(with_room.toJson()).room_profile);
  CHECK_FALSE(ModelConfig::fromJson(cfg.toJson()).room_profile);
  GridNet net(cfg);
  net->eval();
  CHECK(net->word_pe.sizes() == torch::IntArrayRef({6, cfg.d_model}));
  CHECK(net->graph_projector->options.in_features() == cfg.gat_out + nw + cfg.text_dim);
  auto s = randomSample(5, 4, cfg.text_dim, 0, 1);
  s.robot = torch::randn({4, nw});
  s.scene = torch::randn({5, nw});
  auto out = net->forward(collate({&s}));
  CHECK(out.object.sizes() == torch::IntArrayRef({1, 5}));
  // Word positions make the model sensitive to word order.
  auto r = s;
  r.words = s.words.flip({0});
  auto out_r = net->forward(collate({&r}));
  CHECK_FALSE(close(out.object[0], out_r.object[0], 1e-5));
  cfg.word_positions = false;
  GridNet bag(cfg);
  bag->eval();
  CHECK(close(bag->forward(collate({&s})).object[0], bag->forward(collate({&r})).object[0], 1e-4));
  // Too many words or the wrong token width are refused.
  auto long_s = s;
  long_s.words = torch::randn({7, cfg.text_dim});
  CHECK_THROWS_AS(net->forward(collate({&long_s})), engine::Error);
  auto narrow_s = randomSample(5, 4, cfg.text_dim, 0, 1);
  CHECK_THROWS_AS(net->forward(collate({&narrow_s})), engine::Error);
  cfg.node_fields = 2;
  CHECK_THROWS_AS(cfg.validate(), engine::Error);
}

TEST_CASE("GridNet: every trainable part receives gradient and learns a tiny batch") {
  torch::manual_seed(7);
  auto cfg = smallConfig();
  GridNet net(cfg);
  std::vector<SampleFeatures> data;
  for (int i = 0; i < 6; ++i)
    data.push_back(randomSample(5 + i % 3, 3 + i % 2, cfg.text_dim, i % 8, i % 5));
  std::vector<const SampleFeatures*> ptrs;
  for (auto& d : data) ptrs.push_back(&d);
  Batch b = collate(ptrs);

  auto parts = trainableParts(*net);
  CHECK(parts.size() == 8);
  std::map<std::string, torch::Tensor> before;
  for (const auto& item : net->named_parameters())
    before[item.key()] = item.value().detach().clone();

  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(3e-3));
  auto lossOf = [&] {
    auto o = net->forward(b);
    return torch::nn::functional::cross_entropy(o.action, b.action) +
           torch::nn::functional::cross_entropy(o.object, b.object);
  };
  net->train();
  double first = 0, last = 0;
  for (int step = 0; step < 60; ++step) {
    auto loss = lossOf();
    if (step == 0) {
      first = loss.item<double>();
      loss.backward();
      // Gradient reaches every part.
      for (const auto& child : net->named_children()) {
        double g = 0;
        for (const auto& p : child.value()->parameters())
          if (p.grad().defined()) g += p.grad().abs().sum().item<double>();
        CAPTURE(child.key());
        CHECK(g > 0);
      }
      opt.step();
      opt.zero_grad();
      continue;
    }
    opt.zero_grad();
    loss.backward();
    opt.step();
    last = loss.item<double>();
  }
  CHECK(last < 0.5 * first);
  // Every parameter tensor of every part changed.
  for (const auto& item : net->named_parameters()) {
    CAPTURE(item.key());
    CHECK_FALSE(torch::equal(before[item.key()], item.value().detach()));
  }
}

TEST_CASE("ModelConfig: JSON round trip and validation") {
  auto c = smallConfig();
  c.use_enhancer = false;
  auto d = ModelConfig::fromJson(c.toJson());
  CHECK(d.toJson() == c.toJson());
  CHECK(ModelConfig::fromJson("{}").d_model == 32);
  CHECK(ModelConfig::fromJson("{}").enhancer_layers == 8);
  CHECK_THROWS_AS(ModelConfig::fromJson(R"({"d_modle": 32})"), engine::Error);
  CHECK_THROWS_AS(ModelConfig::fromJson(R"({"d_model": "big"})"), engine::Error);
  CHECK_THROWS_AS(ModelConfig::fromJson(R"({"d_model": 30, "nhead": 4})"), engine::Error);
  CHECK_THROWS_AS(ModelConfig::fromJson("[1,"), engine::Error);
}

TEST_CASE("Checkpoint: save/load round trip gives identical outputs") {
  torch::manual_seed(8);
  testing::TempDir tmp;
  auto cfg = smallConfig();
  GridNet net(cfg);
  // Move BatchNorm statistics away from their defaults.
  net->train();
  auto s1 = randomSample(6, 4, cfg.text_dim, 2, 1), s2 = randomSample(7, 3, cfg.text_dim, 3, 2);
  Batch b = collate({&s1, &s2});
  net->forward(b);
  net->eval();
  auto ref = net->forward(b);

  torch::optim::AdamW opt(net->parameters(), torch::optim::AdamWOptions(1e-3));
  CheckpointMeta meta;
  meta.model = cfg;
  meta.encoder.kind = "hashing";
  meta.encoder.id = "hashing-v1-12";
  meta.encoder.dim = 12;
  meta.actions = actionVocabulary();
  meta.epoch = 3;
  meta.created_by = "test";
  const auto path = tmp / "m.pt";
  saveCheckpoint(path, net, &opt, meta);

  CheckpointMeta got;
  GridNet loaded = loadCheckpoint(path, &got);
  auto out = loaded->forward(b);
  CHECK(torch::equal(out.action, ref.action));
  CHECK(torch::equal(out.object, ref.object));
  CHECK(got.format_version == kCheckpointFormatVersion);
  CHECK(got.model.toJson() == cfg.toJson());
  CHECK(got.encoder.id == "hashing-v1-12");
  CHECK(got.epoch == 3);
  CHECK(got.actions.size() == 8);
  CHECK(got.actions[2] == "place_to");

  // Missing file, not a checkpoint, a newer format version.
  try {
    loadCheckpoint(tmp / "none.pt");
    FAIL("no throw");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kNotFound);
  }
  engine::grid::writeFile(tmp / "junk.pt", "not a zip");
  try {
    loadCheckpoint(tmp / "junk.pt");
    FAIL("no throw");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kModel);
  }
  {
    torch::serialize::OutputArchive ar;
    ar.write("sgdb_format", c10::IValue(std::string(kCheckpointFormat)));
    ar.write("sgdb_format_version", c10::IValue(static_cast<std::int64_t>(99)));
    ar.save_to((tmp / "future.pt").string());
  }
  try {
    readCheckpointMeta(tmp / "future.pt");
    FAIL("no throw");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kModel);
    CHECK(std::string(e.what()).find("99") != std::string::npos);
  }
}

}  // namespace
}  // namespace sgdb::planner
