// history(episode, object) — where one physical object was, and in what
// state, over an episode: one row per interval of stages in which nothing
// about it changed.  Identity follows the object's uid across pick/place
// (GRID gives a placed object a new node id; its uid stays).
//
//   CREATE TABLE history(
//     stage_from INTEGER,      -- first stage of the interval
//     stage_to INTEGER,        -- first stage after it; NULL = still so at the latest stage
//     place TEXT,              -- 'scene' (a scene node) | 'held' (in the robot's hand)
//                              --   | 'absent' (neither)
//     node INTEGER,            -- the scene node carrying the object (NULL unless 'scene')
//     type TEXT, label TEXT, color TEXT, state TEXT,
//     container INTEGER,       -- what it is in/on ('scene'); NULL when held
//     container_label TEXT,
//     room INTEGER,            -- its room; when held, the room the robot is in
//     room_label TEXT,
//     uid INTEGER,             -- the object's identity (also usable as the argument)
//     episode HIDDEN,          -- argument 1 (required)
//     object HIDDEN            -- argument 2: a scene node id, see below
//   );
//
//   SELECT * FROM history(1, 45);                        -- the pear, node 45 at stage 0
//   SELECT stage_from, place, room_label FROM history WHERE episode = 1 AND uid = 46;
//
// `object` is a scene node id of the episode's stage 0 (the numbering GRID's
// subtasks use); its uid is taken there.  When that node is blank at stage 0
// (the robot starts holding it), the blueprint node of that id names it; a
// node that only appears later (a placed object's new id) is resolved at its
// first stage, so history(e, 45) and history(e, 97) agree when 97 is 45 after
// place_to.  Unknown node: SQL error.  Alternatively constrain the `uid`
// column (uid = ?) instead of passing `object`; an uid that never occurs in
// the episode gives no rows.
//
// Cost: one pass over the episode's version rows (node and edge versions,
// the robot's held slot, and its room slot only when the object is held),
// replayed in stage order; the containment chain is recomputed only at stages
// that touch the object, its container chain or their neighbours.
//
// xBestIndex: idxNum bit 0 (1) = `episode = ?`, bit 1 (2) = `object = ?`,
// bit 2 (4) = `uid = ?` (argv in that order).  episode is required, and one
// of object / uid; with both, rows are those of object whose uid matches.
// (Bits 8 and up of idxNum carry colUsed: unused columns are not filled;
// see query/sql_vtab.h.)

#include <algorithm>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "query/sql_vtab.h"

namespace sgdb::query {
namespace {

enum Col {
  kFrom,
  kTo,
  kPlace,
  kNode,
  kType,
  kLabel,
  kColor,
  kState,
  kContainer,
  kContainerLabel,
  kRoom,
  kRoomLabel,
  kUid,
  kEpisode,
  kObject,
  kColumns
};

struct Lite {
  std::string type, label, color, state;
  ObjectUid uid = 0;
};

struct EdgeLite {
  std::string type;
  NodeId source = 0, target = 0;
};

// Snapshot edge order: blueprint edges by id, then added edges by id.
using EdgeKey = std::pair<bool, EdgeId>;  // (not in blueprint, id)

struct Placement {
  std::string place;
  std::optional<NodeId> node;
  std::string type, label, color, state;
  std::optional<NodeId> container, room;
  std::optional<std::string> container_label, room_label;
  bool operator==(const Placement& o) const {
    return place == o.place && node == o.node && type == o.type && label == o.label &&
           color == o.color && state == o.state && container == o.container && room == o.room &&
           container_label == o.container_label && room_label == o.room_label;
  }
};

struct NodeEvent {
  NodeId id;
  StageIndex stage;
  bool present;
  Lite lite;
};
struct EdgeEvent {
  EdgeId id;
  StageIndex stage;
  bool present;
  EdgeLite lite;
};
struct SlotEvent {
  int slot;
  StageIndex stage;
  Lite lite;
};

class History {
 public:
  static constexpr const char* kName = "history";
  static constexpr const char* kSchema =
      "CREATE TABLE x(stage_from INTEGER, stage_to INTEGER, place TEXT, node INTEGER, "
      "type TEXT, label TEXT, color TEXT, state TEXT, container INTEGER, container_label TEXT, "
      "room INTEGER, room_label TEXT, uid INTEGER, episode HIDDEN, object HIDDEN)";

