#include "planner/featurize.h"

#include <fmt/format.h>

#include <algorithm>
#include <unordered_map>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "storage/store.h"

namespace sgdb::planner {
namespace {

using engine::Code;
using engine::Error;
using engine::Node;

// "large_object" -> "large object", "revolute_open" -> "revolute open".
std::string words(std::string_view s) {
  std::string out(s);
  std::replace(out.begin(), out.end(), '_', ' ');
  return out;
}

void append(std::string& out, std::string_view w) {
  if (w.empty()) return;
  if (!out.empty()) out += ' ';
  out += w;
}

// Type, color and label of a node.
std::string idWords(const Node& n) {
  std::string s = words(n.type);
  append(s, n.color);
  append(s, n.label);
  return s;
}

// "state revolute close" ("" without a state).
std::string stateWords(const Node& n) {
  return n.state.empty() ? std::string() : "state " + words(n.state);
}

// "can pick place to state revolute close" (operations and state).
std::string tailWords(const Node& n) {
  std::string s;
  bool first = true;
  for (const auto& op : n.operations) {
    if (op.empty()) continue;
    if (first) append(s, "can");
    first = false;
    append(s, words(op));
  }
  append(s, stateWords(n));
  return s;
}

std::string ownWords(const Node& n) {
  std::string s = idWords(n);
  append(s, tailWords(n));
  return s;
}

}  // namespace

std::string nodeSentence(const engine::SceneGraph& g, const Node& n) {
  if (n.blank()) return "empty";
  if (n.type == engine::node_type::kFloor) return "floor";
  if (n.type == engine::node_type::kRoom)
    return words(n.type) + (n.label.empty() ? "" : " " + n.label);
  std::string out = idWords(n);
  // Containment: "in <container> in <room>" (stops at the room; guards cycles).
  auto cur = g.containerOf(n.id);
  for (std::size_t guard = 0; cur && guard < 8; ++guard) {
    const Node* c = g.findNode(*cur);
    if (!c || c->blank() || c->type == engine::node_type::kFloor) break;
    append(out, "in");
    if (c->type != engine::node_type::kRoom) append(out, c->color);
    append(out, c->label);
    if (c->type == engine::node_type::kRoom) break;
    cur = g.containerOf(*cur);
  }
  append(out, tailWords(n));
  return out;
}

std::string slotSentence(const engine::RobotGraph& r, engine::Slot s) {
  const Node& n = r.slot(s);
  switch (s) {
    case engine::Slot::kRobot:
      return "robot";
    case engine::Slot::kNear:
      return n.blank() ? "near nothing" : "near " + ownWords(n);
    case engine::Slot::kHeld:
      return n.blank() ? "holding nothing" : "holding " + ownWords(n);
    case engine::Slot::kRoom:
      if (n.blank()) return "in no room";
      return n.label.empty() ? "in room" : "in room " + n.label;
  }
  return "";
}

namespace {
// Color and label: "yellow mug".
std::string identity(const Node& n) {
  std::string s(n.color);
  append(s, n.label);
  return s;
}
// Type, operations and state: "small object can pick state revolute close".
std::string status(const Node& n, bool operations) {
  std::string s = words(n.type);
  append(s, operations ? tailWords(n) : stateWords(n));
  return s;
}
}  // namespace

FieldSentences nodeFields(const engine::SceneGraph& g, const Node& n,
                          bool small_object_operations) {
  if (n.blank()) return {"", "", "empty"};
  if (n.type == engine::node_type::kFloor) return {"floor", "", "floor"};
  if (n.type == engine::node_type::kRoom) return {n.label.empty() ? "room" : n.label, "", "room"};
  std::string place;
  auto cur = g.containerOf(n.id);
  for (std::size_t guard = 0; cur && guard < 8; ++guard) {
    const Node* c = g.findNode(*cur);
    if (!c || c->blank() || c->type == engine::node_type::kFloor) break;
    append(place, "in");
    if (c->type != engine::node_type::kRoom) append(place, c->color);
    append(place, c->label);
    if (c->type == engine::node_type::kRoom) break;
    cur = g.containerOf(*cur);
  }
  return {identity(n), place,
          status(n, small_object_operations || n.type != engine::node_type::kSmall)};
}

FieldSentences slotFields(const engine::RobotGraph& r, engine::Slot s,
                          bool small_object_operations) {
  const Node& n = r.slot(s);
  const bool ops = small_object_operations || n.type != engine::node_type::kSmall;
  switch (s) {
    case engine::Slot::kRobot:
      return {"robot", "robot", ""};
    case engine::Slot::kNear:
      return n.blank() ? FieldSentences{"nothing", "near", ""}
                       : FieldSentences{identity(n), "near", status(n, ops)};
    case engine::Slot::kHeld:
      return n.blank() ? FieldSentences{"nothing", "holding", ""}
                       : FieldSentences{identity(n), "holding", status(n, ops)};
    case engine::Slot::kRoom:
      return {n.blank() ? "no room" : (n.label.empty() ? "room" : n.label), "in room", ""};
  }
  return {"", "", ""};
}

// ---- EmbeddingCache -----------------------------------------------------------

namespace {
torch::Tensor fromVector(const std::vector<float>& v, std::int64_t rows, std::int64_t dim) {
  if (static_cast<std::int64_t>(v.size()) != rows * dim)
    throw Error(Code::kModel, fmt::format("text encoder returned {} floats, expected {} x {}",
                                          v.size(), rows, dim));
  return torch::from_blob(const_cast<float*>(v.data()), {rows, dim}, torch::kFloat32).clone();
}
}  // namespace

torch::Tensor EmbeddingCache::sentence(const std::string& text) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = sentences_.find(text);
    if (it != sentences_.end()) {
      ++hits_;
      return it->second;
    }
  }
  TextEncoding e = enc_.encode(text);
  torch::Tensor t = fromVector(e.sentence, 1, enc_.dim()).squeeze(0);
  std::lock_guard<std::mutex> lock(mu_);
  ++misses_;
  return sentences_.emplace(text, t).first->second;
}

