#include "query/sql_reader.h"

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "storage/stage_rule.h"

namespace sgdb::query {

using engine::Code;
using engine::Error;

const NodeRow* StageRows::find(NodeId id) const {
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : &nodes[it->second];
}

void StageRows::buildIndex() {
  index_.clear();
  index_.reserve(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) index_.emplace(nodes[i].id, i);
}

// ---- Containment --------------------------------------------------------------

Containment::Containment(const StageRows& s) : s_(s) {
  for (std::size_t i = 0; i < s.edges.size(); ++i) {
    const EdgeRow& e = s.edges[i];
    if (e.type != "in") continue;
    incident_[e.target].push_back(i);
    if (e.source != e.target) incident_[e.source].push_back(i);
  }
}

std::optional<NodeId> Containment::containerOf(NodeId id) const {
  auto typeOf = [this](NodeId n) -> const std::string* {
    const NodeRow* r = s_.find(n);
    return r ? &r->type : nullptr;
  };
  auto forEachIn = [this](NodeId n, const auto& f) {
    auto it = incident_.find(n);
    if (it == incident_.end()) return;
    for (std::size_t i : it->second) f(s_.edges[i].source, s_.edges[i].target);
  };
  return containerRule(id, typeOf, forEachIn);
}

std::optional<NodeId> Containment::roomOf(NodeId id) const {
  const auto typeOf = [this](NodeId n) -> std::optional<std::string_view> {
    const NodeRow* r = s_.find(n);
    return r ? std::optional<std::string_view>(r->type) : std::nullopt;
  };
  return engine::containment::roomOf(id, s_.nodes.size(), typeOf,
                                     [this](NodeId n) { return containerOf(n); });
}

std::optional<NodeId> nodeOfSlot(const StageRows& s, int slot) {
  const NodeRow& r = s.robot[static_cast<std::size_t>(slot)];
  if (r.blank() || r.uid == 0) return std::nullopt;
  std::optional<NodeId> found;
  for (const auto& n : s.nodes) {
    if (n.uid != r.uid || n.blank()) continue;
    if (found) return std::nullopt;
    found = n.id;
  }
  return found;
}

// ---- StageReader --------------------------------------------------------------

StageReader::StageReader(sqlite3* db) : conn_(db) {}
StageReader::~StageReader() = default;

storage::Statement& StageReader::stmt(std::string_view sql) {
  auto it = stmts_.find(std::string(sql));
  if (it == stmts_.end()) {
    std::unique_ptr<storage::Statement> st;
    try {
      st = std::make_unique<storage::Statement>(conn_, sql);
    } catch (const Error& e) {
      throw Error(Code::kStorage,
                  fmt::format("cannot read the sgdb tables ({}); is this an sgdb database?",
                              sqlite3_errmsg(conn_.handle())));
    }
    it = stmts_.emplace(std::string(sql), std::move(st)).first;
  }
  it->second->reset();
  return *it->second;
}

EpisodeMeta StageReader::episode(EpisodeId id) {
  storage::Statement& st = stmt(
      "SELECT scene_id, profile, instruction, (SELECT max(stage) FROM stage s WHERE "
      "s.episode_id = e.episode_id) FROM episode e WHERE episode_id = ?1");
  st.bind(1, id);
  if (!st.step()) {
    st.reset();
    storage::Statement& r = stmt("SELECT min(episode_id), max(episode_id), count(*) FROM episode");
    r.step();
    std::string range = r.integer(2) == 0
                            ? std::string("the database has no episodes")
                            : fmt::format("episodes are {}..{}", r.integer(0), r.integer(1));
    r.reset();
    throw Error(Code::kNotFound, fmt::format("no episode {} ({})", id, range));
  }
  EpisodeMeta m;
  m.id = id;
  m.scene = st.integer(0);
  m.profile = st.text(1);
  m.instruction = st.text(2);
  if (st.isNull(3)) {
    st.reset();
    throw Error(Code::kStorage, fmt::format("episode {} has no stages", id));
  }
  m.latest = static_cast<StageIndex>(st.integer(3));
  st.reset();
  return m;
}

StageIndex StageReader::resolveStage(const EpisodeMeta& e, std::optional<std::int64_t> stage) {
  if (!stage) return e.latest;
  bool ok = *stage >= 0 && *stage <= e.latest;
  if (ok) {
    storage::Statement& st = stmt("SELECT 1 FROM stage WHERE episode_id = ?1 AND stage = ?2");
    st.bind(1, e.id).bind(2, *stage);
    ok = st.step();
    st.reset();
  }
  if (!ok)
    throw Error(Code::kNotFound, fmt::format("episode {} has stages 0..{}; there is no stage {}",
                                             e.id, e.latest, *stage));
  return static_cast<StageIndex>(*stage);
}

bool StageReader::cacheValid() {
  unsigned v = 0;
  if (sqlite3_file_control(conn_.handle(), "main", SQLITE_FCNTL_DATA_VERSION, &v) != SQLITE_OK) {
    blueprints_.clear();
    data_version_.reset();
    return false;
  }
  if (!data_version_ || *data_version_ != v) {
    blueprints_.clear();
    data_version_ = v;
  }
  return true;
}

namespace {
// Columns type,color,label,state,operations,position,attr_mask,uid from `c`.
void readNodeCols(const storage::Statement& st, int c, NodeRow& n) {
  n.type = st.textView(c);
  n.color = st.textView(c + 1);
  n.label = st.textView(c + 2);
  n.state = st.textView(c + 3);
  n.operations = st.textView(c + 4);
  n.position = st.textView(c + 5);
  n.attr_mask = static_cast<int>(st.integer(c + 6));
  n.uid = st.integer(c + 7);
}
}  // namespace

void StageReader::loadBlueprint(SceneId scene) {
  bool cache = cacheValid();
  if (cache && blueprints_.count(scene)) return;
  Blueprint bp;
  storage::Statement& n = stmt(
      "SELECT node_id,type,color,label,state,operations,position,attr_mask,uid "
      "FROM blueprint_node WHERE scene_id = ?1 ORDER BY node_id");
  n.bind(1, scene);
  while (n.step()) {
    NodeRow r;
    r.id = n.integer(0);
    readNodeCols(n, 1, r);
    bp.node_index.emplace(r.id, bp.nodes.size());
    bp.nodes.push_back(std::move(r));
  }
  n.reset();
  storage::Statement& e = stmt(
      "SELECT edge_id,type,source,target,label FROM blueprint_edge WHERE scene_id = ?1 "
      "ORDER BY edge_id");
  e.bind(1, scene);
  while (e.step()) {
    EdgeRow r;
    r.id = e.integer(0);
    r.type = e.textView(1);
    r.source = e.integer(2);
    r.target = e.integer(3);
    r.label = e.textView(4);
    bp.edges.push_back(std::move(r));
  }
  e.reset();
  blueprints_[scene] = std::move(bp);
}

const std::vector<NodeRow>& StageReader::blueprintNodes(SceneId scene) {
  loadBlueprint(scene);
  return blueprints_[scene].nodes;
}

const std::vector<EdgeRow>& StageReader::blueprintEdges(SceneId scene) {
  loadBlueprint(scene);
  return blueprints_[scene].edges;
}

void StageReader::read(const EpisodeMeta& e, StageIndex stage, StageRows& out) {
  loadBlueprint(e.scene);
  // Copy out of the cache entry now: later statements cannot invalidate it
  // within this call, but keep the reference local.
  const Blueprint& bp = blueprints_[e.scene];
  out.episode = e;
  out.stage = stage;
  out.nodes.clear();
  out.edges.clear();

  // The versions valid at `stage` (storage/stage_rule.h), merged with the blueprint.
  namespace rule = storage::stage_rule;
  storage::Statement& nv = stmt(rule::kNodeVersionsAt);
  nv.bind(1, e.id).bind(2, static_cast<std::int64_t>(stage));
  auto over = rule::versionsAt<NodeRow>(nv, [](const storage::Statement& st) {
    NodeRow row;
    row.id = st.integer(0);
    row.since = static_cast<StageIndex>(st.integer(2));
    readNodeCols(st, rule::kNodeCols, row);
    return row;
  });
  out.nodes.reserve(bp.nodes.size() + over.size());
  rule::merge(
      bp.nodes, over, [](const NodeRow& n) { return n.id; },
      [&](NodeRow&& n) { out.nodes.push_back(std::move(n)); });

  storage::Statement& ev = stmt(rule::kEdgeVersionsAt);
  ev.bind(1, e.id).bind(2, static_cast<std::int64_t>(stage));
  auto eover = rule::versionsAt<EdgeRow>(ev, [](const storage::Statement& st) {
    EdgeRow row;
    row.id = st.integer(0);
    row.since = static_cast<StageIndex>(st.integer(2));
    row.type = st.textView(3);
    row.source = st.integer(4);
    row.target = st.integer(5);
    row.label = st.textView(6);
    return row;
  });
  out.edges.reserve(bp.edges.size() + eover.size());
  rule::merge(
      bp.edges, eover, [](const EdgeRow& x) { return x.id; },
      [&](EdgeRow&& x) { out.edges.push_back(std::move(x)); });

  storage::Statement& rv = stmt(storage::stage_rule::kRobotSlotAt);
  for (int slot = 0; slot < engine::kSlotCount; ++slot) {
    rv.bind(1, e.id).bind(2, slot).bind(3, static_cast<std::int64_t>(stage));
    if (!rv.step()) {
      rv.reset();
      throw Error(Code::kStorage,
                  fmt::format("episode {} stage {}: robot slot {} is missing", e.id, stage, slot));
    }
    NodeRow& r = out.robot[static_cast<std::size_t>(slot)];
    r.id = slot;
    r.since = static_cast<StageIndex>(rv.integer(0));
    readNodeCols(rv, storage::stage_rule::kRobotCols, r);
    rv.reset();
  }
  out.buildIndex();
}

StageRows StageReader::read(EpisodeId id, std::optional<std::int64_t> stage) {
  EpisodeMeta m = episode(id);
  StageIndex s = resolveStage(m, stage);
  StageRows r;
  read(m, s, r);
  return r;
}

// ---- conversion ------------------------------------------------------------------

namespace {
engine::Node toNode(const NodeRow& r) {
  engine::Node n;
  n.id = r.id;
  n.type = r.type;
  n.color = r.color;
  n.label = r.label;
  n.state = r.state;
  if (r.operations != "[]" && !r.operations.empty())
    n.operations = nlohmann::json::parse(r.operations).get<std::vector<std::string>>();
  if (r.position != "[]" && !r.position.empty())
    n.position = nlohmann::json::parse(r.position).get<std::vector<double>>();
  n.attr_mask = static_cast<std::uint8_t>(r.attr_mask);
  n.uid = r.uid;
  return n;
}
}  // namespace

engine::World toWorld(const StageRows& s) {
  engine::World w;
  for (const auto& n : s.nodes) w.scene.addNode(toNode(n));
  for (const auto& e : s.edges) w.scene.addEdge({e.id, e.type, e.source, e.target, e.label});
  for (int i = 0; i < engine::kSlotCount; ++i) {
    w.robot.slots[static_cast<std::size_t>(i)] = toNode(s.robot[static_cast<std::size_t>(i)]);
    w.robot.slots[static_cast<std::size_t>(i)].id = i;
  }
  return w;
}

std::string jsonString(std::string_view s) { return nlohmann::json(std::string(s)).dump(); }

}  // namespace sgdb::query
