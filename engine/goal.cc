#include "engine/goal.h"

#include <algorithm>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"

namespace sgdb::engine {

namespace {

using json = nlohmann::ordered_json;

constexpr std::string_view kFactNames[] = {"in", "holds", "hand_empty", "state", "near", "room"};

std::optional<FactKind> parseFactName(std::string_view s) {
  for (int i = 0; i < 6; ++i)
    if (kFactNames[i] == s) return static_cast<FactKind>(i);
  return std::nullopt;
}

bool hasObject(FactKind k) { return k != FactKind::kHandEmpty; }

// The label a fact shows for node `id` of `w`.
std::string labelOf(const World& w, NodeId id) {
  if (id == kHeldNode) return w.robot.slot(Slot::kHeld).label;
  const Node* n = w.scene.findNode(id);
  if (!n) return {};
  return n->label.empty() ? n->type : n->label;
}

// uid -> index into placements, for one world.
struct Index {
  const std::vector<Placement>& pl;
  const Placement* find(ObjectUid uid) const {
    auto it = std::lower_bound(pl.begin(), pl.end(), uid,
                               [](const Placement& p, ObjectUid u) { return p.uid < u; });
    return it != pl.end() && it->uid == uid ? &*it : nullptr;
  }
};

}  // namespace

std::string_view factName(FactKind k) { return kFactNames[static_cast<int>(k)]; }

bool stateMatches(std::string_view actual, std::string_view wanted) {
  if (wanted == "open") return actual == "revolute_open" || actual == "longitudinal_open";
  if (wanted == "closed") return actual == "revolute_close" || actual == "longitudinal_close";
  return actual == wanted;
}

std::vector<Placement> placements(const World& w) {
  const auto containers = w.scene.containerMap();
  std::vector<Placement> out;
  out.reserve(w.scene.nodes().size());
  for (const auto& n : w.scene.nodes()) {
    if (n.blank() || n.uid == 0) continue;
    ObjectUid cu = 0;
    if (auto it = containers.find(n.id); it != containers.end())
      if (const Node* c = w.scene.findNode(it->second)) cu = c->uid;
    out.push_back({n.uid, cu, n.state});
  }
  std::sort(out.begin(), out.end(),
            [](const Placement& a, const Placement& b) { return a.uid < b.uid; });
  // A uid twice (should not happen): keep the first, as a map would.
  out.erase(std::unique(out.begin(), out.end(),
                        [](const Placement& a, const Placement& b) { return a.uid == b.uid; }),
            out.end());
  return out;
}

// ---- JSON ----------------------------------------------------------------------------------

std::string Goal::toJson(const World* w) const {
  json facts_j = json::array();
  for (const auto& f : facts) {
    json j;
    j["fact"] = std::string(factName(f.kind));
    if (hasObject(f.kind)) {
      if (f.object == kHeldNode)
        j["object"] = "held";
      else
        j["object"] = f.object;
      if (w) j["label"] = labelOf(*w, f.object);
    }
    if (f.kind == FactKind::kIn) {
      j["target"] = f.target;
      if (w) j["target_label"] = labelOf(*w, f.target);
    }
    if (f.kind == FactKind::kState) j["state"] = f.state;
    if (f.part >= 0) j["part"] = f.part;
    facts_j.push_back(std::move(j));
  }
  json out;
  out["facts"] = std::move(facts_j);
  out["others_unchanged"] = others_unchanged;
  return out.dump();
}

Goal Goal::fromJson(std::string_view text, const World* w) {
  json j;
  try {
    j = json::parse(text, nullptr, true, /*ignore_comments=*/false);
  } catch (const json::exception& e) {
    throw Error(Code::kInvalidArgument, fmt::format("goal: not JSON: {}", e.what()));
  }
  // A bare list of facts is a goal too.
  if (j.is_array()) j = json{{"facts", j}};
  if (!j.is_object()) throw Error(Code::kInvalidArgument, "goal: expected a JSON object");
  Goal g;
  for (auto& [k, v] : j.items()) {
    if (k == "others_unchanged") {
      if (!v.is_boolean())
        throw Error(Code::kInvalidArgument, "goal: 'others_unchanged' must be true or false");
      g.others_unchanged = v.get<bool>();
    } else if (k != "facts") {
      throw Error(Code::kInvalidArgument,
                  fmt::format("goal: unknown key '{}' (facts, others_unchanged)", k));
    }
  }
  if (!j.contains("facts") || !j["facts"].is_array())
    throw Error(Code::kInvalidArgument, "goal: 'facts' (an array) is required");
  std::size_t i = 0;
  for (const auto& fj : j["facts"]) {
    auto bad = [&](const std::string& why) {
      return Error(Code::kInvalidArgument, fmt::format("goal: fact {}: {}", i, why));
    };
    if (!fj.is_object()) throw bad("expected an object");
    if (!fj.contains("fact") || !fj["fact"].is_string())
      throw bad("'fact' (in, holds, hand_empty, state, near, room) is required");
    auto kind = parseFactName(fj["fact"].get<std::string>());
    if (!kind)
      throw bad(fmt::format("unknown fact '{}' (in, holds, hand_empty, state, near, room)",
                            fj["fact"].get<std::string>()));
    GoalFact f;
    f.kind = *kind;
    static const std::set<std::string> kKeys = {"fact",  "object",       "target", "state",
                                                "label", "target_label", "part"};
    for (auto& [k, v] : fj.items())
      if (!kKeys.count(k)) throw bad(fmt::format("unknown key '{}'", k));
    auto nodeField = [&](const char* key, bool held_ok) -> NodeId {
      if (!fj.contains(key)) throw bad(fmt::format("'{}' (a node id) is required", key));
      const auto& v = fj[key];
      if (held_ok && v.is_string() && v.get<std::string>() == "held") return kHeldNode;
      if (!v.is_number_integer() || v.get<std::int64_t>() < 0)
        throw bad(fmt::format("'{}' must be a node id{}", key, held_ok ? " or \"held\"" : ""));
      return v.get<std::int64_t>();
    };
    if (hasObject(f.kind)) f.object = nodeField("object", f.kind == FactKind::kIn);
    if (f.kind == FactKind::kIn) f.target = nodeField("target", false);
    if (f.kind == FactKind::kState) {
      if (!fj.contains("state") || !fj["state"].is_string() ||
          fj["state"].get<std::string>().empty())
        throw bad("'state' (open, closed or a GRID state) is required");
      f.state = fj["state"].get<std::string>();
    }
    if (fj.contains("part")) {
      if (!fj["part"].is_number_integer() || fj["part"].get<std::int64_t>() < 0)
        throw bad("'part' must be a non-negative integer");
      f.part = static_cast<int>(fj["part"].get<std::int64_t>());
    }
    if (w) {
      auto check = [&](NodeId id, const char* label_key) {
        if (id == kHeldNode) {
          if (w->robot.slot(Slot::kHeld).blank())
            throw Error(Code::kNotFound,
                        fmt::format("goal: fact {}: \"held\" but the robot holds nothing", i));
        } else if (!w->scene.hasNode(id)) {
          throw Error(Code::kNotFound, fmt::format("goal: fact {}: no node {}", i, id));
        }
        if (fj.contains(label_key)) {
          if (!fj[label_key].is_string())
            throw bad(fmt::format("'{}' must be a string", label_key));
          const auto want = fj[label_key].get<std::string>();
          if (want != labelOf(*w, id))
            throw bad(fmt::format("node {} is '{}', not '{}'", id, labelOf(*w, id), want));
        }
      };
      if (hasObject(f.kind)) check(f.object, "label");
      if (f.kind == FactKind::kIn) check(f.target, "target_label");
    }
    g.facts.push_back(std::move(f));
    ++i;
  }
  return g;
}

std::string Goal::str(const World& w) const {
  std::vector<std::string> parts;
  auto name = [&](NodeId id) {
    return id == kHeldNode ? fmt::format("{} (held)", labelOf(w, id))
                           : fmt::format("{} {}", labelOf(w, id), id);
  };
  for (const auto& f : facts) {
    switch (f.kind) {
      case FactKind::kIn:
        parts.push_back(fmt::format("in({}, {})", name(f.object), name(f.target)));
        break;
      case FactKind::kHolds:
        parts.push_back(fmt::format("holds({})", name(f.object)));
        break;
      case FactKind::kHandEmpty:
        parts.push_back("hand_empty");
        break;
      case FactKind::kState:
        parts.push_back(fmt::format("state({}, {})", name(f.object), f.state));
        break;
      case FactKind::kNear:
        parts.push_back(fmt::format("near({})", name(f.object)));
        break;
      case FactKind::kRoom:
        parts.push_back(fmt::format("room({})", name(f.object)));
        break;
    }
  }
  return parts.empty() ? "(no facts)" : fmt::format("{}", fmt::join(parts, "; "));
}

// ---- Deriving a goal from a final world ------------------------------------------------------

Goal goalBetween(const World& ref, const World& fin, bool with_near) {
  Goal g;
  const auto pa = placements(ref), pb = placements(fin);
  const Index a{pa}, b{pb};
  // uid -> node id in the reference world (what the facts name).
  std::map<ObjectUid, NodeId> node_of;
  for (const auto& n : ref.scene.nodes())
    if (n.uid != 0 && !n.blank()) node_of.emplace(n.uid, n.id);
  const Node& held_ref = ref.robot.slot(Slot::kHeld);
  const Node& held_fin = fin.robot.slot(Slot::kHeld);
  auto refNode = [&](ObjectUid uid) -> std::optional<NodeId> {
    if (!held_ref.blank() && held_ref.uid == uid) return kHeldNode;
    auto it = node_of.find(uid);
    if (it == node_of.end()) return std::nullopt;
    return it->second;
  };
  for (const auto& p : b.pl) {
    const Placement* q = a.find(p.uid);
    const bool moved = !q || q->container != p.container;
    if (moved) {
      auto obj = refNode(p.uid);
      auto tgt = node_of.find(p.container);
      if (obj && tgt != node_of.end())
        g.facts.push_back({FactKind::kIn, *obj, tgt->second, "", -1});
    }
    if (q && q->state != p.state && !p.state.empty())
      if (auto obj = refNode(p.uid)) g.facts.push_back({FactKind::kState, *obj, 0, p.state, -1});
  }
  if (!held_fin.blank() && (held_ref.blank() || held_ref.uid != held_fin.uid)) {
    if (auto obj = refNode(held_fin.uid)) g.facts.push_back({FactKind::kHolds, *obj, 0, "", -1});
  } else if (held_fin.blank() && !held_ref.blank()) {
    // Placed: its in fact says where; hand_empty only when it left the scene.
    bool placed = b.find(held_ref.uid) != nullptr;
    if (!placed) g.facts.push_back({FactKind::kHandEmpty, 0, 0, "", -1});
  }
  if (with_near) {
    const Node& near = fin.robot.slot(Slot::kNear);
    if (!near.blank() && near.uid != 0)
      if (auto it = node_of.find(near.uid); it != node_of.end())
        g.facts.push_back({FactKind::kNear, it->second, 0, "", -1});
  }
  return g;
}

// ---- GoalTest -------------------------------------------------------------------------------

GoalTest::GoalTest(const Goal& goal, const World& ref) : goal_(goal) {
  std::set<ObjectUid> moved, stated;
  held_ = ref.robot.slot(Slot::kHeld).blank() ? 0 : ref.robot.slot(Slot::kHeld).uid;
  std::size_t i = 0;
  for (const auto& f : goal.facts) {
    Resolved r;
    r.kind = f.kind;
    r.state = f.state;
    auto resolve = [&](NodeId id) -> ObjectUid {
      if (id == kHeldNode) {
        if (!held_)
          throw Error(Code::kNotFound,
                      fmt::format("goal: fact {}: \"held\" but the robot holds nothing", i));
        return held_;
      }
      const Node* n = ref.scene.findNode(id);
      if (!n) throw Error(Code::kNotFound, fmt::format("goal: fact {}: no node {}", i, id));
      if (n->uid == 0)
        throw Error(Code::kNotFound,
                    fmt::format("goal: fact {}: node {} is not an object of the scene", i, id));
      return n->uid;
    };
    if (hasObject(f.kind)) {
      r.uid = resolve(f.object);
      r.label = labelOf(ref, f.object);
    }
    switch (f.kind) {
      case FactKind::kIn:
        r.target_uid = resolve(f.target);
        r.target_label = labelOf(ref, f.target);
        moved.insert(r.uid);
        if (r.uid == held_) hand_named_ = true;
        break;
      case FactKind::kHolds:
        moved.insert(r.uid);
        hand_named_ = true;
        break;
      case FactKind::kHandEmpty:
        hand_named_ = true;
        break;
      case FactKind::kState: {
        const Node* n = ref.scene.findNode(f.object);
        if (n && n->state.empty())
          throw Error(
              Code::kInvalidArgument,
              fmt::format("goal: fact {}: {} {} has no open/closed state", i, r.label, f.object));
        stated.insert(r.uid);
        break;
      }
      case FactKind::kNear:
      case FactKind::kRoom:
        break;
    }
    facts_.push_back(std::move(r));
    ++i;
  }
  if (goal.others_unchanged)
    for (const auto& p : placements(ref)) {
      if (moved.count(p.uid) && stated.count(p.uid)) continue;
      Place pl{moved.count(p.uid) ? ObjectUid(-1) : p.container,
               stated.count(p.uid) ? std::string("\x01") : p.state, ""};
      for (const auto& n : ref.scene.nodes())
        if (n.uid == p.uid && !n.blank()) {
          pl.label = fmt::format("{} {}", n.label.empty() ? n.type : n.label, n.id);
          break;
        }
      frame_.emplace_back(p.uid, std::move(pl));
    }
}

bool GoalTest::holdsResolved(const World& w, const std::vector<Placement>& now,
                             const Resolved& r) const {
  const Index idx{now};
  switch (r.kind) {
    case FactKind::kIn: {
      const Placement* p = idx.find(r.uid);
      return p && p->container == r.target_uid;
    }
    case FactKind::kHolds: {
      const Node& h = w.robot.slot(Slot::kHeld);
      return !h.blank() && h.uid == r.uid;
    }
    case FactKind::kHandEmpty:
      return w.robot.slot(Slot::kHeld).blank();
    case FactKind::kState: {
      const Placement* p = idx.find(r.uid);
      return p && stateMatches(p->state, r.state);
    }
    case FactKind::kNear: {
      const Node& n = w.robot.slot(Slot::kNear);
      return !n.blank() && n.uid == r.uid;
    }
    case FactKind::kRoom: {
      const Node& n = w.robot.slot(Slot::kRoom);
      return !n.blank() && n.uid == r.uid;
    }
  }
  return false;
}

bool GoalTest::holds(const World& w, std::size_t i) const {
  return holdsResolved(w, placements(w), facts_.at(i));
}

int GoalTest::frameBreaches(const World& w, const std::vector<Placement>& pl_now,
                            std::vector<Unmet>* out) const {
  if (!goal_.others_unchanged) return 0;
  int n = 0;
  const Index now{pl_now};
  const Node& hand = w.robot.slot(Slot::kHeld);
  for (const auto& [uid, pl] : frame_) {
    const Placement* p = now.find(uid);
    if (!p) {
      // In hand (or gone): a breach unless it is the reference's held object.
      if (uid == held_ && !hand_named_ && !hand.blank() && hand.uid == uid) continue;
      if (!hand.blank() && hand.uid == uid && pl.container == ObjectUid(-1)) continue;
      ++n;
      if (out)
        out->push_back(
            {-1, fmt::format("{} should stay where it was, but it is {}", pl.label,
                             !hand.blank() && hand.uid == uid ? "in the robot's hand" : "gone")});
      continue;
    }
    if (pl.container != ObjectUid(-1) && p->container != pl.container) {
      ++n;
      if (out) out->push_back({-1, fmt::format("{} was moved, and no goal asks for it", pl.label)});
    } else if (pl.state != "\x01" && p->state != pl.state) {
      ++n;
      if (out)
        out->push_back({-1, fmt::format("{} is {} instead of {}", pl.label,
                                        p->state.empty() ? "without state" : p->state, pl.state)});
    }
  }
  // The reference's held object, named by no fact, must stay in hand.
  if (held_ && !hand_named_ && (hand.blank() || hand.uid != held_)) {
    ++n;
    if (out) out->push_back({-1, "the robot should still hold what it held"});
  }
  return n;
}

int GoalTest::unmetCount(const World& w) const {
  const auto now = placements(w);
  int n = 0;
  for (const auto& r : facts_) n += holdsResolved(w, now, r) ? 0 : 1;
  return n + frameBreaches(w, now, nullptr);
}

std::vector<Unmet> GoalTest::unmet(const World& w) const {
  std::vector<Unmet> out;
  const auto now = placements(w);
  for (std::size_t i = 0; i < facts_.size(); ++i) {
    const auto& r = facts_[i];
    if (holdsResolved(w, now, r)) continue;
    std::string text;
    switch (r.kind) {
      case FactKind::kIn:
        text = fmt::format("{} is not in/on {}", r.label, r.target_label);
        break;
      case FactKind::kHolds:
        text = fmt::format("the robot does not hold {}", r.label);
        break;
      case FactKind::kHandEmpty:
        text = "the robot's hand is not empty";
        break;
      case FactKind::kState:
        text = fmt::format("{} is not {}", r.label, r.state);
        break;
      case FactKind::kNear:
        text = fmt::format("the robot is not near {}", r.label);
        break;
      case FactKind::kRoom:
        text = fmt::format("the robot is not in {}", r.label);
        break;
    }
    out.push_back({static_cast<int>(i), std::move(text)});
  }
  frameBreaches(w, now, &out);
  return out;
}

}  // namespace sgdb::engine
