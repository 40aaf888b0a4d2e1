// Datasets: scenes and tasks written in the GRID layout
// (datagen/generator.h: generateDataset).
#include "datagen/generator.h"

#include <chrono>
#include <regex>
#include <unordered_set>

#include <fmt/format.h>

#include "datagen/generator_internal.h"
#include "engine/error.h"
#include "engine/grid_json.h"

namespace sgdb::datagen {

using namespace internal;

// ---- Datasets --------------------------------------------------------------------

void validateOptions(const GeneratorOptions& o) {
  if (o.out.empty())
    throw Error(Code::kInvalidArgument, "--out is required (the output directory)");
  if (o.scenes < 1 || o.scenes > 100000)
    throw Error(Code::kInvalidArgument,
                fmt::format("--scenes {} is out of range (1..100000)", o.scenes));
  if (o.tasks_per_scene < 1 || o.tasks_per_scene > 1000000)
    throw Error(
        Code::kInvalidArgument,
        fmt::format("--tasks-per-scene {} is out of range (1..1000000)", o.tasks_per_scene));
  if (o.first_scene < 0)
    throw Error(Code::kInvalidArgument,
                fmt::format("--first-scene {} must not be negative", o.first_scene));
  validateSceneOptions(o.scene);
  validateTaskOptions(o.tasks);
  const int rooms = roomCount(o.scene);
  if (o.tasks.long_horizon && rooms < o.tasks.min_rooms)
    throw Error(Code::kInvalidArgument,
                fmt::format("long-horizon tasks need at least {} rooms, but the scenes have {} "
                            "(raise --rooms or --objects)",
                            o.tasks.min_rooms, rooms));
  for (const auto& dir : o.unseen_from) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
      throw Error(Code::kInvalidArgument,
                  fmt::format("--unseen-from {}: no such directory", dir.string()));
    if (fs::exists(o.out, ec) && fs::equivalent(o.out, dir, ec))
      throw Error(Code::kInvalidArgument, "--unseen-from must name a directory other than --out");
  }
}

namespace {

std::string unseenList(const GeneratorOptions& o) {
  std::string s;
  for (const auto& d : o.unseen_from) {
    if (!s.empty()) s += ',';
    s += d.string();
  }
  return s;
}

// Removes the GRID files of scene `n` in `dir` (for --force).
void removeScene(const fs::path& dir, int n) {
  std::error_code ec;
  fs::remove(grid::blueprintPath(dir, n), ec);
  fs::remove(grid::tasksPath(dir, n), ec);
  fs::remove_all(grid::graphsDir(dir, n), ec);
}

}  // namespace

