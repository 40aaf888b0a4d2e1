// Tasks: goals drawn for a scene, their ground-truth subtasks and wording
// (datagen/generator.h: gridTaskTypes, TaskGenerator).
#include "datagen/generator.h"

#include <algorithm>
#include <numeric>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "datagen/generator_internal.h"
#include "datagen/vocabulary.h"
#include "engine/error.h"
#include "engine/replay.h"

namespace sgdb::datagen {

using namespace internal;

namespace {

// ---- Scene index ---------------------------------------------------------------

bool isClosed(const Node& n) {
  return n.state == "revolute_close" || n.state == "longitudinal_close";
}

Joint jointOf(const Node& n) {
  if (n.state.empty()) return Joint::kNone;
  if (n.hasOperation("revolute_open") && n.hasOperation("revolute_close")) return Joint::kRevolute;
  if (n.hasOperation("longitudinal_open") && n.hasOperation("longitudinal_close"))
    return Joint::kLongitudinal;
  return Joint::kNone;
}

Action openAction(Joint j) { return j == Joint::kRevolute ? Action::kRevOpen : Action::kLongOpen; }
Action closeAction(Joint j) {
  return j == Joint::kRevolute ? Action::kRevClose : Action::kLongClose;
}

}  // namespace

// ---- Task types ------------------------------------------------------------------

const std::vector<TaskTypeInfo>& gridTaskTypes() {
  static const std::vector<TaskTypeInfo> k = {
      {"move_place_to_finish", 42},
      {"pick_place_to_finish", 42},
      {"move_pick_finish", 42},
      {"move_pick_place_to_finish", 42},
      {"pick_move_place_to_finish", 42},
      {"move_pick_place_to_move_finish", 1},
      {"pick_move_place_to_move_finish", 42},
      {"place_to_move_pick_move_place_to_finish", 42},
      {"pick_move_place_to_move_pick_finish", 41},
      {"move_LongOpen_pick_LongClose_finish", 7},
      {"move_LongOpen_place_to_LongClose_finish", 42},
      {"move_LongOpen_place_to_LongClose_move_finish", 42},
      {"move_LongOpen_pick_LongClose_move_place_to_finish", 7},
      {"move_RevOpen_pick_RevClose_finish", 6},
      {"move_RevOpen_place_to_RevClose_finish", 42},
      {"move_RevOpen_place_to_RevClose_move_finish", 42},
      {"move_RevOpen_pick_RevClose_move_place_to_finish", 6},
  };
  return k;
}

void validateTaskOptions(const TaskOptions& o) {
  requireShare("--go-to", o.go_to);
  requireShare("--go-to-small", o.go_to_small);
  requireShare("--leave-open", o.leave_open);
  requireShare("--same-label-target", o.same_label_target);
  requireShare("--typos", o.realiser.typo);
  requireShare("--relative-clauses", o.realiser.relative);
  requireShare("--nearness", o.realiser.nearness);
  requireShare("--terse", o.realiser.terse);
  requireShare("--people-frames", o.realiser.people);
  requireShare("--people-from", o.realiser.people_from);
  requireShare("--then-go-to", o.realiser.then_goto);
  requireShare("--size-words", o.realiser.size_words);
  requireShare("--listed", o.realiser.listed);
  requireShare("--extra-room", o.realiser.extra_room);
  requireShare("--extra-container", o.realiser.extra_container);
  requireShare("--start-near", o.start_near);
  requireShare("--start-away", o.start_away);
  for (const auto& t : o.task_types) {
    bool ok = false;
    for (const auto& k : gridTaskTypes()) ok = ok || k.name == t;
    if (!ok) {
      std::string known;
      for (const auto& k : gridTaskTypes())
        known += (known.empty() ? "" : ", ") + std::string(k.name);
      throw Error(Code::kInvalidArgument,
                  fmt::format("unknown task type '{}' (known: {})", t, known));
    }
  }
  if (o.long_horizon && !o.task_types.empty())
    throw Error(Code::kInvalidArgument,
                "--task-types and --long-horizon exclude each other (long-horizon tasks chain "
                "goals of their own)");
  if (o.min_goals < 1 || o.max_goals > 8 || o.min_goals > o.max_goals)
    throw Error(Code::kInvalidArgument,
                fmt::format("goal bounds {}..{} are invalid (need 1 <= min <= max <= 8)",
                            o.min_goals, o.max_goals));
  if (o.min_subtasks < 0 || o.min_subtasks > 60)
    throw Error(Code::kInvalidArgument,
                fmt::format("minimum subtasks {} is out of range (0..60)", o.min_subtasks));
  if (o.min_rooms < 1 || o.min_rooms > 20)
    throw Error(Code::kInvalidArgument,
                fmt::format("minimum rooms {} is out of range (1..20)", o.min_rooms));
}

namespace {

enum class Start { kNowhere, kHoldNowhere, kNear, kNearHold };

struct Step {
  Action action;
  NodeId node;
};

struct Goal {
  enum Kind { kAt, kHolding, kNear, kClosed, kOpen } kind;
  NodeId object = -1;  // blueprint id of the object (kAt, kHolding) or node (kNear, kClosed, kOpen)
  NodeId target = -1;  // kAt: where it must lie
};

struct Plan {
  std::string type;
  Start start = Start::kNowhere;
  NodeId held = -1;
  NodeId near = -1;
  std::vector<Step> steps;  // without finish
  std::vector<Goal> goals;
  struct ClauseSpec {
    std::string kind;
    std::vector<std::pair<char, NodeId>> roles;
  };
  std::vector<ClauseSpec> clauses;
};

// Long-horizon goal.
struct LGoal {
  enum Kind { kDeliver, kPutAway, kFetch, kVisit } kind;
  NodeId object = -1;  // kDeliver, kFetch (the held object for kPutAway)
  NodeId target = -1;  // kDeliver, kPutAway: where to; kVisit: where to go
};

std::string typeName(const std::vector<Step>& steps) {
  std::string t;
  for (const auto& s : steps) t += std::string(actionName(s.action)) + "_";
  return t + "finish";
}

}  // namespace

struct TaskGenerator::Impl {
  SceneGraph blueprint;
  TaskOptions opt;
  Rng rng;
  Realiser realiser;
  const EffectProfile* profile;
  std::vector<NodeId> smalls, larges, placeables;
  std::unordered_map<NodeId, NodeId> cont, room;
  std::unordered_map<NodeId, ObjectUid> uid;
  std::vector<int> types;                  // allowed GRID types (indices)
  std::vector<double> weights;             // their draw weights (0 = infeasible here)
  std::vector<std::vector<NodeId>> decks;  // per type index
  std::vector<std::size_t> deck_pos;

