#include "storage/grid_io.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/replay.h"

namespace sgdb::storage {

namespace fs = std::filesystem;
using engine::Code;
using engine::Error;
using engine::World;
namespace grid = engine::grid;

namespace {

struct TaskData {
  engine::Task task;
  std::vector<World> stages;  // one per subtask
  std::int64_t bytes = 0;
  std::int64_t anomalies = 0;  // subtasks naming a node blank at their stage
};

// A task's `low` list: finish only as the last subtask, written "finish floor 0".
void checkTaskSubtasks(const fs::path& tasks_file, const engine::Task& t) {
  if (t.subtasks.empty())
    throw Error(Code::kBadInput,
                fmt::format("{}: task {} has no subtasks", tasks_file.string(), t.id));
  for (std::size_t i = 0; i < t.subtasks.size(); ++i) {
    const engine::Subtask& st = t.subtasks[i];
    if (st.action != engine::Action::kFinish) continue;
    if (i + 1 != t.subtasks.size())
      throw Error(Code::kBadInput,
                  fmt::format("{}: task {} low[{}] is '{}', but {} subtask(s) follow it; finish "
                              "is the last subtask of a task",
                              tasks_file.string(), t.id, i, st.str(), t.subtasks.size() - i - 1));
    try {
      engine::checkFinishArguments(st);
    } catch (const Error& e) {
      throw Error(Code::kBadInput,
                  fmt::format("{}: task {} low[{}]: {}", tasks_file.string(), t.id, i, e.what()));
    }
  }
}

// Reads and validates every stage of `t`.
TaskData readTask(const fs::path& dir, int scene, const engine::Task& t,
                  std::uintmax_t max_file_bytes) {
  TaskData d;
  d.task = t;
  for (std::size_t s = 0; s < t.subtasks.size(); ++s) {
    World w;
    fs::path sg = grid::stagePath(dir, scene, t.id, static_cast<int>(s), false);
    fs::path rg = grid::stagePath(dir, scene, t.id, static_cast<int>(s), true);
    std::error_code ec;
    if (!fs::exists(sg, ec))
      throw Error(Code::kBadInput,
                  fmt::format("{}: missing (task {} has {} subtasks, so stages 0..{} must exist)",
                              sg.string(), t.id, t.subtasks.size(), t.subtasks.size() - 1));
    if (!fs::exists(rg, ec))
      throw Error(Code::kBadInput,
                  fmt::format("{}: missing (task {} has {} subtasks, so stages 0..{} must exist)",
                              rg.string(), t.id, t.subtasks.size(), t.subtasks.size() - 1));
    std::string sgt = grid::readFile(sg, max_file_bytes), rgt = grid::readFile(rg, max_file_bytes);
    d.bytes += static_cast<std::int64_t>(sgt.size() + rgt.size());
    w.scene = grid::parseSceneGraph(sgt, sg.string());
    w.robot = grid::parseRobotGraph(rgt, rg.string());
    const engine::Subtask& st = t.subtasks[s];
    if (!w.scene.hasNode(st.object))
      throw Error(Code::kBadInput,
                  fmt::format("{}: task {} low[{}] '{}' names node {}, which is not in stage {} "
                              "({})",
                              grid::tasksPath(dir, scene).string(), t.id, s, st.str(), st.object, s,
                              sg.filename().string()));
    if (st.action != engine::Action::kFinish) {
      // The label is the node's, written the way GRID writes it; a node that
      // is blank at this stage is one of the data's known anomalies.
      if (w.scene.getNode(st.object).blank()) {
        ++d.anomalies;
      } else if (const auto want = engine::makeSubtask(w, st.action, st.object).label;
                 want != st.label) {
        throw Error(Code::kBadInput,
                    fmt::format("{}: task {} low[{}] '{}' names node {} as '{}', but node {} is "
                                "'{}' in stage {} ({})",
                                grid::tasksPath(dir, scene).string(), t.id, s, st.str(), st.object,
                                st.label, st.object, want, s, sg.filename().string()));
      }
    }
    d.stages.push_back(std::move(w));
  }
  return d;
}

// Parses tasks [begin, end) with `threads` workers; the first error wins.
std::vector<TaskData> readTasks(const fs::path& dir, int scene,
                                const std::vector<engine::Task>& tasks, std::size_t begin,
                                std::size_t end, int threads, std::uintmax_t max_file_bytes) {
  std::vector<TaskData> out(end - begin);
  std::atomic<std::size_t> next{begin};
  std::exception_ptr err;
  std::size_t err_index = SIZE_MAX;
  std::mutex mu;
  auto work = [&] {
    for (;;) {
      std::size_t i = next.fetch_add(1);
      if (i >= end) return;
      try {
        out[i - begin] = readTask(dir, scene, tasks[i], max_file_bytes);
      } catch (...) {
        std::lock_guard<std::mutex> l(mu);
        if (i < err_index) {  // report the earliest failing task, deterministically
          err_index = i;
          err = std::current_exception();
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (err) std::rethrow_exception(err);
  return out;
}

}  // namespace

ImportReport importGrid(Store& store, const fs::path& dir, const ImportOptions& opt) {
  ImportReport rep;
  std::vector<int> scenes = grid::listScenes(dir);
  if (opt.threads < 0 || opt.threads > kMaxImportThreads)
    throw Error(Code::kInvalidArgument, fmt::format("import: {} threads; give 0 (all cores) .. {}",
                                                    opt.threads, kMaxImportThreads));
  int threads = opt.threads > 0
                    ? opt.threads
                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  struct SceneInput {
    int number;
    engine::SceneGraph blueprint;
    std::vector<engine::Task> tasks;
  };
  std::vector<SceneInput> inputs;
  std::size_t total_tasks = 0;
  for (int n : scenes) {
    if (store.findGridScene(n))
      throw Error(Code::kInvalidArgument,
                  fmt::format("{}: GRID scene {} is already in {}", dir.string(), n, store.path()));
    fs::path bp = grid::blueprintPath(dir, n);
    fs::path tp = grid::tasksPath(dir, n);
    SceneInput in{
        n, grid::parseSceneGraph(grid::readFile(bp, opt.max_file_bytes), bp.string()), {}};
    if (!fs::exists(tp))
      throw Error(Code::kBadInput,
                  fmt::format("{}: missing (every scene needs its task file)", tp.string()));
    in.tasks = grid::parseTasks(grid::readFile(tp, opt.max_file_bytes), tp.string());
    for (const auto& t : in.tasks) checkTaskSubtasks(tp, t);
    rep.json_bytes += static_cast<std::int64_t>(fs::file_size(bp) + fs::file_size(tp));
    rep.files += 2;
    engine::assignBlueprintUids(in.blueprint);
    total_tasks += in.tasks.size();
    inputs.push_back(std::move(in));
  }

  auto txn = store.beginWrite();
  std::size_t done = 0;
  constexpr std::size_t kChunk = 128;  // tasks parsed per batch (bounds memory)
  for (auto& in : inputs) {
    const std::string name = fmt::format("scene.{}", in.number);
    SceneId sc = store.createScene(name, in.blueprint, in.number);
    for (std::size_t b = 0; b < in.tasks.size(); b += kChunk) {
      std::size_t e = std::min(in.tasks.size(), b + kChunk);
      auto chunk = readTasks(dir, in.number, in.tasks, b, e, threads, opt.max_file_bytes);
      for (auto& d : chunk) {
        TaskId tid = store.addTask(sc, d.task);
        NewEpisode ne;
        ne.scene = sc;
        ne.task = tid;
        ne.instruction = d.task.instruction;
        ne.origin = "import";
        engine::assignStageUids(d.stages[0], in.blueprint);
        EpisodeId ep = store.createEpisode(ne, d.stages[0]);
        const auto& p = engine::profile("grid");
        for (std::size_t s = 1; s < d.stages.size(); ++s) {
          World predicted = d.stages[s - 1];
          try {
            p.applyUnchecked(predicted, d.task.subtasks[s - 1]);
          } catch (const Error&) {
            predicted = d.stages[s - 1];
          }
          engine::inheritUids(d.stages[s], predicted, in.blueprint);
          store.appendStage(ep, d.stages[s - 1], d.stages[s], StageCause::kSubtask,
                            d.task.subtasks[s - 1]);
        }
        const auto& last = d.task.subtasks.back();
        store.recordSubtask(ep, last, last.action == engine::Action::kFinish);
        rep.tasks += 1;
        rep.stages += static_cast<std::int64_t>(d.stages.size());
        rep.files += static_cast<std::int64_t>(2 * d.stages.size());
        rep.json_bytes += d.bytes;
        rep.anomalies += d.anomalies;
        ++done;
        if (opt.progress) opt.progress(done, total_tasks);
      }
    }
    rep.scenes += 1;
  }
  txn.commit();
  return rep;
}

namespace {

struct Writer {
  ExportReport rep;
  void write(const fs::path& p, const std::string& text) {
    grid::writeFile(p, text);
    rep.files += 1;
    rep.bytes += static_cast<std::int64_t>(text.size());
  }
};

int sceneNumber(const Store& store, SceneId sc) {
  for (const auto& s : store.scenes())
    if (s.id == sc) return s.grid_number ? *s.grid_number : static_cast<int>(sc);
  throw Error(Code::kNotFound, fmt::format("no scene {}", sc));
}

void writeEpisode(const Store& store, Writer& w, const fs::path& out, int scene_no,
                  std::int64_t task_no, EpisodeId ep, std::optional<StageIndex> only) {
  StageIndex last = store.latestStage(ep);
  StageIndex from = only ? *only : 0, to = only ? *only : last;
  for (StageIndex s = from; s <= to; ++s) {
    World wd = store.snapshot(ep, s);  // throws kNotFound for a bad stage
    w.write(grid::stagePath(out, scene_no, task_no, s, false), grid::dumpSceneGraph(wd.scene));
    w.write(grid::stagePath(out, scene_no, task_no, s, true), grid::dumpRobotGraph(wd.robot));
  }
}

void makeDirs(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw Error(Code::kInvalidArgument, fmt::format("{}: {}", p.string(), ec.message()));
}

}  // namespace

ExportReport exportGrid(const Store& store, const fs::path& out, const ExportOptions& opt) {
  Writer w;
  makeDirs(out);
  if (opt.episode) {
    EpisodeInfo info = store.episode(*opt.episode);
    int n = sceneNumber(store, info.scene);
    engine::Task t;
    if (info.task) {
      t = store.task(*info.task).task;
    } else {
      t.id = info.id;
      t.type = "episode";
      t.instruction = info.instruction;
      for (const auto& st : store.stages(info.id))
        if (st.subtask) t.subtasks.push_back(*st.subtask);
    }
    makeDirs(grid::graphsDir(out, n));
    w.write(grid::blueprintPath(out, n), grid::dumpSceneGraph(store.blueprint(info.scene)));
    w.write(grid::tasksPath(out, n), grid::dumpTasks({t}));
    writeEpisode(store, w, out, n, t.id, info.id, opt.stage);
    return w.rep;
  }
  if (opt.stage) throw Error(Code::kInvalidArgument, "--stage needs --episode");
  // The scenes to write and their tasks, first: the progress counts tasks.
  std::vector<std::pair<SceneInfo, std::vector<TaskInfo>>> todo;
  std::size_t total = 0, done = 0;
  for (const auto& sc : store.scenes()) {
    if (opt.scene && sc.id != *opt.scene) continue;
    todo.emplace_back(sc, store.tasks(sc.id));
    total += todo.back().second.size();
  }
  for (auto& [sc, infos] : todo) {
    int n = sc.grid_number ? *sc.grid_number : static_cast<int>(sc.id);
    makeDirs(grid::graphsDir(out, n));
    w.write(grid::blueprintPath(out, n), grid::dumpSceneGraph(store.blueprint(sc.id)));
    std::vector<engine::Task> tasks;
    for (auto& ti : infos) {
      auto eps = store.episodesOfTask(ti.id);
      if (!eps.empty()) writeEpisode(store, w, out, n, ti.task.id, eps.front(), std::nullopt);
      tasks.push_back(std::move(ti.task));
      if (opt.progress) opt.progress(++done, total);
    }
    w.write(grid::tasksPath(out, n), grid::dumpTasks(tasks));
  }
  if (opt.scene && w.rep.files == 0)
    throw Error(Code::kNotFound, fmt::format("no scene {}", *opt.scene));
  return w.rep;
}

}  // namespace sgdb::storage
