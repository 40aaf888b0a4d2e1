#include "datagen/generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <regex>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "datagen/vocabulary.h"

namespace sgdb::datagen {

namespace grid = engine::grid;
using engine::EffectProfile;
using engine::profile;

namespace {

using vocab::Joint;
namespace fs = std::filesystem;

constexpr int kMaxObjects = 5000;
constexpr std::uint64_t kTaskStream = 0x7461736b73ULL;  // "tasks"

// ---- Vocabulary views ----------------------------------------------------------

struct VocabView {
  std::vector<const vocab::RoomKind*> rooms;
  std::vector<const vocab::LargeKind*> large;
  std::vector<const vocab::SmallKind*> small;
};

VocabView vocabFor(const SceneOptions& o, vocab::Domain d) {
  VocabView v;
  for (const auto& r : vocab::rooms(d)) v.rooms.push_back(&r);
  auto usable = [&](std::string_view label, bool held_out) {
    if (o.exclude_labels.count(std::string(label))) return false;
    return o.unseen_vocabulary || !held_out;
  };
  for (const auto& k : vocab::largeKinds(d))
    if (usable(k.label, k.held_out)) v.large.push_back(&k);
  for (const auto& k : vocab::smallKinds(d))
    if (usable(k.label, k.held_out)) v.small.push_back(&k);
  return v;
}

void checkVocab(const VocabView& v) {
  int rev = 0, lng = 0, place = 0;
  for (auto* k : v.large) {
    rev += k->joint == Joint::kRevolute;
    lng += k->joint == Joint::kLongitudinal;
    place += k->placeable;
  }
  if (rev == 0 || lng == 0 || place < 2 || v.small.size() < 2)
    throw Error(Code::kInvalidArgument,
                fmt::format("the object vocabulary left after excluding the training set's "
                            "labels is too small ({} revolute and {} longitudinal containers, {} "
                            "placeable large objects, {} small objects; need >= 1, 1, 2, 2)",
                            rev, lng, place, v.small.size()));
}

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

std::string objectKey(const Node& n) { return n.color + " " + n.label; }

}  // namespace

// ---- Scenes ----------------------------------------------------------------------

int roomCount(const SceneOptions& o) {
  if (o.rooms > 0) return o.rooms;
  int r = static_cast<int>(std::lround(o.objects / 10.5));
  r = std::clamp(r, 3, 16);
  return std::max(1, std::min(r, o.objects / 4));
}

void validateSceneOptions(const SceneOptions& o) {
  const int max_rooms = static_cast<int>(vocab::rooms().size());
  if (o.rooms < 0 || o.rooms > max_rooms)
    throw Error(Code::kInvalidArgument,
                fmt::format("--rooms {} is out of range (1..{}, or 0 for the default)", o.rooms,
                            max_rooms));
  if (o.objects > kMaxObjects)
    throw Error(Code::kInvalidArgument,
                fmt::format("--objects {} is too large (at most {})", o.objects, kMaxObjects));
  const int r = roomCount(o);
  const int need = std::max(8, 4 * r);
  if (o.objects < need)
    throw Error(Code::kInvalidArgument,
                fmt::format("--objects {} is too small for {} room{}: each room needs at least 2 "
                            "large and 2 small objects, so at least {} objects{}",
                            o.objects, r, r == 1 ? "" : "s", need,
                            o.rooms > 0 ? " (or pass fewer --rooms)" : ""));
  if (!(o.look_alikes >= 0 && o.look_alikes <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--look-alikes must be in [0, 1], not {}", o.look_alikes));
  if (!(o.workplace >= 0 && o.workplace <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--workplace must be in [0, 1], not {}", o.workplace));
  if (!(o.no_colors >= 0 && o.no_colors <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--no-colors must be in [0, 1], not {}", o.no_colors));
  if (!(o.repeat_rooms >= 0 && o.repeat_rooms <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--repeat-rooms must be in [0, 1], not {}", o.repeat_rooms));
}

SceneGraph generateScene(const SceneOptions& o, Rng& rng) {
  validateSceneOptions(o);
  const vocab::Domain domain = o.workplace > 0 && rng.chance(o.workplace)
                                   ? vocab::Domain::kWorkplace
                                   : vocab::Domain::kHome;
  const VocabView v = vocabFor(o, domain);
  checkVocab(v);
  // Drawn only when the option is on, so that the default output is unchanged.
  const bool colorless = o.no_colors > 0 && rng.chance(o.no_colors);
  const int R = roomCount(o);
  const int N = o.objects;
  // GRID's scene: 31 large and 42 small objects of 73.
  int L = static_cast<int>(std::lround(N * (0.38 + 0.08 * rng.unit())));
  L = std::clamp(L, 2 * R, N - 2 * R);
  const int S = N - L;

  // Rooms, GRID's room types preferred.
  std::vector<const vocab::RoomKind*> rooms;
  {
    std::vector<const vocab::RoomKind*> pool = v.rooms;
    for (int i = 0; i < R; ++i) {
      std::vector<double> w;
      for (auto* k : pool) w.push_back(k->in_grid ? 3.0 : 1.0);
      std::size_t j = rng.weighted(w);
      rooms.push_back(pool[j]);
      if (o.repeat_rooms > 0 && rng.chance(o.repeat_rooms)) continue;  // may recur
      pool.erase(pool.begin() + static_cast<std::ptrdiff_t>(j));
    }
  }
  std::vector<int> large_count(R, 2);
  {
    std::vector<double> w;
    for (int i = 0; i < R; ++i) w.push_back(0.6 + 0.8 * rng.unit());
    for (int i = 2 * R; i < L; ++i) ++large_count[rng.weighted(w)];
  }

  struct Obj {
    const vocab::LargeKind* lk = nullptr;
    const vocab::SmallKind* sk = nullptr;
    std::string color;
    int room = 0;     // room index
    int parent = -1;  // index into larges (small objects)
  };
  std::vector<Obj> larges;
  std::unordered_map<std::string, int> used_labels;
  std::unordered_set<std::string> room_keys;  // "room|colour label"

  std::unordered_map<std::string_view, std::vector<const vocab::LargeKind*>> at_home;
  for (auto* k : v.large)
    for (auto r : k->rooms) at_home[r].push_back(k);

  auto drawLarge = [&](int room, bool need_placeable, Joint want = Joint::kNone,
                       bool force_joint = false) {
    const auto& home = at_home[rooms[room]->label];
    const vocab::LargeKind* best = nullptr;
    for (int tries = 0; tries < 12; ++tries) {
      const vocab::LargeKind* k;
      std::vector<const vocab::LargeKind*> pool;
      const bool use_home = !home.empty() && rng.chance(0.55);
      for (auto* c : use_home ? home : v.large)
        if (!force_joint || c->joint == want) pool.push_back(c);
      if (pool.empty())
        for (auto* c : v.large)
          if (!force_joint || c->joint == want) pool.push_back(c);
      std::vector<double> w;
      // GRID: about a quarter of the large objects are openable.
      for (auto* c : pool)
        w.push_back((c->in_grid ? 2.0 : 1.0) * (c->placeable ? 1.0 : 0.25) *
                    (c->joint != Joint::kNone && !force_joint ? 0.6 : 1.0));
      k = pool[rng.weighted(w)];
      if (need_placeable && !k->placeable) continue;
      best = k;
      if (used_labels.count(std::string(k->label)) && tries < 6 && rng.chance(0.75)) continue;
      break;
    }
    return best;
  };
  auto pickColor = [&](const std::vector<std::string_view>& natural) {
    if (colorless) return std::string();
    const auto& pool = natural.empty() ? vocab::colors() : natural;
    return std::string(pool[rng.below(pool.size())]);
  };
  auto addLarge = [&](int room, const vocab::LargeKind* k) -> bool {
    for (int tries = 0; tries < 20; ++tries) {
      std::string color = pickColor({});
      std::string key = std::string(rooms[room]->label) + "|" + color + " " + std::string(k->label);
      if (room_keys.count(key)) continue;
      room_keys.insert(key);
      ++used_labels[std::string(k->label)];
      larges.push_back({k, nullptr, color, room, -1});
      return true;
    }
    return false;
  };
  // A copy of a large object of another room: same kind, same colour.
  auto addLookAlike = [&](int room, bool need_placeable) -> bool {
    std::vector<int> cand;
    for (int i = 0; i < static_cast<int>(larges.size()); ++i) {
      const Obj& x = larges[i];
      if (x.room == room || (need_placeable && !x.lk->placeable)) continue;
      const std::string key =
          std::string(rooms[room]->label) + "|" + x.color + " " + std::string(x.lk->label);
      if (!room_keys.count(key)) cand.push_back(i);
    }
    if (cand.empty()) return false;
    const Obj x = larges[rng.pick(cand)];
    room_keys.insert(std::string(rooms[room]->label) + "|" + x.color + " " +
                     std::string(x.lk->label));
    ++used_labels[std::string(x.lk->label)];
    larges.push_back({x.lk, nullptr, x.color, room, -1});
    return true;
  };
  for (int r = 0; r < R; ++r) {
    for (int j = 0; j < large_count[r]; ++j) {
      if (o.look_alikes > 0 && rng.chance(o.look_alikes) && addLookAlike(r, j < 2)) continue;
      for (int tries = 0; tries < 50; ++tries) {
        const vocab::LargeKind* k = drawLarge(r, j < 2);
        if (k && addLarge(r, k)) break;
      }
    }
  }
  // At least one container of each joint (GRID's open/close task types need them).
  for (Joint j : {Joint::kRevolute, Joint::kLongitudinal}) {
    bool have =
        std::any_of(larges.begin(), larges.end(), [&](const Obj& x) { return x.lk->joint == j; });
    if (have) continue;
    std::vector<int> cand;
    for (int i = 0; i < static_cast<int>(larges.size()); ++i)
      if (larges[i].lk->joint == Joint::kNone) cand.push_back(i);
    if (cand.empty()) break;
    int i = rng.pick(cand);
    Obj& x = larges[i];
    const vocab::LargeKind* k = drawLarge(x.room, true, j, true);
    std::string old =
        std::string(rooms[x.room]->label) + "|" + x.color + " " + std::string(x.lk->label);
    std::string key =
        std::string(rooms[x.room]->label) + "|" + x.color + " " + std::string(k->label);
    if (room_keys.count(key) && !colorless) {
      for (auto c : vocab::colors()) {
        key =
            std::string(rooms[x.room]->label) + "|" + std::string(c) + " " + std::string(k->label);
        if (!room_keys.count(key)) {
          x.color = std::string(c);
          break;
        }
      }
    }
    room_keys.erase(old);
    room_keys.insert(key);
    x.lk = k;
  }
  if (static_cast<int>(larges.size()) != L)
    throw Error(Code::kInternal, "generateScene: could not place the large objects");

  // Small objects.
  std::vector<Obj> smalls;
  std::unordered_set<std::string> cont_keys;  // "large index|colour label"
  std::vector<double> cont_w;
  for (const auto& x : larges)
    cont_w.push_back(!x.lk->placeable ? 0.4 : x.lk->joint != Joint::kNone ? 1.2 : 1.0);
  auto drawSmall = [&]() {
    const vocab::SmallKind* best = nullptr;
    for (int tries = 0; tries < 8; ++tries) {
      std::vector<double> w;
      for (auto* c : v.small) w.push_back(c->in_grid ? 2.0 : 1.0);
      const vocab::SmallKind* k = v.small[rng.weighted(w)];
      best = k;
      if (used_labels.count(std::string(k->label)) && tries < 5 && rng.chance(0.8)) continue;
      break;
    }
    return best;
  };
  auto containersOf = [&](Joint j) {
    std::vector<int> out;
    for (int i = 0; i < static_cast<int>(larges.size()); ++i)
      if (larges[i].lk->joint == j) out.push_back(i);
    return out;
  };
  for (int i = 0; i < S; ++i) {
    bool placed = false;
    for (int tries = 0; tries < 60 && !placed; ++tries) {
      int parent;
      if (i == 0 && !containersOf(Joint::kRevolute).empty())
        parent = rng.pick(containersOf(Joint::kRevolute));
      else if (i == 1 && !containersOf(Joint::kLongitudinal).empty())
        parent = rng.pick(containersOf(Joint::kLongitudinal));
      else
        parent = static_cast<int>(rng.weighted(cont_w));
      const vocab::SmallKind* k = drawSmall();
      std::string color = pickColor(k->colors);
      std::string key = std::to_string(parent) + "|" + color + " " + std::string(k->label);
      if (cont_keys.count(key)) continue;
      cont_keys.insert(key);
      ++used_labels[std::string(k->label)];
      smalls.push_back({nullptr, k, color, larges[parent].room, parent});
      placed = true;
    }
    if (!placed) throw Error(Code::kInternal, "generateScene: could not place a small object");
  }

  // Emit in GRID's order: floor; each room with its first 2-3 large objects;
  // the other large objects; the small objects.
  SceneGraph g;
  auto attrsEmpty = [](Node& n) { n.attr_mask = kAttrAll; };
  Node floor;
  floor.id = 0;
  floor.type = std::string(node_type::kFloor);
  attrsEmpty(floor);
  g.addNode(floor);
  NodeId next_id = 1;
  EdgeId next_edge = 0;
  std::vector<NodeId> room_id(R), large_id(larges.size(), -1);
  auto emit = [&](Node n, NodeId parent) {
    n.id = next_id++;
    n.attr_mask = kAttrAll;
    Edge e;
    e.id = next_edge++;
    e.type = "in";
    e.source = parent;
    e.target = n.id;
    NodeId id = n.id;
    g.addNode(std::move(n));
    g.addEdge(std::move(e));
    return id;
  };
  auto largeNode = [&](const Obj& x) {
    Node n;
    n.type = std::string(node_type::kLarge);
    n.color = x.color;
    n.label = std::string(x.lk->label);
    if (x.lk->placeable) {
      n.operations.push_back("place_to");
      if (x.lk->joint != Joint::kNone) {
        n.operations.emplace_back(vocab::openOperation(x.lk->joint));
        n.operations.emplace_back(vocab::closeOperation(x.lk->joint));
        n.state = std::string(vocab::closedState(x.lk->joint));
      }
    } else {
      n.operations.push_back("");  // GRID's window: operation [""]
    }
    return n;
  };
  std::vector<int> rest;
  for (int r = 0; r < R; ++r) {
    Node rn;
    rn.type = std::string(node_type::kRoom);
    rn.label = std::string(rooms[r]->label);
    room_id[r] = emit(std::move(rn), kFloorId);
    std::vector<int> mine;
    for (int i = 0; i < static_cast<int>(larges.size()); ++i)
      if (larges[i].room == r) mine.push_back(i);
    const std::size_t first = std::min<std::size_t>(mine.size(), 2 + rng.below(2));
    for (std::size_t j = 0; j < mine.size(); ++j) {
      if (j < first)
        large_id[mine[j]] = emit(largeNode(larges[mine[j]]), room_id[r]);
      else
        rest.push_back(mine[j]);
    }
  }
  rng.shuffle(rest);
  for (int i : rest) large_id[i] = emit(largeNode(larges[i]), room_id[larges[i].room]);
  std::vector<int> order(smalls.size());
  std::iota(order.begin(), order.end(), 0);
  rng.shuffle(order);
  for (int i : order) {
    const Obj& x = smalls[i];
    Node n;
    n.type = std::string(node_type::kSmall);
    n.color = x.color;
    n.label = std::string(x.sk->label);
    for (auto op : x.sk->operations) n.operations.emplace_back(op);
    emit(std::move(n), large_id[x.parent]);
  }
  return g;
}

std::string roomLayout(const SceneGraph& g, NodeId room) {
  std::vector<std::string> items;
  for (NodeId l : g.contentsOf(room)) {
    const Node& ln = g.getNode(l);
    std::vector<std::string> inner;
    for (NodeId s : g.contentsOf(l)) {
      const Node& sn = g.getNode(s);
      if (!sn.blank()) inner.push_back(objectKey(sn));
    }
    std::sort(inner.begin(), inner.end());
    std::string t = objectKey(ln) + "[";
    for (std::size_t i = 0; i < inner.size(); ++i) t += (i ? ";" : "") + inner[i];
    items.push_back(t + "]");
  }
  std::sort(items.begin(), items.end());
  std::string out = g.getNode(room).label + "{";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? "," : "") + items[i];
  return out + "}";
}

std::vector<std::string> roomLayouts(const SceneGraph& g) {
  std::vector<std::string> out;
  for (const auto& n : g.nodes())
    if (n.type == node_type::kRoom) out.push_back(roomLayout(g, n.id));
  std::sort(out.begin(), out.end());
  return out;
}

std::string sceneLayout(const SceneGraph& g) {
  std::string out;
  for (const auto& r : roomLayouts(g)) out += r + "\n";
  return out;
}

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
  if (!(o.go_to >= 0 && o.go_to <= 1))
    throw Error(Code::kInvalidArgument, fmt::format("--go-to must be in [0, 1], not {}", o.go_to));
  if (!(o.realiser.typo >= 0 && o.realiser.typo <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--typos must be in [0, 1], not {}", o.realiser.typo));
  if (!(o.realiser.relative >= 0 && o.realiser.relative <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--relative-clauses must be in [0, 1], not {}", o.realiser.relative));
  for (auto [name, v] :
       {std::pair{"--terse", o.realiser.terse}, std::pair{"--extra-room", o.realiser.extra_room},
        std::pair{"--extra-container", o.realiser.extra_container}})
    if (!(v >= 0 && v <= 1))
      throw Error(Code::kInvalidArgument, fmt::format("{} must be in [0, 1], not {}", name, v));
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
  if (!(o.start_near >= 0 && o.start_near <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--start-near must be in [0, 1], not {}", o.start_near));
  if (!(o.start_away >= 0 && o.start_away <= 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("--start-away must be in [0, 1], not {}", o.start_away));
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
  enum Kind { kAt, kHolding, kNear, kClosed } kind;
  NodeId object = -1;  // blueprint id of the object (kAt, kHolding) or node (kNear, kClosed)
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
    auto sameRoomTarget = [&](NodeId x) {
      return chooseTarget([&](NodeId y) { return room.at(y) == room.at(x) && y != cont.at(x); }, r);
    };
    auto anyTarget = [&](NodeId x) {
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
        (p.start == Start::kNowhere || p.start == Start::kHoldNowhere) && r.chance(opt.start_near)) {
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
            return y != cont.at(o) &&
                   std::none_of(p.steps.begin(), p.steps.end(),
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
  // 30 % of them the instruction names only the object's room.
  std::optional<Plan> buildGoTo(Rng& r) const {
    if (larges.empty()) return std::nullopt;
    Plan p;
    p.type = "move_finish";
    const NodeId D = r.pick(larges);
    if (r.chance(0.25) && !smalls.empty()) {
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
    if (r.chance(0.3)) {
      // "Go to the kitchen": any large object of the room will do; D is one.
      p.clauses.push_back({"move_room_finish", {{'R', room.at(D)}}});
    } else {
      p.clauses.push_back({p.type, {{'D', D}}});
    }
    return p;
  }

  GeneratedTask next(std::int64_t id) {
    for (int attempt = 0; attempt < 400; ++attempt) {
      std::optional<Plan> plan;
      if (opt.long_horizon) {
        plan = buildLong(rng);
      } else if (opt.go_to > 0 && rng.chance(opt.go_to)) {
        plan = buildGoTo(rng);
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

// ---- Datasets --------------------------------------------------------------------

void validateOptions(const GeneratorOptions& o) {
  if (o.out.empty())
    throw Error(Code::kInvalidArgument, "--out is required (the output directory)");
  if (o.scenes < 1 || o.scenes > 100000)
    throw Error(Code::kInvalidArgument,
                fmt::format("--scenes {} is out of range (1..100000)", o.scenes));
  if (o.tasks_per_scene < 1 || o.tasks_per_scene > 1000000)
    throw Error(
        Code::kInvalidArgument,
        fmt::format("--tasks-per-scene {} is out of range (1..1000000)", o.tasks_per_scene));
  if (o.first_scene < 0)
    throw Error(Code::kInvalidArgument,
                fmt::format("--first-scene {} must not be negative", o.first_scene));
  validateSceneOptions(o.scene);
  validateTaskOptions(o.tasks);
  const int rooms = roomCount(o.scene);
  if (o.tasks.long_horizon && rooms < o.tasks.min_rooms)
    throw Error(Code::kInvalidArgument,
                fmt::format("long-horizon tasks need at least {} rooms, but the scenes have {} "
                            "(raise --rooms or --objects)",
                            o.tasks.min_rooms, rooms));
  for (const auto& dir : o.unseen_from) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
      throw Error(Code::kInvalidArgument,
                  fmt::format("--unseen-from {}: no such directory", dir.string()));
    if (fs::exists(o.out, ec) && fs::equivalent(o.out, dir, ec))
      throw Error(Code::kInvalidArgument, "--unseen-from must name a directory other than --out");
  }
}

namespace {

std::string unseenList(const GeneratorOptions& o) {
  std::string s;
  for (const auto& d : o.unseen_from) s += (s.empty() ? "" : ",") + d.string();
  return s;
}

// Removes the GRID files of scene `n` in `dir` (for --force).
void removeScene(const fs::path& dir, int n) {
  std::error_code ec;
  fs::remove(grid::blueprintPath(dir, n), ec);
  fs::remove(grid::tasksPath(dir, n), ec);
  fs::remove_all(grid::graphsDir(dir, n), ec);
}

}  // namespace

GenerateReport generateDataset(const GeneratorOptions& o,
                               const std::function<void(std::int64_t, std::int64_t)>& progress) {
  validateOptions(o);
  const auto t0 = std::chrono::steady_clock::now();
  GenerateReport rep;

  // The training set to stay away from.
  std::unordered_set<std::string> train_rooms, train_scenes;
  SceneOptions sopt = o.scene;
  for (const auto& dir : o.unseen_from) {
    for (int n : grid::listScenes(dir)) {
      SceneGraph g = grid::readSceneGraph(grid::blueprintPath(dir, n));
      for (auto& r : roomLayouts(g)) train_rooms.insert(std::move(r));
      train_scenes.insert(sceneLayout(g));
      if (sopt.unseen_vocabulary)
        for (const auto& nd : g.nodes())
          if (nd.type == node_type::kLarge || nd.type == node_type::kSmall)
            sopt.exclude_labels.insert(nd.label);
    }
  }
  if (sopt.unseen_vocabulary && o.unseen_from.empty()) {
    // No training set given: "unseen" = labels ordinary generation never uses.
    for (auto d : vocab::domains()) {
      for (const auto& k : vocab::largeKinds(d))
        if (!k.held_out) sopt.exclude_labels.insert(std::string(k.label));
      for (const auto& k : vocab::smallKinds(d))
        if (!k.held_out) sopt.exclude_labels.insert(std::string(k.label));
    }
  }
  checkVocab(vocabFor(sopt, vocab::Domain::kHome));
  if (sopt.workplace > 0) checkVocab(vocabFor(sopt, vocab::Domain::kWorkplace));

  // The output directory.
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec)
    throw Error(Code::kInvalidArgument, fmt::format("--out {}: cannot create the directory: {}",
                                                    o.out.string(), ec.message()));
  {
    static const std::regex kRe(R"(scene\.(\d+)\.scene_graph\.json)");
    std::vector<int> existing;
    for (const auto& ent : fs::directory_iterator(o.out)) {
      std::smatch m;
      std::string name = ent.path().filename().string();
      if (std::regex_match(name, m, kRe)) existing.push_back(std::stoi(m[1].str()));
    }
    if (!existing.empty() && !o.force)
      throw Error(Code::kInvalidArgument,
                  fmt::format("--out {} already holds a GRID dataset (scene.{}.scene_graph.json); "
                              "choose an empty directory or pass --force to replace it",
                              o.out.string(), existing.front()));
    for (int n : existing) removeScene(o.out, n);
  }

  const std::int64_t total = static_cast<std::int64_t>(o.scenes) * o.tasks_per_scene;
  std::int64_t done = 0;
  for (int sc = 0; sc < o.scenes; ++sc) {
    const int n = o.first_scene + sc;
    SceneGraph g;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 20000)
        throw Error(Code::kInvalidArgument,
                    fmt::format("could not draw a scene whose layout is unseen in {} (scene {})",
                                unseenList(o), n));
      Rng srng(
          Rng::derive(o.seed, static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(attempt)));
      g = generateScene(sopt, srng);
      if (o.unseen_from.empty()) break;
      bool clash = train_scenes.count(sceneLayout(g)) != 0;
      for (const auto& r : roomLayouts(g)) clash = clash || train_rooms.count(r) != 0;
      if (!clash) break;
      ++rep.layout_rejections;
    }
    const std::string blueprint_text = grid::dumpSceneGraph(g);
    grid::writeFile(grid::blueprintPath(o.out, n), blueprint_text);
    fs::create_directories(grid::graphsDir(o.out, n), ec);
    if (ec)
      throw Error(Code::kInvalidArgument,
                  fmt::format("{}: cannot create the directory: {}",
                              grid::graphsDir(o.out, n).string(), ec.message()));
    rep.files += 1;
    TaskGenerator tg(g, o.tasks, Rng::derive(o.seed ^ kTaskStream, static_cast<std::uint64_t>(n)));
    std::vector<Task> tasks;
    tasks.reserve(o.tasks_per_scene);
    for (int k = 0; k < o.tasks_per_scene; ++k) {
      GeneratedTask gt = tg.next(k);
      std::string sg_text;
      for (std::size_t s = 0; s < gt.stages.size(); ++s) {
        const World& w = gt.stages[s];
        // A move (and the blueprint at stage 0 with an empty hand) leaves the
        // scene as it was: reuse its text.
        if (s == 0) {
          sg_text = w.robot.holding() ? grid::dumpSceneGraph(w.scene) : blueprint_text;
        } else if (gt.task.subtasks[s - 1].action != Action::kMove) {
          sg_text = grid::dumpSceneGraph(w.scene);
        }
        grid::writeFile(grid::stagePath(o.out, n, k, static_cast<int>(s), false), sg_text);
        grid::writeFile(grid::stagePath(o.out, n, k, static_cast<int>(s), true),
                        grid::dumpRobotGraph(w.robot));
        rep.files += 2;
      }
      rep.subtasks += static_cast<std::int64_t>(gt.task.subtasks.size());
      for (const auto& s : gt.task.subtasks) ++rep.per_action[std::string(actionName(s.action))];
      ++rep.per_type[gt.task.type];
      tasks.push_back(std::move(gt.task));
      ++rep.tasks;
      ++done;
      if (progress) progress(done, total);
    }
    grid::writeFile(grid::tasksPath(o.out, n), grid::dumpTasks(tasks));
    rep.files += 1;
    ++rep.scenes;
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace sgdb::datagen