  Impl(const SceneGraph& bp, TaskOptions o, std::uint64_t seed)
      : blueprint(bp), opt(std::move(o)), rng(seed), realiser(opt.realiser) {
    validateTaskOptions(opt);
    profile = &engine::profile(opt.respect_closure ? "strict" : "grid");
    assignBlueprintUids(blueprint);
    for (const auto& n : blueprint.nodes()) {
      if (n.blank()) continue;
      uid[n.id] = n.uid;
      if (n.type != node_type::kSmall && n.type != node_type::kLarge) continue;
      auto c = blueprint.containerOf(n.id);
      auto r = blueprint.roomOf(n.id);
      if (!c || !r) continue;
      cont[n.id] = *c;
      room[n.id] = *r;
      if (n.type == node_type::kSmall) {
        if (blueprint.getNode(*c).type == node_type::kLarge) smalls.push_back(n.id);
      } else {
        larges.push_back(n.id);
        if (n.hasOperation("place_to")) placeables.push_back(n.id);
      }
    }
    const auto& all = gridTaskTypes();
    for (int t = 0; t < static_cast<int>(all.size()); ++t) {
      bool want = opt.task_types.empty() || std::find(opt.task_types.begin(), opt.task_types.end(),
                                                      all[t].name) != opt.task_types.end();
      if (want) types.push_back(t);
    }
    decks.resize(all.size());
    deck_pos.assign(all.size(), 0);
    if (opt.long_horizon) {
      if (smalls.size() < 2 || placeables.size() < 2)
        throw Error(Code::kInvalidArgument, "the scene has too few objects for long-horizon tasks");
      return;
    }
    bool any = false;
    for (int t : types) {
      const bool ok = feasible(t);
      weights.push_back(ok ? all[t].grid_count : 0.0);
      any = any || ok;
    }
    if (!any)
      throw Error(Code::kInvalidArgument,
                  "the scene supports none of the requested task types (it lacks the "
                  "containers or objects they need)");
  }

  // ---- scene queries ----
  const Node& node(NodeId id) const { return blueprint.getNode(id); }
  Joint joint(NodeId id) const { return jointOf(node(id)); }
  bool closed(NodeId id) const { return isClosed(node(id)); }
  bool pickable(NodeId o) const { return !opt.respect_closure || !closed(cont.at(o)); }
  bool placeTarget(NodeId t) const { return !opt.respect_closure || !closed(t); }

