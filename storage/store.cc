#include "storage/store.h"

#include <algorithm>
#include <limits>
#include <map>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "storage/schema.h"
#include "storage/sqlite.h"
#include "storage/stage_rule.h"

namespace sgdb::storage {

using engine::Code;
using engine::Error;
using engine::Node;
using engine::SceneGraph;
using engine::World;

namespace {

[[maybe_unused]] constexpr std::int64_t kOpen = stage_rule::kOpenStage;

std::string encodeOps(const std::vector<std::string>& ops) { return nlohmann::json(ops).dump(); }
std::string encodePos(const std::vector<double>& p) { return nlohmann::json(p).dump(); }

std::vector<std::string> decodeOps(std::string_view s) {
  if (s == "[]" || s.empty()) return {};
  return nlohmann::json::parse(s).get<std::vector<std::string>>();
}
std::vector<double> decodePos(std::string_view s) {
  if (s == "[]" || s.empty()) return {};
  return nlohmann::json::parse(s).get<std::vector<double>>();
}

// Columns type,color,label,state,operations,position,attr_mask,uid starting at `c`.
Node readNodeCols(const Statement& st, int c, engine::NodeId id) {
  Node n;
  n.id = id;
  n.type = st.text(c);
  n.color = st.text(c + 1);
  n.label = st.text(c + 2);
  n.state = st.text(c + 3);
  n.operations = decodeOps(st.textView(c + 4));
  n.position = decodePos(st.textView(c + 5));
  n.attr_mask = static_cast<std::uint8_t>(st.integer(c + 6));
  n.uid = st.integer(c + 7);
  return n;
}

void bindNodeCols(Statement& st, int c, const Node& n) {
  st.bind(c, n.type)
      .bind(c + 1, n.color)
      .bind(c + 2, n.label)
      .bind(c + 3, n.state)
      .bind(c + 4, encodeOps(n.operations))
      .bind(c + 5, encodePos(n.position))
      .bind(c + 6, static_cast<std::int64_t>(n.attr_mask))
      .bind(c + 7, n.uid);
}

bool sameStored(const Node& a, const Node& b) {
  return a.type == b.type && a.color == b.color && a.label == b.label && a.state == b.state &&
         a.operations == b.operations && a.position == b.position && a.attr_mask == b.attr_mask &&
         a.uid == b.uid;
}

bool sameEdge(const engine::Edge& a, const engine::Edge& b) {
  return a.type == b.type && a.source == b.source && a.target == b.target && a.label == b.label;
}

// Gives nodes and slots of `w` that have no uid (0) the uid `guess` has for them.
void fillMissingUids(World& w, const World& guess) {
  for (const auto& n : w.scene.nodes()) {
    if (n.uid != 0 || n.blank()) continue;
    const Node* g = guess.scene.findNode(n.id);
    if (g && g->uid != 0) {
      Node m = n;
      m.uid = g->uid;
      w.scene.replaceNode(m);
    }
  }
  for (int i = 0; i < engine::kSlotCount; ++i)
    if (w.robot.slots[i].uid == 0 && !w.robot.slots[i].blank())
      w.robot.slots[i].uid = guess.robot.slots[i].uid;
}

StageCause parseCause(std::string_view s) {
  if (s == "initial") return StageCause::kInitial;
  if (s == "observation") return StageCause::kObservation;
  return StageCause::kSubtask;
}

}  // namespace

std::string_view causeName(StageCause c) {
  switch (c) {
    case StageCause::kInitial:
      return "initial";
    case StageCause::kSubtask:
      return "subtask";
    case StageCause::kObservation:
      return "observation";
  }
  return "?";
}

struct Store::Impl {
  std::unique_ptr<Connection> conn;
  int schema_version = 0;
  int txn_depth = 0;  // WriteTxn nesting
  mutable std::unordered_map<SceneId, std::unique_ptr<SceneGraph>> blueprints;
  mutable std::unordered_map<EpisodeId, SceneId> episode_scene;

  // Prepared statements, created on first use.
  mutable std::map<std::string, std::unique_ptr<Statement>, std::less<>> stmts;
  Statement& stmt(std::string_view sql) const {
    auto it = stmts.find(sql);
    if (it == stmts.end())
      it = stmts.emplace(std::string(sql), std::make_unique<Statement>(*conn, sql)).first;
    Statement& s = *it->second;
    s.reset();
    return s;
  }

  SceneId sceneOfEpisode(EpisodeId ep) const {
    auto it = episode_scene.find(ep);
    if (it != episode_scene.end()) return it->second;
    Statement& st = stmt("SELECT scene_id FROM episode WHERE episode_id = ?1");
    st.bind(1, ep);
    if (!st.step()) throw Error(Code::kNotFound, fmt::format("no episode {}", ep));
    SceneId sc = st.integer(0);
    st.reset();
    episode_scene.emplace(ep, sc);
    return sc;
  }

