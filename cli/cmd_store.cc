// Store commands:
//   sgdb import  --db FILE DATASET_DIR
//   sgdb export  --db FILE --out DIR [--scene ID] [--episode E [--stage S]]
//   sgdb show    --db FILE --episode E [--stage S] [--json]
//   sgdb info    --db FILE            (scenes, episodes, sizes)
//   sgdb apply   --db FILE --episode E "ACTION LABEL ID"
//   sgdb observe --db FILE --episode E [--scene-graph SG.json] [--robot RG.json]
//   sgdb add-scene   --db FILE [--name N] BLUEPRINT.json
//   sgdb new-episode --db FILE --scene N [--near ID] [--holding ID] [--instruction T]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/progress.h"
#include "cli/registry.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "storage/grid_io.h"
#include "storage/sqlite.h"
#include "storage/store.h"

namespace sgdb::cli {
namespace {

namespace fs = std::filesystem;
using engine::Code;
using engine::Error;

std::unique_ptr<storage::Store> openExisting(const std::string& path, bool read_only) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw Error(Code::kNotFound,
                fmt::format("{}: no such database (create one with sgdb import)", path));
  storage::Options o = cli::storeOptions();
  o.read_only = read_only;
  o.create_if_missing = false;
  return storage::Store::open(path, o);
}

void setupImport(CLI::App& app) {
  struct O {
    std::string db, dir;
    int threads = 0;
    double max_file_mb = static_cast<double>(engine::grid::kMaxFileBytes >> 20);
  };
  auto o = std::make_shared<O>();
  auto* sub =
      app.add_subcommand("import", "load a GRID-layout dataset into a database (all or nothing)");
  sub->add_option("--db", o->db, "database file (created if missing)")->required();
  sub->add_option("DATASET_DIR", o->dir, "GRID-layout directory")->required();
  sub->add_option(
      "--threads", o->threads,
      fmt::format("parser threads (0 = all cores, at most {})", storage::kMaxImportThreads));
  sub->add_option("--max-file-mb", o->max_file_mb,
                  "largest file read, in MiB (a larger one is refused)")
      ->capture_default_str();
  sub->callback([o] {
    auto t0 = std::chrono::steady_clock::now();
    if (o->threads < 0 || o->threads > storage::kMaxImportThreads)
      throw engine::Error(engine::Code::kInvalidArgument,
                          fmt::format("--threads {}: give 0 (all cores) .. {}", o->threads,
                                      storage::kMaxImportThreads));
    if (!(o->max_file_mb > 0) || o->max_file_mb > 1024 * 1024)
      throw engine::Error(engine::Code::kInvalidArgument,
                          fmt::format("--max-file-mb {}: give a size above 0", o->max_file_mb));
    storage::ImportOptions io;
    io.threads = o->threads;
    io.max_file_bytes = static_cast<std::uintmax_t>(o->max_file_mb * 1024 * 1024);
    auto store = storage::Store::open(o->db, cli::storeOptions());
    auto bar = std::make_shared<Progress>("import", "files");
    io.progress = [bar](std::size_t done, std::size_t total) {
      (*bar)(static_cast<std::int64_t>(done), static_cast<std::int64_t>(total));
    };
    auto rep = storage::importGrid(*store, o->dir, io);
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    store->connection().exec("PRAGMA wal_checkpoint(TRUNCATE)");
    auto size = fs::file_size(o->db);
    fmt::print(
        "imported {} scene(s), {} tasks, {} stages from {} files ({:.1f} MB JSON) in "
        "{:.2f} s; {} is {:.2f} MB ({:.2f}% of the JSON)\n",
        rep.scenes, rep.tasks, rep.stages, rep.files, rep.json_bytes / 1e6, secs, o->db, size / 1e6,
        100.0 * static_cast<double>(size) / static_cast<double>(rep.json_bytes));
    if (rep.anomalies > 0)
      fmt::print(
          "{} ground-truth subtask(s) name a node that is blank at their stage (imported "
          "as written; see `sgdb check-effects`)\n",
          rep.anomalies);
  });
}

void setupExport(CLI::App& app) {
  struct O {
    std::string db, out;
    std::optional<std::int64_t> scene, episode;
    std::optional<int> stage;
  };
  auto o = std::make_shared<O>();
  auto* sub =
      app.add_subcommand("export", "write the GRID layout back (all scenes, or one episode/stage)");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_option("--out", o->out, "output directory")->required();
  sub->add_option("--scene", o->scene, "only this scene id");
  sub->add_option("--episode", o->episode, "only this episode");
  sub->add_option("--stage", o->stage, "with --episode: only this stage");
  sub->callback([o] {
    auto store = openExisting(o->db, true);
    storage::ExportOptions eo;
    eo.scene = o->scene;
    eo.episode = o->episode;
    eo.stage = o->stage;
    auto bar = std::make_shared<Progress>("export", "tasks");
    eo.progress = [bar](std::size_t done, std::size_t total) {
      (*bar)(static_cast<std::int64_t>(done), static_cast<std::int64_t>(total));
    };
    auto rep = storage::exportGrid(*store, o->out, eo);
    fmt::print("wrote {} files ({:.1f} MB) to {}\n", rep.files, rep.bytes / 1e6, o->out);
  });
}

std::string nodeLine(const engine::Node& n) {
  std::string s = fmt::format("{:>4}  {:<13} {:<8} {:<22}", n.id, n.type.empty() ? "-" : n.type,
                              n.color, n.label);
  if (!n.state.empty()) s += fmt::format(" state={}", n.state);
  if (!n.operations.empty()) s += fmt::format(" ops=[{}]", fmt::join(n.operations, ","));
  return s;
}

void setupShow(CLI::App& app) {
  struct O {
    std::string db;
    std::int64_t episode = 0;
    std::optional<int> stage;
    bool json = false;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand("show", "print the robot and scene graph of one stage");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_option("--episode", o->episode, "episode id")->required();
  sub->add_option("--stage", o->stage, "stage (default: the latest)");
  sub->add_flag("--json", o->json, "print the two graphs as GRID JSON");
  sub->callback([o] {
    auto store = openExisting(o->db, true);
    auto info = store->episode(o->episode);
    int s = o->stage ? *o->stage : info.latest;
    engine::World w = store->snapshot(o->episode, s);
    if (o->json) {
      fmt::print("{{\"episode\": {}, \"stage\": {}, \"robot_graph\": {}, \"scene_graph\": {}}}\n",
                 o->episode, s, engine::grid::dumpRobotGraph(w.robot),
                 engine::grid::dumpSceneGraph(w.scene));
      return;
    }
    auto stages = store->stages(o->episode);
    fmt::print("episode {} stage {} of 0..{}  ({})\n", o->episode, s, info.latest,
               info.instruction);
    if (s < static_cast<int>(stages.size()) && stages[s].subtask)
      fmt::print("subtask at this stage: {}\n", stages[s].subtask->str());
    fmt::print("robot graph:\n");
    for (int i = 0; i < engine::kSlotCount; ++i)
      fmt::print("  {:<5} {}\n", engine::slotName(static_cast<engine::Slot>(i)),
                 nodeLine(w.robot.slots[i]));
    fmt::print("scene graph ({} nodes, {} edges):\n", w.scene.nodes().size(),
               w.scene.edges().size());
    for (const auto& n : w.scene.nodes()) {
      auto c = w.scene.containerOf(n.id);
      fmt::print("  {}{}\n", nodeLine(n), c ? fmt::format("  in {}", *c) : "");
    }
  });
}

void setupInfo(CLI::App& app) {
  struct O {
    std::string db;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand("info", "list the scenes and episodes of a database");
  sub->add_option("--db", o->db, "database file")->required();
  sub->callback([o] {
    auto store = openExisting(o->db, true);
    fmt::print("{}: schema version {}\n", o->db, store->schemaVersion());
    for (const auto& s : store->scenes())
      fmt::print("scene {} '{}': {} nodes, {} tasks, {} episodes\n", s.id, s.name, s.nodes, s.tasks,
                 s.episodes);
    auto eps = store->episodes();
    std::size_t shown = 0;
    for (const auto& e : eps) {
      if (++shown > 20) {
        fmt::print("... {} episodes in all\n", eps.size());
        break;
      }
      fmt::print("episode {} (scene {}, {}, stages 0..{}{}): {}\n", e.id, e.scene, e.origin,
                 e.latest, e.finished ? ", finished" : "", e.instruction);
    }
  });
}

void setupApply(CLI::App& app) {
  struct O {
    std::string db, subtask;
    std::int64_t episode = 0;
    bool unchecked = false;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand(
      "apply", "apply one subtask to an episode's latest stage (preconditions checked)");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_option("--episode", o->episode, "episode id")->required();
  sub->add_option("SUBTASK", o->subtask, "\"ACTION LABEL ID\", e.g. \"pick pear 45\"")->required();
  sub->add_flag("--unchecked", o->unchecked, "apply even when a precondition fails");
  sub->callback([o] {
    auto store = openExisting(o->db, false);
    engine::ApplyOptions ao;
    ao.check_preconditions = !o->unchecked;
    auto r = store->applySubtask(o->episode, engine::Subtask::parse(o->subtask), ao);
    if (r.finished) {
      fmt::print("episode {} finished at stage {}\n", o->episode, r.stage);
      return;
    }
    fmt::print("stage {} written: {} node change(s), {} edge(s) added, {} robot slot(s) changed\n",
               r.stage, r.changes.nodes.size(), r.changes.edges_added.size(),
               r.changes.robot_slots.size());
  });
}

void setupScene(CLI::App& app) {
  struct O {
    std::string db, file, name;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand("add-scene", "store a scene blueprint (a GRID scene_graph.json)");
  sub->add_option("--db", o->db, "database file (created if missing)")->required();
  sub->add_option("--name", o->name, "scene name (default: the file name)");
  sub->add_option("BLUEPRINT", o->file, "scene graph JSON file")->required();
  sub->callback([o] {
    auto store = storage::Store::open(o->db, cli::storeOptions());
    auto g = engine::grid::readSceneGraph(o->file);
    std::string name = o->name.empty() ? fs::path(o->file).stem().string() : o->name;
    auto id = store->createScene(name, g);
    fmt::print("scene {} '{}': {} nodes, {} edges\n", id, name, g.nodes().size(), g.edges().size());
  });
}

void setupEpisode(CLI::App& app) {
  struct O {
    std::string db, scene, instruction, profile = "grid";
    std::optional<std::int64_t> near, holding;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand("new-episode", "start an episode on a stored scene (stage 0)");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_option("--scene", o->scene, "scene name or id")->required();
  sub->add_option("--near", o->near, "node the robot starts near (default: none)");
  sub->add_option("--holding", o->holding, "node the robot starts holding");
  sub->add_option("--instruction", o->instruction, "the task's instruction");
  sub->add_option("--profile", o->profile, "effect profile: grid or strict")->capture_default_str();
  sub->callback([o] {
    auto store = openExisting(o->db, false);
    auto sc = store->findScene(o->scene);
    if (!sc && !o->scene.empty() && o->scene.find_first_not_of("0123456789") == std::string::npos &&
        store->hasScene(std::stoll(o->scene)))
      sc = std::stoll(o->scene);
    if (!sc) throw Error(Code::kNotFound, fmt::format("no scene '{}' in {}", o->scene, o->db));
    auto w = engine::startWorld(store->blueprint(*sc), o->near, o->holding);
    storage::NewEpisode ne;
    ne.scene = *sc;
    ne.instruction = o->instruction;
    ne.profile = o->profile;
    auto ep = store->createEpisode(ne, w);
    fmt::print("{}\n", ep);
  });
}

void setupObserve(CLI::App& app) {
  struct O {
    std::string db, scene_graph, robot;
    std::int64_t episode = 0;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand(
      "observe", "write an observed change (scene and/or robot graph) as a new stage");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_option("--episode", o->episode, "episode id")->required();
  sub->add_option("--scene-graph", o->scene_graph, "observed scene graph JSON");
  sub->add_option("--robot", o->robot, "observed robot graph JSON");
  sub->callback([o] {
    if (o->scene_graph.empty() && o->robot.empty())
      throw Error(Code::kInvalidArgument, "give --scene-graph and/or --robot");
    auto store = openExisting(o->db, false);
    engine::World w = store->current(o->episode);
    if (!o->scene_graph.empty()) w.scene = engine::grid::readSceneGraph(o->scene_graph);
    if (!o->robot.empty()) w.robot = engine::grid::readRobotGraph(o->robot);
    auto s = store->observe(o->episode, w);
    fmt::print("stage {} written (observation)\n", s);
  });
}

void setupAll(CLI::App& app) {
  setupScene(app);
  setupObserve(app);
  setupEpisode(app);
  setupImport(app);
  setupExport(app);
  setupShow(app);
  setupInfo(app);
  setupApply(app);
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(store, sgdb::cli::setupAll)