  template <class Pred>
  NodeId choose(const std::vector<NodeId>& pool, Pred pred, Rng& r) const {
    std::vector<NodeId> c;
    for (NodeId x : pool)
      if (pred(x)) c.push_back(x);
    return c.empty() ? -1 : r.pick(c);
  }

  // A place target of a plain (no open/close) placement.  GRID places into a
  // closed container without opening it less often than its share of the
  // large objects: weight 0.4.
  template <class Pred>
  NodeId chooseTarget(Pred pred, Rng& r) const {
    std::vector<NodeId> c;
    std::vector<double> w;
    for (NodeId x : placeables)
      if (placeTarget(x) && pred(x)) {
        c.push_back(x);
        w.push_back(closed(x) ? 0.4 : 1.0);
      }
    return c.empty() ? -1 : c[r.weighted(w)];
  }

  // The primary object of each type (the deck it is dealt from).
  bool primaryOk(int t, NodeId o) const {
    switch (t) {
      case 0:
      case 10:
      case 11:
      case 14:
      case 15:
        return true;  // the held object
      case 9:
      case 12:
        return joint(cont.at(o)) == Joint::kLongitudinal;
      case 13:
      case 16:
        return joint(cont.at(o)) == Joint::kRevolute;
      default:
        return pickable(o);
    }
  }

  bool feasible(int t) {
    Rng scratch(0x5eed);
    for (NodeId o : smalls)
      if (primaryOk(t, o) && build(t, o, scratch)) return true;
    return false;
  }

  NodeId deal(int t) {
    auto& d = decks[t];
    if (deck_pos[t] >= d.size()) {
      d.clear();
      for (NodeId o : smalls)
        if (primaryOk(t, o)) d.push_back(o);
      rng.shuffle(d);
      deck_pos[t] = 0;
      if (d.empty()) return -1;
    }
    return d[deck_pos[t]++];
  }

