// sgdb::query::StageReader — reads one stage of an episode straight from the
// versioned tables on a raw sqlite3* (the query layer runs inside SQLite
// callbacks and inside the loadable extension, where no storage::Store exists).
//
// It applies the rule of storage::Store::snapshot (storage/stage_rule.h, the
// same SQL and merge code; schema/001_init.sql):
// per node, the blueprint row overridden by the episode's version with the
// largest stage_from <= S (present = 0: removed); node order = blueprint order,
// then added nodes by id; the same for edges; robot slots from robot_version.
// Rows keep the stored text of `operations` and `position` (JSON arrays), so
// reading a stage decodes no JSON; world() builds an engine::World when a
// caller needs one (plan_step).  tests/query checks it against Store::snapshot
// on every stage of the shared scene and of long random episodes.
//
// Containment follows engine::SceneGraph::containerOf / roomOf (same rule, with
// an adjacency index so it is linear in the scene size).
//
// Errors: engine::Error(kNotFound) for an unknown episode or stage (the
// message names the valid range), kStorage when the tables cannot be read.
// Not thread-safe; one reader per connection and thread.
#pragma once

#include <sqlite3.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "engine/types.h"
#include "storage/sqlite.h"

namespace sgdb::query {

using engine::EdgeId;
using engine::NodeId;
using engine::ObjectUid;
using engine::StageIndex;
using EpisodeId = std::int64_t;
using SceneId = std::int64_t;

inline constexpr std::int64_t kOpenStage = 2147483647;  // stage_to of a version still valid

struct EpisodeMeta {
  EpisodeId id = 0;
  SceneId scene = 0;
  StageIndex latest = 0;
  std::string profile;
  std::string instruction;
};

struct NodeRow {
  NodeId id = 0;
  std::string type, color, label, state;
  std::string operations = "[]";  // JSON array text, as stored
  std::string position = "[]";    // JSON array text, as stored
  int attr_mask = engine::kAttrAll;
  ObjectUid uid = 0;
  StageIndex since = 0;  // first stage of the version valid at this stage (0: blueprint row)
  bool blank() const { return type.empty(); }
};

struct EdgeRow {
  EdgeId id = 0;
  std::string type;
  NodeId source = 0, target = 0;
  std::string label;
  StageIndex since = 0;
};

// One stage: the scene's nodes and edges in snapshot order, and the robot's 4 slots.
struct StageRows {
  EpisodeMeta episode;
  StageIndex stage = 0;
  std::vector<NodeRow> nodes;
  std::vector<EdgeRow> edges;
  std::array<NodeRow, engine::kSlotCount> robot;

  const NodeRow* find(NodeId id) const;
  void buildIndex();

 private:
  std::unordered_map<NodeId, std::size_t> index_;
};

// Rank in the containment tree (engine/types.cc): floor 0, room 1, large 2,
// small 3, anything else (blank, unknown) 4.
int containmentRank(std::string_view type);

// The rule of engine::SceneGraph::containerOf, over any graph view:
// `typeOf(id)` gives a node's type (nullptr when absent) and
// `forEachIn(id, f)` calls f(source, target) for each `in` edge touching the
// node, in the scene's edge order.  Among those edges the other end with the
// lowest rank below the node's own wins (the first on ties); otherwise the
// source of the first blueprint-direction edge (target == node).
template <class TypeOf, class ForEachIn>
std::optional<NodeId> containerRule(NodeId id, const TypeOf& typeOf, const ForEachIn& forEachIn) {
  const std::string* self = typeOf(id);
  if (!self) return std::nullopt;
  int best_rank = containmentRank(*self);
  std::optional<NodeId> best, blueprint_dir;
  forEachIn(id, [&](NodeId source, NodeId target) {
    NodeId other;
    if (target == id) {
      other = source;
      if (!blueprint_dir) blueprint_dir = other;
    } else {
      other = target;
    }
    const std::string* t = typeOf(other);
    if (!t) return;
    int r = containmentRank(*t);
    if (r < best_rank) {
      best_rank = r;
      best = other;
    }
  });
  return best ? best : blueprint_dir;
}

// engine::SceneGraph::roomOf: follow containerRule up to a node of type room.
template <class TypeOf, class ForEachIn>
std::optional<NodeId> roomRule(NodeId id, std::size_t node_count, const TypeOf& typeOf,
                               const ForEachIn& forEachIn) {
  std::optional<NodeId> cur = id;
  for (std::size_t guard = 0; cur && guard <= node_count; ++guard) {
    const std::string* t = typeOf(*cur);
    if (!t) return std::nullopt;
    if (*t == engine::node_type::kRoom) return cur;
    cur = containerRule(*cur, typeOf, forEachIn);
  }
  return std::nullopt;
}

// engine::SceneGraph::containerOf / roomOf over a StageRows.
class Containment {
 public:
  explicit Containment(const StageRows& s);
  std::optional<NodeId> containerOf(NodeId id) const;
  std::optional<NodeId> roomOf(NodeId id) const;

 private:
  const StageRows& s_;
  std::unordered_map<NodeId, std::vector<std::size_t>> incident_;  // node -> `in` edges, in order
};

// The scene node a robot slot copies: the unique non-blank scene node with the
// slot's uid (nullopt when the slot is empty, has no uid, or it is ambiguous).
std::optional<NodeId> nodeOfSlot(const StageRows& s, int slot);

class StageReader {
 public:
  explicit StageReader(sqlite3* db);
  ~StageReader();
  StageReader(const StageReader&) = delete;
  StageReader& operator=(const StageReader&) = delete;

  sqlite3* db() const { return conn_.handle(); }

  // Throws kNotFound "no episode 99 (episodes are 1..530)".
  EpisodeMeta episode(EpisodeId id);
  // `stage` nullopt = the latest stage.  Throws kNotFound naming the range.
  StageIndex resolveStage(const EpisodeMeta& e, std::optional<std::int64_t> stage);
  // Reads stage `stage` of `e`.  REQUIRES: the stage exists (resolveStage).
  void read(const EpisodeMeta& e, StageIndex stage, StageRows& out);
  // Convenience: episode + resolveStage + read.
  StageRows read(EpisodeId id, std::optional<std::int64_t> stage);

  // The blueprint rows of a scene (node order = node id), cached while the
  // database is unchanged.
  const std::vector<NodeRow>& blueprintNodes(SceneId scene);
  const std::vector<EdgeRow>& blueprintEdges(SceneId scene);

  // A prepared statement owned by the reader (created on first use, reset).
  storage::Statement& stmt(std::string_view sql);

 private:
  void loadBlueprint(SceneId scene);
  bool cacheValid();

  storage::Connection conn_;  // borrowed handle
  std::unordered_map<std::string, std::unique_ptr<storage::Statement>> stmts_;
  struct Blueprint {
    std::vector<NodeRow> nodes;
    std::vector<EdgeRow> edges;
    std::unordered_map<NodeId, std::size_t> node_index;
  };
  std::unordered_map<SceneId, Blueprint> blueprints_;
  std::optional<unsigned> data_version_;
};

// The engine::World of a stage (decodes operations and positions).
engine::World toWorld(const StageRows& s);

// "[\"a\",\"b\"]" helpers for JSON output without a JSON library round trip.
std::string jsonString(std::string_view s);

}  // namespace sgdb::query
