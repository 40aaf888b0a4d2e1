// diff(episode [, from_stage [, to_stage]]) — what differs between two stages.
//
//   CREATE TABLE diff(
//     kind TEXT,               -- 'node' | 'edge' | 'robot'
//     id INTEGER,              -- node id, edge id, or robot slot (0..3)
//     name TEXT,               -- node label (type when it has none), 'S type T' for an
//                              --   edge, slot name for the robot
//     change TEXT,             -- 'added' | 'removed' | 'changed'
//     attribute TEXT,          -- for 'changed': type color label state operations position
//                              --   uid container room (nodes), type source target label
//                              --   (edges), type color label state operations position uid
//                              --   (robot slots); NULL for added/removed
//     old_value,               -- 'changed': the attribute's value at from_stage;
//                              --   'removed': the whole row as a JSON object; else NULL
//     new_value,               -- 'changed': the value at to_stage; 'added': JSON object
//     uid INTEGER,             -- the object's identity (to_stage's, else from_stage's)
//     episode HIDDEN,          -- argument 1 (required)
//     from_stage HIDDEN,       -- argument 2; omitted/NULL = to_stage - 1 (the last step)
//     to_stage HIDDEN          -- argument 3; omitted/NULL = the latest stage
//   );
//
//   SELECT * FROM diff(1, 0, 2);                 -- everything stages 0 -> 2 changed
//   SELECT * FROM diff(1);                       -- what the last subtask changed
//   SELECT name, old_value, new_value FROM diff(4, 0) WHERE attribute = 'state';
//
// The difference is net (from_stage's world against to_stage's), not the
// list of intermediate steps; from_stage may be later than to_stage.  A
// robot slot going from empty to filled is 'added' (filled to empty:
// 'removed').  `container` and `room` are derived (engine containerOf /
// roomOf); attr_mask (which keys the source file had) is not compared.
// Cost: two stage reads through the (episode, node, stage_from) primary key,
// so it does not grow with the episode's length.
//
// xBestIndex: idxNum bit 0 (1) = `episode = ?`, bit 1 (2) = `from_stage = ?`,
// bit 2 (4) = `to_stage = ?` (argv in that order); episode is required.
// (Bits 8 and up of idxNum carry colUsed: unused columns are not filled;
// see query/sql_vtab.h.)

#include <algorithm>
#include <map>

#include "query/sql_vtab.h"

namespace sgdb::query {
namespace {

enum Col {
  kKind,
  kId,
  kEntityName,
  kChange,
  kAttribute,
  kOld,
  kNew,
  kUid,
  kEpisode,
  kFrom,
  kTo,
  kColumns
};

std::string nodeJson(const NodeRow& n) {
  return fmt::format(
      "{{\"id\":{},\"type\":{},\"label\":{},\"color\":{},\"state\":{},\"operations\":{},"
      "\"position\":{},\"uid\":{}}}",
      n.id, jsonString(n.type), jsonString(n.label), jsonString(n.color), jsonString(n.state),
      n.operations.empty() ? "[]" : n.operations, n.position.empty() ? "[]" : n.position, n.uid);
}

std::string edgeJson(const EdgeRow& e) {
  return fmt::format("{{\"id\":{},\"type\":{},\"source\":{},\"target\":{},\"label\":{}}}", e.id,
                     jsonString(e.type), e.source, e.target, jsonString(e.label));
}

std::string nodeName(const NodeRow& n) { return n.label.empty() ? n.type : n.label; }

class Diff {
 public:
  static constexpr const char* kName = "diff";
  static constexpr const char* kSchema =
      "CREATE TABLE x(kind TEXT, id INTEGER, name TEXT, change TEXT, attribute TEXT, "
      "old_value, new_value, uid INTEGER, episode HIDDEN, from_stage HIDDEN, to_stage HIDDEN)";

  explicit Diff(sqlite3* db) : reader_(db) {}

  int bestIndex(sqlite3_index_info* info) {
    return vtab::bestIndexArgs(info, {kEpisode, kFrom, kTo}, 1, 20, 10);
  }

  void filter(int mask, sqlite3_value** argv, vtab::RowSet& out) {
    using engine::Code;
    using engine::Error;
    if (!(mask & 1))
      throw Error(Code::kInvalidArgument,
                  "the episode argument is required: diff(episode [, from_stage [, to_stage]])");
    int a = 0;
    auto ep = vtab::intArg(argv[a++], "episode", false);
    std::optional<std::int64_t> from, to;
    if (mask & 2) from = vtab::intArg(argv[a++], "from_stage", true);
    if (mask & 4) to = vtab::intArg(argv[a++], "to_stage", true);
    EpisodeMeta m = reader_.episode(*ep);
    StageIndex t = reader_.resolveStage(m, to);
    StageIndex f = from ? reader_.resolveStage(m, from) : std::max<StageIndex>(0, t - 1);
    reader_.read(m, f, a_);
    reader_.read(m, t, b_);
    out.reset(kColumns);
    out_ = &out;
    ep_ = m.id;
    from_ = f;
    to_ = t;
    diffNodes();
    diffEdges();
    diffRobot();
  }

