#include "planner/goal_reader.h"

#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <random>
#include <set>

#include <fmt/format.h>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "planner/data_dir.h"
#include "planner/glove.h"
#include "planner/instruction.h"
#include "planner/text_encoder.h"

namespace sgdb::planner {

using engine::Code;
using engine::Error;
using engine::NodeId;
using engine::World;

namespace {

// The classes of a mention.
enum Role : std::int64_t { kOther = 0, kMoved, kDestination, kFetched, kGoto, kOpened, kRoles };

constexpr int kSpan = 8;        // words before and after a mention, at most
constexpr int kVectors = 5;     // word vectors per mention (see features)
constexpr int kExtras = 13;     // the features besides the word vectors
constexpr int kTokenFlags = 6;  // per-token features besides the vector
constexpr const char* kFormat =
    "sgdb-goal-reader-5";  // 2: rooms are mentions; 3: context; 4: opened, members;
                           // 5: said again unless a colour or size tells apart, a
                           // room's landmark

// A mention of an object in a part's tokens [begin, end): its label, or the
// held object spoken of without it ("the object", "it").
struct Mention {
  std::string label;
  std::size_t begin = 0, end = 0;
  bool pseudo = false;
  bool room = false;    // a room's label ("head into the kitchen")
  bool plural = false;  // "the lamps"
};

struct Part {
  std::vector<std::string> tokens;
  std::vector<Mention> mentions;
};

bool isObjectType(const engine::Node& n) {
  return !n.blank() && (n.type == engine::node_type::kSmall || n.type == engine::node_type::kLarge);
}

const engine::Node* heldNode(const World& w) {
  const engine::Node& h = w.robot.slot(engine::Slot::kHeld);
  return h.blank() ? nullptr : &h;
}

// The colours of `w`'s nodes.
std::set<std::string> coloursOf(const World& w) {
  std::set<std::string> c;
  for (const auto& n : w.scene.nodes())
    if (!n.color.empty()) c.insert(n.color);
  return c;
}

// `known`: whether a token is a word of the vocabulary (findLabels: a known
// word is never read as a label with a slip).
Part mentionsOf(std::string_view text, const World& w,
                const std::function<bool(const std::string&)>& known) {
  Part p;
  p.tokens = tokenize(text);
  std::vector<std::vector<std::string>> label_tokens;
  std::vector<std::string> labels;
  std::vector<bool> is_room;
  std::set<std::string> seen;
  auto add = [&](const std::string& label, bool room) {
    if (label.empty() || !seen.insert(label).second) return;
    label_tokens.push_back(tokenize(label));
    labels.push_back(label);
    is_room.push_back(room);
  };
  for (const auto& n : w.scene.nodes())
    if (isObjectType(n)) add(n.label, false);
  const engine::Node* held = heldNode(w);
  if (held) add(held->label, false);
  for (const auto& n : w.scene.nodes())  // an object's label wins over a room's
    if (!n.blank() && n.type == engine::node_type::kRoom) add(n.label, true);
  const auto found = findLabels(p.tokens, label_tokens, known);
  const std::set<std::string> colours = coloursOf(w);
  for (std::size_t i = 0; i < found.size(); ++i) {
    const auto& m = found[i];
    // A label that is also a colour, said just before another label, is the
    // colour ("the orange hairbrush").
    if (m.end - m.begin == 1 && colours.count(p.tokens[m.begin]) && i + 1 < found.size() &&
        found[i + 1].begin == m.end)
      continue;
    p.mentions.push_back({labels[m.label], m.begin, m.end, false, is_room[m.label], m.plural});
  }
  if (held && std::none_of(p.mentions.begin(), p.mentions.end(),
                           [&](const Mention& m) { return !m.room && m.label == held->label; })) {
    // "the object", "the item", "the thing" first; else the first "it".
    std::optional<std::size_t> at;
    for (std::size_t i = 0; i < p.tokens.size() && !at; ++i) {
      const auto& t = p.tokens[i];
      if (t == "object" || t == "item" || t == "thing") at = i;
    }
    for (std::size_t i = 0; i < p.tokens.size() && !at; ++i)
      if (p.tokens[i] == "it") at = i;
    if (at) p.mentions.push_back({held->label, *at, *at + 1, true});
    std::stable_sort(p.mentions.begin(), p.mentions.end(),
                     [](const Mention& a, const Mention& b) { return a.begin < b.begin; });
  }
  return p;
}

// Whether any of tokens [a, b) is one of `words`.
bool anyOf(const std::vector<std::string>& toks, std::size_t a, std::size_t b,
           std::initializer_list<std::string_view> words) {
  for (std::size_t i = a; i < std::min(b, toks.size()); ++i)
    for (auto wd : words)
      if (toks[i] == wd) return true;
  return false;
}

// Where mention m is among p's mentions (p.mentions.size() where not).
std::size_t indexOf(const Part& p, const Mention& m) {
  std::size_t at = 0;
  while (at < p.mentions.size() &&
         !(p.mentions[at].begin == m.begin && p.mentions[at].end == m.end))
    ++at;
  return at;
}

// Whether mention j is an object said of the room named just before it, to
// tell that room from others of its label ("the bedroom with the sofa bed",
// "the bathroom that has the shower"): no object the task acts on.
bool qualifiesRoom(const Part& p, std::size_t j) {
  if (j == 0 || j >= p.mentions.size()) return false;
  const Mention& room = p.mentions[j - 1];
  const Mention& o = p.mentions[j];
  return room.room && !o.room && !o.pseudo && o.begin > room.end && o.begin <= room.end + 4 &&
         anyOf(p.tokens, room.end, o.begin, {"with", "has", "have", "containing", "where"});
}

// Whether `label` names a small object of `w` (or the held one).
bool isSmall(const World& w, const std::string& label) {
  if (const engine::Node* h = heldNode(w); h && h->label == label) return true;
  for (const auto& n : w.scene.nodes())
    if (isObjectType(n) && n.label == label) return n.type == engine::node_type::kSmall;
  return false;
}

// A size word: -1 for one of small ("small", "smaller", "little"), +1 for
// one of big, 0 for any other word.
int sizeWord(const std::string& t) {
  static const std::set<std::string> small{"small", "smaller", "smallest", "little", "tiny"};
  static const std::set<std::string> big{"big",    "bigger",  "biggest", "large",
                                         "larger", "largest", "huge"};
  return small.count(t) ? -1 : big.count(t) ? 1 : 0;
}

// What a mention's own words say to tell it from others of its label: a
// colour and a size said just before it ("the small table", "the red cup"),
// empty where none is.
struct Qualifiers {
  std::string colour;
  int size = 0;
  bool empty() const { return colour.empty() && size == 0; }
  // Whether both can be said of one object (no colour or size differs).
  bool agrees(const Qualifiers& o) const {
    return (colour.empty() || o.colour.empty() || colour == o.colour) &&
           (size == 0 || o.size == 0 || size == o.size);
  }
};
Qualifiers qualifiersOf(const Part& p, std::size_t i, const std::set<std::string>& colours) {
  Qualifiers q;
  const Mention& m = p.mentions[i];
  std::size_t from = m.begin >= 3 ? m.begin - 3 : 0;
  if (i > 0) from = std::max(from, p.mentions[i - 1].end);
  for (std::size_t k = from; k < m.begin; ++k) {
    if (colours.count(p.tokens[k])) q.colour = p.tokens[k];
    if (int s = sizeWord(p.tokens[k])) q.size = s;
  }
  return q;
}

// Whether mention i names again an object named before: its label said
// before, and not told apart from it ("the drawer ... the drawer"; not "the
// small table ... the big table"). Said without qualifiers, it is the one
// said before.
bool saidAgain(const Part& p, std::size_t i, const std::set<std::string>& colours) {
  const Mention& m = p.mentions[i];
  const Qualifiers q = qualifiersOf(p, i, colours);
  for (std::size_t j = 0; j < i; ++j) {
    const Mention& o = p.mentions[j];
    if (o.room != m.room || o.label != m.label) continue;
    if (q.empty()) return true;
    if (const Qualifiers qo = qualifiersOf(p, j, colours); !qo.empty() && q.agrees(qo)) return true;
  }
  return false;
}

// A part featurised: x, the mentions' own features (rows of Impl::dim());
// tok, the tokens' (rows of Impl::tokenDim()); spans, each mention's tokens.
struct Example {
  std::vector<float> x;
  std::vector<float> tok;
  std::size_t tokens = 0;
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  std::vector<std::int64_t> y;
  std::string instruction;
  World start;
  engine::Goal reference;
};

}  // namespace

struct GoalReader::Impl {
  std::string path;
  std::unique_ptr<GloveVectors> glove;
  // The classifier reads a mention's own features and the part read whole
  // both ways (`context`): the words next to a mention cannot tell "put the
  // book on the bench" (a destination) from "the book on the bench" (where it
  // lies), nor "leave the whisk on the counter" after "shut the drawer".
  // Several such classifiers, trained alike from different seeds, are averaged
  // (GoalReaderOptions::members): one alone swings with its seed on wordings
  // the data lacks.
  struct Member {
    torch::nn::Sequential net{nullptr};
    torch::nn::GRU context{nullptr};
  };
  mutable std::vector<Member> members;
  int hidden = 64;
  int context_size = 32;  // per direction