std::pair<torch::Tensor, torch::Tensor> EmbeddingCache::instruction(const std::string& text) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = instructions_.find(text);
    if (it != instructions_.end()) {
      ++hits_;
      return it->second;
    }
  }
  TextEncoding e = enc_.encode(text);
  const std::int64_t d = enc_.dim();
  std::int64_t rows = static_cast<std::int64_t>(e.words.size()) / std::max<std::int64_t>(d, 1);
  torch::Tensor w = rows > 0 ? fromVector(e.words, rows, d) : torch::zeros({1, d});
  torch::Tensor s = fromVector(e.sentence, 1, d).squeeze(0);
  std::lock_guard<std::mutex> lock(mu_);
  ++misses_;
  return instructions_.emplace(text, std::make_pair(w, s)).first->second;
}

torch::Tensor EmbeddingCache::unitWords(const std::string& text) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = unit_words_.find(text);
    if (it != unit_words_.end()) {
      ++hits_;
      return it->second;
    }
  }
  TextEncoding e = enc_.encode(text);
  const std::int64_t d = enc_.dim();
  const std::int64_t rows =
      static_cast<std::int64_t>(e.words.size()) / std::max<std::int64_t>(d, 1);
  torch::Tensor w = rows > 0 ? fromVector(e.words, rows, d) : torch::zeros({0, d});
  if (rows > 0) w = w / w.norm(2, 1, true).clamp_min(1e-6);
  std::lock_guard<std::mutex> lock(mu_);
  ++misses_;
  return unit_words_.emplace(text, w).first->second;
}

torch::Tensor EmbeddingCache::findToken(const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = tokens_.find(key);
  return it == tokens_.end() ? torch::Tensor() : it->second;
}

void EmbeddingCache::putToken(const std::string& key, const torch::Tensor& token) {
  std::lock_guard<std::mutex> lock(mu_);
  if (tokens_.size() >= kMaxTokens) tokens_.clear();
  tokens_.emplace(key, token);
}

std::size_t EmbeddingCache::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return sentences_.size() + instructions_.size() + unit_words_.size();
}

