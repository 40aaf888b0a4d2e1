// sgdb::storage::Store — the versioned scene-graph store over SQLite.
//
//   auto db = storage::Store::open("world.db");
//   SceneId sc = db->createScene("home", blueprint);
//   EpisodeId ep = db->createEpisode({.scene = sc, .instruction = "..."}, stage0);
//   auto r = db->applySubtask(ep, engine::Subtask::parse("move teacup 11"));
//   engine::World w = db->snapshot(ep, 0);      // any past stage, exactly
//
// Guarantees:
//  * Every write is one SQLite transaction (WAL mode, foreign keys on): a
//    failed call (bad argument, violated precondition, disk full, crash)
//    leaves the database as it was; no partial stage is ever visible.
//  * snapshot(E, S) reads one node version per touched node via the primary
//    key, so its cost depends on the scene size, not on the episode length.
//  * Readers in other connections/processes see whole stages only (each
//    snapshot runs inside one read transaction).
//
// Errors: engine::Error (kNotFound unknown scene/episode/stage, kPrecondition
// violated subtask, kSchema newer/unknown schema, kReadOnly, kFull, kBusy,
// kStorage).  A Store is not thread-safe; use one per thread (SQLite WAL
// gives each its own snapshot).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/effects.h"
#include "engine/goal.h"
#include "engine/types.h"

namespace sgdb::storage {

using SceneId = std::int64_t;
using TaskId = std::int64_t;
using EpisodeId = std::int64_t;
using engine::StageIndex;

class Connection;

struct Options {
  // Open without writing (no schema creation or migration).
  bool read_only = false;
  // Create the file (and schema) when missing.  Ignored when read_only.
  bool create_if_missing = true;
  // How long a writer waits for another writer's lock before Error(kBusy).
  int busy_timeout_ms = 5000;
  // synchronous=FULL: a committed stage survives power loss, not only a
  // process crash (WAL + NORMAL, the default, survives process crashes).
  bool durable = false;
};

enum class StageCause { kInitial, kSubtask, kObservation };
std::string_view causeName(StageCause c);

struct SceneInfo {
  SceneId id = 0;
  std::string name;
  std::optional<int> grid_number;
  std::int64_t nodes = 0;
  std::int64_t tasks = 0;
  std::int64_t episodes = 0;
};

struct TaskInfo {
  TaskId id = 0;
  SceneId scene = 0;
  engine::Task task;  // task.id is the dataset's K
};

struct EpisodeInfo {
  EpisodeId id = 0;
  SceneId scene = 0;
  std::optional<TaskId> task;
  std::string instruction;
  std::string origin;   // import | plan | api | generate
  std::string profile;  // effect profile name
  bool finished = false;
  StageIndex latest = 0;  // index of the newest stage
};

struct StageInfo {
  StageIndex stage = 0;
  StageCause cause = StageCause::kInitial;
  std::optional<engine::Subtask> subtask;  // executed at this stage
};

struct NewEpisode {
  SceneId scene = 0;
  std::optional<TaskId> task;
  std::string instruction;
  std::string origin = "api";
  std::string profile = "grid";
};

// The goal an episode must reach (engine/goal.h), its facts over the node ids
// of stage `stage`.
struct StoredGoal {
  engine::Goal goal;
  StageIndex stage = 0;
  std::string source;  // "caller" (passed in), or what produced it
};

struct ApplyResult {
  StageIndex stage = 0;  // the stage written (or, for finish, the final stage)
  engine::ChangeSet changes;
  bool finished = false;
};

class Store {
 public:
  // Opens (and if needed creates or migrates) a database.  ":memory:" works.
  static std::unique_ptr<Store> open(const std::string& path, const Options& opt = {});
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  const std::string& path() const;
  int schemaVersion() const;

  // ---- scenes and tasks ----
  // Stores a blueprint.  Nodes with uid 0 get engine::blueprintUid(id).
  // Throws kInvalidArgument when the name (or grid number) is taken.
  SceneId createScene(std::string_view name, const engine::SceneGraph& blueprint,
                      std::optional<int> grid_number = {});
  bool hasScene(SceneId id) const;
  std::optional<SceneId> findScene(std::string_view name) const;
  std::optional<SceneId> findGridScene(int grid_number) const;
  // The blueprint (cached; blueprints are immutable).  Throws kNotFound.
  const engine::SceneGraph& blueprint(SceneId id) const;
  std::vector<SceneInfo> scenes() const;