  int dim() const { return kVectors * glove->dim() + kExtras; }
  int tokenDim() const { return glove->dim() + kTokenFlags; }
  // Whether a token is a word of the GloVe vocabulary.
  std::function<bool(const std::string&)> known() const {
    return [g = glove.get()](const std::string& t) { return g->find(t) >= 0; };
  }

  // Mean of the word vectors of tokens [a, b) (punctuation and unknown words
  // left out) added into out[0, dim).
  void meanInto(const std::vector<std::string>& toks, std::ptrdiff_t a, std::ptrdiff_t b,
                float* out) const {
    a = std::max<std::ptrdiff_t>(a, 0);
    b = std::min<std::ptrdiff_t>(b, static_cast<std::ptrdiff_t>(toks.size()));
    int n = 0;
    const int d = glove->dim();
    for (std::ptrdiff_t i = a; i < b; ++i) {
      const auto& t = toks[static_cast<std::size_t>(i)];
      if (isPunctuation(t)) continue;
      const std::int64_t k = glove->find(t);
      if (k < 0) continue;
      const float* v = glove->vector(static_cast<std::size_t>(k));
      for (int j = 0; j < d; ++j) out[j] += v[j];
      ++n;
    }
    if (n > 1)
      for (int j = 0; j < d; ++j) out[j] /= static_cast<float>(n);
  }

  // Per mention: the mean vector of the words before it back to the previous
  // mention, of those after it up to the next (kSpan at most), the label's last word, the nearest
  // word before it and after it that is not an article or a colour ("to" in "to the pink desk");
  // then its kind (small, large, the held object unnamed, the held object's label), its place among
  // the part's mentions, whether a small or large object is mentioned before or after it, and
  // whether it tells a room from its look-alikes (qualifiesRoom).
  // `small`: per mention, whether it names a small object (or the held one: encode).
  void features(const Part& p, const World& w, const std::vector<bool>& small,
                std::vector<float>& out) const {
    const int d = glove->dim();
    const std::size_t n = p.mentions.size();
    const engine::Node* held = heldNode(w);
    std::set<std::string> skip{"the",    "a",     "an",     "this",    "that",
                               "your",   "my",    "small",  "smaller", "big",
                               "bigger", "large", "larger", "far",     "corner"};
    for (const auto& node : w.scene.nodes())
      if (!node.color.empty()) skip.insert(node.color);
    auto nearest = [&](std::ptrdiff_t from, std::ptrdiff_t step) -> std::ptrdiff_t {
      for (std::ptrdiff_t k = from; k >= 0 && k < static_cast<std::ptrdiff_t>(p.tokens.size());
           k += step)
        if (!skip.count(p.tokens[static_cast<std::size_t>(k)])) return k;
      return -1;
    };
    // Rooms are mentions of their own but leave the objects' features as they
    // were without them: an object's neighbours, place and count are among the
    // object mentions; a room's place is among those too.
    std::vector<std::size_t> objs;
    for (std::size_t i = 0; i < n; ++i)
      if (!p.mentions[i].room) objs.push_back(i);
    const std::size_t no = objs.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Mention& m = p.mentions[i];
      const std::size_t at = out.size();
      out.resize(at + static_cast<std::size_t>(dim()), 0.f);
      float* f = out.data() + at;
      const auto b = static_cast<std::ptrdiff_t>(m.begin), e = static_cast<std::ptrdiff_t>(m.end);
      // k: the object mentions before this one.
      std::size_t k = 0;
      while (k < no && p.mentions[objs[k]].begin < m.begin) ++k;
      const std::size_t next_obj = k < no && objs[k] == i ? k + 1 : k;
      // The words from the previous object mention to this one, and on to the
      // next (at most kSpan each).
      const auto prev_end = k > 0 ? static_cast<std::ptrdiff_t>(p.mentions[objs[k - 1]].end) : 0;
      const auto next_begin = next_obj < no
                                  ? static_cast<std::ptrdiff_t>(p.mentions[objs[next_obj]].begin)
                                  : static_cast<std::ptrdiff_t>(p.tokens.size());
      meanInto(p.tokens, std::max(prev_end, b - kSpan), b, f);
      meanInto(p.tokens, e, std::min(next_begin, e + kSpan), f + d);
      meanInto(p.tokens, e - 1, e, f + 2 * d);
      if (auto t = nearest(b - 1, -1); t >= 0) meanInto(p.tokens, t, t + 1, f + 3 * d);
      if (auto t = nearest(e, 1); t >= 0) meanInto(p.tokens, t, t + 1, f + 4 * d);
      float* x = f + kVectors * d;
      x[0] = small[i] ? 1.f : 0.f;
      x[1] = small[i] || m.room ? 0.f : 1.f;  // neither: a room
      x[2] = m.pseudo ? 1.f : 0.f;
      x[3] = !m.room && held && held->label == m.label ? 1.f : 0.f;
      x[4] = no > 1 ? std::min(1.f, static_cast<float>(k) / static_cast<float>(no - 1)) : 0.f;
      x[5] = k == 0 ? 1.f : 0.f;
      x[6] = next_obj >= no ? 1.f : 0.f;
      x[7] = static_cast<float>(no) / 8.f;
      x[12] = qualifiesRoom(p, i) ? 1.f : 0.f;
      for (std::size_t j : objs) {
        if (j == i) continue;
        const int slot = 8 + (small[j] ? 0 : 2) + (p.mentions[j].begin < m.begin ? 0 : 1);
        x[slot] = 1.f;
      }
    }
  }