  explicit History(sqlite3* db) : reader_(db) {}

  int bestIndex(sqlite3_index_info* info) {
    int rc = vtab::bestIndexArgs(info, {kEpisode, kObject, kUid}, 1, 50, 20);
    if (rc == SQLITE_OK && !(info->idxNum & 6)) {
      info->estimatedCost = 1e300;  // needs object or uid
      info->estimatedRows = 1000000000;
    }
    return rc;
  }

  void filter(int mask, sqlite3_value** argv, vtab::RowSet& out) {
    using engine::Code;
    using engine::Error;
    const char* sig = "history(episode, object) or history WHERE episode = ? AND uid = ?";
    if (!(mask & 1))
      throw Error(Code::kInvalidArgument, fmt::format("the episode argument is required: {}", sig));
    if (!(mask & 6))
      throw Error(Code::kInvalidArgument, fmt::format("the object argument is required: {}", sig));
    int a = 0;
    auto ep = vtab::intArg(argv[a++], "episode", false);
    std::optional<std::int64_t> object, uid_arg;
    if (mask & 2) object = vtab::intArg(argv[a++], "object", false);
    if (mask & 4) uid_arg = vtab::intArg(argv[a++], "uid", false);
    meta_ = reader_.episode(*ep);
    ObjectUid uid = object ? resolveObject(*object) : *uid_arg;
    out.reset(kColumns);
    if (uid_arg && *uid_arg != uid) return;
    if (uid == 0) return;
    run(uid, object, out);
  }

 private:
  // The uid of scene node `object` at stage 0 (see the header comment).
  ObjectUid resolveObject(NodeId object) {
    using engine::Code;
    using engine::Error;
    const auto& bp = reader_.blueprintNodes(meta_.scene);
    const NodeRow* bpn = nullptr;
    auto it = std::lower_bound(bp.begin(), bp.end(), object,
                               [](const NodeRow& n, NodeId id) { return n.id < id; });
    if (it != bp.end() && it->id == object) bpn = &*it;
    storage::Statement& st = reader_.stmt(
        "SELECT present, uid, type FROM node_version WHERE episode_id = ?1 AND node_id = ?2 "
        "AND stage_from = 0");
    st.bind(1, meta_.id).bind(2, object);
    std::optional<ObjectUid> at0;
    bool removed0 = false;
    if (st.step()) {
      if (st.integer(0))
        at0 = st.integer(1);
      else
        removed0 = true;
    } else if (bpn) {
      at0 = bpn->uid;
    }
    st.reset();
    if (at0 && *at0 != 0) return *at0;
    if (at0 || removed0) {
      // Blank at stage 0: the blueprint's object of that id (held at the start).
      if (bpn && bpn->uid != 0) return bpn->uid;
      throw Error(Code::kNotFound,
                  fmt::format("node {} is blank at stage 0 of episode {}; it names no object",
                              object, meta_.id));
    }
    storage::Statement& later = reader_.stmt(
        "SELECT uid, stage_from FROM node_version WHERE episode_id = ?1 AND node_id = ?2 AND "
        "present = 1 AND uid != 0 ORDER BY stage_from LIMIT 1");
    later.bind(1, meta_.id).bind(2, object);
    if (later.step()) {
      ObjectUid u = later.integer(0);
      later.reset();
      return u;
    }
    later.reset();
    throw Error(Code::kNotFound,
                fmt::format("episode {} has no node {} (at stage 0 or later; stages 0..{})",
                            meta_.id, object, meta_.latest));
  }