// ---- featurize ------------------------------------------------------------------

torch::Tensor robotAdjacency() {
  static const torch::Tensor adj = [] {
    auto a = torch::eye(engine::kSlotCount, torch::kBool);
    for (const auto& e : engine::RobotGraph::fixedEdges()) {
      a[e.source][e.target] = true;
      a[e.target][e.source] = true;
    }
    return a;
  }();
  return adj;
}

SampleFeatures featurize(const engine::World& w, std::string_view instruction,
                         EmbeddingCache& cache, const FeaturizeOptions& opt) {
  const auto& nodes = w.scene.nodes();
  if (nodes.empty()) throw Error(Code::kInvalidArgument, "featurize: the scene graph has no nodes");
  SampleFeatures f;
  auto [words_t, sent] = cache.instruction(std::string(instruction));
  f.words = words_t.size(0) > opt.max_words ? words_t.narrow(0, 0, opt.max_words) : words_t;
  f.instr = sent;

  if (opt.node_fields != 1 && opt.node_fields != 3)
    throw Error(Code::kInvalidArgument,
                fmt::format("featurize: node_fields must be 1 or 3, not {}", opt.node_fields));
  const bool fields = opt.node_fields == 3;
  auto token = [&](const FieldSentences& fs) {
    return torch::cat({cache.sentence(fs[0]), cache.sentence(fs[1]), cache.sentence(fs[2])});
  };
  std::vector<torch::Tensor> rows;
  rows.reserve(engine::kSlotCount);
  for (int i = 0; i < engine::kSlotCount; ++i) {
    const auto slot = static_cast<engine::Slot>(i);
    rows.push_back(fields ? token(slotFields(w.robot, slot, opt.small_object_operations))
                          : cache.sentence(slotSentence(w.robot, slot)));
  }
  f.robot = torch::stack(rows);

  // Mention profiles (see FeaturizeOptions::mention_profiles).
  torch::Tensor unit_instr;
  if (opt.mention_profiles) {
    unit_instr = f.words / f.words.norm(2, 1, true).clamp_min(1e-6);  // [L, D]
  }
  const std::int64_t l = f.words.size(0);
  // Phrase-aligned: out[p] = mean over the k words of `text` of cos(text word j,
  // instruction word p - k + 1 + j), so "dining table" scores 1 where the
  // instruction says "dining table" and about 0.7 at "kitchen table".
  auto profile = [&](const std::string& text) {
    auto out = torch::zeros({opt.max_words});
    auto tok = cache.unitWords(text);
    const std::int64_t k = tok.size(0);
    if (k == 0) return out;
    auto sim = torch::matmul(tok, unit_instr.t());  // [k, L]
    auto acc = out.narrow(0, 0, l);
    for (std::int64_t j = 0; j < k; ++j) {
      const std::int64_t shift = k - 1 - j;  // word j of the phrase sits `shift` before its end
      if (shift >= l) continue;
      acc.narrow(0, shift, l - shift).add_(sim[j].narrow(0, 0, l - shift));
    }
    acc.div_(static_cast<double>(k));
    return out;
  };
  const std::int64_t n_prof = opt.room_profile ? 3 : 2;
  // The label of the room `node` is in ("" when none; a room: its own label).
  auto roomLabel = [&](const Node& node) -> std::string {
    if (node.type == engine::node_type::kRoom) return node.label;
    auto r = w.scene.roomOf(node.id);
    const Node* rn = r ? w.scene.findNode(*r) : nullptr;
    return rn ? rn->label : std::string();
  };
  // `room`: the room label for the third profile (unused without room_profile).
  auto profiles = [&](const Node& node, const std::string& room) {
    if (node.blank()) return torch::zeros({n_prof * opt.max_words});
    if (!opt.room_profile) return torch::cat({profile(node.label), profile(node.color)});
    return torch::cat({profile(node.label), profile(node.color), profile(room)});
  };
  if (opt.mention_profiles) {
    std::vector<torch::Tensor> prof;
    for (int i = 0; i < engine::kSlotCount; ++i) {
      const auto slot = static_cast<engine::Slot>(i);
      // Robot slots are copies, not scene nodes: their room profile stays zero.
      prof.push_back(slot == engine::Slot::kRobot ? torch::zeros({n_prof * opt.max_words})
                                                  : profiles(w.robot.slot(slot), std::string()));
    }
    f.robot = torch::cat({f.robot, torch::stack(prof)}, 1);
  }

  rows.clear();
  rows.reserve(nodes.size());
  std::unordered_map<engine::NodeId, std::int64_t> row_of;
  f.node_ids.reserve(nodes.size());
  std::string key;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (opt.skip_blank && nodes[i].blank()) continue;
    // The token depends only on the node's sentences (and, with profiles, its label,
    // color and the instruction): memoised, so a planning step or the next stage of
    // a task builds only the tokens of changed nodes.
    FieldSentences fs;
    if (fields) {
      fs = nodeFields(w.scene, nodes[i], opt.small_object_operations);
      key = fs[0] + '\x1f' + fs[1] + '\x1f' + fs[2];
    } else {
      key = nodeSentence(w.scene, nodes[i]);
    }
    std::string room;
    if (opt.mention_profiles) {
      key += '\x1e';
      key += nodes[i].blank() ? std::string("\x1d") : nodes[i].label + '\x1f' + nodes[i].color;
      if (opt.room_profile) {
        room = roomLabel(nodes[i]);
        key += "\x1f\x1c" + room;
      }
      key += '\x1e';
      key += instruction;
      key += '\x1e' + std::to_string(opt.max_words);
    }
    torch::Tensor t = cache.findToken(key);
    if (!t.defined()) {
      t = fields ? token(fs) : cache.sentence(key.substr(0, key.find('\x1e')));
      if (opt.mention_profiles) t = torch::cat({t, profiles(nodes[i], room)});
      cache.putToken(key, t);
    }
    row_of[nodes[i].id] = static_cast<std::int64_t>(rows.size());
    rows.push_back(t);
    f.node_ids.push_back(nodes[i].id);
  }
  if (rows.empty())
    throw Error(Code::kInvalidArgument, "featurize: the scene graph has only blank nodes");
  f.scene = torch::stack(rows);
  const auto n = static_cast<std::int64_t>(rows.size());

  auto adj = torch::eye(n, torch::kBool);
  auto* a = adj.data_ptr<bool>();
  for (const auto& e : w.scene.edges()) {
    auto s = row_of.find(e.source), t = row_of.find(e.target);
    if (s == row_of.end() || t == row_of.end()) continue;
    a[s->second * n + t->second] = true;
    a[t->second * n + s->second] = true;
  }
  f.scene_adj = adj;
  return f;
}