  // Per token: its word vector (zero for punctuation and unknown words), then
  // whether it is in a mention of a small object (or the held one unnamed), of
  // a large one, of a room, begins a mention, is no word of the vocabulary, is
  // in a mention of an object named before ("the whisk" again: saidAgain).
  void tokenFeatures(const Part& p, const std::vector<bool>& small,
                     const std::set<std::string>& colours, Example& e) const {
    const int d = glove->dim();
    e.tokens = p.tokens.size();
    e.tok.assign(e.tokens * static_cast<std::size_t>(tokenDim()), 0.f);
    for (std::size_t k = 0; k < e.tokens; ++k) {
      float* f = e.tok.data() + k * static_cast<std::size_t>(tokenDim());
      const auto& t = p.tokens[k];
      const std::int64_t id = isPunctuation(t) ? -1 : glove->find(t);
      if (id >= 0) std::copy_n(glove->vector(static_cast<std::size_t>(id)), d, f);
      f[d + 4] = id < 0 && !isPunctuation(t) ? 1.f : 0.f;
    }
    e.spans.clear();
    for (std::size_t i = 0; i < p.mentions.size(); ++i) {
      const Mention& m = p.mentions[i];
      e.spans.emplace_back(m.begin, m.end);
      const bool again = saidAgain(p, i, colours);
      for (std::size_t k = m.begin; k < m.end && k < e.tokens; ++k) {
        float* f = e.tok.data() + k * static_cast<std::size_t>(tokenDim()) + d;
        f[m.room ? 2 : small[i] ? 0 : 1] = 1.f;
        f[3] = k == m.begin ? 1.f : 0.f;
        f[5] = again ? 1.f : 0.f;
      }
    }
  }

  // A part as the classifier reads it: the mentions' features and the tokens'.
  void encode(const Part& p, const World& w, Example& e) const {
    std::vector<bool> small(p.mentions.size());
    for (std::size_t i = 0; i < small.size(); ++i)
      small[i] = p.mentions[i].pseudo || (!p.mentions[i].room && isSmall(w, p.mentions[i].label));
    features(p, w, small, e.x);
    tokenFeatures(p, small, coloursOf(w), e);
  }

  // The role scores of every mention of `batch`, in order, by member `m`.
  torch::Tensor logits(const std::vector<const Example*>& batch, Member& m) const {
    std::int64_t t_max = 1, rows = 0;
    for (const auto* e : batch) {
      t_max = std::max<std::int64_t>(t_max, static_cast<std::int64_t>(e->tokens));
      rows += static_cast<std::int64_t>(e->spans.size());
    }
    const auto b = static_cast<std::int64_t>(batch.size());
    const std::int64_t td = tokenDim();
    auto tok = torch::zeros({b, t_max, td});
    auto pool = torch::zeros({rows, b * t_max});  // mean over each mention's tokens
    std::vector<float> x;
    x.reserve(static_cast<std::size_t>(rows * dim()));
    float* tp = tok.data_ptr<float>();
    float* pp = pool.data_ptr<float>();
    std::int64_t row = 0;
    for (std::int64_t i = 0; i < b; ++i) {
      const Example& e = *batch[static_cast<std::size_t>(i)];
      std::copy(e.tok.begin(), e.tok.end(), tp + i * t_max * td);
      x.insert(x.end(), e.x.begin(), e.x.end());
      for (const auto& [a, z] : e.spans) {
        const auto n = static_cast<float>(std::max<std::size_t>(z - a, 1));
        for (std::size_t k = a; k < z && k < e.tokens; ++k)
          pp[row * b * t_max + i * t_max + static_cast<std::int64_t>(k)] = 1.f / n;
        ++row;
      }
    }
    auto xs = torch::from_blob(x.data(), {rows, dim()}, torch::kFloat32).clone();
    auto out = std::get<0>(m.context->forward(tok)).reshape({b * t_max, 2 * context_size});
    return m.net->forward(torch::cat({xs, pool.mm(out)}, 1));
  }

  // The members' role probabilities, averaged.
  torch::Tensor probabilities(const std::vector<const Example*>& batch) const {
    torch::NoGradGuard ng;
    torch::Tensor p;
    for (auto& m : members) {
      auto q = torch::softmax(logits(batch, m), 1);
      p = p.defined() ? p + q : q;
    }
    return (p / static_cast<double>(members.size())).contiguous();
  }

  // Every task of the datasets, its mentions featurised and classed.
  std::vector<Example> examples(const std::vector<std::string>& datasets) const;

  // Adds a member, its weights drawn from torch's generator.
  Member& addMember() {
    Member m;
    m.net = torch::nn::Sequential(torch::nn::Linear(dim() + 2 * context_size, hidden),
                                  torch::nn::ReLU(),
                                  torch::nn::Linear(hidden, static_cast<std::int64_t>(kRoles)));
    m.context = torch::nn::GRU(
        torch::nn::GRUOptions(tokenDim(), context_size).batch_first(true).bidirectional(true));
    members.push_back(std::move(m));
    return members.back();
  }
  static std::vector<torch::Tensor> parameters(const Member& m) {
    auto p = m.net->parameters();
    for (auto& t : m.context->parameters()) p.push_back(t);
    return p;
  }
  void train(bool on) const {
    for (auto& m : members) {
      m.net->train(on);
      m.context->train(on);
    }
  }
};