  // One GRID task type instantiated with primary object `o`.
  std::optional<Plan> build(int t, NodeId o, Rng& r) const {
    Plan p;
    p.type = std::string(gridTaskTypes()[t].name);
    // With same_label_target, a share of the targets has the label of what x
    // lies on (where there is such a look-alike).
    auto lookAlike = [&](NodeId x, bool same_room) -> NodeId {
      if (opt.same_label_target <= 0 || !r.chance(opt.same_label_target)) return -1;
      const NodeId s = cont.at(x);
      return chooseTarget(
          [&](NodeId y) {
            return y != s && node(y).label == node(s).label &&
                   (!same_room || room.at(y) == room.at(x));
          },
          r);
    };
    auto sameRoomTarget = [&](NodeId x) {
      if (NodeId y = lookAlike(x, true); y >= 0) return y;
      return chooseTarget([&](NodeId y) { return room.at(y) == room.at(x) && y != cont.at(x); }, r);
    };
    auto anyTarget = [&](NodeId x) {
      if (NodeId y = lookAlike(x, false); y >= 0) return y;
      return chooseTarget([&](NodeId y) { return y != cont.at(x); }, r);
    };
    auto otherSmall = [&](NodeId x, bool must_pick) {
      return choose(
          smalls, [&](NodeId y) { return y != x && (!must_pick || pickable(y)); }, r);
    };
    auto otherLarge = [&](NodeId x) {
      return choose(
          larges, [&](NodeId y) { return y != x; }, r);
    };
    auto add = [&](Action a, NodeId n) { p.steps.push_back({a, n}); };
    auto clause = [&](std::vector<std::pair<char, NodeId>> roles) {
      p.clauses.push_back({p.type, std::move(roles)});
    };
    using A = Action;
    switch (t) {
      case 0: {  // move_place_to_finish
        NodeId T = chooseTarget([](NodeId) { return true; }, r);
        if (T < 0) return std::nullopt;
        p.start = Start::kHoldNowhere;
        p.held = o;
        add(A::kMove, T);
        add(A::kPlaceTo, T);
        p.goals = {{Goal::kAt, o, T}};
        clause({{'T', T}, {'H', o}});
        break;
      }
      case 1:    // pick_place_to_finish
      case 3: {  // move_pick_place_to_finish
        NodeId T = sameRoomTarget(o);
        if (T < 0) return std::nullopt;
        if (t == 1) {
          p.start = Start::kNear;
          p.near = o;
        } else {
          add(A::kMove, o);
        }
        add(A::kPick, o);
        add(A::kPlaceTo, T);
        p.goals = {{Goal::kAt, o, T}};
        clause({{'O', o}, {'T', T}});
        break;
      }
      case 2: {  // move_pick_finish
        add(A::kMove, o);
        add(A::kPick, o);
        p.goals = {{Goal::kHolding, o, -1}};
        clause({{'O', o}});
        break;
      }
      case 4: {  // pick_move_place_to_finish
        NodeId T = anyTarget(o);
        if (T < 0) return std::nullopt;
        p.start = Start::kNear;
        p.near = o;
        add(A::kPick, o);
        add(A::kMove, T);
        add(A::kPlaceTo, T);
        p.goals = {{Goal::kAt, o, T}};
        clause({{'O', o}, {'T', T}});
        break;
      }
      case 5: {  // move_pick_place_to_move_finish
        NodeId T = sameRoomTarget(o);
        NodeId P = otherSmall(o, false);
        if (T < 0 || P < 0) return std::nullopt;
        add(A::kMove, o);
        add(A::kPick, o);
        add(A::kPlaceTo, T);
        add(A::kMove, P);
        p.goals = {{Goal::kAt, o, T}, {Goal::kNear, P, -1}};
        clause({{'O', o}, {'T', T}, {'D', P}});
        break;
      }
      case 6: {  // pick_move_place_to_move_finish
        NodeId T = anyTarget(o);
        if (T < 0) return std::nullopt;
        NodeId D = otherLarge(T);
        if (D < 0) return std::nullopt;
        p.start = Start::kNear;
        p.near = o;
        add(A::kPick, o);
        add(A::kMove, T);
        add(A::kPlaceTo, T);
        add(A::kMove, D);
        p.goals = {{Goal::kAt, o, T}, {Goal::kNear, D, -1}};
        clause({{'O', o}, {'T', T}, {'D', D}});
        break;
      }
      case 7: {  // place_to_move_pick_move_place_to_finish
        NodeId H = otherSmall(o, false);
        if (H < 0) return std::nullopt;
        NodeId T = chooseTarget([](NodeId) { return true; }, r);
        if (T < 0) return std::nullopt;
        NodeId U = chooseTarget([&](NodeId y) { return y != cont.at(o) && y != T; }, r);
        if (U < 0) return std::nullopt;
        p.start = Start::kNearHold;
        p.near = T;
        p.held = H;
        add(A::kPlaceTo, T);
        add(A::kMove, o);
        add(A::kPick, o);
        add(A::kMove, U);
        add(A::kPlaceTo, U);
        p.goals = {{Goal::kAt, H, T}, {Goal::kAt, o, U}};
        clause({{'T', T}, {'H', H}, {'O', o}, {'U', U}});
        break;
      }
      case 8: {  // pick_move_place_to_move_pick_finish
        NodeId T = anyTarget(o);
        NodeId P = otherSmall(o, true);
        if (T < 0 || P < 0) return std::nullopt;
        p.start = Start::kNear;
        p.near = o;
        add(A::kPick, o);
        add(A::kMove, T);
        add(A::kPlaceTo, T);
        add(A::kMove, P);
        add(A::kPick, P);
        p.goals = {{Goal::kAt, o, T}, {Goal::kHolding, P, -1}};
        clause({{'O', o}, {'T', T}, {'P', P}});
        break;
      }
      default: {  // the container types 9..16
        const Joint j = t <= 12 ? Joint::kLongitudinal : Joint::kRevolute;
        const int k = (t - 9) % 4;  // 0 pick, 1 place, 2 place+move, 3 pick+move+place
        if (k == 0 || k == 3) {
          NodeId C = cont.at(o);
          if (joint(C) != j) return std::nullopt;
          NodeId T = -1;
          if (k == 3) {
            T = chooseTarget([&](NodeId y) { return y != C; }, r);
            if (T < 0) return std::nullopt;
          }
          add(A::kMove, C);
          add(openAction(j), C);
          add(A::kPick, o);
          add(closeAction(j), C);
          if (k == 3) {
            add(A::kMove, T);
            add(A::kPlaceTo, T);
            p.goals = {{Goal::kAt, o, T}, {Goal::kClosed, C, -1}};
            clause({{'C', C}, {'O', o}, {'T', T}});
          } else {
            p.goals = {{Goal::kHolding, o, -1}, {Goal::kClosed, C, -1}};
            clause({{'C', C}, {'O', o}});
          }
        } else {
          NodeId C = choose(
              larges, [&](NodeId y) { return joint(y) == j && closed(y); }, r);
          if (C < 0) return std::nullopt;
          NodeId D = -1;
          if (k == 2) {
            D = otherLarge(C);
            if (D < 0) return std::nullopt;
          }
          p.start = Start::kHoldNowhere;
          p.held = o;
          add(A::kMove, C);
          add(openAction(j), C);
          add(A::kPlaceTo, C);
          add(closeAction(j), C);
          p.goals = {{Goal::kAt, o, C}, {Goal::kClosed, C, -1}};
          if (k == 2) {
            add(A::kMove, D);
            p.goals.push_back({Goal::kNear, D, -1});
            clause({{'C', C}, {'H', o}, {'D', D}});
          } else {
            clause({{'C', C}, {'H', o}});
          }
        }
        break;
      }
    }
    if (opt.start_near > 0 && p.near < 0 &&
        (p.start == Start::kNowhere || p.start == Start::kHoldNowhere) &&
        r.chance(opt.start_near)) {
      NodeId L = choose(
          larges,
          [&](NodeId y) {
            return std::none_of(p.steps.begin(), p.steps.end(),
                                [&](const Step& s) { return s.node == y; });
          },
          r);
      if (L >= 0) p.near = L;
    }
    if (opt.start_away > 0 && p.start == Start::kNear && p.held < 0 && p.near == o &&
        !p.steps.empty() && p.steps.front().action == A::kPick && p.steps.front().node == o &&
        r.chance(opt.start_away)) {
      NodeId L = choose(
          larges,
          [&](NodeId y) {
            return y != cont.at(o) && std::none_of(p.steps.begin(), p.steps.end(),
                                                   [&](const Step& s) { return s.node == y; });
          },
          r);
      if (L >= 0) {
        p.near = L;
        p.steps.insert(p.steps.begin(), {A::kMove, o});
      }
    }
    return p;
  }

