// sgdb render --db FILE --episode E [--stage S] --out x.svg|x.png|x.pdf|x.dot
// sgdb render --db FILE --episode E --strip [--from A] [--to B] --out strip.png
//
// Draws a stage's scene graph with Graphviz (query/render.h): rooms as
// clusters, nodes filled by colour, the robot with what it holds and is near,
// nodes changed since the previous stage outlined in red.  --strip draws
// stages A..B (default: all, at most --max-stages) side by side.
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cli/registry.h"
#include "engine/error.h"
#include "query/render.h"
#include "query/sql_session.h"
#include "storage/sqlite.h"

namespace sgdb::cli {
namespace {

struct Options {
  std::string db, out;
  std::int64_t episode = 0;
  std::optional<std::int64_t> stage, from, to;
  bool strip = false, blank = false, no_changes = false, all_rooms = false;
  int max_stages = 12;
};

void run(const Options& o) {
  auto store = query::openForQuery(o.db, false);
  sqlite3* db = store->connection().handle();
  query::RenderOptions ro;
  ro.mark_changed = !o.no_changes;
  ro.show_blank = o.blank;
  ro.max_stages = o.max_stages;
  ro.show_all_rooms = o.all_rooms;
  std::string dot = o.strip ? query::stripDot(db, o.episode, o.from, o.to, ro)
                            : query::stageDot(db, o.episode, o.stage, ro);
  query::writeGraph(dot, o.out);
  fmt::print("wrote {}\n", o.out);
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("render", "draw a stage (or a strip of stages) with Graphviz");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_option("--episode", o->episode, "episode id")->required();
  sub->add_option("--stage", o->stage, "stage (default: the latest)");
  sub->add_option("--out", o->out, "output file: .svg, .png, .pdf or .dot")->required();
  sub->add_flag("--strip", o->strip, "draw several stages side by side");
  sub->add_option("--from", o->from, "strip: first stage (default 0)");
  sub->add_option("--to", o->to, "strip: last stage (default: the latest)");
  sub->add_option("--max-stages", o->max_stages, "strip: at most this many stages")
      ->capture_default_str();
  sub->add_flag(
      "--all-rooms", o->all_rooms,
      "strip: draw every room (default: those the robot, the subtasks or a change touch)");
  sub->add_flag("--blank", o->blank, "also draw blank nodes (picked objects' old places)");
  sub->add_flag("--no-changes", o->no_changes, "do not mark changed nodes");
  sub->callback([o] {
    if (o->strip && o->stage)
      throw engine::Error(engine::Code::kInvalidArgument,
                          "--stage and --strip do not go together (use --from/--to)");
    run(*o);
  });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(render, sgdb::cli::setup)