namespace {

// Where a node is: the centre of its box (a DSG scene's position is its
// position, then its box's centre and dimensions: engine/dsg_json.h), else its
// position; nullopt where the scene has no geometry (GRID files).
std::optional<std::array<double, 3>> centreOf(const engine::Node& n) {
  const auto& x = n.position;
  if (x.size() >= 6) return std::array<double, 3>{x[3], x[4], x[5]};
  if (x.size() >= 3) return std::array<double, 3>{x[0], x[1], x[2]};
  return std::nullopt;
}

// The volume of a node's box; nullopt without one.
std::optional<double> volumeOf(const engine::Node& n) {
  const auto& x = n.position;
  if (x.size() >= 9) return x[6] * x[7] * x[8];
  return std::nullopt;
}

double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

std::optional<NodeId> ground(const Mention& m, const Part& p, const World& w,
                             std::optional<NodeId> avoid = std::nullopt, int depth = 0);

// The room that the last room mention before mention `at` names (of label
// `label`; any where empty): "that same bathroom", "in that same room".
std::optional<NodeId> roomNamedBefore(const Part& p, const World& w, std::size_t at,
                                      const std::string& label, int depth) {
  for (std::size_t j = at; j-- > 0;)
    if (p.mentions[j].room && (label.empty() || p.mentions[j].label == label))
      return ground(p.mentions[j], p, w, std::nullopt, depth + 1);
  return std::nullopt;
}

// Points for each of several candidates of a mention from what the words
// say of them besides their label (the scores of ground below):
//  * the room it is in, said after it: "the towel rail in the bathroom with
//    the bathtub", "the closet in that same room" (ground's room), +3;
//  * nearness to the next object named, "the lamp next to the small table",
//    "the chair at the big table" (by the scene's geometry: those about as
//    near as the nearest; without it, the same room), +3; "isn't near",
//    "away from": the farthest, +3;
//  * size, "the small table", "the larger chair at the big table": the
//    smallest or largest box, among the near ones where a nearness is said,
//    +3;
//  * "the far lamp", "the corner lamp", "the lamp in the far corner": the one
//    farthest from the scene's other objects, +3;
//  * "that table", "the same table": the one its label's previous mention
//    names, +3; "the other lamp": any other, +3.
std::vector<int> qualifierPoints(const std::vector<const engine::Node*>& cand, const Mention& m,
                                 const Part& p, const World& w, int depth) {
  std::vector<int> pts(cand.size(), 0);
  const auto& t = p.tokens;
  const std::size_t at = indexOf(p, m);
  // The next mentions after m: a room, then an object said "with" it.
  const Mention* room = nullptr;
  const Mention* relatum = nullptr;
  std::size_t relatum_at = 0;
  for (std::size_t j = at + 1; j < p.mentions.size(); ++j) {
    const Mention& o = p.mentions[j];
    if (o.begin > m.end + 6) break;
    if (o.room) {
      if (!room) room = &o;
      continue;
    }
    if (!o.pseudo && !relatum) relatum = &o, relatum_at = j;
    break;
  }
  // The room it is in, said after it ("the towel in the bathroom with the
  // shower stall", "the closet in that same room"); not where it goes ("to
  // the kitchen").
  std::optional<NodeId> in_room;
  if (depth < 2) {
    const std::size_t said_to = room ? room->begin : std::min(m.end + 5, t.size());
    const bool in = anyOf(t, m.end, said_to, {"in", "inside", "from", "of"}) &&
                    !anyOf(t, m.end, said_to, {"to", "into", "onto", "toward", "towards"});
    if (in && room) {
      in_room = ground(*room, p, w, std::nullopt, depth + 1);
    } else if (in && anyOf(t, m.end, said_to, {"room"}) &&
               anyOf(t, m.end, said_to, {"same", "that"})) {
      in_room = roomNamedBefore(p, w, at, "", depth);
    }
  }
  if (in_room)
    for (std::size_t c = 0; c < cand.size(); ++c)
      if (w.scene.roomOf(cand[c]->id) == in_room) pts[c] += 3;
  if (room && relatum && qualifiesRoom(p, relatum_at))
    relatum = nullptr;  // the room's qualifier, not a neighbour
  std::vector<std::optional<std::array<double, 3>>> at_(cand.size());
  bool geometry = true;
  for (std::size_t c = 0; c < cand.size(); ++c)
    geometry &= (at_[c] = centreOf(*cand[c])).has_value();
  // Nearness to the relatum: the words between m and it say how.
  std::vector<bool> near(cand.size(), true);
  if (relatum && depth < 2 && relatum->label != m.label) {
    const bool said_near = anyOf(t, m.end, relatum->begin,
                                 {"next", "by", "beside", "near", "at", "close", "nearest",
                                  "closest", "alongside", "against"});
    const bool said_far =
        anyOf(t, m.end, relatum->begin,
              {"away", "far", "farthest", "furthest", "not", "n't"});  // "isn't": is n't
    const auto r =
        (said_near || said_far) ? ground(*relatum, p, w, std::nullopt, depth + 1) : std::nullopt;
    const engine::Node* rn = r && *r != engine::kHeldNode ? w.scene.findNode(*r) : nullptr;
    if (rn) {
      const auto rc = centreOf(*rn);
      if (geometry && rc) {
        std::vector<double> d(cand.size());
        for (std::size_t c = 0; c < cand.size(); ++c) d[c] = distance(*at_[c], *rc);
        const double lo = *std::min_element(d.begin(), d.end());
        if (said_far) {
          pts[static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin())] += 3;
        } else {
          // All about as near as the nearest ("the chairs at the big table"):
          // a size word, below, tells them apart.
          for (std::size_t c = 0; c < cand.size(); ++c) {
            near[c] = d[c] <= 2 * lo + 0.5;
            if (near[c]) pts[c] += 3;
          }
        }
      } else if (!said_far) {
        const auto rr = w.scene.roomOf(rn->id);
        for (std::size_t c = 0; c < cand.size(); ++c)
          if (rr && w.scene.roomOf(cand[c]->id) == rr) pts[c] += 3;
      }
    }
  }
  // Size, said before the label.
  const std::size_t before = m.begin >= 4 ? m.begin - 4 : 0;
  bool small = false, big = false;
  for (std::size_t k = before; k < m.begin; ++k) {
    small |= sizeWord(t[k]) < 0;
    big |= sizeWord(t[k]) > 0;
  }
  if (small != big) {
    std::optional<std::size_t> best;
    std::optional<double> best_v;
    for (std::size_t c = 0; c < cand.size(); ++c) {
      const auto v = volumeOf(*cand[c]);
      if (!v || !near[c]) continue;
      if (!best_v || (small ? *v < *best_v : *v > *best_v)) best = c, best_v = v;
    }
    if (best) pts[*best] += 3;
  }
  // "That table", "the same table": the one its label named before; "the
  // other lamp", "another chair": not that one.
  const std::size_t just = m.begin >= 2 ? m.begin - 2 : 0;
  const bool same = anyOf(t, just, m.begin, {"that", "same", "this"});
  const bool other = anyOf(t, just, m.begin, {"other", "another"});
  if ((same || other) && depth < 2)
    for (std::size_t j = at; j-- > 0;) {
      const Mention& o = p.mentions[j];
      if (o.room || o.pseudo || o.label != m.label) continue;
      if (const auto before_node = ground(o, p, w, std::nullopt, depth + 1))
        for (std::size_t c = 0; c < cand.size(); ++c)
          if ((cand[c]->id == *before_node) == same) pts[c] += 3;
      break;
    }
  // Far, in a corner: the farthest from the other objects' middle.
  // "In the far corner" after it counts up to the next mention ("the lamp by
  // the small table goes on the big table, and the corner lamp ...": not the
  // big table's).
  const std::size_t next_at = at + 1 < p.mentions.size() ? p.mentions[at + 1].begin : t.size();
  const bool corner = anyOf(t, m.begin >= 2 ? m.begin - 2 : 0, m.begin, {"far", "corner"}) ||
                      anyOf(t, m.end, std::min(m.end + 4, next_at), {"corner"});
  if (corner && geometry) {
    std::array<double, 3> mid{0, 0, 0};
    int k = 0;
    for (const auto& x : w.scene.nodes())
      if (isObjectType(x) && x.label != m.label)
        if (auto c = centreOf(x)) {
          for (int i = 0; i < 3; ++i)
            mid[static_cast<std::size_t>(i)] += (*c)[static_cast<std::size_t>(i)];
          ++k;
        }
    if (k > 0) {
      for (auto& v : mid) v /= k;
      std::size_t best = 0;
      for (std::size_t c = 1; c < cand.size(); ++c)
        if (distance(*at_[c], mid) > distance(*at_[best], mid)) best = c;
      pts[best] += 3;
    }
  }
  return pts;
}

