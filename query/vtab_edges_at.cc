// edges_at(episode [, stage]) — the scene graph's edges of one stage.
//
//   CREATE TABLE edges_at(
//     edge INTEGER,            -- edge id
//     type TEXT,               -- 'in' in GRID scenes
//     source INTEGER, target INTEGER,
//     label TEXT,
//     source_label TEXT, target_label TEXT,
//     container INTEGER,       -- for an `in` edge: the end that contains the other
//     content INTEGER,         --   (GRID writes placed objects' edges reversed:
//                              --    source = object, target = its new container)
//     since INTEGER,           -- the stage this edge last changed (0 = blueprint/stage 0)
//     episode HIDDEN,          -- argument 1 (required)
//     stage HIDDEN             -- argument 2; omitted or NULL = latest stage
//   );
//
//   SELECT edge, source_label, target_label FROM edges_at(1, 2) WHERE since > 0;
//   SELECT container, count(*) FROM edges_at(3) GROUP BY container;
//
// container/content come from engine::SceneGraph::containerOf: the end with
// the lower containment rank (floor < room < large < small) is the container;
// NULL when neither end is the other's container.
//
// xBestIndex: idxNum bit 0 (1) = `episode = ?`, bit 1 (2) = `stage = ?`
// (argv in that order); episode is required (a plan without it is priced out
// and xFilter reports the missing argument).
// (Bits 8 and up of idxNum carry colUsed: unused columns are not filled;
// see query/sql_vtab.h.)

#include "query/sql_vtab.h"

namespace sgdb::query {
namespace {

enum Col {
  kEdge,
  kType,
  kSource,
  kTarget,
  kLabel,
  kSourceLabel,
  kTargetLabel,
  kContainer,
  kContent,
  kSince,
  kEpisode,
  kStage,
  kColumns
};

class EdgesAt {
 public:
  static constexpr const char* kName = "edges_at";
  static constexpr const char* kSchema =
      "CREATE TABLE x(edge INTEGER, type TEXT, source INTEGER, target INTEGER, label TEXT, "
      "source_label TEXT, target_label TEXT, container INTEGER, content INTEGER, since INTEGER, "
      "episode HIDDEN, stage HIDDEN)";

  explicit EdgesAt(sqlite3* db) : reader_(db) {}

  int bestIndex(sqlite3_index_info* info) {
    return vtab::bestIndexArgs(info, {kEpisode, kStage}, 1, 10, 100);
  }

  void filter(int mask, sqlite3_value** argv, vtab::RowSet& out) {
    vtab::readStageArgs(reader_, mask, argv, "edges_at(episode [, stage])", rows_);
    out.reset(kColumns);
    Containment c(rows_);
    for (const auto& e : rows_.edges) {
      std::size_t r = out.addRow();
      out.setInt(r, kEdge, e.id);
      out.setText(r, kType, e.type);
      out.setInt(r, kSource, e.source);
      out.setInt(r, kTarget, e.target);
      out.setText(r, kLabel, e.label);
      if (const NodeRow* s = rows_.find(e.source)) out.setText(r, kSourceLabel, s->label);
      if (const NodeRow* t = rows_.find(e.target)) out.setText(r, kTargetLabel, t->label);
      if (e.type == "in") {
        if (c.containerOf(e.target) == std::optional<NodeId>(e.source)) {
          out.setInt(r, kContainer, e.source);
          out.setInt(r, kContent, e.target);
        } else if (c.containerOf(e.source) == std::optional<NodeId>(e.target)) {
          out.setInt(r, kContainer, e.target);
          out.setInt(r, kContent, e.source);
        }
      }
      out.setInt(r, kSince, e.since);
      out.setInt(r, kEpisode, rows_.episode.id);
      out.setInt(r, kStage, rows_.stage);
    }
  }

 private:
  StageReader reader_;
  StageRows rows_;
};

}  // namespace

int registerEdgesAt(sqlite3* db) { return vtab::registerModule<EdgesAt>(db); }

}  // namespace sgdb::query
