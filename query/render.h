// Pictures of stages through Graphviz (`sgdb render`).
//
//   std::string dot = query::stageDot(db, 1, 2, {});     // Graphviz DOT text
//   query::writeGraph(dot, "stage.png");                  // .dot/.gv as is, else runs `dot`
//
// A stage picture: each room is a cluster holding its objects (small objects
// hang under the large object they are in), nodes are filled with their
// `color` attribute, the robot sits in its room with a "holds" edge to what it
// holds and a dashed "near" edge to the object it is near (both highlighted in
// blue), and nodes that changed at this stage (added or modified since the
// previous stage) get a red double outline.  Blank nodes (a picked object's
// old place) are drawn dashed only when they changed at this stage.
// A single stage lays its rooms out in a grid.  A strip puts several stages
// of an episode side by side, each in its own cluster titled with its index
// and the subtask executed there, showing the rooms involved in the strip
// (the robot's, the subtasks' and where something changed).
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace sgdb::query {

struct RenderOptions {
  // Mark nodes changed since the previous stage.
  bool mark_changed = true;
  // Also draw blank nodes that did not change at this stage.
  bool show_blank = false;
  // Strip: at most this many stages (the first ones of the range).
  int max_stages = 12;
  // Strip: draw every room, not only those where the robot is, the subtasks
  // act or something changes.
  bool show_all_rooms = false;
};

// DOT text of stage `stage` (nullopt = latest) of an episode.  Throws
// engine::Error(kNotFound) for an unknown episode or stage.
std::string stageDot(sqlite3* db, std::int64_t episode, std::optional<std::int64_t> stage,
                     const RenderOptions& opt = {});

// DOT text of stages from..to (defaults: 0 .. latest) side by side.
std::string stripDot(sqlite3* db, std::int64_t episode, std::optional<std::int64_t> from,
                     std::optional<std::int64_t> to, const RenderOptions& opt = {});

// Writes `dot` to `out`: .dot/.gv as text; .svg/.png/.pdf by running
// Graphviz's `dot` program.  Throws engine::Error(kInvalidArgument) for
// another extension, kNotFound when `dot` is missing, kStorage when it fails.
void writeGraph(const std::string& dot, const std::filesystem::path& out);

// The Graphviz fill colour for a GRID colour name ("lightgray" when unknown).
std::string fillColor(const std::string& grid_color);

}  // namespace sgdb::query