// The node a mention names in `w`: kHeldNode for the held object, else the
// node with its label; among several, the one whose colour is said just
// before the label, then the one whose room is named just before or after it
// or whose container after it, and not `avoid` (where a moved object already
// is) unless the words say so.
std::optional<NodeId> ground(const Mention& m, const Part& p, const World& w,
                             std::optional<NodeId> avoid, int depth) {
  const engine::Node* held = heldNode(w);
  if (m.pseudo) return engine::kHeldNode;
  if (m.room) {
    // A room. "That same bathroom": the one its label named before.
    const std::size_t at = indexOf(p, m);
    // "That same room" (the last word of a room's label alone): the last one named.
    const bool generic = m.end == m.begin + 1 && p.tokens[m.begin] == "room";
    if (depth < 2 && anyOf(p.tokens, m.begin >= 2 ? m.begin - 2 : 0, m.begin, {"same", "that"}))
      if (auto r = roomNamedBefore(p, w, at, generic ? "" : m.label, depth)) return r;
    // Of several with the label, the first that holds the object said with
    // it ("the bathroom with the shower stall"), else one the words name.
    std::set<std::string> named;
    if (qualifiesRoom(p, at + 1))
      named.insert(p.mentions[at + 1].label);
    else
      for (const auto& o : p.mentions)
        if (!o.room && !o.pseudo) named.insert(o.label);
    std::optional<NodeId> first;
    for (const auto& n : w.scene.nodes()) {
      if (n.blank() || n.type != engine::node_type::kRoom || n.label != m.label) continue;
      if (!first) first = n.id;
      for (const auto& x : w.scene.nodes())
        if (isObjectType(x) && named.count(x.label) && w.scene.roomOf(x.id) == n.id) return n.id;
    }
    return first;
  }
  std::vector<const engine::Node*> cand;
  for (const auto& n : w.scene.nodes())
    if (isObjectType(n) && n.label == m.label) cand.push_back(&n);
  if (held && held->label == m.label) {
    bool colour_matches_other = false;
    for (const auto* c : cand)
      for (std::size_t k = m.begin >= 2 ? m.begin - 2 : 0; k < m.begin; ++k)
        colour_matches_other |= !c->color.empty() && p.tokens[k] == c->color;
    if (!colour_matches_other) return engine::kHeldNode;
  }
  if (cand.empty()) return std::nullopt;
  if (cand.size() == 1) return cand.front()->id;
  auto said = [&](std::string_view word, std::size_t a, std::size_t b) {
    const auto toks = tokenize(word);
    if (toks.empty()) return false;
    for (std::size_t i = a; i + toks.size() <= std::min(b, p.tokens.size()); ++i)
      if (std::equal(toks.begin(), toks.end(), p.tokens.begin() + static_cast<std::ptrdiff_t>(i)))
        return true;
    return false;
  };
  const std::vector<int> points = qualifierPoints(cand, m, p, w, depth);
  const engine::Node* best = nullptr;
  int best_score = std::numeric_limits<int>::min();
  for (std::size_t ci = 0; ci < cand.size(); ++ci) {
    const auto* c = cand[ci];
    int score = points[ci];
    if (!c->color.empty() && said(c->color, m.begin >= 2 ? m.begin - 2 : 0, m.begin)) score += 4;
    if (auto r = w.scene.roomOf(c->id))
      if (const auto* rn = w.scene.findNode(*r);
          rn && (said(rn->label, m.end, m.end + 6) ||
                 said(rn->label, m.begin >= 3 ? m.begin - 3 : 0, m.begin)))
        score += 2;
    if (auto k = w.scene.containerOf(c->id))
      if (const auto* kn = w.scene.findNode(*k);
          kn && kn->type != engine::node_type::kRoom && said(kn->label, m.end, m.end + 6))
        score += 1;
    if (avoid && c->id == *avoid) score -= 3;  // a destination is not where the object is
    if (score > best_score) best = c, best_score = score;
  }
  return best->id;
}

// The object node of `start` that has uid `uid`: kHeldNode for the held one.
std::optional<NodeId> startNode(const World& start, engine::ObjectUid uid) {
  if (!uid) return std::nullopt;
  if (const engine::Node* h = heldNode(start); h && h->uid == uid) return engine::kHeldNode;
  for (const auto& n : start.scene.nodes())
    if (!n.blank() && n.uid == uid) return n.id;
  return std::nullopt;
}

// Adds fact f, dropping an earlier in or holds fact on the same object (a
// later part's word wins).
void putFact(engine::Goal& g, const engine::GoalFact& f) {
  if (f.kind == engine::FactKind::kIn || f.kind == engine::FactKind::kHolds)
    std::erase_if(g.facts, [&](const engine::GoalFact& o) {
      return (o.kind == engine::FactKind::kIn || o.kind == engine::FactKind::kHolds) &&
             o.object == f.object;
    });
  // The robot ends in one place: a later go-to replaces an earlier one.
  auto place = [](const engine::GoalFact& o) {
    return o.kind == engine::FactKind::kNear || o.kind == engine::FactKind::kRoom;
  };
  if (place(f)) std::erase_if(g.facts, place);
  g.facts.push_back(f);
}

// What a task's ground-truth subtasks do from `start`, walked once: the held
// object and the target of every place_to, the object held at the end (not
// the one held from the start), the target of a final move; as uids and
// labels.  referenceGoal makes facts of it, the trainer labels mentions by it.
struct Reference {
  struct Placed {
    engine::ObjectUid object = 0, target = 0;
    std::string label, target_label;
  };
  std::vector<Placed> placed;
  engine::ObjectUid fetched = 0, go_to = 0;
  std::string fetched_label, go_to_label;
  std::string go_to_room_label;  // the room of the final move's target
  // The containers closed at the start and open at the end (opened and left open).
  std::vector<std::pair<engine::ObjectUid, std::string>> opened;
};

Reference walkSubtasks(const World& start, const std::vector<engine::Subtask>& subtasks) {
  Reference r;
  World w = start;
  const engine::Subtask* last = nullptr;
  auto uidAt = [](const World& at, NodeId id) -> engine::ObjectUid {
    const engine::Node* n = at.scene.findNode(id);
    return n ? n->uid : 0;
  };
  for (const auto& s : subtasks) {
    if (s.action == engine::Action::kFinish) continue;
    if (s.action == engine::Action::kPlaceTo)
      if (const engine::Node* h = heldNode(w))
        r.placed.push_back({h->uid, uidAt(w, s.object), h->label, s.label});
    engine::apply(w, s, engine::profile("grid"), {.check_preconditions = false});
    last = &s;
  }
  const engine::Node* h0 = heldNode(start);
  if (const engine::Node* h = heldNode(w); h && !(h0 && h0->uid == h->uid)) {
    r.fetched = h->uid;
    r.fetched_label = h->label;
  }
  for (const auto& n : start.scene.nodes())
    if (!n.blank() && engine::stateMatches(n.state, "closed"))
      if (const engine::Node* e = w.scene.findNode(n.id);
          e && engine::stateMatches(e->state, "open"))
        r.opened.emplace_back(n.uid, n.label);
  if (last && last->action == engine::Action::kMove) {
    r.go_to = uidAt(w, last->object);
    r.go_to_label = last->label;
    if (auto room = w.scene.roomOf(last->object))
      if (const engine::Node* rn = w.scene.findNode(*room)) r.go_to_room_label = rn->label;
  }
  return r;
}