  void load() {
    nodes_.clear();
    edges_.clear();
    incident_.clear();
    carriers_.clear();
    rooms_by_uid_.clear();
    node_events_.clear();
    edge_events_.clear();
    slot_events_.clear();
    bp_edges_.clear();
    for (const auto& n : reader_.blueprintNodes(meta_.scene))
      setNode(n.id, Lite{n.type, n.label, n.color, n.state, n.uid});
    for (const auto& e : reader_.blueprintEdges(meta_.scene)) {
      bp_edges_.insert(e.id);
      setEdge(e.id, EdgeLite{e.type, e.source, e.target});
    }
    storage::Statement& nv = reader_.stmt(
        "SELECT node_id, stage_from, present, type, label, color, state, uid FROM node_version "
        "WHERE episode_id = ?1");
    nv.bind(1, meta_.id);
    while (nv.step()) {
      NodeEvent ev;
      ev.id = nv.integer(0);
      ev.stage = static_cast<StageIndex>(nv.integer(1));
      ev.present = nv.integer(2) != 0;
      ev.lite.type = nv.textView(3);
      ev.lite.label = nv.textView(4);
      ev.lite.color = nv.textView(5);
      ev.lite.state = nv.textView(6);
      ev.lite.uid = nv.integer(7);
      node_events_.push_back(std::move(ev));
    }
    nv.reset();
    storage::Statement& evs = reader_.stmt(
        "SELECT edge_id, stage_from, present, type, source, target FROM edge_version "
        "WHERE episode_id = ?1");
    evs.bind(1, meta_.id);
    while (evs.step()) {
      EdgeEvent ev;
      ev.id = evs.integer(0);
      ev.stage = static_cast<StageIndex>(evs.integer(1));
      ev.present = evs.integer(2) != 0;
      ev.lite.type = evs.textView(3);
      ev.lite.source = evs.integer(4);
      ev.lite.target = evs.integer(5);
      edge_events_.push_back(std::move(ev));
    }
    evs.reset();
  }

  void loadSlots(ObjectUid uid) {
    storage::Statement& held = reader_.stmt(
        "SELECT stage_from, stage_to, type, label, color, state, uid FROM robot_version "
        "WHERE episode_id = ?1 AND slot = 2");
    held.bind(1, meta_.id);
    std::int64_t lo = kOpenStage, hi = -1;
    while (held.step()) {
      SlotEvent ev;
      ev.slot = 2;
      ev.stage = static_cast<StageIndex>(held.integer(0));
      ev.lite = Lite{held.text(2), held.text(3), held.text(4), held.text(5), held.integer(6)};
      if (ev.lite.uid == uid) {
        lo = std::min<std::int64_t>(lo, held.integer(0));
        hi = std::max<std::int64_t>(hi, held.integer(1));
      }
      slot_events_.push_back(std::move(ev));
    }
    held.reset();
    if (hi < 0) return;  // never held: the room slot does not matter
    storage::Statement& room = reader_.stmt(
        "SELECT stage_from, type, label, color, state, uid FROM robot_version "
        "WHERE episode_id = ?1 AND slot = 3 AND stage_from < ?3 AND stage_to > ?2");
    room.bind(1, meta_.id).bind(2, lo).bind(3, hi);
    while (room.step()) {
      SlotEvent ev;
      ev.slot = 3;
      ev.stage = static_cast<StageIndex>(room.integer(0));
      ev.lite = Lite{room.text(1), room.text(2), room.text(3), room.text(4), room.integer(5)};
      slot_events_.push_back(std::move(ev));
    }
    room.reset();
  }

  // ---- the replayed state ----

