#include "datagen/realiser.h"

#include <algorithm>
#include <cctype>
#include <functional>
#include <map>
#include <mutex>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "datagen/grammar.h"
#include "datagen/template.h"
#include "datagen/vocabulary.h"
#include "engine/error.h"

namespace sgdb::datagen {

using tmpl::collectRoles;
using tmpl::Expander;
using tmpl::tidy;

namespace {

// ---- Referring expressions ---------------------------------------------------

bool isObject(const Node& n) {
  return !n.blank() && (n.type == node_type::kLarge || n.type == node_type::kSmall);
}

const std::unordered_set<std::string>& containsLabels() {
  static const std::unordered_set<std::string> s = [] {
    std::unordered_set<std::string> s;
    for (auto d : vocab::domains())
      for (const auto& k : vocab::largeKinds(d))
        if (k.contains) s.emplace(k.label);
    return s;
  }();
  return s;
}

// Objects lie *in* n (openable, or a basket / box ...).
bool holdsInside(const Node& n) {
  for (const auto& op : n.operations)
    if (op.find("_open") != std::string::npos) return true;
  return containsLabels().count(n.label) != 0;
}

std::string roomLabel(const SceneGraph& g, NodeId id) {
  auto r = g.roomOf(id);
  if (!r) return {};
  const Node* n = g.findNode(*r);
  return n ? n->label : std::string();
}

// Whether room `room` holds a large object labelled `landmark` directly.
bool roomHas(const SceneGraph& g, NodeId room, const std::string& landmark) {
  for (NodeId c : g.contentsOf(room)) {
    const Node* cn = g.findNode(c);
    if (cn && isObject(*cn) && cn->label == landmark) return true;
  }
  return false;
}

bool roomMatches(const SceneGraph& g, NodeId room, const std::string& label,
                 const std::string& landmark) {
  const Node* n = g.findNode(room);
  return n && n->type == node_type::kRoom && n->label == label &&
         (landmark.empty() || roomHas(g, room, landmark));
}

bool matches(const World& w, const Node& n, const Reference& r) {
  if (r.is_room) return roomMatches(w.scene, n.id, r.label, r.room_landmark);
  if (!isObject(n) || n.label != r.label) return false;
  if (!r.color.empty() && n.color != r.color) return false;
  if (!r.room.empty()) {
    auto room = w.scene.roomOf(n.id);
    if (!room || !roomMatches(w.scene, *room, r.room, r.room_landmark)) return false;
  }
  if (!r.container_label.empty()) {
    auto c = w.scene.containerOf(n.id);
    const Node* cn = c ? w.scene.findNode(*c) : nullptr;
    if (!cn || !isObject(*cn) || cn->label != r.container_label || cn->color != r.container_color)
      return false;
    if (!r.container_room.empty() && roomLabel(w.scene, cn->id) != r.container_room) return false;
  }
  return true;
}

std::string referenceText(const Reference& r, const World& w0) {
  std::string t = r.color.empty() ? r.label : r.color + " " + r.label;
  if (!r.room.empty()) t += (r.room == "balcony" ? " on the " : " in the ") + r.room;
  if (!r.room_landmark.empty()) t += " with the " + r.room_landmark;
  if (!r.container_label.empty()) {
    auto c = w0.scene.containerOf(r.node);
    const Node* cn = c ? w0.scene.findNode(*c) : nullptr;
    t += (cn && holdsInside(*cn)) ? " in the " : " on the ";
    t += (r.container_color.empty() ? "" : r.container_color + " ") + r.container_label;
    if (!r.container_room.empty()) t += " in the " + r.container_room;
  }
  return t;
}

// "cup on the desk" -> "cup that is on the desk" (or "that's", "which is",
// "sitting", "lying"): the first qualifier after position `from` as a
// relative clause.
std::string relativeClause(const std::string& text, std::size_t from, Rng& rng) {
  for (const char* prep : {" on the ", " in the "}) {
    const std::size_t at = text.find(prep, from);
    if (at == std::string::npos) continue;
    static const char* const kWho[] = {" that is", " that's", " which is", " that is",
                                       " sitting", " lying",  " that's"};
    const std::string word = std::string(kWho[rng.below(std::size(kWho))]);
    return text.substr(0, at) + word + text.substr(at);
  }
  return text;
}

// "cup on the desk" -> "cup by the desk" (or "next to", "beside", "near",
// "at"): the first support qualifier after position `from` said as nearness.
std::string nearnessClause(const std::string& text, std::size_t from, Rng& rng) {
  const std::size_t at = text.find(" on the ", from);
  if (at == std::string::npos) return text;
  static const char* const kNear[] = {" by the ",   " next to the ", " beside the ",
                                      " near the ", " at the ",      " right by the "};
  return text.substr(0, at) + kNear[rng.below(std::size(kNear))] + text.substr(at + 8);
}

class Describer {
 public:
  Describer(const std::vector<World>& stages, const RealiserOptions& opt, Rng& rng)
      : stages_(stages), opt_(opt), rng_(rng) {}