// The reader's goal for `ref`: facts over `start`'s node ids.
engine::Goal goalOf(const World& start, const Reference& ref) {
  engine::Goal g;
  for (const auto& p : ref.placed) {
    auto obj = startNode(start, p.object), tgt = startNode(start, p.target);
    if (obj && tgt && *tgt != engine::kHeldNode)
      putFact(g, {engine::FactKind::kIn, *obj, *tgt, "", -1});
  }
  if (auto obj = startNode(start, ref.fetched); obj && *obj != engine::kHeldNode)
    putFact(g, {engine::FactKind::kHolds, *obj, 0, "", -1});
  if (auto t = startNode(start, ref.go_to); t && *t != engine::kHeldNode)
    putFact(g, {engine::FactKind::kNear, *t, 0, "", -1});
  for (const auto& [uid, label] : ref.opened)
    if (auto c = startNode(start, uid); c && *c != engine::kHeldNode)
      putFact(g, {engine::FactKind::kState, *c, 0, "open", -1});
  return g;
}

// Whether goal `read` asks what the reference `ref` asks (over `start`): the
// same facts, a room go-to counting as the reference's move to an object of
// that room ("go to the kitchen" ends near one of its objects).
bool sameFacts(const engine::Goal& read, const engine::Goal& ref, const World& start) {
  auto key = [&](const engine::Goal& g, bool rooms) {
    std::set<std::tuple<int, NodeId, NodeId>> s;
    for (const auto& f : g.facts) {
      if (f.kind == engine::FactKind::kHandEmpty) continue;
      if (rooms && f.kind == engine::FactKind::kNear)
        if (auto room = start.scene.roomOf(f.object))
          if (std::any_of(read.facts.begin(), read.facts.end(), [&](const engine::GoalFact& r) {
                return r.kind == engine::FactKind::kRoom && r.object == *room;
              })) {
            s.emplace(static_cast<int>(engine::FactKind::kRoom), *room, 0);
            continue;
          }
      s.emplace(static_cast<int>(f.kind), f.object, f.target);
    }
    return s;
  };
  return key(read, false) == key(ref, true);
}

std::unique_ptr<GloveVectors> openGlove(const std::string& glove) {
  return GloveVectors::open(glove.empty() ? dataFiles().glove.string() : glove);
}

}  // namespace

engine::Goal referenceGoal(const World& start, const std::vector<engine::Subtask>& subtasks) {
  return goalOf(start, walkSubtasks(start, subtasks));
}

std::vector<Example> GoalReader::Impl::examples(const std::vector<std::string>& datasets) const {
  namespace grid = engine::grid;
  std::vector<Example> out;
  for (const auto& d : datasets) {
    for (int sc : grid::listScenes(d)) {
      auto bp = grid::readSceneGraph(grid::blueprintPath(d, sc));
      engine::assignBlueprintUids(bp);
      for (const auto& t : grid::readTasks(grid::tasksPath(d, sc))) {
        Example ex;
        ex.start.scene = grid::readSceneGraph(grid::stagePath(d, sc, t.id, 0, false));
        ex.start.robot = grid::readRobotGraph(grid::stagePath(d, sc, t.id, 0, true));
        engine::assignStageUids(ex.start, bp);
        ex.instruction = t.instruction;
        const Reference ref = walkSubtasks(ex.start, t.subtasks);
        ex.reference = goalOf(ex.start, ref);
        // The reference pairs in the order of the words: the moved object's
        // first mention after the previous pair, then its destination's; of
        // several mentions of a label, the first that names the node itself
        // ("from the red table to the blue table": the blue one) and tells no
        // room apart, else the first.
        const Part p = mentionsOf(t.instruction, ex.start, known());
        const std::size_t n = p.mentions.size();
        std::vector<Role> roles(n, kOther);
        std::size_t from = 0;
        for (const auto& placed : ref.placed) {
          auto first = [&](const std::string& label, engine::ObjectUid uid, std::size_t not_at) {
            const auto node = startNode(ex.start, uid);
            std::size_t by_label = n, qualifier = n;
            for (std::size_t i = from; i < n; ++i) {
              const Mention& m = p.mentions[i];
              if (m.room || m.label != label || roles[i] != kOther || i == not_at) continue;
              if (by_label == n) by_label = i;
              if (!node || ground(m, p, ex.start) != node) continue;
              // "The bedroom with the sofa bed ... on the sofa bed": the second.
              if (!qualifiesRoom(p, i)) return i;
              if (qualifier == n) qualifier = i;
            }
            return qualifier < n ? qualifier : by_label;
          };
          const std::size_t i = first(placed.label, placed.object, n);
          const std::size_t j = first(placed.target_label, placed.target, i);
          if (i >= n || j >= n || i == j) continue;  // not both named after the previous pair
          roles[i] = kMoved;
          roles[j] = kDestination;
          from = std::max(i, j) + 1;
        }
        auto lastOf = [&](const std::string& label, Role role, bool room) {
          for (std::size_t i = n; i-- > from;)
            if (p.mentions[i].label == label && p.mentions[i].room == room && roles[i] == kOther) {
              roles[i] = role;
              return true;
            }
          return false;
        };
        if (!ref.fetched_label.empty()) lastOf(ref.fetched_label, kFetched, false);
        for (const auto& o : ref.opened) lastOf(o.second, kOpened, false);
        // A go-to names its target, or only the target's room ("head into the
        // kitchen").
        if (!ref.go_to_label.empty() && !lastOf(ref.go_to_label, kGoto, false) &&
            !ref.go_to_room_label.empty())
          lastOf(ref.go_to_room_label, kGoto, true);
        ex.y.assign(roles.begin(), roles.end());
        encode(p, ex.start, ex);
        out.push_back(std::move(ex));
      }
    }
  }
  return out;
}

GoalReader::GoalReader() : impl_(std::make_unique<Impl>()) {}
GoalReader::~GoalReader() = default;
const std::string& GoalReader::path() const { return impl_->path; }

std::string GoalReader::defaultPath() { return (dataFiles().models / "goal-reader.pt").string(); }

std::unique_ptr<GoalReader> GoalReader::choose(const std::string& choice) {
  if (choice == "none") return nullptr;
  if (choice.empty() && !std::filesystem::exists(defaultPath())) return nullptr;
  return load(choice);
}

std::unique_ptr<GoalReader> GoalReader::load(const std::string& path, const std::string& glove) {
  const std::string p = path.empty() ? defaultPath() : path;
  if (!std::filesystem::exists(p))
    throw Error(Code::kNotFound,
                fmt::format("goal reader {} not found (sgdb train --goal-reader makes one)", p));
  std::unique_ptr<GoalReader> r(new GoalReader());
  auto& im = *r->impl_;
  im.path = p;
  im.glove = openGlove(glove);
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(p);
    c10::IValue format, glove_id, hidden, context, count;
    ar.read("meta.format", format);
    if (!format.isString() || format.toStringRef() != kFormat)
      throw Error(Code::kModel, fmt::format("{} is not an sgdb goal reader ({})", p, kFormat));
    ar.read("meta.glove", glove_id);
    ar.read("meta.hidden", hidden);
    ar.read("meta.context", context);
    ar.read("meta.members", count);
    if (glove_id.toStringRef() != im.glove->id())
      throw Error(Code::kModel, fmt::format("{}: trained with word vectors {}, but {} was loaded",
                                            p, glove_id.toStringRef(), im.glove->id()));
    im.hidden = static_cast<int>(hidden.toInt());
    im.context_size = static_cast<int>(context.toInt());
    for (std::int64_t k = 0; k < count.toInt(); ++k) {
      auto& m = im.addMember();
      torch::serialize::InputArchive params, ctx;
      ar.read(fmt::format("net.{}", k), params);
      m.net->load(params);
      ar.read(fmt::format("context.{}", k), ctx);
      m.context->load(ctx);
    }
    if (im.members.empty()) throw Error(Code::kModel, fmt::format("{}: no classifier", p));
  } catch (const c10::Error& e) {
    throw Error(Code::kModel,
                fmt::format("{} is not a readable goal reader: {}", p, e.what_without_backtrace()));
  }
  im.train(false);
  return r;
}