  // ---- worlds ----
  World startWorld(const Plan& p) const {
    World w;
    w.scene = blueprint;
    w.robot.slot(Slot::kRoom).type = std::string(node_type::kRoom);
    if (p.held >= 0) {
      w.robot.slot(Slot::kHeld) = slotCopy(node(p.held), Slot::kHeld);
      Node b;
      b.id = p.held;
      b.attr_mask = kAttrColor | kAttrLabel;  // GRID writes {"color": "", "label": ""}
      w.scene.replaceNode(b);
    }
    if (p.near >= 0) {
      w.robot.slot(Slot::kNear) = slotCopy(node(p.near), Slot::kNear);
      w.robot.slot(Slot::kRoom) = slotCopy(node(room.at(p.near)), Slot::kRoom);
    }
    return w;
  }

  bool goalsHold(const World& w, const std::vector<Goal>& goals) const {
    for (const auto& g : goals) {
      switch (g.kind) {
        case Goal::kAt: {
          const ObjectUid u = uid.at(g.object);
          bool ok = false;
          for (const auto& n : w.scene.nodes()) {
            if (n.uid != u || n.blank()) continue;
            auto c = w.scene.containerOf(n.id);
            ok = c && *c == g.target;
            break;
          }
          if (!ok) return false;
          break;
        }
        case Goal::kHolding:
          if (w.robot.slot(Slot::kHeld).uid != uid.at(g.object)) return false;
          break;
        case Goal::kNear:
          if (w.robot.slot(Slot::kNear).uid != uid.at(g.object)) return false;
          break;
        case Goal::kClosed: {
          const Node* n = w.scene.findNode(g.object);
          if (!n || !isClosed(*n)) return false;
          break;
        }
        case Goal::kOpen: {
          const Node* n = w.scene.findNode(g.object);
          if (!n || n->state.empty() || isClosed(*n)) return false;
          break;
        }
      }
    }
    return true;
  }

  // Runs the plan through the updater; nullopt when a precondition fails, the
  // goal is not reached or the instruction has no unambiguous wording.
  std::optional<GeneratedTask> execute(const Plan& p, std::int64_t id) {
    GeneratedTask g;
    g.task.id = id;
    g.task.type = p.type;
    World w = startWorld(p);
    g.stages.push_back(w);
    for (const auto& st : p.steps) {
      Subtask s = makeSubtask(w, st.action, st.node);
      try {
        apply(w, s, *profile);
      } catch (const Error& e) {
        if (e.code() == Code::kPrecondition) return std::nullopt;
        throw;
      }
      g.task.subtasks.push_back(std::move(s));
      g.stages.push_back(w);
    }
    g.task.subtasks.push_back(makeSubtask(w, Action::kFinish, kFloorId));
    if (!goalsHold(w, p.goals)) return std::nullopt;
    std::vector<Clause> clauses;
    for (const auto& c : p.clauses) {
      Clause cl;
      cl.kind = c.kind;
      for (auto [role, n] : c.roles) {
        int use = 0;
        for (std::size_t s = 0; s < p.steps.size(); ++s)
          if (p.steps[s].node == n) {
            use = static_cast<int>(s);
            break;
          }
        cl.roles.push_back({role, n, use});
      }
      clauses.push_back(std::move(cl));
    }
    auto text = realiser.realise(clauses, g.stages, rng);
    if (!text) return std::nullopt;
    g.task.instruction = std::move(text->text);
    g.references = std::move(text->references);
    return g;
  }