  TaskId addTask(SceneId scene, const engine::Task& t);
  std::vector<TaskInfo> tasks(SceneId scene) const;
  TaskInfo task(TaskId id) const;  // throws kNotFound

  // ---- episodes and stages ----
  // Nodes and robot slots of stage0 with uid 0 get the uid of the blueprint
  // object they are (engine::assignStageUids); given uids are kept.
  EpisodeId createEpisode(const NewEpisode& e, const engine::World& stage0);
  bool hasEpisode(EpisodeId id) const;
  EpisodeInfo episode(EpisodeId id) const;  // throws kNotFound
  std::vector<EpisodeInfo> episodes(std::optional<SceneId> scene = {}) const;
  // Episodes that replay a task (oldest first).
  std::vector<EpisodeId> episodesOfTask(TaskId task) const;
  StageIndex latestStage(EpisodeId id) const;
  std::vector<StageInfo> stages(EpisodeId id) const;
  // Stages first..last (inclusive, clamped to the episode's range) through the
  // stage table's primary key: the cost depends on the range, not on the
  // episode's length.
  std::vector<StageInfo> stages(EpisodeId id, StageIndex first, StageIndex last) const;

  // The robot and scene graph of stage `stage`.  Throws kNotFound naming the
  // episode's stage range when the stage does not exist.
  engine::World snapshot(EpisodeId id, StageIndex stage) const;
  engine::World current(EpisodeId id) const { return snapshot(id, latestStage(id)); }

  // The updater: checks `s` against the latest stage with the episode's
  // profile, applies it and writes the next stage, all in one transaction.
  // finish marks the episode finished and writes no stage.  Throws
  // kPrecondition (nothing written) when a precondition fails, kInvalidArgument
  // when the episode is already finished.
  ApplyResult applySubtask(EpisodeId id, const engine::Subtask& s, engine::ApplyOptions opt = {});

  // ---- goals ----
  // Stores (or replaces) the goal of episode `id`, its node ids those of stage
  // `stage` (nullopt: the latest).  Checked first against that stage: every
  // node must exist and given labels match (Error(kInvalidArgument) /
  // kNotFound naming the fact), and engine::GoalTest must accept it.
  void setGoal(EpisodeId id, const engine::Goal& g, std::optional<StageIndex> stage = {},
               std::string_view source = "caller");
  // nullopt when the episode has no goal.  Throws kNotFound for an unknown episode.
  std::optional<StoredGoal> goal(EpisodeId id) const;
  // Removes the episode's goal (no-op without one).
  void clearGoal(EpisodeId id);

  // Writes an externally observed world (a person moved an object, a door
  // closed) as a new stage with cause kObservation; returns its index.
  // Nodes without a uid inherit it from the same node of the latest stage.
  StageIndex observe(EpisodeId id, const engine::World& observed);

  // Low level (import): writes `next` as stage latest+1, storing only its
  // difference from `prev`, and records `executed` as the subtask of the
  // previous stage.  REQUIRES: prev == snapshot(id, latestStage(id)).
  StageIndex appendStage(EpisodeId id, const engine::World& prev, const engine::World& next,
                         StageCause cause, const std::optional<engine::Subtask>& executed);
  // Records the subtask executed at the latest stage (e.g. finish) and
  // optionally marks the episode finished.
  void recordSubtask(EpisodeId id, const engine::Subtask& s, bool finished);

  // ---- transactions ----
  // Groups many writes into one all-or-nothing transaction:
  //   { auto txn = store.beginWrite(); ...writes...; txn.commit(); }
  // Writes made inside join it; destroying it uncommitted rolls all back.
  class WriteTxn {
   public:
    explicit WriteTxn(Store& s);
    ~WriteTxn();
    WriteTxn(WriteTxn&& o) noexcept : s_(o.s_), outer_(o.outer_), done_(o.done_) { o.done_ = true; }
    WriteTxn(const WriteTxn&) = delete;
    WriteTxn& operator=(const WriteTxn&) = delete;
    void commit();

   private:
    Store* s_;
    bool outer_;
    bool done_ = false;
  };
  WriteTxn beginWrite() { return WriteTxn(*this); }

  // The SQLite connection (for the query layer).  Owned by the Store.
  Connection& connection() const;

  struct Impl;

 private:
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgdb::storage