GoalReaderSummary GoalReader::train(const std::vector<std::string>& datasets,
                                    const std::string& out, const GoalReaderOptions& o,
                                    const std::string& glove) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.members < 1)
    throw Error(Code::kInvalidArgument,
                fmt::format("goal reader: members must be at least 1, not {}", o.members));
  GoalReader r;
  auto& im = *r.impl_;
  im.glove = openGlove(glove);
  im.hidden = o.hidden;
  std::vector<Example> ex = im.examples(datasets);
  if (ex.empty()) throw Error(Code::kInvalidArgument, "goal reader: the datasets hold no task");
  std::vector<std::size_t> order(ex.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(o.seed);
  std::shuffle(order.begin(), order.end(), rng);
  const auto n_val = static_cast<std::size_t>(o.val_fraction * static_cast<double>(ex.size()));
  std::vector<std::size_t> val(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n_val));
  std::vector<std::size_t> tr(order.begin() + static_cast<std::ptrdiff_t>(n_val), order.end());
  // Batches of whole parts (the context reads each part whole); parts without
  // a mention teach nothing.
  std::erase_if(tr, [&](std::size_t i) { return ex[i].y.empty(); });
  auto labels = [&](const std::vector<const Example*>& b) {
    std::vector<std::int64_t> y;
    for (const auto* e : b) y.insert(y.end(), e->y.begin(), e->y.end());
    return torch::from_blob(y.data(), {static_cast<std::int64_t>(y.size())}, torch::kInt64).clone();
  };
  // Member k: weights and batch order from seed + k (member 0 as a reader of
  // one member trained with the seed).
  const std::size_t batch = 32;
  for (int k = 0; k < o.members; ++k) {
    torch::manual_seed(o.seed + static_cast<std::uint64_t>(k));
    auto& m = im.addMember();
    std::mt19937_64 order_rng(o.seed + static_cast<std::uint64_t>(k));
    std::mt19937_64& batches = k == 0 ? rng : order_rng;
    torch::optim::Adam opt(Impl::parameters(m), torch::optim::AdamOptions(o.lr));
    for (int ep = 0; ep < o.epochs; ++ep) {
      im.train(true);
      std::shuffle(tr.begin(), tr.end(), batches);
      for (std::size_t b = 0; b < tr.size(); b += batch) {
        std::vector<const Example*> part;
        for (std::size_t j = b; j < std::min(tr.size(), b + batch); ++j) part.push_back(&ex[tr[j]]);
        opt.zero_grad();
        auto loss = torch::nn::functional::cross_entropy(im.logits(part, m), labels(part));
        loss.backward();
        opt.step();
      }
    }
  }
  im.train(false);
  // Mentions classed right, and mentions, of the parts `ids`.
  auto acc = [&](const std::vector<std::size_t>& ids) {
    torch::NoGradGuard ng;
    std::int64_t right = 0, rows = 0;
    for (std::size_t b = 0; b < ids.size(); b += 256) {
      std::vector<const Example*> part;
      for (std::size_t k = b; k < std::min(ids.size(), b + 256); ++k)
        if (!ex[ids[k]].y.empty()) part.push_back(&ex[ids[k]]);
      if (part.empty()) continue;
      const auto y = labels(part);
      right += im.probabilities(part).argmax(1).eq(y).sum().item<std::int64_t>();
      rows += y.numel();
    }
    return std::make_pair(right, rows);
  };
  GoalReaderSummary s;
  s.out = out;
  s.tasks = static_cast<std::int64_t>(ex.size());
  const auto [tr_right, tr_rows] = acc(tr);
  const auto [val_right, val_rows] = acc(val);
  s.mentions = tr_rows + val_rows;
  s.train_acc = tr_rows ? static_cast<double>(tr_right) / static_cast<double>(tr_rows) : 0.0;
  s.val_acc = val_rows ? static_cast<double>(val_right) / static_cast<double>(val_rows) : 0.0;
  std::size_t same = 0;
  for (auto i : val)
    same += sameFacts(r.read(ex[i].instruction, ex[i].start), ex[i].reference, ex[i].start);
  s.val_goal_acc = val.empty() ? 0.0 : static_cast<double>(same) / static_cast<double>(val.size());
  torch::serialize::OutputArchive ar;
  for (std::size_t k = 0; k < im.members.size(); ++k) {
    torch::serialize::OutputArchive params, ctx;
    im.members[k].net->save(params);
    ar.write(fmt::format("net.{}", k), params);
    im.members[k].context->save(ctx);
    ar.write(fmt::format("context.{}", k), ctx);
  }
  ar.write("meta.members", c10::IValue(static_cast<std::int64_t>(im.members.size())));
  ar.write("meta.context", c10::IValue(static_cast<std::int64_t>(im.context_size)));
  ar.write("meta.format", c10::IValue(std::string(kFormat)));
  ar.write("meta.glove", c10::IValue(im.glove->id()));
  ar.write("meta.hidden", c10::IValue(static_cast<std::int64_t>(im.hidden)));
  ar.save_to(out);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