  // ---- long horizon ----
  // The node the robot is near in `w` (-1: none or unknown).
  NodeId nearNode(const World& w) const {
    const ObjectUid u = w.robot.slot(Slot::kNear).uid;
    if (u == 0) return -1;
    for (const auto& n : w.scene.nodes())
      if (n.uid == u && !n.blank()) return n.id;
    return -1;
  }

  // Subtasks achieving `g` from `w`, with the moves it needs.  Nearness is
  // tracked as the updater sets it: move X / open X / close X / place_to X ->
  // near X; pick from an openable container -> near it; other picks -> none.
  std::vector<Step> expand(const LGoal& g, const World& w) const {
    std::vector<Step> out;
    NodeId near = nearNode(w);
    auto moveTo = [&](NodeId n) {
      if (near != n) out.push_back({Action::kMove, n});
      near = n;
    };
    if (g.kind == LGoal::kDeliver || g.kind == LGoal::kFetch) {
      const NodeId o = g.object;
      auto c = w.scene.containerOf(o);
      const NodeId C = c ? *c : -1;
      const Node* cn = C >= 0 ? w.scene.findNode(C) : nullptr;
      if (cn && isClosed(*cn) && jointOf(*cn) != Joint::kNone) {
        const Joint j = jointOf(*cn);
        moveTo(C);
        out.push_back({openAction(j), C});
        out.push_back({Action::kPick, o});
        out.push_back({closeAction(j), C});
        near = C;
      } else {
        if (near != o && near != C) moveTo(o);
        out.push_back({Action::kPick, o});
        near = (cn && !cn->state.empty()) ? C : -1;
      }
    }
    if (g.kind == LGoal::kDeliver || g.kind == LGoal::kPutAway) {
      const NodeId T = g.target;
      const Node* tn = w.scene.findNode(T);
      moveTo(T);
      if (tn && isClosed(*tn) && jointOf(*tn) != Joint::kNone) {
        const Joint j = jointOf(*tn);
        out.push_back({openAction(j), T});
        out.push_back({Action::kPlaceTo, T});
        out.push_back({closeAction(j), T});
      } else {
        out.push_back({Action::kPlaceTo, T});
      }
    }
    if (g.kind == LGoal::kVisit) moveTo(g.target);
    return out;
  }

  // Simulates goals in `order`; the steps, or nullopt when infeasible.
  std::optional<std::vector<Step>> simulate(const std::vector<LGoal>& goals,
                                            const std::vector<int>& order, const World& start,
                                            int* room_changes) const {
    World w = start;
    std::vector<Step> all;
    int changes = 0;
    std::string last_room = w.robot.slot(Slot::kRoom).label;
    for (int gi : order) {
      for (const auto& st : expand(goals[gi], w)) {
        Subtask s = makeSubtask(w, st.action, st.node);
        if (!profile->violations(w, s).empty()) return std::nullopt;
        profile->applyUnchecked(w, s);
        const std::string& rl = w.robot.slot(Slot::kRoom).label;
        if (rl != last_room) {
          ++changes;
          last_room = rl;
        }
        all.push_back(st);
      }
    }
    if (room_changes) *room_changes = changes;
    return all;
  }