  void setNode(NodeId id, const Lite& l) {
    auto it = nodes_.find(id);
    if (it != nodes_.end()) {
      // Same identity and type (a state or attribute change): the indexes stand.
      if (it->second.uid != l.uid || it->second.type != l.type) {
        unindexNode(id, it->second);
        indexNode(id, l);
      }
      it->second = l;
      return;
    }
    indexNode(id, l);
    nodes_.emplace(id, l);
  }
  void removeNode(NodeId id) {
    auto it = nodes_.find(id);
    if (it == nodes_.end()) return;
    unindexNode(id, it->second);
    nodes_.erase(it);
  }
  void indexNode(NodeId id, const Lite& l) {
    if (l.uid == uid_ && uid_ != 0) carriers_.insert(id);
    if (l.type == engine::node_type::kRoom && l.uid != 0) rooms_by_uid_[l.uid].insert(id);
  }
  void unindexNode(NodeId id, const Lite& l) {
    carriers_.erase(id);
    if (l.type == engine::node_type::kRoom && l.uid != 0) {
      auto it = rooms_by_uid_.find(l.uid);
      if (it != rooms_by_uid_.end()) it->second.erase(id);
    }
  }
  void unlinkEdge(EdgeKey k, const EdgeLite& e) {
    if (e.type != "in") return;
    for (NodeId n : {e.source, e.target}) {
      auto it = incident_.find(n);
      if (it == incident_.end()) continue;
      auto& v = it->second;
      v.erase(std::remove(v.begin(), v.end(), k), v.end());
    }
  }
  void linkEdge(EdgeKey k, const EdgeLite& e) {
    if (e.type != "in") return;
    auto add = [&](NodeId n) {
      auto& v = incident_[n];
      v.insert(std::lower_bound(v.begin(), v.end(), k), k);
    };
    add(e.target);
    if (e.source != e.target) add(e.source);
  }
  void setEdge(EdgeId id, EdgeLite e) {
    EdgeKey k{!bp_edges_.count(id), id};
    auto it = edges_.find(k);
    if (it != edges_.end()) unlinkEdge(k, it->second);
    linkEdge(k, e);
    edges_[k] = std::move(e);
  }
  void removeEdge(EdgeId id) {
    EdgeKey k{!bp_edges_.count(id), id};
    auto it = edges_.find(k);
    if (it == edges_.end()) return;
    unlinkEdge(k, it->second);
    edges_.erase(it);
  }

  const std::string* typeOf(NodeId id) const {
    auto it = nodes_.find(id);
    return it == nodes_.end() ? nullptr : &it->second.type;
  }
  template <class F>
  void forEachIn(NodeId id, const F& f) const {
    auto it = incident_.find(id);
    if (it == incident_.end()) return;
    for (const EdgeKey& k : it->second) {
      const EdgeLite& e = edges_.at(k);
      f(e.source, e.target);
    }
  }

  // Where the object is now; also refreshes watch_.
  std::vector<Placement> place() {
    std::vector<Placement> out;
    watch_.clear();
    auto typeOfF = [this](NodeId n) { return typeOf(n); };
    auto forEachF = [this](NodeId n, const auto& f) { forEachIn(n, f); };
    auto watchAround = [&](NodeId n) {
      watch_.insert(n);
      forEachIn(n, [&](NodeId s, NodeId t) {
        watch_.insert(s);
        watch_.insert(t);
      });
    };
    std::vector<NodeId> carriers(carriers_.begin(), carriers_.end());
    std::sort(carriers.begin(), carriers.end());
    for (NodeId c : carriers) {
      const Lite& l = nodes_.at(c);
      Placement p;
      p.place = "scene";
      p.node = c;
      p.type = l.type;
      p.label = l.label;
      p.color = l.color;
      p.state = l.state;
      watchAround(c);
      p.container = containerRule(c, typeOfF, forEachF);
      if (p.container) {
        auto it = nodes_.find(*p.container);
        if (it != nodes_.end()) p.container_label = it->second.label;
      }
      // Walk up the chain (as roomRule does), watching every node on it.
      std::optional<NodeId> cur = c;
      for (std::size_t guard = 0; cur && guard <= nodes_.size(); ++guard) {
        const std::string* t = typeOf(*cur);
        if (!t) break;
        watchAround(*cur);
        if (*t == engine::node_type::kRoom) {
          p.room = cur;
          p.room_label = nodes_.at(*cur).label;
          break;
        }
        cur = containerRule(*cur, typeOfF, forEachF);
      }
      out.push_back(std::move(p));
    }
    if (held_.uid == uid_) {
      Placement p;
      p.place = "held";
      p.type = held_.type;
      p.label = held_.label;
      p.color = held_.color;
      p.state = held_.state;
      if (!room_.type.empty()) {
        if (!room_.label.empty()) p.room_label = room_.label;
        auto it = rooms_by_uid_.find(room_.uid);
        if (room_.uid != 0 && it != rooms_by_uid_.end() && it->second.size() == 1) {
          p.room = *it->second.begin();
          for (NodeId r : it->second) watch_.insert(r);
        }
      }
      out.push_back(std::move(p));
    }
    if (out.empty()) {
      Placement p;
      p.place = "absent";
      out.push_back(std::move(p));
    }
    return out;
  }