  // `plain`: add no optional qualifier (the clause names the container anyway).
  std::optional<Reference> describe(char role, NodeId id, int use_stage, bool plain = false) {
    const World& w0 = stages_.front();
    const Node* x = w0.scene.findNode(id);
    if (!x || !isObject(*x)) return std::nullopt;
    const int last = std::clamp(use_stage, 0, static_cast<int>(stages_.size()) - 1);
    auto unique = [&](const Reference& r) {
      for (int s = 0; s <= last; ++s) {
        const World& w = stages_[s];
        const Node* self = w.scene.findNode(id);
        if (!self || !matches(w, *self, r)) return false;
        for (const auto& n : w.scene.nodes())
          if (n.id != id && matches(w, n, r)) return false;
      }
      return true;
    };
    Reference base;
    base.role = role;
    base.node = id;
    base.first_stage = 0;
    base.last_stage = last;
    base.color = x->color;
    base.label = x->label;
    const std::string room = roomLabel(w0.scene, id);
    std::vector<Reference> levels;
    levels.push_back(base);
    if (!room.empty()) {
      Reference r = base;
      r.room = room;
      levels.push_back(r);
      if (auto lm = landmark(w0.scene, *w0.scene.roomOf(id))) {
        r.room_landmark = *lm;
        levels.push_back(r);
      }
    }
    auto c = w0.scene.containerOf(id);
    const Node* cn = c ? w0.scene.findNode(*c) : nullptr;
    const bool has_container = x->type == node_type::kSmall && cn && isObject(*cn);
    if (has_container) {
      Reference r = base;
      r.container_color = cn->color;
      r.container_label = cn->label;
      levels.push_back(r);
      r.container_room = roomLabel(w0.scene, cn->id);
      if (!r.container_room.empty()) levels.push_back(r);
    }
    std::optional<Reference> chosen;
    for (const auto& r : levels)
      if (unique(r)) {
        chosen = r;
        break;
      }
    if (!chosen) return std::nullopt;
    const bool minimal_is_base = chosen->room.empty() && chosen->container_label.empty();
    if (minimal_is_base && !plain) {
      if (levels.size() > 1 && !levels[1].room.empty() && rng_.chance(opt_.extra_room)) {
        chosen = levels[1];
      } else if (has_container && rng_.chance(opt_.extra_container)) {
        for (const auto& r : levels)
          if (!r.container_label.empty() && unique(r)) {
            chosen = r;
            break;
          }
      } else if (rng_.chance(opt_.label_only)) {
        Reference r = base;
        r.color.clear();
        if (unique(r)) chosen = r;
      }
    }
    chosen->text = referenceText(*chosen, w0);
    if (!chosen->room_landmark.empty() && rng_.chance(0.4)) {
      const std::size_t at = chosen->text.find(" with the ");
      chosen->text.replace(at, 10, rng_.chance(0.5) ? " that has the " : " with a ");
    }
    if (opt_.nearness > 0 && !chosen->container_label.empty() && rng_.chance(opt_.nearness))
      chosen->text =
          nearnessClause(chosen->text, chosen->label.size() + chosen->color.size(), rng_);
    // A large object said by another of its room ("the chair by the table";
    // without geometry, near is the same room), where nothing else qualifies it.
    if (opt_.nearness > 0 && x->type == node_type::kLarge && chosen->room.empty() &&
        rng_.chance(opt_.nearness / 2)) {
      std::vector<const Node*> others;
      const auto r = w0.scene.roomOf(id);
      for (const auto& n : w0.scene.nodes())
        if (n.id != id && n.type == node_type::kLarge && n.label != x->label && r &&
            w0.scene.roomOf(n.id) == r)
          others.push_back(&n);
      if (!others.empty()) {
        static const char* const kBy[] = {" by the ", " next to the ", " beside the ", " at the ",
                                          " near the "};
        const Node* o = others[rng_.below(others.size())];
        chosen->text += kBy[rng_.below(std::size(kBy))] + sizeWord() + o->label;
      }
    }
    if (opt_.relative > 0 && (!chosen->room.empty() || !chosen->container_label.empty()) &&
        rng_.chance(opt_.relative))
      chosen->text =
          relativeClause(chosen->text, chosen->label.size() + chosen->color.size(), rng_);
    if (opt_.size_words > 0) chosen->text = sizeWord(2) + chosen->text;
    return chosen;
  }

