#include "planner/suite.h"

#include <chrono>
#include <cstdlib>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/dsg_json.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "engine/goal.h"
#include "engine/grid_json.h"
#include "storage/store.h"

namespace sgdb::planner {
namespace {

namespace fs = std::filesystem;
using engine::Code;
using engine::Error;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

[[noreturn]] void bad(const std::string& where, const std::string& why) {
  throw Error(Code::kBadInput, fmt::format("{}: {}", where, why));
}

std::string str(const json& j, const char* key, const std::string& where, bool required = true) {
  if (!j.contains(key)) {
    if (required) bad(where, fmt::format("'{}' is required", key));
    return {};
  }
  if (!j[key].is_string()) bad(where, fmt::format("'{}' must be a string", key));
  return j[key].get<std::string>();
}

engine::NodeId nodeId(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number_integer())
    bad(where, fmt::format("'{}' (a node id) is required", key));
  return j[key].get<engine::NodeId>();
}

// The scene of a suite: {"grid": F} | {"grid_mini": F} | {"dsg": F, "labels": L}; nullopt
// when it is grid-mini's and that is not here.
std::optional<engine::SceneGraph> readScene(const json& s, const fs::path& dir,
                                            const fs::path& grid_mini, const std::string& where) {
  if (!s.is_object()) bad(where, "'scene' must be an object (grid, grid_mini or dsg)");
  if (s.contains("grid")) return engine::grid::readSceneGraph(dir / str(s, "grid", where));
  if (s.contains("grid_mini")) {
    fs::path root = grid_mini;
    if (root.empty())
      if (const char* e = std::getenv("SGDB_GRID_MINI")) root = e;
    const fs::path file = root / str(s, "grid_mini", where);
    std::error_code ec;
    if (root.empty() || !fs::is_regular_file(file, ec)) return std::nullopt;
    return engine::grid::readSceneGraph(file);
  }
  if (s.contains("dsg")) {
    const fs::path file = dir / str(s, "dsg", where);
    engine::dsg::ImportOptions o;
    if (s.contains("labels")) {
      const fs::path lf = dir / str(s, "labels", where);
      o.labels = engine::dsg::LabelSpace::parse(engine::grid::readFile(lf), lf.string());
    }
    return engine::dsg::importDsg(engine::grid::readFile(file), file.string(), o).scene;
  }
  bad(where, "'scene' needs one of grid, grid_mini, dsg");
}

ojson countJson(const SuiteCount& c) {
  return {{"tasks", c.tasks},
          {"success", c.success},
          {"finished", c.finished},
          {"success_rate", c.rate()}};
}

}  // namespace

std::vector<Suite> readSuites(const std::vector<fs::path>& files, const fs::path& grid_mini,
                              std::vector<std::string>* skipped) {
  std::vector<Suite> out;
  for (const auto& f : files) {
    const std::string where = f.string();
    json j;
    try {
      j = json::parse(engine::grid::readFile(f));
    } catch (const json::exception& e) {
      bad(where, fmt::format("not JSON: {}", e.what()));
    }
    if (!j.is_object()) bad(where, "expected a JSON object");
    Suite s;
    s.path = where;
    s.name = str(j, "name", where);
    s.source = str(j, "source", where, false);
    if (!j.contains("scene")) bad(where, "'scene' is required");
    auto scene = readScene(j["scene"], f.parent_path(), grid_mini, where);
    if (!scene) {
      if (skipped)
        skipped->push_back(
            fmt::format("{} (the shared grid-mini scene is not here: set "
                        "SGDB_GRID_MINI)",
                        where));
      continue;
    }
    s.scene = std::move(*scene);
    if (!j.contains("tasks") || !j["tasks"].is_array())
      bad(where, "'tasks' (an array) is required");
    for (std::size_t i = 0; i < j["tasks"].size(); ++i) {
      const json& t = j["tasks"][i];
      const std::string tw = fmt::format("{}: task {}", where, i);
      if (!t.is_object()) bad(tw, "expected an object");
      SuiteTask st;
      st.id = str(t, "id", tw);
      const std::string w2 = fmt::format("{}: task {}", where, st.id);
      st.instruction = str(t, "instruction", w2);
      st.near = nodeId(t, "near", w2);
      if (t.contains("holding") && !t["holding"].is_null()) st.holding = nodeId(t, "holding", w2);
      if (t.contains("tags")) {
        if (!t["tags"].is_array()) bad(w2, "'tags' must be an array of strings");
        for (const auto& g : t["tags"]) {
          if (!g.is_string()) bad(w2, "'tags' must be an array of strings");
          st.tags.push_back(g.get<std::string>());
        }
      }
      if (!t.contains("goal")) bad(w2, "'goal' is required");
      st.goal_json = t["goal"].dump();
      if (t.contains("solution")) {
        if (!t["solution"].is_array()) bad(w2, "'solution' must be an array of subtasks");
        for (const auto& x : t["solution"]) {
          if (!x.is_string()) bad(w2, "'solution' must be an array of subtasks");
          try {
            st.solution.push_back(engine::Subtask::parse(x.get<std::string>()));
          } catch (const Error& e) {
            bad(w2, e.what());
          }
        }
      }
      s.tasks.push_back(std::move(st));
    }
    out.push_back(std::move(s));
  }
  return out;
}

