// robot_at(episode [, stage]) — the robot graph of one stage: its four slots.
//
//   CREATE TABLE robot_at(
//     slot INTEGER,            -- 0 robot, 1 near, 2 held, 3 room
//     name TEXT,               -- 'robot' | 'near' | 'held' | 'room'
//     type TEXT,               -- '' for an empty slot (nothing held ...)
//     label TEXT, color TEXT, state TEXT,
//     operations TEXT, position TEXT,   -- JSON arrays
//     uid INTEGER,             -- identity of the object the slot copies (0 = none)
//     node INTEGER,            -- the scene node of this stage with that uid
//                              --   (NULL: none, e.g. a held object, or ambiguous)
//     since INTEGER,           -- the stage this slot last changed
//     episode HIDDEN,          -- argument 1 (required)
//     stage HIDDEN             -- argument 2; omitted or NULL = latest stage
//   );
//
//   SELECT label FROM robot_at(1, 1) WHERE name = 'held';
//   SELECT s.stage, r.label FROM v_stages s, robot_at(s.episode_id, s.stage) r
//    WHERE s.episode_id = 1 AND r.name = 'room';
//
// xBestIndex: idxNum bit 0 (1) = `episode = ?`, bit 1 (2) = `stage = ?`
// (argv in that order); episode is required.
// (Bits 8 and up of idxNum carry colUsed: unused columns are not filled;
// see query/sql_vtab.h.)

#include "query/sql_vtab.h"

namespace sgdb::query {
namespace {

enum Col {
  kSlot,
  kSlotName,
  kType,
  kLabel,
  kColor,
  kState,
  kOps,
  kPos,
  kUid,
  kNode,
  kSince,
  kEpisode,
  kStage,
  kColumns
};

class RobotAt {
 public:
  static constexpr const char* kName = "robot_at";
  static constexpr const char* kSchema =
      "CREATE TABLE x(slot INTEGER, name TEXT, type TEXT, label TEXT, color TEXT, state TEXT, "
      "operations TEXT, position TEXT, uid INTEGER, node INTEGER, since INTEGER, "
      "episode HIDDEN, stage HIDDEN)";

  explicit RobotAt(sqlite3* db) : reader_(db) {}

  int bestIndex(sqlite3_index_info* info) {
    return vtab::bestIndexArgs(info, {kEpisode, kStage}, 1, 5, 4);
  }

  void filter(int mask, sqlite3_value** argv, vtab::RowSet& out) {
    vtab::readStageArgs(reader_, mask, argv, "robot_at(episode [, stage])", rows_);
    out.reset(kColumns);
    for (int i = 0; i < engine::kSlotCount; ++i) {
      const NodeRow& n = rows_.robot[static_cast<std::size_t>(i)];
      std::size_t r = out.addRow();
      out.setInt(r, kSlot, i);
      out.setText(r, kSlotName, engine::slotName(static_cast<engine::Slot>(i)));
      out.setText(r, kType, n.type);
      out.setText(r, kLabel, n.label);
      out.setText(r, kColor, n.color);
      out.setText(r, kState, n.state);
      out.setText(r, kOps, n.operations);
      out.setText(r, kPos, n.position);
      out.setInt(r, kUid, n.uid);
      if (i != static_cast<int>(engine::Slot::kRobot))
        out.setOptInt(r, kNode, nodeOfSlot(rows_, i));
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

int registerRobotAt(sqlite3* db) { return vtab::registerModule<RobotAt>(db); }

}  // namespace sgdb::query
