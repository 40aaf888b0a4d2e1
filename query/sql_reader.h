// Internal to query/: not installed (public headers: cmake/SgdbInstall.cmake).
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

#include "engine/containment.h"
#include "engine/types.h"
#include "storage/sqlite.h"
#include "storage/stage_rule.h"
#include "storage/store.h"

namespace sgdb::query {

using engine::EdgeId;
using engine::NodeId;
using engine::ObjectUid;
using engine::StageIndex;
using storage::EpisodeId;
using storage::SceneId;

using storage::stage_rule::kOpenStage;  // stage_to of a version still valid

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

// The containment rule (engine/containment.h) over any graph view:
// `typeOf(id)` gives a node's type (nullptr when absent) and
// `forEachIn(id, f)` calls f(source, target) for each `in` edge touching the
// node, in the scene's edge order.
template <class TypeOf, class ForEachIn>
std::optional<NodeId> containerRule(NodeId id, const TypeOf& typeOf, const ForEachIn& forEachIn) {
  const std::string* self = typeOf(id);
  if (!self) return std::nullopt;
  engine::containment::Pick pick(engine::containment::rank(*self));
  std::string_view other_type;
  forEachIn(id, [&](NodeId source, NodeId target) {
    const NodeId other = target == id ? source : target;
    const std::string* t = typeOf(other);
    if (t) other_type = *t;
    pick.consider(other, target == id, t ? &other_type : nullptr);
  });
  return pick.result();
}

// engine::SceneGraph::roomOf over the same view.
template <class TypeOf, class ForEachIn>
std::optional<NodeId> roomRule(NodeId id, std::size_t node_count, const TypeOf& typeOf,
                               const ForEachIn& forEachIn) {
  return engine::containment::roomOf(
      id, node_count,
      [&](NodeId n) -> std::optional<std::string_view> {
        const std::string* t = typeOf(n);
        return t ? std::optional<std::string_view>(*t) : std::nullopt;
      },
      [&](NodeId n) { return containerRule(n, typeOf, forEachIn); });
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