  StageIndex latest(EpisodeId ep) const {
    sceneOfEpisode(ep);
    Statement& st = stmt("SELECT max(stage) FROM stage WHERE episode_id = ?1");
    st.bind(1, ep);
    st.step();
    if (st.isNull(0)) throw Error(Code::kInternal, fmt::format("episode {} has no stage", ep));
    auto v = static_cast<StageIndex>(st.integer(0));
    st.reset();
    return v;
  }

  void writeDelta(EpisodeId ep, StageIndex q, const World& prev, const World& next,
                  bool with_robot_all);
};

// ---- write scope: BEGIN IMMEDIATE at the outermost level, SAVEPOINT inside ----

namespace {
// SQLite may roll a whole transaction back after an I/O error or a full disk
// (sqlite3_get_autocommit tells): a batch (WriteTxn) whose transaction is gone
// must refuse further writes instead of committing each one on its own.
void checkBatchAlive(const Store::Impl& impl) {
  if (impl.txn_depth > 0 && !impl.conn->inTransaction())
    throw Error(Code::kStorage,
                "the batch's transaction was rolled back by an earlier error; nothing of the "
                "batch is kept (end it and start a new batch)");
}

class WriteScope {
 public:
  explicit WriteScope(const Store::Impl& impl) : c_(*impl.conn), outer_(!c_.inTransaction()) {
    checkBatchAlive(impl);
    c_.exec(outer_ ? "BEGIN IMMEDIATE" : "SAVEPOINT sgdb_write", "begin write");
  }
  ~WriteScope() {
    if (done_) return;
    if (outer_) {
      sqlite3_exec(c_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
    } else {
      sqlite3_exec(c_.handle(), "ROLLBACK TO sgdb_write; RELEASE sgdb_write", nullptr, nullptr,
                   nullptr);
    }
  }
  void commit() {
    c_.exec(outer_ ? "COMMIT" : "RELEASE sgdb_write", "commit");
    done_ = true;
  }

 private:
  Connection& c_;
  bool outer_;
  bool done_ = false;
};

// A consistent read: one read transaction unless one is already open.
class ReadScope {
 public:
  explicit ReadScope(Connection& c) : c_(c), outer_(!c.inTransaction()) {
    if (outer_) c_.exec("BEGIN", "begin read");
  }
  ~ReadScope() {
    if (outer_) sqlite3_exec(c_.handle(), "COMMIT", nullptr, nullptr, nullptr);
  }

