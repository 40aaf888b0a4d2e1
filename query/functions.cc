#include "query/functions.h"

#include <memory>
#include <mutex>

#include <fmt/format.h>

#include "engine/error.h"
#include "query/sql_modules.h"

namespace sgdb::query {

using engine::Code;
using engine::Error;

int registerFunctionsNoThrow(sqlite3* db, std::string* err) {
  struct Step {
    const char* what;
    int (*fn)(sqlite3*);
  };
  static const Step kSteps[] = {
      {"scene_at", registerSceneAt},         {"edges_at", registerEdgesAt},
      {"robot_at", registerRobotAt},         {"diff", registerDiff},
      {"history", registerHistory},          {"goal_of", registerGoalOf},
      {"scalar functions", registerScalars},
  };
  for (const auto& s : kSteps) {
    int rc = s.fn(db);
    if (rc != SQLITE_OK) {
      if (err)
        *err =
            fmt::format("registering {}: {}", s.what, db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
      return rc;
    }
  }
  return SQLITE_OK;
}

void registerFunctions(sqlite3* db) {
  std::string err;
  if (registerFunctionsNoThrow(db, &err) != SQLITE_OK) throw Error(Code::kStorage, err);
}

const std::vector<SqlObject>& sqlSurface() {
  static const std::vector<SqlObject> kSurface = {
      {"scene_at", "table", "scene_at(episode [, stage])",
       "nodes of a stage: node type label color state operations position uid container "
       "container_label room room_label since"},
      {"edges_at", "table", "edges_at(episode [, stage])",
       "edges of a stage: edge type source target label source_label target_label container "
       "content since"},
      {"robot_at", "table", "robot_at(episode [, stage])",
       "robot slots: slot name type label color state operations position uid node since"},
      {"diff", "table", "diff(episode [, from_stage [, to_stage]])",
       "changes between two stages: kind id name change attribute old_value new_value uid"},
      {"history", "table", "history(episode, object)",
       "an object's intervals: stage_from stage_to place node type label color state "
       "container container_label room room_label uid"},
      {"goal_of", "table", "goal_of(episode [, stage])",
       "the episode's goal, one row per fact: fact_index fact object label target target_label "
       "state part met why source ref_stage"},
      {"latest_stage", "scalar", "latest_stage(episode)", "the episode's newest stage"},
      {"room_of", "scalar", "room_of(episode, stage, node)", "label of the node's room"},
      {"path", "scalar", "path(episode, stage, from_node, to_node)",
       "JSON array of the rooms passed going from one node to another"},
      {"path_nodes", "scalar", "path_nodes(episode, stage, from_node, to_node)",
       "JSON array of the node ids on that path"},
      {"plan_step", "scalar", "plan_step(episode, stage, instruction)",
       "the planner's next subtask as 'ACTION LABEL ID'"},
      {"v_episodes", "view", "v_episodes", "episodes with scene, task and stage count"},
      {"v_stages", "view", "v_stages", "stages with the subtask executed and the ground truth"},
      {"v_tasks", "view", "v_tasks", "tasks with their ground-truth subtasks"},
      {"v_node_versions", "view", "v_node_versions",
       "node versions with stage intervals (stage_to NULL = still valid)"},
      {"v_edge_versions", "view", "v_edge_versions", "edge versions with stage intervals"},
      {"v_robot_versions", "view", "v_robot_versions", "robot slot versions with slot names"},
  };
  return kSurface;
}

namespace {
std::mutex& hookMutex() {
  static std::mutex m;
  return m;
}
std::shared_ptr<PlanStepHook>& hookSlot() {
  static std::shared_ptr<PlanStepHook> h;
  return h;
}
}  // namespace

void setPlanStepHook(PlanStepHook hook) {
  std::lock_guard<std::mutex> lock(hookMutex());
  hookSlot() = hook ? std::make_shared<PlanStepHook>(std::move(hook)) : nullptr;
}

bool planStepAvailable() {
  std::lock_guard<std::mutex> lock(hookMutex());
  return hookSlot() != nullptr;
}

std::string callPlanStep(const PlanRequest& r) {
  std::shared_ptr<PlanStepHook> h;
  {
    std::lock_guard<std::mutex> lock(hookMutex());
    h = hookSlot();
  }
  if (!h) throw Error(Code::kModel, "planner not available in this build");
  return (*h)(r);
}

}  // namespace sgdb::query