  // With RealiserOptions::size_words, a size word and a space, with
  // probability `p` / 2 times size_words ("" otherwise): people say "the
  // small table" where the generator's scenes have no sizes to tell.
  std::string sizeWord(double p = 1) const {
    if (opt_.size_words <= 0 || !rng_.chance(p / 2 * opt_.size_words)) return "";
    static const char* const kSizes[] = {"small ",   "big ",    "large ",  "little ", "tall ",
                                         "smaller ", "bigger ", "larger ", "low ",    "huge "};
    return kSizes[rng_.below(std::size(kSizes))];
  }

  // A room: "kitchen", or "bathroom with the bathtub" where the label is not
  // unique; nullopt when neither picks it out.
  std::optional<Reference> describeRoom(char role, NodeId id) {
    const World& w0 = stages_.front();
    const Node* x = w0.scene.findNode(id);
    if (!x || x->type != node_type::kRoom || x->label.empty()) return std::nullopt;
    Reference r;
    r.role = role;
    r.node = id;
    r.label = x->label;
    r.is_room = true;
    if (!uniqueRoom(w0.scene, r)) {
      auto lm = landmark(w0.scene, id);
      if (!lm) return std::nullopt;
      r.room_landmark = *lm;
      if (!uniqueRoom(w0.scene, r)) return std::nullopt;
    }
    r.text = r.label;
    if (!r.room_landmark.empty())
      r.text += std::string(rng_.chance(0.5) ? " with the " : " that has the ") + r.room_landmark;
    return r;
  }

 private:
  static bool uniqueRoom(const SceneGraph& g, const Reference& r) {
    int n = 0;
    for (const auto& node : g.nodes())
      if (roomMatches(g, node.id, r.label, r.room_landmark)) ++n;
    return n == 1;
  }

  // A large object's label that room `room` holds and no other room of the
  // same label does; nullopt when the room label is unique in the scene (no
  // landmark needed) or no such label exists.  The first such label in node
  // order, so that the choice does not draw from the PRNG.
  static std::optional<std::string> landmark(const SceneGraph& g, NodeId room) {
    const Node* rn = g.findNode(room);
    if (!rn) return std::nullopt;
    std::vector<NodeId> twins;
    for (const auto& n : g.nodes())
      if (n.id != room && n.type == node_type::kRoom && n.label == rn->label) twins.push_back(n.id);
    if (twins.empty()) return std::nullopt;
    for (NodeId c : g.contentsOf(room)) {
      const Node* cn = g.findNode(c);
      if (!cn || !isObject(*cn) || cn->type != node_type::kLarge) continue;
      bool shared = false;
      for (NodeId t : twins) shared = shared || roomHas(g, t, cn->label);
      if (!shared) return cn->label;
    }
    return std::nullopt;
  }