 private:
  Connection& c_;
  bool outer_;
};
}  // namespace

Store::WriteTxn::WriteTxn(Store& s) : s_(&s), outer_(!s.impl_->conn->inTransaction()) {
  checkBatchAlive(*s_->impl_);
  s_->impl_->conn->exec(outer_ ? "BEGIN IMMEDIATE" : "SAVEPOINT sgdb_batch", "begin batch");
  ++s_->impl_->txn_depth;
}
Store::WriteTxn::~WriteTxn() {
  if (done_) return;
  --s_->impl_->txn_depth;
  sqlite3_exec(s_->impl_->conn->handle(),
               outer_ ? "ROLLBACK" : "ROLLBACK TO sgdb_batch; RELEASE sgdb_batch", nullptr, nullptr,
               nullptr);
  // Cached episode/scene lookups may name rows that were rolled back.
  s_->impl_->episode_scene.clear();
  s_->impl_->blueprints.clear();
}
void Store::WriteTxn::commit() {
  checkBatchAlive(*s_->impl_);
  s_->impl_->conn->exec(outer_ ? "COMMIT" : "RELEASE sgdb_batch", "commit batch");
  --s_->impl_->txn_depth;
  done_ = true;
}

// ---- open ----

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::~Store() = default;

std::unique_ptr<Store> Store::open(const std::string& path, const Options& opt) {
  auto impl = std::make_unique<Impl>();
  Connection::Options co;
  co.read_only = opt.read_only;
  co.create = opt.create_if_missing;
  co.busy_timeout_ms = opt.busy_timeout_ms;
  impl->conn = std::make_unique<Connection>(path, co);
  Connection& c = *impl->conn;
  // Reject files that are not SQLite databases before touching them.
  try {
    Statement probe(c, "SELECT count(*) FROM sqlite_schema");
    probe.step();
  } catch (const Error& e) {
    throw Error(Code::kSchema, fmt::format("{}: not an sgdb database ({})", path, e.what()));
  }
  if (!opt.read_only && path != ":memory:" && !path.empty()) {
    Statement wal(c, "PRAGMA journal_mode = WAL");
    wal.step();
  }
  c.exec("PRAGMA foreign_keys = ON");
  c.exec(opt.durable ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL");
  impl->schema_version = migrate(c, opt.read_only);
  return std::unique_ptr<Store>(new Store(std::move(impl)));
}

const std::string& Store::path() const { return impl_->conn->path(); }
int Store::schemaVersion() const { return impl_->schema_version; }
Connection& Store::connection() const { return *impl_->conn; }

// ---- scenes and tasks ----

SceneId Store::createScene(std::string_view name, const SceneGraph& bp,
                           std::optional<int> grid_number) {
  if (name.empty()) throw Error(Code::kInvalidArgument, "scene name must not be empty");
  engine::grid::validateSceneGraph(bp, name);
  if (findScene(name))
    throw Error(Code::kInvalidArgument, fmt::format("a scene named '{}' already exists", name));
  if (grid_number && findGridScene(*grid_number))
    throw Error(Code::kInvalidArgument,
                fmt::format("GRID scene {} is already in this database", *grid_number));
  WriteScope w(*impl_);
  Statement& ins = impl_->stmt("INSERT INTO scene(name, grid_number, sg_version) VALUES(?1,?2,?3)");
  ins.bind(1, name);
  if (grid_number)
    ins.bind(2, static_cast<std::int64_t>(*grid_number));
  else
    ins.bindNull(2);
  ins.bind(3, bp.version);
  ins.run();
  SceneId id = impl_->conn->lastInsertRowid();
  Statement& n = impl_->stmt(
      "INSERT INTO blueprint_node(scene_id,node_id,type,color,label,state,operations,position,"
      "attr_mask,uid) VALUES(?1,?2,?3,?4,?5,?6,?7,?8,?9,?10)");
  for (const auto& node : bp.nodes()) {
    Node m = node;
    if (m.uid == 0 && !m.blank()) m.uid = engine::blueprintUid(m.id);
    n.bind(1, id).bind(2, m.id);
    bindNodeCols(n, 3, m);
    n.run();
  }
  Statement& e = impl_->stmt(
      "INSERT INTO blueprint_edge(scene_id,edge_id,type,source,target,label) "
      "VALUES(?1,?2,?3,?4,?5,?6)");
  for (const auto& edge : bp.edges()) {
    e.bind(1, id)
        .bind(2, edge.id)
        .bind(3, edge.type)
        .bind(4, edge.source)
        .bind(5, edge.target)
        .bind(6, edge.label);
    e.run();
  }
  w.commit();
  return id;
}

bool Store::hasScene(SceneId id) const {
  Statement& st = impl_->stmt("SELECT 1 FROM scene WHERE scene_id = ?1");
  st.bind(1, id);
  bool r = st.step();
  st.reset();
  return r;
}

std::optional<SceneId> Store::findScene(std::string_view name) const {
  Statement& st = impl_->stmt("SELECT scene_id FROM scene WHERE name = ?1");
  st.bind(1, name);
  std::optional<SceneId> r;
  if (st.step()) r = st.integer(0);
  st.reset();
  return r;
}

std::optional<SceneId> Store::findGridScene(int n) const {
  Statement& st = impl_->stmt("SELECT scene_id FROM scene WHERE grid_number = ?1");
  st.bind(1, static_cast<std::int64_t>(n));
  std::optional<SceneId> r;
  if (st.step()) r = st.integer(0);
  st.reset();
  return r;
}

const SceneGraph& Store::blueprint(SceneId id) const {
  auto it = impl_->blueprints.find(id);
  if (it != impl_->blueprints.end()) return *it->second;
  ReadScope r(*impl_->conn);
  Statement& sv = impl_->stmt("SELECT sg_version FROM scene WHERE scene_id = ?1");
  sv.bind(1, id);
  if (!sv.step()) throw Error(Code::kNotFound, fmt::format("no scene {}", id));
  auto g = std::make_unique<SceneGraph>();
  g->version = sv.text(0);
  sv.reset();
  Statement& n = impl_->stmt(
      "SELECT node_id,type,color,label,state,operations,position,attr_mask,uid "
      "FROM blueprint_node WHERE scene_id = ?1 ORDER BY node_id");
  n.bind(1, id);
  while (n.step()) g->addNode(readNodeCols(n, 1, n.integer(0)));
  n.reset();
  Statement& e = impl_->stmt(
      "SELECT edge_id,type,source,target,label FROM blueprint_edge WHERE scene_id = ?1 "
      "ORDER BY edge_id");
  e.bind(1, id);
  while (e.step()) g->addEdge({e.integer(0), e.text(1), e.integer(2), e.integer(3), e.text(4)});
  e.reset();
  auto& ref = *g;
  impl_->blueprints.emplace(id, std::move(g));
  return ref;
}

std::vector<SceneInfo> Store::scenes() const {
  ReadScope r(*impl_->conn);
  Statement& st = impl_->stmt(
      "SELECT s.scene_id, s.name, s.grid_number,"
      " (SELECT count(*) FROM blueprint_node b WHERE b.scene_id = s.scene_id),"
      " (SELECT count(*) FROM task t WHERE t.scene_id = s.scene_id),"
      " (SELECT count(*) FROM episode e WHERE e.scene_id = s.scene_id)"
      " FROM scene s ORDER BY s.scene_id");
  std::vector<SceneInfo> out;
  while (st.step()) {
    SceneInfo i;
    i.id = st.integer(0);
    i.name = st.text(1);
    if (!st.isNull(2)) i.grid_number = static_cast<int>(st.integer(2));
    i.nodes = st.integer(3);
    i.tasks = st.integer(4);
    i.episodes = st.integer(5);
    out.push_back(std::move(i));
  }
  st.reset();
  return out;
}

TaskId Store::addTask(SceneId scene, const engine::Task& t) {
  if (!hasScene(scene)) throw Error(Code::kNotFound, fmt::format("no scene {}", scene));
  if (t.subtasks.empty())
    throw Error(Code::kInvalidArgument, fmt::format("task {} has no subtasks", t.id));
  WriteScope w(*impl_);
  Statement& ord = impl_->stmt("SELECT coalesce(max(ord)+1, 0) FROM task WHERE scene_id = ?1");
  ord.bind(1, scene);
  ord.step();
  std::int64_t o = ord.integer(0);
  ord.reset();
  Statement& ins = impl_->stmt(
      "INSERT INTO task(scene_id, grid_id, ord, type, instruction) VALUES(?1,?2,?3,?4,?5)");
  ins.bind(1, scene).bind(2, t.id).bind(3, o).bind(4, t.type).bind(5, t.instruction);
  try {
    ins.run();
  } catch (const Error& e) {
    if (e.code() == Code::kInvalidArgument)
      throw Error(Code::kInvalidArgument,
                  fmt::format("scene {} already has a task {}", scene, t.id));
    throw;
  }
  TaskId id = impl_->conn->lastInsertRowid();
  Statement& s = impl_->stmt(
      "INSERT INTO task_subtask(task_id, idx, action, label, node_id) VALUES(?1,?2,?3,?4,?5)");
  for (std::size_t i = 0; i < t.subtasks.size(); ++i) {
    const auto& st = t.subtasks[i];
    s.bind(1, id)
        .bind(2, static_cast<std::int64_t>(i))
        .bind(3, engine::actionName(st.action))
        .bind(4, st.label)
        .bind(5, st.object);
    s.run();
  }
  w.commit();
  return id;
}

namespace {
void loadSubtasks(const Store::Impl& impl, TaskId id, engine::Task& t) {
  Statement& s =
      impl.stmt("SELECT action, label, node_id FROM task_subtask WHERE task_id = ?1 ORDER BY idx");
  s.bind(1, id);
  while (s.step()) {
    engine::Subtask st;
    auto a = engine::parseAction(s.textView(0));
    if (!a)
      throw Error(Code::kStorage,
                  fmt::format("task {}: stored action '{}' is unknown", id, s.textView(0)));
    st.action = *a;
    st.label = s.text(1);
    st.object = s.integer(2);
    t.subtasks.push_back(std::move(st));
  }
  s.reset();
}
}  // namespace

std::vector<TaskInfo> Store::tasks(SceneId scene) const {
  ReadScope r(*impl_->conn);
  std::vector<TaskInfo> out;
  {
    Statement& st = impl_->stmt(
        "SELECT task_id, grid_id, type, instruction FROM task WHERE scene_id = ?1 ORDER BY ord");
    st.bind(1, scene);
    while (st.step()) {
      TaskInfo i;
      i.id = st.integer(0);
      i.scene = scene;
      i.task.id = st.integer(1);
      i.task.type = st.text(2);
      i.task.instruction = st.text(3);
      out.push_back(std::move(i));
    }
    st.reset();
  }
  for (auto& i : out) loadSubtasks(*impl_, i.id, i.task);
  return out;
}

TaskInfo Store::task(TaskId id) const {
  ReadScope r(*impl_->conn);
  Statement& st =
      impl_->stmt("SELECT scene_id, grid_id, type, instruction FROM task WHERE task_id = ?1");
  st.bind(1, id);
  if (!st.step()) throw Error(Code::kNotFound, fmt::format("no task {}", id));
  TaskInfo i;
  i.id = id;
  i.scene = st.integer(0);
  i.task.id = st.integer(1);
  i.task.type = st.text(2);
  i.task.instruction = st.text(3);
  st.reset();
  loadSubtasks(*impl_, id, i.task);
  return i;
}

// ---- episodes ----

void Store::Impl::writeDelta(EpisodeId ep, StageIndex q, const World& prev, const World& next,
                             bool with_robot_all) {
  Statement& close_node = stmt(
      "UPDATE node_version SET stage_to = ?3 WHERE episode_id = ?1 AND node_id = ?2 AND "
      "stage_from = (SELECT max(stage_from) FROM node_version WHERE episode_id = ?1 AND "
      "node_id = ?2)");
  Statement& ins_node = stmt(
      "INSERT INTO node_version(episode_id,node_id,stage_from,present,type,color,label,state,"
      "operations,position,attr_mask,uid) VALUES(?1,?2,?3,?4,?5,?6,?7,?8,?9,?10,?11,?12)");
  Statement& touch_node =
      stmt("INSERT OR IGNORE INTO episode_node(episode_id, node_id) VALUES(?1, ?2)");
  auto putNode = [&](const Node& n, bool present) {
    close_node.bind(1, ep).bind(2, n.id).bind(3, static_cast<std::int64_t>(q));
    close_node.run();
    ins_node.bind(1, ep)
        .bind(2, n.id)
        .bind(3, static_cast<std::int64_t>(q))
        .bind(4, present ? 1 : 0);
    bindNodeCols(ins_node, 5, present ? n : Node{});
    ins_node.run();
    touch_node.bind(1, ep).bind(2, n.id);
    touch_node.run();
  };
  for (const auto& n : next.scene.nodes()) {
    const Node* p = prev.scene.findNode(n.id);
    if (!p || !sameStored(*p, n)) putNode(n, true);
  }
  for (const auto& p : prev.scene.nodes())
    if (!next.scene.hasNode(p.id)) putNode(p, false);

  Statement& close_edge = stmt(
      "UPDATE edge_version SET stage_to = ?3 WHERE episode_id = ?1 AND edge_id = ?2 AND "
      "stage_from = (SELECT max(stage_from) FROM edge_version WHERE episode_id = ?1 AND "
      "edge_id = ?2)");
  Statement& ins_edge = stmt(
      "INSERT INTO edge_version(episode_id,edge_id,stage_from,present,type,source,target,label) "
      "VALUES(?1,?2,?3,?4,?5,?6,?7,?8)");
  Statement& touch_edge =
      stmt("INSERT OR IGNORE INTO episode_edge(episode_id, edge_id) VALUES(?1, ?2)");
  std::unordered_map<engine::EdgeId, const engine::Edge*> pe, ne;
  for (const auto& e : prev.scene.edges()) pe.emplace(e.id, &e);
  for (const auto& e : next.scene.edges()) {
    if (!ne.emplace(e.id, &e).second)
      throw Error(Code::kBadInput,
                  fmt::format("episode {} stage {}: duplicate edge id {}", ep, q, e.id));
  }
  auto putEdge = [&](const engine::Edge& e, bool present) {
    close_edge.bind(1, ep).bind(2, e.id).bind(3, static_cast<std::int64_t>(q));
    close_edge.run();
    ins_edge.bind(1, ep)
        .bind(2, e.id)
        .bind(3, static_cast<std::int64_t>(q))
        .bind(4, present ? 1 : 0)
        .bind(5, present ? e.type : "")
        .bind(6, present ? e.source : 0)
        .bind(7, present ? e.target : 0)
        .bind(8, present ? e.label : "");
    ins_edge.run();
    touch_edge.bind(1, ep).bind(2, e.id);
    touch_edge.run();
  };
  for (const auto& e : next.scene.edges()) {
    auto it = pe.find(e.id);
    if (it == pe.end() || !sameEdge(*it->second, e)) putEdge(e, true);
  }
  for (const auto& e : prev.scene.edges())
    if (!ne.count(e.id)) putEdge(e, false);

  Statement& close_slot = stmt(
      "UPDATE robot_version SET stage_to = ?3 WHERE episode_id = ?1 AND slot = ?2 AND "
      "stage_from = (SELECT max(stage_from) FROM robot_version WHERE episode_id = ?1 AND "
      "slot = ?2)");
  Statement& ins_slot = stmt(
      "INSERT INTO robot_version(episode_id,slot,stage_from,type,color,label,state,operations,"
      "position,attr_mask,uid) VALUES(?1,?2,?3,?4,?5,?6,?7,?8,?9,?10,?11)");
  for (int i = 0; i < engine::kSlotCount; ++i) {
    const Node& a = prev.robot.slots[i];
    const Node& b = next.robot.slots[i];
    if (!with_robot_all && sameStored(a, b)) continue;
    if (!with_robot_all) {
      close_slot.bind(1, ep).bind(2, i).bind(3, static_cast<std::int64_t>(q));
      close_slot.run();
    }
    ins_slot.bind(1, ep).bind(2, i).bind(3, static_cast<std::int64_t>(q));
    bindNodeCols(ins_slot, 4, b);
    ins_slot.run();
  }
}

EpisodeId Store::createEpisode(const NewEpisode& e, const World& stage0) {
  const SceneGraph& bp = blueprint(e.scene);  // throws kNotFound
  engine::profile(e.profile);                 // throws for an unknown profile
  engine::grid::validateSceneGraph(stage0.scene, "stage 0");
  if (e.task) task(*e.task);  // throws kNotFound
  WriteScope w(*impl_);
  Statement& ins = impl_->stmt(
      "INSERT INTO episode(scene_id, task_id, instruction, origin, profile) "
      "VALUES(?1,?2,?3,?4,?5)");
  ins.bind(1, e.scene).bind(2, e.task).bind(3, e.instruction).bind(4, e.origin).bind(5, e.profile);
  ins.run();
  EpisodeId id = impl_->conn->lastInsertRowid();
  Statement& st = impl_->stmt(
      "INSERT INTO stage(episode_id, stage, cause, sg_version) VALUES(?1, 0, 'initial', ?2)");
  st.bind(1, id).bind(2, stage0.scene.version);
  st.run();
  // Callers that build stage 0 from a file have no uids: take the blueprint's.
  World s0 = stage0;
  World guess = stage0;
  engine::assignStageUids(guess, bp);
  fillMissingUids(s0, guess);
  World base;
  base.scene = bp;
  impl_->writeDelta(id, 0, base, s0, /*with_robot_all=*/true);
  w.commit();
  impl_->episode_scene[id] = e.scene;
  return id;
}

bool Store::hasEpisode(EpisodeId id) const {
  Statement& st = impl_->stmt("SELECT 1 FROM episode WHERE episode_id = ?1");
  st.bind(1, id);
  bool r = st.step();
  st.reset();
  return r;
}

namespace {
constexpr const char* kEpisodeCols =
    "SELECT e.episode_id, e.scene_id, e.task_id, e.instruction, e.origin, e.profile, e.finished,"
    " (SELECT max(stage) FROM stage s WHERE s.episode_id = e.episode_id) FROM episode e ";

EpisodeInfo readEpisode(const Statement& st) {
  EpisodeInfo i;
  i.id = st.integer(0);
  i.scene = st.integer(1);
  if (!st.isNull(2)) i.task = st.integer(2);
  i.instruction = st.text(3);
  i.origin = st.text(4);
  i.profile = st.text(5);
  i.finished = st.integer(6) != 0;
  i.latest = static_cast<StageIndex>(st.integer(7));
  return i;
}
}  // namespace

EpisodeInfo Store::episode(EpisodeId id) const {
  Statement& st = impl_->stmt(std::string(kEpisodeCols) + "WHERE e.episode_id = ?1");
  st.bind(1, id);
  if (!st.step()) throw Error(Code::kNotFound, fmt::format("no episode {}", id));
  EpisodeInfo i = readEpisode(st);
  st.reset();
  return i;
}

std::vector<EpisodeInfo> Store::episodes(std::optional<SceneId> scene) const {
  Statement& st = impl_->stmt(std::string(kEpisodeCols) +
                              "WHERE ?1 IS NULL OR e.scene_id = ?1 ORDER BY e.episode_id");
  st.bind(1, scene);
  std::vector<EpisodeInfo> out;
  while (st.step()) out.push_back(readEpisode(st));
  st.reset();
  return out;
}

std::vector<EpisodeId> Store::episodesOfTask(TaskId task) const {
  Statement& st =
      impl_->stmt("SELECT episode_id FROM episode WHERE task_id = ?1 ORDER BY episode_id");
  st.bind(1, task);
  std::vector<EpisodeId> out;
  while (st.step()) out.push_back(st.integer(0));
  st.reset();
  return out;
}

StageIndex Store::latestStage(EpisodeId id) const { return impl_->latest(id); }

std::vector<StageInfo> Store::stages(EpisodeId id) const {
  return stages(id, 0, std::numeric_limits<StageIndex>::max());
}

std::vector<StageInfo> Store::stages(EpisodeId id, StageIndex first, StageIndex last) const {
  impl_->sceneOfEpisode(id);
  Statement& st = impl_->stmt(
      "SELECT stage, cause, subtask FROM stage WHERE episode_id = ?1 AND stage BETWEEN ?2 AND ?3 "
      "ORDER BY stage");
  st.bind(1, id).bind(2, static_cast<std::int64_t>(first)).bind(3, static_cast<std::int64_t>(last));
  std::vector<StageInfo> out;
  while (st.step()) {
    StageInfo i;
    i.stage = static_cast<StageIndex>(st.integer(0));
    i.cause = parseCause(st.textView(1));
    if (!st.isNull(2)) i.subtask = engine::Subtask::parse(st.textView(2));
    out.push_back(std::move(i));
  }
  st.reset();
  return out;
}

World Store::snapshot(EpisodeId id, StageIndex stage) const {
  ReadScope r(*impl_->conn);
  const SceneId sc = impl_->sceneOfEpisode(id);
  const SceneGraph& bp = blueprint(sc);
  Statement& sv = impl_->stmt("SELECT sg_version FROM stage WHERE episode_id = ?1 AND stage = ?2");
  sv.bind(1, id).bind(2, static_cast<std::int64_t>(stage));
  if (!sv.step()) {
    sv.reset();
    StageIndex last = impl_->latest(id);
    throw Error(Code::kNotFound,
                fmt::format("episode {} has stages 0..{}; there is no stage {}", id, last, stage));
  }
  World w;
  w.scene.version = sv.text(0);
  sv.reset();

  // The versions valid at `stage` (storage/stage_rule.h), merged with the blueprint.
  Statement& nv = impl_->stmt(stage_rule::kNodeVersionsAt);
  nv.bind(1, id).bind(2, static_cast<std::int64_t>(stage));
  auto over = stage_rule::versionsAt<Node>(nv, [](const Statement& st) {
    return readNodeCols(st, stage_rule::kNodeCols, st.integer(0));
  });
  stage_rule::merge(
      bp.nodes(), over, [](const Node& n) { return n.id; },
      [&](Node&& n) { w.scene.addNode(std::move(n)); });

  Statement& ev = impl_->stmt(stage_rule::kEdgeVersionsAt);
  ev.bind(1, id).bind(2, static_cast<std::int64_t>(stage));
  auto eover = stage_rule::versionsAt<engine::Edge>(ev, [](const Statement& st) {
    return engine::Edge{st.integer(0), st.text(3), st.integer(4), st.integer(5), st.text(6)};
  });
  stage_rule::merge(
      bp.edges(), eover, [](const engine::Edge& e) { return e.id; },
      [&](engine::Edge&& e) { w.scene.addEdge(std::move(e)); });

  Statement& rv = impl_->stmt(stage_rule::kRobotSlotAt);
  for (int slot = 0; slot < engine::kSlotCount; ++slot) {
    rv.bind(1, id).bind(2, slot).bind(3, static_cast<std::int64_t>(stage));
    if (!rv.step())
      throw Error(Code::kStorage,
                  fmt::format("episode {} stage {}: robot slot {} is missing", id, stage, slot));
    w.robot.slots[slot] = readNodeCols(rv, stage_rule::kRobotCols, slot);
    rv.reset();
  }
  return w;
}

StageIndex Store::appendStage(EpisodeId id, const World& prev, const World& next, StageCause cause,
                              const std::optional<engine::Subtask>& executed) {
  engine::grid::validateSceneGraph(next.scene, fmt::format("episode {} new stage", id));
  WriteScope w(*impl_);
  StageIndex p = impl_->latest(id);
  StageIndex q = p + 1;
  if (executed) {
    Statement& up =
        impl_->stmt("UPDATE stage SET subtask = ?3 WHERE episode_id = ?1 AND stage = ?2");
    up.bind(1, id).bind(2, static_cast<std::int64_t>(p)).bind(3, executed->str());
    up.run();
  }
  Statement& st =
      impl_->stmt("INSERT INTO stage(episode_id, stage, cause, sg_version) VALUES(?1, ?2, ?3, ?4)");
  st.bind(1, id)
      .bind(2, static_cast<std::int64_t>(q))
      .bind(3, causeName(cause))
      .bind(4, next.scene.version);
  st.run();
  impl_->writeDelta(id, q, prev, next, false);
  w.commit();
  return q;
}

void Store::setGoal(EpisodeId id, const engine::Goal& g, std::optional<StageIndex> stage,
                    std::string_view source) {
  WriteScope w(*impl_);
  const StageIndex at = stage ? *stage : impl_->latest(id);
  const World ref = snapshot(id, at);  // kNotFound names the stage range
  // Node ids and labels against the reference stage, then the test itself.
  const engine::Goal checked = engine::Goal::fromJson(g.toJson(), &ref);
  engine::GoalTest test(checked, ref);
  Statement& st = impl_->stmt(
      "INSERT INTO goal(episode_id, stage, goal, source) VALUES (?1, ?2, ?3, ?4) "
      "ON CONFLICT(episode_id) DO UPDATE SET stage = excluded.stage, goal = excluded.goal, "
      "source = excluded.source, created = julianday('now')");
  st.bind(1, id)
      .bind(2, static_cast<std::int64_t>(at))
      .bind(3, checked.toJson(&ref))
      .bind(4, source);
  st.run();
  w.commit();
}

std::optional<StoredGoal> Store::goal(EpisodeId id) const {
  impl_->sceneOfEpisode(id);  // kNotFound for an unknown episode
  Statement& st = impl_->stmt("SELECT stage, goal, source FROM goal WHERE episode_id = ?1");
  st.bind(1, id);
  std::optional<StoredGoal> out;
  if (st.step()) {
    StoredGoal g;
    g.stage = static_cast<StageIndex>(st.integer(0));
    g.goal = engine::Goal::fromJson(st.textView(1));
    g.source = st.text(2);
    out = std::move(g);
  }
  st.reset();
  return out;
}

void Store::clearGoal(EpisodeId id) {
  WriteScope w(*impl_);
  impl_->sceneOfEpisode(id);
  Statement& st = impl_->stmt("DELETE FROM goal WHERE episode_id = ?1");
  st.bind(1, id);
  st.run();
  w.commit();
}

void Store::recordSubtask(EpisodeId id, const engine::Subtask& s, bool finished) {
  WriteScope w(*impl_);
  StageIndex p = impl_->latest(id);
  Statement& up = impl_->stmt("UPDATE stage SET subtask = ?3 WHERE episode_id = ?1 AND stage = ?2");
  up.bind(1, id).bind(2, static_cast<std::int64_t>(p)).bind(3, s.str());
  up.run();
  if (finished) {
    Statement& f = impl_->stmt("UPDATE episode SET finished = 1 WHERE episode_id = ?1");
    f.bind(1, id);
    f.run();
  }
  w.commit();
}

ApplyResult Store::applySubtask(EpisodeId id, const engine::Subtask& s, engine::ApplyOptions opt) {
  WriteScope w(*impl_);  // the read and the write see one snapshot
  EpisodeInfo info = episode(id);
  if (info.finished)
    throw Error(Code::kInvalidArgument,
                fmt::format("episode {} is finished; no subtask can follow finish", id));
  World cur = snapshot(id, info.latest);
  World next = cur;
  ApplyResult r;
  r.changes = engine::apply(next, s, engine::profile(info.profile), opt);  // throws kPrecondition
  if (s.action == engine::Action::kFinish) {
    recordSubtask(id, s, true);
    r.stage = info.latest;
    r.finished = true;
  } else {
    r.stage = appendStage(id, cur, next, StageCause::kSubtask, s);
  }
  w.commit();
  return r;
}

namespace {

// An observed world must be one the updater and the planner can read: a scene
// graph with nodes, and a robot that stands near (and in) nodes of that scene.
void checkObservation(const World& w, EpisodeId id) {
  if (w.scene.nodes().empty())
    throw Error(Code::kBadInput,
                fmt::format("observe (episode {}): the scene graph has no nodes", id));
  for (engine::Slot slot : {engine::Slot::kNear, engine::Slot::kRoom}) {
    const engine::Node& n = w.robot.slot(slot);
    if (n.type.empty() || n.uid == 0) continue;
    bool found = false;
    for (const auto& sn : w.scene.nodes())
      if (sn.uid == n.uid) {
        found = true;
        break;
      }
    if (!found)
      throw Error(Code::kBadInput,
                  fmt::format("observe (episode {}): the robot graph's {} slot is '{}', which the "
                              "observed scene graph does not have; send a robot graph that "
                              "matches the scene graph",
                              id, slot == engine::Slot::kNear ? "near" : "room",
                              n.label.empty() ? n.type : n.label));
  }
}

}  // namespace

StageIndex Store::observe(EpisodeId id, const World& observed) {
  WriteScope w(*impl_);
  EpisodeInfo info = episode(id);
  World cur = snapshot(id, info.latest);
  // An observation from a sensor carries no uids: same node, same object.
  World obs = observed;
  World guess = observed;
  engine::inheritUids(guess, cur, blueprint(info.scene));
  fillMissingUids(obs, guess);
  checkObservation(obs, id);
  StageIndex q = appendStage(id, cur, obs, StageCause::kObservation, std::nullopt);
  if (info.finished) {
    Statement& f = impl_->stmt("UPDATE episode SET finished = 0 WHERE episode_id = ?1");
    f.bind(1, id);
    f.run();
  }
  w.commit();
  return q;
}

}  // namespace sgdb::storage