GoalReaderSummary GoalReader::evaluate(
    const std::vector<std::string>& datasets,
    const std::function<void(const std::string&, const std::string&, const std::string&)>& mismatch)
    const {
  const auto t0 = std::chrono::steady_clock::now();
  const auto ex = impl_->examples(datasets);
  GoalReaderSummary s;
  s.tasks = static_cast<std::int64_t>(ex.size());
  std::int64_t right = 0, same = 0;
  for (const auto& e : ex) {
    const auto rows = e.y.size();
    s.mentions += static_cast<std::int64_t>(rows);
    if (rows) {
      const auto pr = impl_->probabilities({&e}).argmax(1);
      for (std::size_t i = 0; i < rows; ++i)
        right += pr[static_cast<std::int64_t>(i)].item<std::int64_t>() == e.y[i];
    }
    const engine::Goal g = read(e.instruction, e.start);
    if (sameFacts(g, e.reference, e.start)) {
      ++same;
    } else if (mismatch) {
      mismatch(e.instruction, g.str(e.start), e.reference.str(e.start));
    }
  }
  s.val_acc = s.mentions ? static_cast<double>(right) / static_cast<double>(s.mentions) : 0.0;
  s.val_goal_acc = s.tasks ? static_cast<double>(same) / static_cast<double>(s.tasks) : 0.0;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

engine::Goal GoalReader::read(std::string_view instruction, const World& w) const {
  const auto& im = *impl_;
  engine::Goal g;
  const Part p = mentionsOf(instruction, w, im.known());
  if (p.mentions.empty()) return g;
  Example e;
  im.encode(p, w, e);
  const auto prob = im.probabilities({&e});
  const float* pp = prob.data_ptr<float>();
  auto pr = [&](std::size_t i, Role r) {
    return static_cast<double>(pp[i * static_cast<std::size_t>(kRoles) + r]);
  };
  // A moved object's destination is the likeliest destination among the
  // mentions after it, up to the next moved object ("take the cup to the
  // desk"); where there is none, among those before it, back to the previous
  // moved object ("go to the desk and put the cup there").
  const std::size_t n = p.mentions.size();
  std::vector<std::optional<NodeId>> node(n);
  for (std::size_t i = 0; i < n; ++i) node[i] = ground(p.mentions[i], p, w);
  // The roles a mention's node can take: only a small object (or the one in
  // hand) is moved or fetched, only a large one is a destination, only a
  // closed container is opened; the held object is only moved.
  auto feasible = [&](std::size_t i, Role r) {
    if (r == kOther || !node[i]) return true;
    if (*node[i] == engine::kHeldNode) return r == kMoved;
    const engine::Node* nd = w.scene.findNode(*node[i]);
    if (!nd) return true;
    const bool small = nd->type == engine::node_type::kSmall;
    switch (r) {
      case kMoved:
      case kFetched:
        return small;
      case kDestination:
        return !small;
      case kOpened:
        return !small && engine::stateMatches(nd->state, "closed");
      default:
        return true;
    }
  };
  // Pairs each moved object of `role` with its destination (pair[i], and
  // shared[i] where it shares the next moved object's: "move the plum and the
  // pear to the desk"); whether every moved object has one and every
  // destination is some moved object's.
  auto isDestination = [&](const std::vector<Role>& role, std::size_t j) {
    return role[j] == kDestination && !p.mentions[j].room && node[j] &&
           *node[j] != engine::kHeldNode;
  };
  struct Pairing {
    std::vector<std::optional<std::size_t>> pair;
    std::vector<bool> shared, used;
    std::vector<std::size_t> moved;
    bool whole = true;
  };
  auto pairUp = [&](const std::vector<Role>& role) {
    Pairing q{std::vector<std::optional<std::size_t>>(n),
              std::vector<bool>(n, false),
              std::vector<bool>(n, false),
              {},
              true};
    for (std::size_t i = 0; i < n; ++i)
      if (role[i] == kMoved && node[i]) q.moved.push_back(i);
    auto best = [&](std::size_t a, std::size_t b) -> std::optional<std::size_t> {
      std::optional<std::size_t> d;
      for (std::size_t j = a; j < b; ++j)
        if (!q.used[j] && isDestination(role, j) &&
            (!d || pr(j, kDestination) > pr(*d, kDestination)))
          d = j;
      return d;
    };
    const auto& mv = q.moved;
    for (std::size_t k = 0; k < mv.size(); ++k) {
      const std::size_t i = mv[k];
      const std::size_t next = k + 1 < mv.size() ? mv[k + 1] : n;
      auto d = best(i + 1, next);
      if (!d) d = best(k > 0 ? mv[k - 1] + 1 : 0, i);
      if (!d && k + 1 < mv.size() && p.mentions[next].begin <= p.mentions[i].end + 3) {
        d = best(next + 1, k + 2 < mv.size() ? mv[k + 2] : n);
        q.shared[i] = d.has_value();
      }
      q.pair[i] = d;
      if (d && !q.shared[i]) q.used[*d] = true;
      q.whole = q.whole && d.has_value();
    }
    for (std::size_t j = 0; j < n; ++j) q.whole = q.whole && (!isDestination(role, j) || q.used[j]);
    return q;
  };
  // The roles read: of the assignments of likely, feasible roles to the
  // mentions, the likeliest (product of the probabilities) in which every moved
  // object has a destination and every destination a moved object; a room is
  // only gone to, named as any target.  Where none is whole, each mention's
  // likeliest role.
  std::vector<std::vector<Role>> options(n);
  std::vector<Role> role(n, kOther);
  for (std::size_t i = 0; i < n; ++i) {
    double best = pr(i, kOther);
    for (Role r : {kMoved, kDestination, kFetched, kGoto, kOpened})
      if (feasible(i, r) && pr(i, r) > best) role[i] = r, best = pr(i, r);
    if (p.mentions[i].room) role[i] = pr(i, kOther) < 0.5 ? kGoto : kOther;
    options[i].push_back(role[i]);
    if (!p.mentions[i].room)
      for (Role r : {kOther, kMoved, kDestination, kFetched, kGoto, kOpened})
        if (r != role[i] && feasible(i, r) && pr(i, r) >= 0.05) options[i].push_back(r);
  }
  constexpr std::size_t kMaxAssignments = 1u << 13;  // beyond: each mention's likeliest
  std::size_t combos = 1;
  for (const auto& o : options) combos = std::min(combos * o.size(), kMaxAssignments);
  if (combos < kMaxAssignments) {
    std::optional<double> best_score;
    std::vector<Role> best_role, r(n);
    for (std::size_t c = 0; c < combos; ++c) {
      std::size_t x = c;
      double score = 0;
      for (std::size_t i = 0; i < n; ++i) {
        r[i] = options[i][x % options[i].size()];
        x /= options[i].size();
        score += std::log(std::max(pr(i, r[i]), 1e-9));
      }
      if ((!best_score || score > *best_score) && pairUp(r).whole)
        best_score = score, best_role = r;
    }
    if (best_score) role = best_role;
  }
  const Pairing q = pairUp(role);
  // Facts in the order of the words (GoalFact::part numbers them).
  std::vector<std::pair<std::size_t, engine::GoalFact>> facts;
  for (const std::size_t i : q.moved) {
    const auto d = q.pair[i];
    const bool shared = q.shared[i];
    if (d) {
      std::optional<NodeId> where;
      if (*node[i] != engine::kHeldNode) where = w.scene.containerOf(*node[i]);
      const auto target = ground(p.mentions[*d], p, w, where);
      if (target && *target != *node[i]) {
        facts.push_back({i, {engine::FactKind::kIn, *node[i], *target, "", -1}});
        // "Both lamps", "all the cups": every object of the label goes there.
        const Mention& m = p.mentions[i];
        if (m.plural && anyOf(p.tokens, m.begin >= 3 ? m.begin - 3 : 0, m.begin,
                              {"both", "all", "two", "three"}))
          for (const auto& x : w.scene.nodes())
            if (x.type == engine::node_type::kSmall && x.label == m.label && x.id != *node[i] &&
                x.id != *target)
              facts.push_back({i, {engine::FactKind::kIn, x.id, *target, "", -1}});
        continue;
      }
      if (!shared) continue;
    }
    // Moved with nowhere to go: fetched or gone to, whichever the words make
    // likelier ("get the plum out of the cupboard" ends holding it).
    role[i] = pr(i, kGoto) > pr(i, kFetched) ? kGoto : kFetched;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (node[i] && *node[i] != engine::kHeldNode) {
      if (role[i] == kFetched)
        facts.push_back({i, {engine::FactKind::kHolds, *node[i], 0, "", -1}});
      if (role[i] == kOpened)
        facts.push_back({i, {engine::FactKind::kState, *node[i], 0, "open", -1}});
      if (role[i] == kGoto)
        facts.push_back({i,
                         {p.mentions[i].room ? engine::FactKind::kRoom : engine::FactKind::kNear,
                          *node[i], 0, "", -1}});
    }
  std::stable_sort(facts.begin(), facts.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  int goal_no = 0;
  for (auto& [at, f] : facts) {
    f.part = goal_no++;
    putFact(g, f);
  }
  return g;
}

}  // namespace sgdb::planner
