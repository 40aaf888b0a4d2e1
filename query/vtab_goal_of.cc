// goal_of(episode [, stage]) — the goal an episode must reach (schema 003,
// storage::Store::setGoal), one row per fact, with whether it holds now.
//
//   CREATE TABLE goal_of(
//     fact_index INTEGER,      -- position in the goal's facts; -1 for others_unchanged
//     fact TEXT,               -- in | holds | hand_empty | state | near | room | others_unchanged
//     object INTEGER,          -- the node (reference-stage id; NULL: none, -1: what the robot
//     held) label TEXT,              -- its label target INTEGER,          -- in: the container or
//     support target_label TEXT, state TEXT,              -- state: open | closed | a GRID state
//     part INTEGER,            -- the instruction part that asks for it (NULL: not known)
//     met INTEGER,             -- 1 when the fact holds at `stage` (others_unchanged: nothing
//                              --   else was disturbed)
//     why TEXT,                -- when not met: what is wrong, for people
//     source TEXT,             -- where the goal came from ('caller', ...)
//     ref_stage INTEGER,       -- the stage whose node ids the facts use
//     episode HIDDEN,          -- argument 1 (required)
//     stage HIDDEN             -- argument 2; omitted or NULL = the latest stage
//   );
//
//   SELECT fact, label, target_label, met FROM goal_of(3);
//   SELECT count(*) = sum(met) AS done FROM goal_of(3);           -- the goal reached?
//   SELECT e.episode_id FROM episode e WHERE EXISTS (SELECT 1 FROM goal_of(e.episode_id) WHERE NOT
//   met);
//
// An episode without a goal has no rows.
//
// xBestIndex: idxNum bit 0 (1) = `episode = ?`, bit 1 (2) = `stage = ?`
// (argv in that order); episode is required.

#include <nlohmann/json.hpp>

#include "engine/goal.h"
#include "query/sql_vtab.h"

namespace sgdb::query {
namespace {

enum Col {
  kIndex,
  kFact,
  kObject,
  kLabel,
  kTarget,
  kTargetLabel,
  kState,
  kPart,
  kMet,
  kWhy,
  kSource,
  kRefStage,
  kEpisode,
  kStage,
  kColumns
};

class GoalOf {
 public:
  static constexpr const char* kName = "goal_of";
  static constexpr const char* kSchema =
      "CREATE TABLE x(fact_index INTEGER, fact TEXT, object INTEGER, label TEXT, target INTEGER, "
      "target_label TEXT, state TEXT, part INTEGER, met INTEGER, why TEXT, source TEXT, "
      "ref_stage INTEGER, episode HIDDEN, stage HIDDEN)";

  explicit GoalOf(sqlite3* db) : reader_(db) {}

  int bestIndex(sqlite3_index_info* info) {
    return vtab::bestIndexArgs(info, {kEpisode, kStage}, 1, 5, 4);
  }

  void filter(int mask, sqlite3_value** argv, vtab::RowSet& out) {
    using engine::Code;
    using engine::Error;
    out.reset(kColumns);
    if (!(mask & 1))
      throw Error(Code::kInvalidArgument,
                  "the episode argument is required: goal_of(episode [, stage])");
    const auto ep = vtab::intArg(argv[0], "episode", false);
    std::optional<std::int64_t> stage;
    if (mask & 2) stage = vtab::intArg(argv[1], "stage", true);
    EpisodeMeta m = reader_.episode(*ep);
    const StageIndex now = reader_.resolveStage(m, stage);
    auto& st = reader_.stmt("SELECT stage, goal, source FROM goal WHERE episode_id = ?1");
    st.bind(1, m.id);
    if (!st.step()) {
      st.reset();
      return;
    }
    const auto ref_stage = static_cast<StageIndex>(st.integer(0));
    const std::string text = st.text(1), source = st.text(2);
    st.reset();
    reader_.read(m, ref_stage, rows_);
    const engine::World ref = toWorld(rows_);
    reader_.read(m, now, rows_);
    const engine::World w = toWorld(rows_);
    const engine::Goal goal = engine::Goal::fromJson(text);
    const engine::GoalTest test(goal, ref);
    const auto unmet = test.unmet(w);
    const auto j = nlohmann::json::parse(text);
    auto why = [&](int fact) {
      std::string s;
      for (const auto& u : unmet)
        if (u.fact == fact) s += (s.empty() ? "" : "; ") + u.text;
      return s;
    };
    auto common = [&](std::size_t r) {
      out.setText(r, kSource, source);
      out.setInt(r, kRefStage, ref_stage);
      out.setInt(r, kEpisode, m.id);
      out.setInt(r, kStage, now);
    };
    for (std::size_t i = 0; i < goal.facts.size(); ++i) {
      const auto& f = goal.facts[i];
      const auto& fj = j["facts"][i];
      const std::size_t r = out.addRow();
      out.setInt(r, kIndex, static_cast<std::int64_t>(i));
      out.setText(r, kFact, engine::factName(f.kind));
      if (f.kind != engine::FactKind::kHandEmpty) {
        out.setInt(r, kObject, f.object);
        if (fj.contains("label")) out.setText(r, kLabel, fj["label"].get<std::string>());
      }
      if (f.kind == engine::FactKind::kIn) {
        out.setInt(r, kTarget, f.target);
        if (fj.contains("target_label"))
          out.setText(r, kTargetLabel, fj["target_label"].get<std::string>());
      }
      if (f.kind == engine::FactKind::kState) out.setText(r, kState, f.state);
      out.setOptInt(r, kPart, f.part >= 0 ? std::optional<std::int64_t>(f.part) : std::nullopt);
      const bool met = test.holds(w, i);
      out.setInt(r, kMet, met ? 1 : 0);
      if (!met) out.setText(r, kWhy, why(static_cast<int>(i)));
      common(r);
    }
    if (goal.others_unchanged) {
      const std::size_t r = out.addRow();
      out.setInt(r, kIndex, -1);
      out.setText(r, kFact, "others_unchanged");
      const std::string w2 = why(-1);
      out.setInt(r, kMet, w2.empty() ? 1 : 0);
      if (!w2.empty()) out.setText(r, kWhy, w2);
      common(r);
    }
  }

 private:
  StageReader reader_;
  StageRows rows_;
};

}  // namespace

int registerGoalOf(sqlite3* db) { return vtab::registerModule<GoalOf>(db); }

}  // namespace sgdb::query
