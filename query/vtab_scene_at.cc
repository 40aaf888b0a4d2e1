// scene_at(episode [, stage]) — the scene graph of one stage, one row per node.
//
//   CREATE TABLE scene_at(
//     node INTEGER,            -- node id in this stage
//     type TEXT,               -- floor | room | large_object | small_object | '' (blank)
//     label TEXT, color TEXT, state TEXT,
//     operations TEXT,         -- JSON array, e.g. ["pick"]
//     position TEXT,           -- JSON array
//     uid INTEGER,             -- stable object identity across pick/place (0 = none)
//     container INTEGER,       -- the node it is in (engine containerOf), NULL for the floor
//     container_label TEXT,   -- its label (its type when it has none: 'floor')
//     room INTEGER,            -- the room it is in (engine roomOf; a room is its own room)
//     room_label TEXT,
//     since INTEGER,           -- the stage this node last changed (0 = as in stage 0/blueprint)
//     episode HIDDEN,          -- argument 1 (required)
//     stage HIDDEN             -- argument 2; omitted or NULL = the episode's latest stage
//   );
//
//   SELECT node, label, room_label FROM scene_at(1, 0) WHERE type = 'small_object';
//   SELECT count(*) FROM scene_at(7);                       -- latest stage of episode 7
//   SELECT e.episode_id, s.label FROM episode e, scene_at(e.episode_id, 0) s
//    WHERE s.state = 'revolute_open';
//
// Rows come in snapshot order (storage::Store::snapshot: blueprint nodes,
// then added nodes by id); blank nodes (a picked object's old place) are
// included with type ''.
//
// xBestIndex: idxNum bit 0 (1) = `episode = ?` usable, bit 1 (2) = `stage = ?`
// usable; argv holds them in that order.  Without bit 0 the plan is priced out
// and xFilter fails with "the episode argument is required".  An unknown
// episode or stage is an SQL error naming the valid range.
// (Bits 8 and up of idxNum carry colUsed: unused columns are not filled;
// see query/sql_vtab.h.)

#include "query/sql_vtab.h"

namespace sgdb::query {
namespace {

enum Col {
  kNode,
  kType,
  kLabel,
  kColor,
  kState,
  kOps,
  kPos,
  kUid,
  kContainer,
  kContainerLabel,
  kRoom,
  kRoomLabel,
  kSince,
  kEpisode,
  kStage,
  kColumns
};

class SceneAt {
 public:
  static constexpr const char* kName = "scene_at";
  static constexpr const char* kSchema =
      "CREATE TABLE x(node INTEGER, type TEXT, label TEXT, color TEXT, state TEXT, "
      "operations TEXT, position TEXT, uid INTEGER, container INTEGER, container_label TEXT, "
      "room INTEGER, room_label TEXT, since INTEGER, episode HIDDEN, stage HIDDEN)";

  explicit SceneAt(sqlite3* db) : reader_(db) {}

  int bestIndex(sqlite3_index_info* info) {
    return vtab::bestIndexArgs(info, {kEpisode, kStage}, 1, 10, 100);
  }

  void filter(int mask, sqlite3_value** argv, vtab::RowSet& out) {
    vtab::readStageArgs(reader_, mask, argv, "scene_at(episode [, stage])", rows_);
    out.reset(kColumns);
    Containment c(rows_);
    for (const auto& n : rows_.nodes) {
      std::size_t r = out.addRow();
      out.setInt(r, kNode, n.id);
      out.setText(r, kType, n.type);
      out.setText(r, kLabel, n.label);
      out.setText(r, kColor, n.color);
      out.setText(r, kState, n.state);
      out.setText(r, kOps, n.operations);
      out.setText(r, kPos, n.position);
      out.setInt(r, kUid, n.uid);
      if (auto k = c.containerOf(n.id)) {
        out.setInt(r, kContainer, *k);
        if (const NodeRow* kn = rows_.find(*k))
          out.setText(r, kContainerLabel, kn->label.empty() ? kn->type : kn->label);
      }
      if (auto room = c.roomOf(n.id)) {
        out.setInt(r, kRoom, *room);
        if (const NodeRow* rn = rows_.find(*room)) out.setText(r, kRoomLabel, rn->label);
      }
      out.setInt(r, kSince, n.since);
      out.setInt(r, kEpisode, rows_.episode.id);
      out.setInt(r, kStage, rows_.stage);
    }
  }

 private:
  StageReader reader_;
  StageRows rows_;
};

}  // namespace

int registerSceneAt(sqlite3* db) { return vtab::registerModule<SceneAt>(db); }

}  // namespace sgdb::query
