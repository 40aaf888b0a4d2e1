// sgdb::query — the SQL surface of sgdb, registered on an SQLite connection.
//
//   auto db = storage::Store::open("world.db");
//   query::registerFunctions(db->connection().handle());
//   // SELECT label, room_label FROM scene_at(1, 0) WHERE type = 'small_object';
//
// The same objects are what the loadable extension libsgdb_sqlite.so
// registers (`.load ./libsgdb_sqlite` in the sqlite3 shell; query/extension.cc).
//
// Table-valued functions (eponymous virtual tables, query/vtab_*.cc; each
// file's opening comment has its columns):
//   scene_at(episode [, stage])                 one row per node of a stage
//   edges_at(episode [, stage])                 one row per edge of a stage
//   robot_at(episode [, stage])                 the robot's 4 slots
//   diff(episode [, from_stage [, to_stage]])   added / removed / changed rows
//   history(episode, object)                    an object's placements and states over time
//   goal_of(episode [, stage])                  the episode's goal, a row per fact, met or not
// A stage omitted or NULL means the episode's latest stage (the "now" form).
//
// Scalar functions (query/sql_scalar.cc):
//   latest_stage(episode)                       the newest stage index
//   room_of(episode, stage, node)               label of the node's room (NULL: none)
//   path(episode, stage, from_node, to_node)    JSON array of the room labels passed
//   path_nodes(episode, stage, from_node, to_node)  JSON array of the node ids on the way
//   plan_step(episode, stage, instruction)      the planner's next subtask, as text
//
// Views (schema/002_views.sql, plain SQL, no extension needed): v_episodes,
// v_stages, v_tasks, v_node_versions, v_edge_versions, v_robot_versions.
//
// Every function checks its arguments: an unknown episode, stage or node, or
// an argument of the wrong type, is an SQL error whose message starts with the
// function's name and names the valid range.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/types.h"

namespace sgdb::query {

// Registers every table-valued and scalar function on `db` (idempotent).
// Throws engine::Error(kStorage) when SQLite refuses a registration.
void registerFunctions(sqlite3* db);
// The same without exceptions: an SQLite result code, the message in *err.
int registerFunctionsNoThrow(sqlite3* db, std::string* err);

// One entry of the SQL surface (for `.help` and documentation).
struct SqlObject {
  std::string name;
  std::string kind;       // "table" (table-valued function), "scalar", "view"
  std::string signature;  // e.g. "scene_at(episode [, stage])"
  std::string summary;
};
const std::vector<SqlObject>& sqlSurface();

// ---- plan_step and the planner ----------------------------------------------------
//
// plan_step calls a hook set by whoever links the planner (the query layer
// does not depend on planner/ or LibTorch).  Until one is set it fails with
// the SQL error "plan_step: planner not available in this build".
//
//   query::setPlanStepHook([planner](const query::PlanRequest& r) {
//     auto p = planner->predict(*r.world, r.instruction);
//     auto s = planner::bestFeasible(p, *r.world, engine::profile(r.profile));
//     return (s ? *s : p.subtask).str();
//   });
struct PlanRequest {
  std::int64_t episode = 0;
  engine::StageIndex stage = 0;
  std::string profile;                   // the episode's effect profile ("grid")
  std::string instruction;               // as passed, or the episode's own when NULL
  const engine::World* world = nullptr;  // the stage's robot + scene graph
};
// Returns the next subtask as "ACTION LABEL ID"; may throw engine::Error
// (its message becomes the SQL error).
using PlanStepHook = std::function<std::string(const PlanRequest&)>;

// Sets (or, with an empty function, clears) the process-wide hook.  Thread-safe.
void setPlanStepHook(PlanStepHook hook);
bool planStepAvailable();
// Calls the hook.  Throws engine::Error(kModel) "planner not available in this
// build" when none is set.
std::string callPlanStep(const PlanRequest& r);

}  // namespace sgdb::query