  void run(ObjectUid uid, std::optional<NodeId> object, vtab::RowSet& out) {
    uid_ = uid;
    load();
    // Re-index carriers for this uid (load() indexed before uid_ was final).
    carriers_.clear();
    for (const auto& [id, l] : nodes_)
      if (l.uid == uid_) carriers_.insert(id);
    loadSlots(uid);
    held_ = Lite{};
    room_ = Lite{};

    // Event order: by stage (a counting sort: stages are 0..latest); within a
    // stage the order does not matter.  Versions past the latest stage (none
    // in a consistent database) are dropped.
    const std::size_t kEdgeTag = std::size_t{1} << 62, kSlotTag = std::size_t{1} << 63;
    const std::size_t nstages = static_cast<std::size_t>(meta_.latest) + 1;
    std::vector<std::uint32_t> start(nstages + 1, 0);
    auto inRange = [&](StageIndex st) { return st >= 0 && st <= meta_.latest; };
    for (const auto& e : node_events_)
      if (inRange(e.stage)) ++start[static_cast<std::size_t>(e.stage) + 1];
    for (const auto& e : edge_events_)
      if (inRange(e.stage)) ++start[static_cast<std::size_t>(e.stage) + 1];
    for (const auto& e : slot_events_)
      if (inRange(e.stage)) ++start[static_cast<std::size_t>(e.stage) + 1];
    for (std::size_t k = 1; k <= nstages; ++k) start[k] += start[k - 1];
    std::vector<std::pair<StageIndex, std::size_t>> order(start[nstages]);
    {
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      auto put = [&](StageIndex st, std::size_t tagged) {
        if (inRange(st)) order[fill[static_cast<std::size_t>(st)]++] = {st, tagged};
      };
      for (std::size_t k = 0; k < node_events_.size(); ++k) put(node_events_[k].stage, k);
      for (std::size_t k = 0; k < edge_events_.size(); ++k)
        put(edge_events_[k].stage, k | kEdgeTag);
      for (std::size_t k = 0; k < slot_events_.size(); ++k)
        put(slot_events_[k].stage, k | kSlotTag);
    }

    // The open rows are `cur`, all since `open_from` (a change closes them all).
    std::vector<Placement> cur;
    StageIndex open_from = 0;
    bool first = true;
    bool seen = false;
    auto emit = [&](StageIndex from, std::optional<StageIndex> to, const Placement& p) {
      std::size_t r = out.addRow();
      out.setInt(r, kFrom, from);
      if (to) out.setInt(r, kTo, *to);
      out.setSharedText(r, kPlace, p.place);
      out.setOptInt(r, kNode, p.node);
      if (p.place != "absent") {
        out.setSharedText(r, kType, p.type);
        out.setSharedText(r, kLabel, p.label);
        out.setSharedText(r, kColor, p.color);
        out.setSharedText(r, kState, p.state);
      }
      out.setOptInt(r, kContainer, p.container);
      if (p.container_label) out.setSharedText(r, kContainerLabel, *p.container_label);
      out.setOptInt(r, kRoom, p.room);
      if (p.room_label) out.setSharedText(r, kRoomLabel, *p.room_label);
      out.setInt(r, kUid, uid_);
      out.setInt(r, kEpisode, meta_.id);
      if (object) out.setInt(r, kObject, *object);
    };

    std::size_t i = 0;
    while (i < order.size() || first) {
      StageIndex s = i < order.size() ? order[i].first : 0;
      if (s > meta_.latest) break;
      if (first && s != 0) s = 0;  // nothing at stage 0 in the tables: the blueprint holds
      bool relevant = first;
      // structural: the set of carriers, a container chain or the robot's
      // hand/room may have changed; otherwise only a carrier's own
      // attributes did, and the placements are patched in place.
      bool structural = first;
      for (; i < order.size() && order[i].first == s; ++i) {
        std::size_t k = order[i].second;
        if (k & kSlotTag) {
          const SlotEvent& ev = slot_events_[k & ~kSlotTag];
          if (ev.slot == 2) {
            if (held_.uid == uid_ || ev.lite.uid == uid_) relevant = structural = true;
            held_ = ev.lite;
          } else {
            if (held_.uid == uid_) relevant = structural = true;
            room_ = ev.lite;
          }
        } else if (k & kEdgeTag) {
          const EdgeEvent& ev = edge_events_[k & ~kEdgeTag];
          if (ev.present)
            setEdge(ev.id, ev.lite);
          else
            removeEdge(ev.id);
          relevant = structural = true;
        } else {
          const NodeEvent& ev = node_events_[k];
          auto it = nodes_.find(ev.id);
          bool was = it != nodes_.end() && it->second.uid == uid_;
          bool is = ev.present && ev.lite.uid == uid_;
          if (was || is || watch_.count(ev.id)) relevant = true;
          if (was != is || (!was && watch_.count(ev.id)) ||
              (was && it->second.type != ev.lite.type))
            structural = true;
          if (ev.present)
            setNode(ev.id, ev.lite);
          else
            removeNode(ev.id);
        }
      }
      if (relevant) {
        // A held object's room comes from the room slot: make sure it is
        // current even when the object became held at this stage.
        if (structural) {
          std::vector<Placement> now = place();
          if (now.size() != 1 || now[0].place != "absent") seen = true;
          if (first || now != cur) {
            if (!first)
              for (const auto& p : cur) emit(open_from, s, p);
            cur = std::move(now);
            open_from = s;
          }
        } else {
          // Only carriers' own attributes changed: patch in place.
          bool changed = false;
          for (const auto& p : cur) {
            if (p.place != "scene") continue;
            const Lite& l = nodes_.at(*p.node);
            changed = changed || p.label != l.label || p.color != l.color || p.state != l.state;
          }
          if (changed) {
            for (const auto& p : cur) emit(open_from, s, p);
            for (auto& p : cur) {
              if (p.place != "scene") continue;
              const Lite& l = nodes_.at(*p.node);
              p.label = l.label;
              p.color = l.color;
              p.state = l.state;
            }
            open_from = s;
          }
        }
      }
      first = false;
    }
    for (const auto& p : cur) emit(open_from, std::nullopt, p);
    // An uid never seen in the episode: no rows (not one long 'absent').
    if (!seen) out.reset(kColumns);
  }

  StageReader reader_;
  EpisodeMeta meta_;
  ObjectUid uid_ = 0;
  std::unordered_map<NodeId, Lite> nodes_;
  std::map<EdgeKey, EdgeLite> edges_;
  std::unordered_set<EdgeId> bp_edges_;
  std::unordered_map<NodeId, std::vector<EdgeKey>> incident_;
  std::set<NodeId> carriers_;
  std::unordered_map<ObjectUid, std::set<NodeId>> rooms_by_uid_;
  std::unordered_set<NodeId> watch_;
  Lite held_, room_;
  std::vector<NodeEvent> node_events_;
  std::vector<EdgeEvent> edge_events_;
  std::vector<SlotEvent> slot_events_;
};

}  // namespace

int registerHistory(sqlite3* db) { return vtab::registerModule<History>(db); }

}  // namespace sgdb::query
