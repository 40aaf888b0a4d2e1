// Spark-DSG / Hydra scene graphs (JSON) <-> sgdb scene graphs (docs/dsg.md).
//
//   auto labels = dsg::LabelSpace::parse(grid::readFile("labels.json"), "labels.json");
//   dsg::ImportOptions opt;
//   opt.labels = labels;                       // optional: else the file's own
//   auto r = dsg::importDsg(grid::readFile("dsg.json"), "dsg.json", opt);
//   db->createScene("apartment", r.scene);     // floor 0 -> rooms -> large -> small
//   fmt::print("{}", dsg::summary(r.report));  // what was mapped, what was dropped
//   std::string back = dsg::exportDsg(r.scene, {});  // Spark-DSG 1.1.3 JSON
//
// Reads what Spark-DSG's io::json::readGraph reads: the legacy layout (no
// header; "layer_ids", agents with "prefix"/"timestamp", colours as arrays,
// boxes as min/max) and the current one ("SPARK_DSG_header", "layer_keys",
// "layer_names", "partition", colours as {r,g,b,a}, boxes as dimensions and
// centre, label spaces in "metadata").  Objects (layer 2) become large or
// small objects, rooms (layer 4) rooms, the building (layer 5) the floor;
// places, agents, the mesh and other layers are dropped and reported.
//
// sgdb ids: a DSG id is a NodeSymbol (category char << 56 | index); node
// O(11) gets the sgdb id 'O' * 10^12 + 11 = 79000000000011 (dsgToSgdbId), so
// ids survive the store and come back on export.  The building becomes the
// floor, id 0.
//
// Positions: Node::position is [x, y, z] (the DSG position), followed, when
// the node has a bounding box, by its centre and dimensions
// [cx, cy, cz, dx, dy, dz] (Spark-DSG's own encoding, so both directions are
// exact) and, for a rotated box (OBB / RAABB), its rotation [qw, qx, qy, qz]:
// 3, 9 or 13 numbers.
//
// Every reader validates what it reads and throws Error(kBadInput) naming the
// source and the node (or label entry) and the problem: malformed JSON,
// missing "nodes", a node on an undeclared layer, duplicate ids, edges to
// missing nodes, wrong field types.  Nothing is returned half-built.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/types.h"

namespace sgdb::engine::dsg {

// Semantic label (an integer in the DSG) <-> class name.
struct LabelSpace {
  std::map<std::int64_t, std::string> names;

  bool empty() const { return names.empty(); }
  std::optional<std::string> name(std::int64_t label) const;
  // The lowest label with this name (Hydra's spaces repeat a name sometimes).
  std::optional<std::int64_t> label(std::string_view name) const;

  // Reads any of
  //   {"5": "chair", "11": "lamp"}                    label -> name
  //   ["unknown", "appliance", ...]                   name of label 0, 1, ...
  //   [[5, "chair"], [11, "lamp"]]                    Spark-DSG metadata form
  //   [{"label": 5, "name": "chair"}, ...]            Hydra's label_names
  //   {"label_names": [{"label": 5, "name": "chair"}, ...], ...}  a Hydra
  //                                                   label space file as JSON
  // Throws Error(kBadInput) "<where>: ..." naming the entry on anything else,
  // a negative or repeated label, or an empty name.
  static LabelSpace parse(std::string_view json_text, std::string_view where);
};

// The default large-object (furniture) classes: bed, sofa, table, chair ...
const std::vector<std::string>& defaultLargeLabels();

struct ImportOptions {
  // Object labels; empty: the file's metadata labelspaces "_l2p0" if any.
  LabelSpace labels;
  // Room labels; empty: the file's metadata labelspaces "_l4p0" if any.
  LabelSpace room_labels;
  // Objects whose label is one of these are large_object, others small_object.
  std::vector<std::string> large_labels = defaultLargeLabels();
  // > 0: an object whose box is at least this many m^3 is large too.
  double large_min_volume = 0;
  // A small object is in/on the smallest large object of its room whose box,
  // grown by `margin` (m) sideways and below and by `on_height` (m) above,
  // holds its position; else directly in the room.
  double margin = 0.05;
  double on_height = 0.3;
  // Keep the DSG colour as "#rrggbb" (default: empty; GRID colours are words).
  bool keep_color = false;
  std::vector<std::string> small_operations = {"pick"};
  std::vector<std::string> large_operations = {"place_to"};
};

struct ImportReport {
  std::string format;  // "Spark-DSG 1.1.3", "Spark-DSG legacy (no header)"
  std::size_t rooms = 0, large = 0, small = 0;
  // Dropped DSG nodes per kind: "places", "agents", "buildings" (beyond the
  // one that became the floor), "segments", "layer 20", ...
  std::map<std::string, std::size_t> dropped;
  std::size_t edges_read = 0;
  // Semantic labels not in the label space (label -> nodes); they are named
  // "label N".
  std::map<std::int64_t, std::size_t> unknown_labels;
  // Objects placed in the room nearest by position (no room through the DSG
  // edges), and whether a room had to be made up (the file has none).
  std::size_t nearest_room = 0;
  bool made_room = false;
  bool mesh = false;  // the file carries a mesh (not mapped)
  std::vector<std::string> notes;
};

struct ImportResult {
  SceneGraph scene;
  std::map<std::uint64_t, NodeId> ids;  // DSG node id -> sgdb node id (mapped nodes)
  ImportReport report;
};

ImportResult importDsg(std::string_view json_text, std::string_view where,
                       const ImportOptions& opt = {});

// What importDsg mapped and dropped, one fact a line.
std::string summary(const ImportReport& r);

struct ExportOptions {
  // Label -> semantic label.  Labels missing here ("label N" gives N) get the
  // next free numbers; the spaces used are written to the file's metadata.
  LabelSpace labels;
  LabelSpace room_labels;
  // Write attributes.metadata.sgdb (id, type, label, colour, state,
  // operations): what a DSG cannot hold, so that importDsg(exportDsg(g)) gives
  // g back (importDsg prefers these to its rules).
  bool sgdb_metadata = true;
};

// Spark-DSG 1.1.3 JSON of a scene graph: the floor as building B(0), rooms,
// objects, one edge per `in` edge (container as source).  Blank nodes and
// robot-type nodes are left out.  Throws Error(kBadInput) when two nodes would
// get the same DSG id or a position has a length other than 0, 3, 9 or 13.
std::string exportDsg(const SceneGraph& g, const ExportOptions& opt = {});

// The id mapping (see above).  dsgToSgdbId throws Error(kBadInput) for an
// index past 10^12 - 1; sgdbToDsgId is nullopt for an id that is no encoding.
inline constexpr std::int64_t kIdCategoryBase = 1'000'000'000'000;
NodeId dsgToSgdbId(std::uint64_t dsg_id, std::string_view where);
std::optional<std::uint64_t> sgdbToDsgId(NodeId id);
// "O(11)" for a DSG id.
std::string symbolText(std::uint64_t dsg_id);

}  // namespace sgdb::engine::dsg