bool setTarget(SampleFeatures& s, const engine::Subtask& target) {
  s.action = -1;
  s.object = -1;
  auto it = std::find(s.node_ids.begin(), s.node_ids.end(), target.object);
  if (it == s.node_ids.end()) return false;
  s.action = static_cast<std::int64_t>(target.action);
  s.object = it - s.node_ids.begin();
  return true;
}

Batch collate(const std::vector<const SampleFeatures*>& samples) {
  if (samples.empty()) throw Error(Code::kInvalidArgument, "collate: empty batch");
  const auto b = static_cast<std::int64_t>(samples.size());
  const std::int64_t d = samples[0]->instr.size(0), nw = samples[0]->scene.size(1);
  std::int64_t max_l = 1, max_n = 1;
  for (auto* s : samples) {
    if (s->instr.size(0) != d || s->scene.size(1) != nw || s->robot.size(1) != nw)
      throw Error(Code::kInvalidArgument, "collate: samples have different embedding widths");
    max_l = std::max(max_l, s->words.size(0));
    max_n = std::max(max_n, s->scene.size(0));
  }
  Batch out;
  out.words = torch::zeros({b, max_l, d});
  out.word_pad = torch::ones({b, max_l}, torch::kBool);
  out.scene = torch::zeros({b, max_n, nw});
  out.scene_pad = torch::ones({b, max_n}, torch::kBool);
  out.scene_adj = torch::eye(max_n, torch::kBool).unsqueeze(0).repeat({b, 1, 1});
  out.action = torch::empty({b}, torch::kInt64);
  out.object = torch::empty({b}, torch::kInt64);
  std::vector<torch::Tensor> instr, robot;
  instr.reserve(b);
  robot.reserve(b);
  auto* act = out.action.data_ptr<std::int64_t>();
  auto* obj = out.object.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < b; ++i) {
    const auto& s = *samples[i];
    const auto l = s.words.size(0), n = s.scene.size(0);
    out.words[i].narrow(0, 0, l).copy_(s.words);
    out.word_pad[i].narrow(0, 0, l).fill_(false);
    out.scene[i].narrow(0, 0, n).copy_(s.scene);
    out.scene_pad[i].narrow(0, 0, n).fill_(false);
    out.scene_adj[i].narrow(0, 0, n).narrow(1, 0, n).copy_(s.scene_adj);
    instr.push_back(s.instr);
    robot.push_back(s.robot);
    act[i] = s.action;
    obj[i] = s.object;
  }
  out.instr = torch::stack(instr);
  out.robot = torch::stack(robot);
  out.robot_adj = robotAdjacency().unsqueeze(0).expand({b, engine::kSlotCount, engine::kSlotCount});
  return out;
}

