// Scenes: rooms, furniture and objects drawn from the vocabulary
// (datagen/generator.h: generateScene, roomLayout, sceneLayout).
#include "datagen/generator.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "datagen/generator_internal.h"
#include "datagen/vocabulary.h"
#include "engine/error.h"

namespace sgdb::datagen {

using namespace internal;

namespace internal {

// ---- Vocabulary views ----------------------------------------------------------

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

void requireShare(const char* flag, double v) {
  if (!(v >= 0 && v <= 1))
    throw Error(Code::kInvalidArgument, fmt::format("{} must be in [0, 1], not {}", flag, v));
}

}  // namespace internal

namespace {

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
  requireShare("--look-alikes", o.look_alikes);
  requireShare("--workplace", o.workplace);
  requireShare("--no-colors", o.no_colors);
  requireShare("--repeat-rooms", o.repeat_rooms);
}

SceneGraph generateScene(const SceneOptions& o, Rng& rng) {
  validateSceneOptions(o);
  const vocab::Domain domain =
      o.workplace > 0 && rng.chance(o.workplace) ? vocab::Domain::kWorkplace : vocab::Domain::kHome;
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

}  // namespace sgdb::datagen