 private:
  std::size_t row(std::string_view kind, std::int64_t id, std::string_view name,
                  std::string_view change, std::int64_t uid) {
    std::size_t r = out_->addRow();
    out_->setText(r, kKind, kind);
    out_->setInt(r, kId, id);
    out_->setText(r, kEntityName, name);
    out_->setText(r, kChange, change);
    out_->setInt(r, kUid, uid);
    out_->setInt(r, kEpisode, ep_);
    out_->setInt(r, kFrom, from_);
    out_->setInt(r, kTo, to_);
    return r;
  }
  void changedText(std::string_view kind, std::int64_t id, std::string_view name, std::int64_t uid,
                   std::string_view attr, const std::string& o, const std::string& n) {
    if (o == n) return;
    std::size_t r = row(kind, id, name, "changed", uid);
    out_->setText(r, kAttribute, attr);
    out_->setText(r, kOld, o);
    out_->setText(r, kNew, n);
  }
  void changedInt(std::string_view kind, std::int64_t id, std::string_view name, std::int64_t uid,
                  std::string_view attr, std::optional<std::int64_t> o,
                  std::optional<std::int64_t> n) {
    if (o == n) return;
    std::size_t r = row(kind, id, name, "changed", uid);
    out_->setText(r, kAttribute, attr);
    out_->setOptInt(r, kOld, o);
    out_->setOptInt(r, kNew, n);
  }
  void compareNodeAttrs(std::string_view kind, std::int64_t id, const NodeRow& x,
                        const NodeRow& y) {
    std::string name = nodeName(y.blank() ? x : y);
    std::int64_t uid = y.uid ? y.uid : x.uid;
    changedText(kind, id, name, uid, "type", x.type, y.type);
    changedText(kind, id, name, uid, "color", x.color, y.color);
    changedText(kind, id, name, uid, "label", x.label, y.label);
    changedText(kind, id, name, uid, "state", x.state, y.state);
    changedText(kind, id, name, uid, "operations", x.operations, y.operations);
    changedText(kind, id, name, uid, "position", x.position, y.position);
    changedInt(kind, id, name, uid, "uid", x.uid, y.uid);
  }

  void diffNodes() {
    std::map<NodeId, std::pair<const NodeRow*, const NodeRow*>> ids;
    for (const auto& n : a_.nodes) ids[n.id].first = &n;
    for (const auto& n : b_.nodes) ids[n.id].second = &n;
    Containment ca(a_), cb(b_);
    for (const auto& [id, p] : ids) {
      const NodeRow* x = p.first;
      const NodeRow* y = p.second;
      if (!x) {
        std::size_t r = row("node", id, nodeName(*y), "added", y->uid);
        out_->setText(r, kNew, nodeJson(*y));
      } else if (!y) {
        std::size_t r = row("node", id, nodeName(*x), "removed", x->uid);
        out_->setText(r, kOld, nodeJson(*x));
      } else {
        compareNodeAttrs("node", id, *x, *y);
        std::string name = nodeName(y->blank() ? *x : *y);
        std::int64_t uid = y->uid ? y->uid : x->uid;
        changedInt("node", id, name, uid, "container", ca.containerOf(id), cb.containerOf(id));
        changedInt("node", id, name, uid, "room", ca.roomOf(id), cb.roomOf(id));
      }
    }
  }

  void diffEdges() {
    std::map<EdgeId, std::pair<const EdgeRow*, const EdgeRow*>> ids;
    for (const auto& e : a_.edges) ids[e.id].first = &e;
    for (const auto& e : b_.edges) ids[e.id].second = &e;
    auto name = [](const EdgeRow& e) {
      return fmt::format("{} {} {}", e.source, e.type, e.target);
    };
    for (const auto& [id, p] : ids) {
      const EdgeRow* x = p.first;
      const EdgeRow* y = p.second;
      if (!x) {
        std::size_t r = row("edge", id, name(*y), "added", 0);
        out_->setText(r, kNew, edgeJson(*y));
      } else if (!y) {
        std::size_t r = row("edge", id, name(*x), "removed", 0);
        out_->setText(r, kOld, edgeJson(*x));
      } else {
        std::string nm = name(*y);
        changedText("edge", id, nm, 0, "type", x->type, y->type);
        changedInt("edge", id, nm, 0, "source", x->source, y->source);
        changedInt("edge", id, nm, 0, "target", x->target, y->target);
        changedText("edge", id, nm, 0, "label", x->label, y->label);
      }
    }
  }

  void diffRobot() {
    for (int i = 0; i < engine::kSlotCount; ++i) {
      const NodeRow& x = a_.robot[static_cast<std::size_t>(i)];
      const NodeRow& y = b_.robot[static_cast<std::size_t>(i)];
      std::string_view nm = engine::slotName(static_cast<engine::Slot>(i));
      if (x.blank() && !y.blank()) {
        std::size_t r = row("robot", i, nm, "added", y.uid);
        out_->setText(r, kNew, nodeJson(y));
      } else if (!x.blank() && y.blank()) {
        std::size_t r = row("robot", i, nm, "removed", x.uid);
        out_->setText(r, kOld, nodeJson(x));
      } else {
        std::int64_t uid = y.uid ? y.uid : x.uid;
        changedText("robot", i, nm, uid, "type", x.type, y.type);
        changedText("robot", i, nm, uid, "color", x.color, y.color);
        changedText("robot", i, nm, uid, "label", x.label, y.label);
        changedText("robot", i, nm, uid, "state", x.state, y.state);
        changedText("robot", i, nm, uid, "operations", x.operations, y.operations);
        changedText("robot", i, nm, uid, "position", x.position, y.position);
        changedInt("robot", i, nm, uid, "uid", x.uid, y.uid);
      }
    }
  }

  StageReader reader_;
  StageRows a_, b_;
  vtab::RowSet* out_ = nullptr;
  std::int64_t ep_ = 0;
  StageIndex from_ = 0, to_ = 0;
};

}  // namespace

int registerDiff(sqlite3* db) { return vtab::registerModule<Diff>(db); }

}  // namespace sgdb::query