// ---- Data sets --------------------------------------------------------------------

namespace {
// The samples of an sgdb database: every task with an imported episode
// (origin "import"), stage by stage, worlds read back from the store.
void loadStoreSamples(const std::filesystem::path& path, std::vector<Sample>& out,
                      std::int64_t& key) {
  storage::Options o;
  o.read_only = true;
  auto store = storage::Store::open(path.string(), o);
  for (const auto& sc : store->scenes()) {
    for (const auto& ep : store->episodes(sc.id)) {
      if (!ep.task || ep.origin != "import") continue;
      const auto t = store->task(*ep.task);
      const int len = static_cast<int>(t.task.subtasks.size());
      if (ep.latest + 1 < len)
        throw Error(Code::kBadInput,
                    fmt::format("{}: episode {} has {} stages, its task {} has {} subtasks",
                                path.string(), ep.id, ep.latest + 1, t.task.id, len));
      for (int stage = 0; stage < len; ++stage) {
        Sample s;
        s.dataset = path.string();
        s.scene = sc.grid_number.value_or(static_cast<int>(sc.id));
        s.task = t.task.id;
        s.stage = stage;
        s.task_type = t.task.type;
        s.task_length = len;
        s.instruction = t.task.instruction;
        s.world = store->snapshot(ep.id, stage);
        s.target = t.task.subtasks[stage];
        s.task_key = key;
        out.push_back(std::move(s));
      }
      ++key;
    }
  }
}
}  // namespace

std::vector<Sample> loadGridSamples(const std::vector<std::filesystem::path>& dirs) {
  namespace grid = engine::grid;
  std::vector<Sample> out;
  std::int64_t key = 0;
  for (const auto& dir : dirs) {
    if (std::filesystem::is_regular_file(dir)) {
      loadStoreSamples(dir, out, key);
      continue;
    }
    for (int scene : grid::listScenes(dir)) {
      for (const auto& task : grid::readTasks(grid::tasksPath(dir, scene))) {
        const int len = static_cast<int>(task.subtasks.size());
        for (int stage = 0; stage < len; ++stage) {
          Sample s;
          s.dataset = dir.string();
          s.scene = scene;
          s.task = task.id;
          s.stage = stage;
          s.task_type = task.type;
          s.task_length = len;
          s.instruction = task.instruction;
          s.world.robot = grid::readRobotGraph(grid::stagePath(dir, scene, task.id, stage, true));
          s.world.scene = grid::readSceneGraph(grid::stagePath(dir, scene, task.id, stage, false));
          s.target = task.subtasks[stage];
          s.task_key = key;
          out.push_back(std::move(s));
        }
        ++key;
      }
    }
  }
  return out;
}

}  // namespace sgdb::planner