  std::optional<Plan> buildLong(Rng& r) const {
    Plan p;
    const double u = r.unit();
    if (u < 0.40) {
      p.start = Start::kNowhere;
    } else if (u < 0.75) {
      p.start = Start::kNear;
      p.near = r.pick(larges);
    } else {
      p.start = Start::kHoldNowhere;
      p.held = r.pick(smalls);
    }
    const double kw[] = {0.30, 0.45, 0.25};
    int k = 2 + static_cast<int>(r.weighted({kw[0], kw[1], kw[2]}));
    k = std::clamp(k, opt.min_goals, opt.max_goals);
    std::vector<LGoal> goals;
    std::unordered_set<NodeId> used;
    auto targetFor = [&](NodeId o) {
      NodeId best = -1;
      for (int tries = 0; tries < 6; ++tries) {
        NodeId t = r.pick(placeables);
        if (o >= 0 && t == cont.at(o)) continue;
        best = t;
        if (o >= 0 && room.at(t) == room.at(o) && tries < 5 && r.chance(0.8)) continue;
        break;
      }
      return best;
    };
    if (p.held >= 0) {
      used.insert(p.held);
      NodeId t = targetFor(p.held);
      if (t < 0) return std::nullopt;
      goals.push_back({LGoal::kPutAway, p.held, t});
    }
    while (static_cast<int>(goals.size()) < k) {
      NodeId o = -1;
      for (int tries = 0; tries < 20 && o < 0; ++tries) {
        NodeId c = r.pick(smalls);
        if (!used.count(c)) o = c;
      }
      if (o < 0) return std::nullopt;
      used.insert(o);
      NodeId t = targetFor(o);
      if (t < 0) return std::nullopt;
      goals.push_back({LGoal::kDeliver, o, t});
    }
    // The last goal may be a fetch (end holding an object) or a visit.
    const double v = r.unit();
    if (v < 0.12 && goals.back().kind == LGoal::kDeliver) {
      goals.back().kind = LGoal::kFetch;
      goals.back().target = -1;
    } else if (v < 0.24) {
      NodeId d = r.pick(larges);
      if (static_cast<int>(goals.size()) >= opt.max_goals) goals.pop_back();
      if (static_cast<int>(goals.size()) + 1 < opt.min_goals) return std::nullopt;
      goals.push_back({LGoal::kVisit, -1, d});
    }
    // Rooms involved.
    std::unordered_set<NodeId> rooms_seen;
    if (p.near >= 0) rooms_seen.insert(room.at(p.near));
    for (const auto& g : goals) {
      if (g.object >= 0) rooms_seen.insert(room.at(g.object));
      if (g.target >= 0) rooms_seen.insert(room.at(g.target));
    }
    if (static_cast<int>(rooms_seen.size()) < opt.min_rooms) return std::nullopt;

    // Search: every order of the goals, keeping put-away first and a fetch or
    // visit last; the executable order with the fewest subtasks and room
    // changes wins (ties broken at random).
    const World start = startWorld(p);
    std::vector<int> order(goals.size());
    std::iota(order.begin(), order.end(), 0);
    std::optional<std::vector<Step>> best;
    std::vector<int> best_order;
    double best_cost = 0;
    do {
      bool ok = true;
      for (std::size_t i = 0; i < order.size(); ++i) {
        const auto kind = goals[order[i]].kind;
        if (kind == LGoal::kPutAway && i != 0) ok = false;
        if ((kind == LGoal::kFetch || kind == LGoal::kVisit) && i + 1 != order.size()) ok = false;
      }
      if (!ok) continue;
      int changes = 0;
      auto steps = simulate(goals, order, start, &changes);
      if (!steps) continue;
      const double cost = steps->size() + 2.0 * changes + 0.5 * r.unit();
      if (!best || cost < best_cost) {
        best = std::move(steps);
        best_order = order;
        best_cost = cost;
      }
    } while (std::next_permutation(order.begin(), order.end()));
    if (!best) return std::nullopt;
    if (static_cast<int>(best->size()) < opt.min_subtasks) return std::nullopt;
    p.steps = std::move(*best);
    p.type = typeName(p.steps);

    // Goals to check and the clauses of the instruction.
    for (int gi : best_order) {
      const LGoal& g = goals[gi];
      Plan::ClauseSpec c;
      auto sourceContainer = [&]() -> NodeId {
        NodeId C = cont.at(g.object);
        return jointOf(node(C)) != Joint::kNone ? C : -1;
      };
      auto into = [&](NodeId t) { return jointOf(node(t)) != Joint::kNone; };
      switch (g.kind) {
        case LGoal::kDeliver: {
          NodeId C = sourceContainer();
          const bool in = into(g.target);
          c.kind = C >= 0 ? (in ? "lh_deliver_from_into" : "lh_deliver_from")
                          : (in ? "lh_deliver_into" : "lh_deliver");
          c.roles = {{'O', g.object}, {'T', g.target}};
          if (C >= 0) {
            c.roles.push_back({'C', C});
            p.goals.push_back({Goal::kClosed, C, -1});
          }
          if (in) p.goals.push_back({Goal::kClosed, g.target, -1});
          p.goals.push_back({Goal::kAt, g.object, g.target});
          break;
        }
        case LGoal::kPutAway: {
          const bool in = into(g.target);
          c.kind = in ? "lh_putaway_into" : "lh_putaway";
          c.roles = {{'H', g.object}, {'T', g.target}};
          if (in) p.goals.push_back({Goal::kClosed, g.target, -1});
          p.goals.push_back({Goal::kAt, g.object, g.target});
          break;
        }
        case LGoal::kFetch: {
          NodeId C = sourceContainer();
          c.kind = C >= 0 ? "lh_fetch_from" : "lh_fetch";
          c.roles = {{'O', g.object}};
          if (C >= 0) {
            c.roles.push_back({'C', C});
            p.goals.push_back({Goal::kClosed, C, -1});
          }
          p.goals.push_back({Goal::kHolding, g.object, -1});
          break;
        }
        case LGoal::kVisit:
          c.kind = "lh_visit";
          c.roles = {{'D', g.target}};
          p.goals.push_back({Goal::kNear, g.target, -1});
          break;
      }
      p.clauses.push_back(std::move(c));
    }
    return p;
  }