  const std::vector<World>& stages_;
  const RealiserOptions& opt_;
  Rng& rng_;
};

std::string heldPhrase(Rng& rng) {
  static const char* const k[] = {"the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the item",
                                  "the object in your hand",
                                  "the thing you are holding",
                                  "the object you are holding"};
  return k[rng.below(std::size(k))];
}

}  // namespace

namespace {

// One typing slip in one word of 3+ letters, never its first letter: a letter
// dropped, doubled or swapped with the next ("bathrom", "teh", "hedphone").
void addTypo(std::string& text, Rng& rng) {
  std::vector<std::pair<std::size_t, std::size_t>> words;  // [begin, end) of long words
  for (std::size_t i = 0; i < text.size();) {
    if (!std::isalpha(static_cast<unsigned char>(text[i]))) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < text.size() && std::isalpha(static_cast<unsigned char>(text[j]))) ++j;
    if (j - i >= 3) words.emplace_back(i, j);
    i = j;
  }
  if (words.empty()) return;
  auto [b, e] = words[rng.below(words.size())];
  const std::size_t at = b + 1 + rng.below(e - b - 2);  // never the first letter
  switch (rng.below(3)) {
    case 0:
      text.erase(at, 1);
      break;
    case 1:
      text.insert(at, 1, text[at]);
      break;
    default:
      std::swap(text[at], text[at + 1]);
      break;
  }
}

}  // namespace

std::vector<NodeId> resolveReference(const World& w, const Reference& r) {
  std::vector<NodeId> out;
  for (const auto& n : w.scene.nodes())
    if (matches(w, n, r)) out.push_back(n.id);
  return out;
}

Realiser::Realiser(RealiserOptions opt) : opt_(opt) { (void)grammar(); }

std::vector<std::string> Realiser::gridKinds() {
  std::vector<std::string> out;
  for (const auto& k : grammar().kind_names)
    if (std::string_view(k).substr(0, 3) != "lh_") out.push_back(k);
  return out;
}

std::vector<std::string> Realiser::longHorizonKinds() {
  std::vector<std::string> out;
  for (const auto& k : grammar().kind_names)
    if (std::string_view(k).substr(0, 3) == "lh_") out.push_back(k);
  return out;
}