SuiteReport runSuites(const Planner* planner, const std::vector<Suite>& suites,
                      const LoopOptions& loop, const SuiteMode& mode,
                      const std::function<void(std::size_t, std::size_t)>& progress) {
  const bool replay = mode.replay;
  if (!planner && !replay) throw Error(Code::kInvalidArgument, "runSuites: no planner");
  SuiteReport rep;
  if (planner) rep.model = planner->info().path;
  std::size_t total = 0, done = 0;
  for (const auto& s : suites) total += s.tasks.size();
  auto store = storage::Store::open(":memory:");
  for (const auto& s : suites) {
    const auto sc = store->createScene(s.name, s.scene);
    const engine::SceneGraph& bp = store->blueprint(sc);
    for (const auto& t : s.tasks) {
      const std::string where = fmt::format("{}: task {}", s.path, t.id);
      const auto t0 = std::chrono::steady_clock::now();
      engine::World start;
      try {
        start = engine::startWorld(bp, t.near, t.holding);
      } catch (const Error& e) {
        bad(where, e.what());
      }
      storage::NewEpisode ne;
      ne.scene = sc;
      ne.instruction = t.instruction;
      ne.origin = replay ? "api" : "plan";
      const auto ep = store->createEpisode(ne, start);
      const engine::World w0 = store->snapshot(ep, 0);
      std::unique_ptr<engine::GoalTest> test;
      try {
        const engine::Goal g = engine::Goal::fromJson(t.goal_json, &w0);
        test = std::make_unique<engine::GoalTest>(g, w0);
        if (mode.give_goal) store->setGoal(ep, g, 0, "suite");
      } catch (const Error& e) {
        bad(where, fmt::format("goal: {}", e.what()));
      }
      SuiteTaskResult r;
      r.suite = s.name;
      r.id = t.id;
      r.instruction = t.instruction;
      r.tags = t.tags;
      if (replay) {
        for (const auto& st : t.solution) {
          try {
            auto ar = store->applySubtask(ep, st);
            r.planned.push_back(st.str());
            r.finished = ar.finished;
          } catch (const Error& e) {
            r.stop = fmt::format("refused: {}", e.what());
            break;
          }
        }
        if (r.stop.empty()) r.stop = r.finished ? "finished" : "no finish";
      } else {
        LoopResult lr = mode.search
                            ? runSearchLoop(*store, ep, *planner, t.instruction, *mode.search)
                            : runLoop(*store, ep, *planner, t.instruction, loop);
        rep.expansions += lr.expansions;
        for (const auto& st : lr.steps) r.planned.push_back(st.subtask.str());
        r.finished = lr.finished;
        r.stop = std::string(stopReasonName(lr.reason));
        r.untouched = lr.untouched;
        r.doubtful = !lr.doubtful.empty();
        if (const auto g = store->goal(ep); g && g->source == kGoalReadSource)
          r.goal_read = g->goal.str(store->snapshot(ep, g->stage));
      }
      const engine::World fin = store->current(ep);
      for (const auto& u : test->unmet(fin)) r.unmet.push_back(u.text);
      r.success = r.finished && r.unmet.empty();
      r.ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      auto add = [&](SuiteCount& c) {
        c.tasks++;
        c.success += r.success;
        c.finished += r.finished;
      };
      add(rep.overall);
      add(rep.by_suite[s.name]);
      for (const auto& g : t.tags) add(rep.by_tag[g]);
      rep.false_finish += r.finished && !r.success;
      rep.false_finish_flagged += r.finished && !r.success && r.flagged();
      rep.success_flagged += r.success && r.flagged();
      rep.tasks.push_back(std::move(r));
      if (progress) progress(++done, total);
    }
  }
  return rep;
}

std::string SuiteReport::json() const {
  ojson j;
  j["model"] = model;
  j["tasks"] = overall.tasks;
  j["success"] = overall.success;
  j["success_rate"] = overall.rate();
  j["finished"] = overall.finished;
  j["false_finish"] = false_finish;
  j["false_finish_flagged"] = false_finish_flagged;
  j["success_flagged"] = success_flagged;
  if (expansions) j["expansions"] = expansions;
  auto& bs = j["by_suite"] = ojson::object();
  for (const auto& [k, v] : by_suite) bs[k] = countJson(v);
  auto& bt = j["by_tag"] = ojson::object();
  for (const auto& [k, v] : by_tag) bt[k] = countJson(v);
  auto& rs = j["results"] = ojson::array();
  for (const auto& r : tasks)
    rs.push_back({{"suite", r.suite},
                  {"id", r.id},
                  {"instruction", r.instruction},
                  {"tags", r.tags},
                  {"success", r.success},
                  {"finished", r.finished},
                  {"stop", r.stop},
                  {"planned", r.planned},
                  {"unmet", r.unmet},
                  {"untouched", r.untouched},
                  {"doubtful", r.doubtful},
                  {"goal_read", r.goal_read},
                  {"ms", r.ms}});
  return j.dump();
}

std::string SuiteReport::text() const {
  std::string s =
      model.empty() ? "reference solutions (replay)\n" : fmt::format("model {}\n", model);
  s += fmt::format(
      "suite: {} tasks, success {:.1f}% ({}), finished {}, finished without the goal {}\n",
      overall.tasks, 100 * overall.rate(), overall.success, overall.finished, false_finish);
  if (!model.empty())
    s += fmt::format(
        "  the plan flagged {} of the {} finishes without the goal (an object it never "
        "touched, or a doubtful step), and {} of the {} successes\n",
        false_finish_flagged, false_finish, success_flagged, overall.success);
  s += "by suite:\n";
  for (const auto& [k, v] : by_suite)
    s += fmt::format("  {:<16} {:>4} tasks  success {:5.1f}%\n", k, v.tasks, 100 * v.rate());
  s += "by tag:\n";
  for (const auto& [k, v] : by_tag)
    s += fmt::format("  {:<24} {:>4} tasks  success {:5.1f}%\n", k, v.tasks, 100 * v.rate());
  return s;
}

}  // namespace sgdb::planner