  // A go-to task (type move_finish): move to a large object, from nowhere or
  // from near another large object, a quarter of them holding something; in
  // 30 % of them the instruction names only the object's room.  With
  // go_to_small, a share of them moves to a small object instead, the hand
  // empty, the object named ("walk over to the candlestick").
  std::optional<Plan> buildGoTo(Rng& r) const {
    if (larges.empty()) return std::nullopt;
    Plan p;
    p.type = "move_finish";
    NodeId D = r.pick(larges);
    const bool small = opt.go_to_small > 0 && !smalls.empty() && r.chance(opt.go_to_small);
    if (small) D = r.pick(smalls);
    if (!small && r.chance(0.25) && !smalls.empty()) {
      p.start = Start::kHoldNowhere;
      p.held = r.pick(smalls);
    }
    if (r.chance(0.5)) {
      NodeId L = choose(
          larges, [&](NodeId y) { return y != D; }, r);
      if (L >= 0) p.near = L;
    }
    p.steps.push_back({Action::kMove, D});
    p.goals = {{Goal::kNear, D, -1}};
    if (!small && r.chance(0.3)) {
      // "Go to the kitchen": any large object of the room will do; D is one.
      p.clauses.push_back({"move_room_finish", {{'R', room.at(D)}}});
    } else {
      p.clauses.push_back({small ? "move_small_finish" : p.type, {{'D', D}}});
    }
    return p;
  }

  // An open-and-leave task (type move_RevOpen_finish or move_LongOpen_finish;
  // TaskOptions::leave_open): move to a closed container, open it, finish,
  // the hand empty, from nowhere or from near another large object ("open the
  // wardrobe and leave it open").
  std::optional<Plan> buildLeaveOpen(Rng& r) const {
    Plan p;
    const NodeId C = choose(
        larges, [&](NodeId y) { return joint(y) != Joint::kNone && closed(y); }, r);
    if (C < 0) return std::nullopt;
    if (r.chance(0.5)) {
      NodeId L = choose(
          larges, [&](NodeId y) { return y != C; }, r);
      if (L >= 0) p.near = L;
    }
    p.steps = {{Action::kMove, C}, {openAction(joint(C)), C}};
    p.type = typeName(p.steps);
    p.goals = {{Goal::kOpen, C, -1}};
    p.clauses.push_back({"leave_open", {{'C', C}}});
    return p;
  }

  GeneratedTask next(std::int64_t id) {
    for (int attempt = 0; attempt < 400; ++attempt) {
      std::optional<Plan> plan;
      if (opt.long_horizon) {
        plan = buildLong(rng);
      } else if (opt.go_to > 0 && rng.chance(opt.go_to)) {
        plan = buildGoTo(rng);
      } else if (opt.leave_open > 0 && rng.chance(opt.leave_open)) {
        plan = buildLeaveOpen(rng);
      } else {
        const int t = types[rng.weighted(weights)];
        const std::size_t tries = std::max<std::size_t>(1, smalls.size());
        for (std::size_t i = 0; i < tries && !plan; ++i) {
          NodeId o = deal(t);
          if (o < 0) break;
          plan = build(t, o, rng);
        }
      }
      if (!plan) continue;
      auto task = execute(*plan, id);
      if (task) return std::move(*task);
    }
    throw Error(Code::kInternal,
                fmt::format("could not build a valid task {} in 400 attempts (scene too small "
                            "or degenerate?)",
                            id));
  }
};

TaskGenerator::TaskGenerator(const SceneGraph& blueprint, TaskOptions opt, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(blueprint, std::move(opt), seed)) {}
TaskGenerator::~TaskGenerator() = default;
GeneratedTask TaskGenerator::next(std::int64_t id) { return impl_->next(id); }
std::string_view TaskGenerator::profileName() const { return impl_->profile->name(); }

}  // namespace sgdb::datagen
