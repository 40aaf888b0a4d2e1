#include "planner/closed_loop_eval.h"

#include <algorithm>
#include <map>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/goal.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "planner/state_key.h"

namespace sgdb::planner {

using engine::World;

bool sameGoalState(const World& got, const World& want, std::string* why) {
  auto a = placementMap(got), b = placementMap(want);
  auto fail = [&](std::string msg) {
    if (why) *why = std::move(msg);
    return false;
  };
  const auto& ha = got.robot.slot(engine::Slot::kHeld);
  const auto& hb = want.robot.slot(engine::Slot::kHeld);
  if (ha.blank() != hb.blank() || (!ha.blank() && ha.uid != hb.uid))
    return fail(fmt::format("robot holds '{}' instead of '{}'", ha.label, hb.label));
  for (const auto& [uid, pl] : b) {
    auto it = a.find(uid);
    if (it == a.end()) {
      // In hand in `got` but placed in `want`, or the other way round.
      return fail(fmt::format("object {} is not in the scene", uid));
    }
    if (it->second.first != pl.first)
      return fail(fmt::format("object {} is in {} instead of {}", uid, it->second.first, pl.first));
    if (it->second.second != pl.second)
      return fail(
          fmt::format("object {} is '{}' instead of '{}'", uid, it->second.second, pl.second));
  }
  for (const auto& [uid, pl] : a)
    if (!b.count(uid)) return fail(fmt::format("object {} should not be in the scene", uid));
  return true;
}

ClosedLoopReport runClosedLoopEvaluation(const Planner& planner, const ClosedLoopRequest& req) {
  struct Item {
    std::string dir;
    int scene;
    engine::Task task;
  };
  std::vector<Item> items;
  for (const auto& d : req.datasets)
    for (int sc : engine::grid::listScenes(d))
      for (auto& t : engine::grid::readTasks(engine::grid::tasksPath(d, sc)))
        items.push_back({d, sc, std::move(t)});
  if (req.max_tasks && items.size() > req.max_tasks) items.resize(req.max_tasks);

  ClosedLoopReport rep;
  double total_ms = 0;
  std::vector<double> task_ms;
  auto store = storage::Store::open(":memory:");
  std::map<std::pair<std::string, int>, storage::SceneId> scenes;
  std::size_t done = 0;
  for (const auto& it : items) {
    auto key = std::make_pair(it.dir, it.scene);
    if (!scenes.count(key)) {
      auto bp = engine::grid::readSceneGraph(engine::grid::blueprintPath(it.dir, it.scene));
      scenes[key] = store->createScene(fmt::format("{}#{}", it.dir, it.scene), bp);
    }
    const engine::SceneGraph& bp = store->blueprint(scenes[key]);
    World w0;
    w0.scene = engine::grid::readSceneGraph(
        engine::grid::stagePath(it.dir, it.scene, it.task.id, 0, false));
    w0.robot = engine::grid::readRobotGraph(
        engine::grid::stagePath(it.dir, it.scene, it.task.id, 0, true));
    engine::assignStageUids(w0, bp);
    // The goal: the state the ground-truth subtasks reach.
    World goal = w0;
    for (const auto& s : it.task.subtasks)
      engine::apply(goal, s, engine::profile("grid"), {.check_preconditions = false});
    storage::NewEpisode ne;
    ne.scene = scenes[key];
    ne.instruction = it.task.instruction;
    ne.origin = "plan";
    auto ep = store->createEpisode(ne, w0);
    const engine::Goal g = engine::goalBetween(w0, goal);
    if (req.give_goal) store->setGoal(ep, g, 0, "closed-loop evaluation");
    std::size_t goals = 0;
    for (const auto& f : g.facts)
      goals += f.kind == engine::FactKind::kIn || f.kind == engine::FactKind::kHolds;
    LoopResult r = req.runner ? req.runner(*store, ep, it.task.instruction)
                              : runLoop(*store, ep, planner, it.task.instruction, req.loop);
    std::string why;
    bool ok = r.finished && sameGoalState(store->current(ep), goal, &why);
    if (!ok && req.on_failure) {
      ClosedLoopFailure f;
      f.dataset = it.dir;
      f.scene = it.scene;
      f.task = it.task.id;
      f.type = it.task.type;
      f.instruction = it.task.instruction;
      for (const auto& s : it.task.subtasks) f.expected.push_back(s.str());
      for (const auto& s : r.steps) f.planned.push_back(s.subtask.str());
      f.finished = r.finished;
      f.stop = std::string(stopReasonName(r.reason));
      f.why = r.finished ? why : r.detail;
      req.on_failure(f);
    }
    rep.all.tasks++;
    rep.all.success += ok;
    rep.finished += r.finished;
    rep.masked += r.masked;
    rep.undo_avoided += r.undo_avoided;
    rep.moved_first += r.moved_first;
    rep.noop_avoided += r.noop_avoided;
    rep.revisit_avoided += r.revisit_avoided;
    rep.steps += static_cast<std::int64_t>(r.steps.size());
    total_ms += r.total_ms;
    task_ms.push_back(r.total_ms);
    rep.searches += r.searches;
    rep.expansions += r.expansions;
    auto& gc = rep.by_goals[std::max<std::size_t>(goals, 1)];
    gc.tasks++;
    gc.success += ok;
    auto& l = rep.by_length[it.task.subtasks.size()];
    l.tasks++;
    l.success += ok;
    auto& ty = rep.by_type[it.task.type];
    ty.tasks++;
    ty.success += ok;
    ++done;
    if (req.progress) req.progress(done, items.size());
  }
  rep.mean_task_ms = items.empty() ? 0.0 : total_ms / static_cast<double>(items.size());
  if (!task_ms.empty()) {
    std::sort(task_ms.begin(), task_ms.end());
    rep.p50_task_ms = task_ms[task_ms.size() / 2];
    rep.max_task_ms = task_ms.back();
  }
  return rep;
}

}  // namespace sgdb::planner