std::optional<Realisation> Realiser::realise(const std::vector<Clause>& clauses,
                                             const std::vector<World>& stages, Rng& rng) const {
  if (clauses.empty()) throw Error(Code::kInvalidArgument, "realise: no clauses");
  if (stages.empty()) throw Error(Code::kInvalidArgument, "realise: no stages");
  const Grammar& g = grammar();
  Realisation out;
  Describer describer(stages, opt_, rng);

  // Per clause: the roles' texts, described once (every mention uses the same words).
  struct Bound {
    const Grammar::Kind* kind;
    std::unordered_map<char, std::string> text;
    std::unordered_map<char, NodeId> node;
    std::string held;
    bool from = false;  // use the kind's from-templates (role S bound)
  };
  std::vector<Bound> bound;
  for (const auto& c : clauses) {
    auto it = g.kinds.find(c.kind);
    if (it == g.kinds.end())
      throw Error(Code::kInvalidArgument, fmt::format("realise: unknown clause kind '{}'", c.kind));
    Bound b;
    b.kind = &it->second;
    b.held = heldPhrase(rng);
    bool names_container = false;
    const RoleBinding* picked = nullptr;
    for (const auto& rb : c.roles) {
      names_container = names_container || rb.role == 'C' || rb.role == 'S';
      if (rb.role == 'O') picked = &rb;
    }
    // Role S ("from the table"): what O lies on at stage 0, for a share of the tasks.
    bool source = false;
    RoleBinding src{'S', 0, 0};
    if (opt_.from_source > 0 && !b.kind->from.empty() && picked && !names_container &&
        rng.chance(opt_.from_source)) {
      const World& w0 = stages.front();
      const Node* o = w0.scene.findNode(picked->node);
      auto sup = w0.scene.containerOf(picked->node);
      const Node* sn = sup ? w0.scene.findNode(*sup) : nullptr;
      if (o && o->type == node_type::kSmall && sn && isObject(*sn)) {
        source = true;
        src = RoleBinding{'S', sn->id, picked->use_stage};
      }
    }
    for (const auto& rb : c.roles) {
      b.node[rb.role] = rb.node;
      if (rb.role == 'H') continue;
      auto ref = rb.role == 'R' ? describer.describeRoom(rb.role, rb.node)
                                : describer.describe(rb.role, rb.node, rb.use_stage,
                                                     (names_container || source) && rb.role == 'O');
      if (!ref) return std::nullopt;
      // O must read well after "from @S": no qualifier of its own.
      if (source && rb.role == 'O' && (!ref->room.empty() || !ref->container_label.empty()))
        source = false;
      b.text[rb.role] = ref->text;
      out.references.push_back(std::move(*ref));
    }
    if (source) {
      auto ref = describer.describe('S', src.node, src.use_stage);
      if (ref) {
        b.node['S'] = src.node;
        b.text['S'] = ref->text;
        b.from = true;
        out.references.push_back(std::move(*ref));
      }
    }
    std::unordered_set<char> need;
    for (const auto* v : {&b.kind->vp, &b.kind->ger, &b.kind->full, &b.kind->terse, &b.kind->people,
                          &b.kind->then_goto})
      for (const auto& n : *v) collectRoles(n, need, g.macros);
    if (b.from)
      for (const auto* v : {&b.kind->from, &b.kind->people_from})
        for (const auto& n : *v) collectRoles(n, need, g.macros);
    for (char r : need)
      if (r != 'H' && !b.text.count(r))
        throw Error(Code::kInvalidArgument,
                    fmt::format("realise: clause '{}' needs role {}", c.kind, r));
    bound.push_back(std::move(b));
  }

  // Whether a from-source clause is said with one verb (RealiserOptions::people_from).
  auto peopleFrom = [&](const Grammar::Kind& k) {
    return opt_.people_from > 0 && !k.people_from.empty() && rng.chance(opt_.people_from);
  };
  auto expanderFor = [&](const Bound& b) {
    Expander e{g.macros, rng, {}, {}, nullptr};
    e.role = [&b, this, &rng](char r, bool force) -> std::string {
      if (r == 'H') return b.held;
      const std::string& t = b.text.at(r);
      const bool qualified =
          t.find(" in the ") != std::string::npos || t.find(" on the ") != std::string::npos;
      const bool the = force || rng.chance(qualified ? 0.6 : opt_.article);
      return the ? "the " + t : t;
    };
    e.prep = [&b, &stages, &rng](char r) -> std::string {
      auto it = b.node.find(r);
      const Node* n = it == b.node.end() ? nullptr : stages.front().scene.findNode(it->second);
      if (n && holdsInside(*n)) {
        static const char* const k[] = {"in", "into", "inside", "in", "into", "on", "at"};
        return k[rng.below(std::size(k))];
      }
      static const char* const k[] = {"on",   "on",   "on", "on", "on",
                                      "onto", "onto", "at", "at", "at"};
      return k[rng.below(std::size(k))];
    };
    return e;
  };
  // Every instruction ends the same way: tidied, then perhaps one typing slip.
  auto done = [&](const std::string& text) {
    out.text = tidy(text);
    if (opt_.typo > 0 && rng.chance(opt_.typo)) addTypo(out.text, rng);
    return out;
  };

  if (bound.size() == 1) {
    const Bound& b = bound.front();
    const auto& k = *b.kind;
    Expander e = expanderFor(b);
    if (opt_.terse > 0 && !b.from && !k.terse.empty() && rng.chance(opt_.terse)) {
      return done(e(k.terse[rng.below(k.terse.size())]));
    }
    // A verb phrase as people say it, in an imperative or a question frame.
    auto saidByPeople = [&](Expander& ex, const std::vector<GNode>& pool) {
      std::string vp = ex(pool[rng.below(pool.size())]);
      ex.hole = &vp;
      const auto& frames = rng.chance(0.75) ? g.imperative : g.question;
      return done(ex(frames[rng.below(frames.size())]));
    };
    if (opt_.then_goto > 0 && !b.from && !k.then_goto.empty() && rng.chance(opt_.then_goto))
      return saidByPeople(e, k.then_goto);
    if (opt_.people > 0 && !b.from && !k.people.empty() && rng.chance(opt_.people)) {
      // People name what the robot holds half the time ("put the car keys in
      // the shoe cupboard and close it").
      Bound named = b;
      const Node& h = stages.front().robot.slot(engine::Slot::kHeld);
      if (!h.blank() && !h.label.empty() && rng.chance(0.5)) named.held = "the " + h.label;
      Expander en = expanderFor(named);
      return saidByPeople(en, k.people);
    }
    double u = rng.unit();
    const bool has_ger = !k.ger.empty();
    if (b.from) {
      const auto& pool = peopleFrom(k) ? k.people_from : k.from;
      std::string vp = e(pool[rng.below(pool.size())]);
      e.hole = &vp;
      double f = rng.unit();
      const auto& frames = f < 0.5 ? g.imperative_help : f < 0.75 ? g.question : g.declarative;
      out.text = e(frames[rng.below(frames.size())]);
    } else if ((!k.full.empty() && u < k.p_full) || k.vp.empty()) {
      if (k.full.empty())
        throw Error(Code::kInternal, fmt::format("realiser: kind {} has no templates", "?"));
      out.text = e(k.full[rng.below(k.full.size())]);
    } else if (has_ger && rng.chance(0.12)) {
      std::string vp = e(k.ger[rng.below(k.ger.size())]);
      e.hole = &vp;
      out.text = e(g.gerund[rng.below(g.gerund.size())]);
    } else {
      std::string vp = e(k.vp[rng.below(k.vp.size())]);
      e.hole = &vp;
      double f = rng.unit();
      const auto& imperative = opt_.from_source > 0 ? g.imperative_help : g.imperative;
      const auto& frames = f < 0.42 ? imperative : f < 0.68 ? g.question : g.declarative;
      out.text = e(frames[rng.below(frames.size())]);
    }
    return done(out.text);
  }

  // Deliveries listed as people list them: "put A on B, C on D, and E on F".
  const bool listable = std::all_of(bound.begin(), bound.end(), [](const Bound& b) {
    return !b.from && !b.kind->listed_first.empty() && !b.kind->listed_next.empty();
  });
  if (opt_.listed > 0 && listable && rng.chance(opt_.listed)) {
    std::string text;
    for (std::size_t i = 0; i < bound.size(); ++i) {
      Expander e = expanderFor(bound[i]);
      const auto& pool = i == 0 ? bound[i].kind->listed_first : bound[i].kind->listed_next;
      if (i > 0) {
        static const char* const kAnd[] = {", and ", " and ", ", and then ", ", then "};
        text += i + 1 == bound.size() ? kAnd[rng.below(std::size(kAnd))] : ", ";
      }
      text += e(pool[rng.below(pool.size())]);
    }
    static const char* const kOpen[] = {"", "", "Please ", "Tidy up: ", "Rearrange things: "};
    return done(kOpen[rng.below(std::size(kOpen))] + text + ".");
  }
  // Long horizon: one verb phrase per goal, joined by ordinal connectives.
  std::vector<std::string> vps;
  for (const auto& b : bound) {
    Expander e = expanderFor(b);
    const auto& pool =
        b.from ? (peopleFrom(*b.kind) ? b.kind->people_from : b.kind->from) : b.kind->vp;
    vps.push_back(e(pool[rng.below(pool.size())]));
  }
  Expander plain{g.macros, rng, [](char, bool) { return std::string(); },
                 [](char) { return std::string(); }, nullptr};
  std::string text = plain(g.preamble[rng.below(g.preamble.size())]);
  const std::size_t n = vps.size();
  if (rng.chance(0.7)) {
    // "First, A. After that, B. In the end, C."
    for (std::size_t i = 0; i < n; ++i) {
      const GNode& conn = i == 0 ? g.first : (i + 1 == n ? g.last : g.next);
      text += plain(conn) + ", " + vps[i] + ". ";
    }
  } else {
    // "Please first A, then B, and finally C."
    static const char* const kOpen[] = {"",           "Please ",        "Could you ",
                                        "Can you ",   "I need you to ", "Your task is to ",
                                        "You should "};
    std::size_t o = rng.below(std::size(kOpen));
    const bool question = o == 2 || o == 3;
    text += std::string(kOpen[o]) + "first " + vps[0];
    for (std::size_t i = 1; i < n; ++i) {
      if (i + 1 == n) {
        static const char* const kEnd[] = {", and finally ", ", and in the end ", ", and lastly ",
                                           ", and at the end "};
        text += kEnd[rng.below(std::size(kEnd))];
      } else {
        static const char* const kMid[] = {", then ", ", after that ", ", next ", "; then "};
        text += kMid[rng.below(std::size(kMid))];
      }
      text += vps[i];
    }
    text += question ? "?" : ".";
  }
  return done(text);
}

std::vector<std::string> instructionWords(std::string_view text) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : text) {
    unsigned char c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) || c == '\'') {
      cur += static_cast<char>(std::tolower(c));
    } else if (!cur.empty()) {
      out.push_back(std::move(cur));
      cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(std::move(cur));
  return out;
}

}  // namespace sgdb::datagen
