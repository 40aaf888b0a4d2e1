// Spark-DSG / Hydra scene graphs (docs/dsg.md):
//   sgdb import-dsg --db FILE [--name N] [--labels L.json] [--room-labels L.json]
//                   [--large-labels a,b,...] [--large-volume M3] [--keep-color] [--ids]
//                   DSG.json
//   sgdb export-dsg --db FILE (--scene N | --episode E [--stage S]) [--labels L.json]
//                   [--room-labels L.json] [--no-sgdb-metadata] --out OUT.json
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cli/registry.h"
#include "engine/dsg_json.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "storage/store.h"

namespace sgdb::cli {
namespace {

namespace fs = std::filesystem;
namespace dsg = engine::dsg;
using engine::Code;
using engine::Error;

std::uintmax_t maxBytes(double mb) {
  if (!(mb > 0) || mb > 1024 * 1024)
    throw Error(Code::kInvalidArgument, fmt::format("--max-file-mb {}: give a size above 0", mb));
  return static_cast<std::uintmax_t>(mb * 1024 * 1024);
}

dsg::LabelSpace readLabels(const std::string& path) {
  if (path.empty()) return {};
  return dsg::LabelSpace::parse(engine::grid::readFile(path), path);
}

void setupImportDsg(CLI::App& app) {
  struct O {
    std::string db, file, name, labels, room_labels;
    std::optional<std::vector<std::string>> large_labels;
    double large_volume = 0;
    double max_file_mb = 1024;
    bool keep_color = false, ids = false;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand(
      "import-dsg", "store a Spark-DSG / Hydra scene graph (JSON) as a scene (docs/dsg.md)");
  sub->add_option("--db", o->db, "database file (created if missing)")->required();
  sub->add_option("--name", o->name, "scene name (default: the file name)");
  sub->add_option("--labels", o->labels,
                  "object label space JSON (default: the file's metadata, if any)");
  sub->add_option("--room-labels", o->room_labels,
                  "room label space JSON (default: the file's metadata, if any)");
  sub->add_option("--large-labels", o->large_labels,
                  "labels that are large objects, comma-separated (replaces the default list)")
      ->delimiter(',');
  sub->add_option("--large-volume", o->large_volume,
                  "objects whose box is at least this many m^3 are large too (0: off)")
      ->capture_default_str();
  sub->add_flag("--keep-color", o->keep_color, "keep the DSG colours as #rrggbb");
  sub->add_flag("--ids", o->ids, "print each mapped DSG node id and its sgdb id");
  sub->add_option("--max-file-mb", o->max_file_mb, "largest file read, in MiB")
      ->capture_default_str();
  sub->add_option("DSG_JSON", o->file, "Spark-DSG JSON file")->required();
  sub->callback([o] {
    if (o->large_volume < 0)
      throw Error(Code::kInvalidArgument,
                  fmt::format("--large-volume {}: give 0 (off) or more", o->large_volume));
    // Everything is read and checked before the database is touched.
    dsg::ImportOptions opt;
    opt.labels = readLabels(o->labels);
    opt.room_labels = readLabels(o->room_labels);
    if (o->large_labels) opt.large_labels = *o->large_labels;
    opt.large_min_volume = o->large_volume;
    opt.keep_color = o->keep_color;
    auto r =
        dsg::importDsg(engine::grid::readFile(o->file, maxBytes(o->max_file_mb)), o->file, opt);
    std::string name = o->name.empty() ? fs::path(o->file).stem().string() : o->name;
    auto store = storage::Store::open(o->db, cli::storeOptions());
    auto id = store->createScene(name, r.scene);
    fmt::print("{}", dsg::summary(r.report));
    fmt::print("scene {} '{}': {} nodes, {} edges\n", id, name, r.scene.nodes().size(),
               r.scene.edges().size());
    if (o->ids)
      for (const auto& [d, s] : r.ids) fmt::print("{} {} -> {}\n", dsg::symbolText(d), d, s);
  });
}

void setupExportDsg(CLI::App& app) {
  struct O {
    std::string db, out, scene, labels, room_labels;
    std::optional<std::int64_t> episode;
    std::optional<int> stage;
    bool no_metadata = false;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand(
      "export-dsg", "write a scene or an episode's stage as Spark-DSG 1.1.3 JSON (docs/dsg.md)");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_option("--scene", o->scene, "scene name or id (its blueprint)");
  sub->add_option("--episode", o->episode, "episode id (its latest stage, or --stage)");
  sub->add_option("--stage", o->stage, "with --episode: this stage");
  sub->add_option("--labels", o->labels, "object label space JSON (label -> semantic label)");
  sub->add_option("--room-labels", o->room_labels, "room label space JSON");
  sub->add_flag("--no-sgdb-metadata", o->no_metadata,
                "leave out attributes.metadata.sgdb (ids, types, states, operations)");
  sub->add_option("--out", o->out, "output file")->required();
  sub->callback([o] {
    if (o->scene.empty() == !o->episode)
      throw Error(Code::kInvalidArgument, "give one of --scene or --episode");
    if (o->stage && !o->episode) throw Error(Code::kInvalidArgument, "--stage needs --episode");
    dsg::ExportOptions opt;
    opt.labels = readLabels(o->labels);
    opt.room_labels = readLabels(o->room_labels);
    opt.sgdb_metadata = !o->no_metadata;
    std::error_code ec;
    if (!fs::exists(o->db, ec))
      throw Error(Code::kNotFound, fmt::format("{}: no such database", o->db));
    storage::Options so = cli::storeOptions();
    so.read_only = true;
    so.create_if_missing = false;
    auto store = storage::Store::open(o->db, so);
    engine::SceneGraph g;
    if (o->episode) {
      auto info = store->episode(*o->episode);
      g = store->snapshot(*o->episode, o->stage ? *o->stage : info.latest).scene;
    } else {
      auto sc = store->findScene(o->scene);
      if (!sc && o->scene.find_first_not_of("0123456789") == std::string::npos &&
          o->scene.size() < 19 && store->hasScene(std::stoll(o->scene)))
        sc = std::stoll(o->scene);
      if (!sc) throw Error(Code::kNotFound, fmt::format("no scene '{}' in {}", o->scene, o->db));
      g = store->blueprint(*sc);
    }
    std::string text = dsg::exportDsg(g, opt);
    engine::grid::writeFile(o->out, text);
    std::size_t written = 0;
    for (const auto& n : g.nodes())
      if (!n.blank() && n.type != engine::node_type::kRobot) ++written;
    fmt::print("wrote {}: {} DSG nodes from a scene of {} nodes, {} bytes\n", o->out, written,
               g.nodes().size(), text.size());
  });
}

void setupAll(CLI::App& app) {
  setupImportDsg(app);
  setupExportDsg(app);
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(dsg, sgdb::cli::setupAll)