GenerateReport generateDataset(const GeneratorOptions& o,
                               const std::function<void(std::int64_t, std::int64_t)>& progress) {
  validateOptions(o);
  const auto t0 = std::chrono::steady_clock::now();
  GenerateReport rep;

  // The training set to stay away from.
  std::unordered_set<std::string> train_rooms, train_scenes;
  SceneOptions sopt = o.scene;
  for (const auto& dir : o.unseen_from) {
    for (int n : grid::listScenes(dir)) {
      SceneGraph g = grid::readSceneGraph(grid::blueprintPath(dir, n));
      for (auto& r : roomLayouts(g)) train_rooms.insert(std::move(r));
      train_scenes.insert(sceneLayout(g));
      if (sopt.unseen_vocabulary)
        for (const auto& nd : g.nodes())
          if (nd.type == node_type::kLarge || nd.type == node_type::kSmall)
            sopt.exclude_labels.insert(nd.label);
    }
  }
  if (sopt.unseen_vocabulary && o.unseen_from.empty()) {
    // No training set given: "unseen" = labels ordinary generation never uses.
    for (auto d : vocab::domains()) {
      for (const auto& k : vocab::largeKinds(d))
        if (!k.held_out) sopt.exclude_labels.insert(std::string(k.label));
      for (const auto& k : vocab::smallKinds(d))
        if (!k.held_out) sopt.exclude_labels.insert(std::string(k.label));
    }
  }
  checkVocab(vocabFor(sopt, vocab::Domain::kHome));
  if (sopt.workplace > 0) checkVocab(vocabFor(sopt, vocab::Domain::kWorkplace));

  // The output directory.
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec)
    throw Error(Code::kInvalidArgument, fmt::format("--out {}: cannot create the directory: {}",
                                                    o.out.string(), ec.message()));
  {
    static const std::regex kRe(R"(scene\.(\d+)\.scene_graph\.json)");
    std::vector<int> existing;
    for (const auto& ent : fs::directory_iterator(o.out)) {
      std::smatch m;
      std::string name = ent.path().filename().string();
      if (std::regex_match(name, m, kRe)) existing.push_back(std::stoi(m[1].str()));
    }
    if (!existing.empty() && !o.force)
      throw Error(Code::kInvalidArgument,
                  fmt::format("--out {} already holds a GRID dataset (scene.{}.scene_graph.json); "
                              "choose an empty directory or pass --force to replace it",
                              o.out.string(), existing.front()));
    for (int n : existing) removeScene(o.out, n);
  }

  const std::int64_t total = static_cast<std::int64_t>(o.scenes) * o.tasks_per_scene;
  std::int64_t done = 0;
  for (int sc = 0; sc < o.scenes; ++sc) {
    const int n = o.first_scene + sc;
    SceneGraph g;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 20000)
        throw Error(Code::kInvalidArgument,
                    fmt::format("could not draw a scene whose layout is unseen in {} (scene {})",
                                unseenList(o), n));
      Rng srng(
          Rng::derive(o.seed, static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(attempt)));
      g = generateScene(sopt, srng);
      if (o.unseen_from.empty()) break;
      bool clash = train_scenes.count(sceneLayout(g)) != 0;
      for (const auto& r : roomLayouts(g)) clash = clash || train_rooms.count(r) != 0;
      if (!clash) break;
      ++rep.layout_rejections;
    }
    const std::string blueprint_text = grid::dumpSceneGraph(g);
    grid::writeFile(grid::blueprintPath(o.out, n), blueprint_text);
    fs::create_directories(grid::graphsDir(o.out, n), ec);
    if (ec)
      throw Error(Code::kInvalidArgument,
                  fmt::format("{}: cannot create the directory: {}",
                              grid::graphsDir(o.out, n).string(), ec.message()));
    rep.files += 1;
    TaskGenerator tg(g, o.tasks, Rng::derive(o.seed ^ kTaskStream, static_cast<std::uint64_t>(n)));
    std::vector<Task> tasks;
    tasks.reserve(o.tasks_per_scene);
    for (int k = 0; k < o.tasks_per_scene; ++k) {
      GeneratedTask gt = tg.next(k);
      std::string sg_text;
      for (std::size_t s = 0; s < gt.stages.size(); ++s) {
        const World& w = gt.stages[s];
        // A move (and the blueprint at stage 0 with an empty hand) leaves the
        // scene as it was: reuse its text.
        if (s == 0) {
          sg_text = w.robot.holding() ? grid::dumpSceneGraph(w.scene) : blueprint_text;
        } else if (gt.task.subtasks[s - 1].action != Action::kMove) {
          sg_text = grid::dumpSceneGraph(w.scene);
        }
        grid::writeFile(grid::stagePath(o.out, n, k, static_cast<int>(s), false), sg_text);
        grid::writeFile(grid::stagePath(o.out, n, k, static_cast<int>(s), true),
                        grid::dumpRobotGraph(w.robot));
        rep.files += 2;
      }
      rep.subtasks += static_cast<std::int64_t>(gt.task.subtasks.size());
      for (const auto& s : gt.task.subtasks) ++rep.per_action[std::string(actionName(s.action))];
      ++rep.per_type[gt.task.type];
      tasks.push_back(std::move(gt.task));
      ++rep.tasks;
      ++done;
      if (progress) progress(done, total);
    }
    grid::writeFile(grid::tasksPath(o.out, n), grid::dumpTasks(tasks));
    rep.files += 1;
    ++rep.scenes;
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace sgdb::datagen
