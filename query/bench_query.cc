// Benchmarks of the query layer (sgdb bench --only query_scene_at,query_diff,...).
//
//   query_scene_at   SELECT * FROM scene_at(E, S) on the bench scene (~80 nodes):
//                    stage 10 of a 10-stage episode vs stages 10 / mid / last of a
//                    --stages (10,000) episode; target < 1 ms and last within 2x.
//   query_diff       diff(E, from, to) on the long episode: the last step, half the
//                    episode, and 0 -> last; target < 10 ms.
//   query_history    history(E, object) on the long episode for the object that
//                    changed most, and for the most-moved object of a pick/place
//                    walk (its stage count printed); target < 10 ms.
//   query_scalar     room_of and path on the bench scene (one call each).
//
// Each measurement prepares the statement once, then re-runs it (bind, step
// every row reading every column, reset): the cost of the query itself.
#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/effects.h"
#include "engine/error.h"
#include "query/bench.h"
#include "query/functions.h"
#include "storage/sqlite.h"
#include "storage/store.h"

namespace sgdb::query::bench {
namespace {

using Clock = std::chrono::steady_clock;

engine::World startOf(const engine::SceneGraph& bp) {
  for (const auto& n : bp.nodes())
    if (n.type == engine::node_type::kLarge) return engine::startWorld(bp, n.id);
  return engine::startWorld(bp, std::nullopt);
}

struct Bench {
  std::unique_ptr<storage::Store> db;
  storage::SceneId scene = 0;
  storage::EpisodeId short_ep = 0, long_ep = 0;
  int last = 0;
  double build_s = 0;
};

// One database per run of `sgdb bench`, shared by the query benchmarks.
Bench& setup(const Context& ctx) {
  static std::unique_ptr<Bench> b;
  static std::filesystem::path made_in;
  if (b && made_in == ctx.tmp) return *b;
  b = std::make_unique<Bench>();
  made_in = ctx.tmp;
  b->db = storage::Store::open((ctx.tmp / "query.db").string());
  auto bp = benchBlueprint(ctx);
  auto sc = b->db->createScene("bench", bp);
  b->scene = sc;
  b->short_ep = b->db->createEpisode({.scene = sc}, startOf(bp));
  randomWalk(*b->db, b->short_ep, 10, 2, false);
  b->long_ep = b->db->createEpisode({.scene = sc}, startOf(bp));
  auto t0 = Clock::now();
  randomWalk(*b->db, b->long_ep, ctx.stages, 3, false);
  b->build_s = micros(t0, Clock::now()) / 1e6;
  b->last = b->db->latestStage(b->long_ep);
  registerFunctions(b->db->connection().handle());
  return *b;
}

// Runs `sql` with integer binds `reps` times; returns latencies and the row count.
Stats measure(sqlite3* db, const std::string& sql, const std::vector<std::int64_t>& binds, int reps,
              std::size_t* rows_out = nullptr) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK)
    throw engine::Error(engine::Code::kInternal, fmt::format("bench: {}", sqlite3_errmsg(db)));
  std::vector<double> us;
  std::size_t rows = 0;
  for (int i = 0; i < reps + 3; ++i) {  // 3 warm-up runs
    auto a = Clock::now();
    for (std::size_t k = 0; k < binds.size(); ++k)
      sqlite3_bind_int64(st, static_cast<int>(k + 1), binds[k]);
    rows = 0;
    int rc;
    const int nc = sqlite3_column_count(st);
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
      ++rows;
      for (int c = 0; c < nc; ++c) (void)sqlite3_column_text(st, c);
    }
    if (rc != SQLITE_DONE) {
      std::string m = sqlite3_errmsg(db);
      sqlite3_finalize(st);
      throw engine::Error(engine::Code::kInternal, fmt::format("bench: {}", m));
    }
    sqlite3_reset(st);
    if (i >= 3) us.push_back(micros(a, Clock::now()));
  }
  sqlite3_finalize(st);
  if (rows_out) *rows_out = rows;
  return summarize(us);
}

std::int64_t scalar(sqlite3* db, const std::string& sql) {
  storage::Connection c(db);
  storage::Statement st(c, sql);
  if (!st.step()) return -1;
  return st.integer(0);
}

void benchSceneAt(const Context& ctx, Reporter& out) {
  Bench& b = setup(ctx);
  sqlite3* db = b.db->connection().handle();
  const std::string q = "SELECT * FROM scene_at(?1, ?2)";
  std::size_t nodes = 0;
  auto s10 = measure(db, q, {b.short_ep, 10}, 500, &nodes);
  auto l10 = measure(db, q, {b.long_ep, 10}, 500);
  auto lmid = measure(db, q, {b.long_ep, b.last / 2}, 500);
  auto llast = measure(db, q, {b.long_ep, b.last}, 500);
  auto lnow = measure(db, "SELECT * FROM scene_at(?1)", {b.long_ep}, 500);
  nlohmann::ordered_json j;
  j["nodes"] = nodes;
  j["stages"] = b.last + 1;
  j["build_s"] = b.build_s;
  j["short_episode_stage_10"] = toJson(s10);
  j["long_episode_stage_10"] = toJson(l10);
  j["long_episode_stage_mid"] = toJson(lmid);
  j["long_episode_stage_last"] = toJson(llast);
  j["long_episode_now"] = toJson(lnow);
  j["ratio_last_vs_short"] = llast.p50_us / s10.p50_us;
  out.report(
      "query_scene_at", j,
      fmt::format("scene_at p50 ({} nodes): 10-stage episode {:.0f} us; {}-stage episode at "
                  "10 {:.0f} us, mid {:.0f} us, last {:.0f} us (x{:.2f}), now-form {:.0f} us",
                  nodes, s10.p50_us, b.last + 1, l10.p50_us, lmid.p50_us, llast.p50_us,
                  llast.p50_us / s10.p50_us, lnow.p50_us));
}

void benchDiff(const Context& ctx, Reporter& out) {
  Bench& b = setup(ctx);
  sqlite3* db = b.db->connection().handle();
  const std::string q = "SELECT * FROM diff(?1, ?2, ?3)";
  std::size_t r_step = 0, r_half = 0, r_all = 0;
  auto step = measure(db, q, {b.long_ep, b.last - 1, b.last}, 300, &r_step);
  auto half = measure(db, q, {b.long_ep, b.last / 2, b.last}, 300, &r_half);
  auto all = measure(db, q, {b.long_ep, 0, b.last}, 300, &r_all);
  nlohmann::ordered_json j;
  j["stages"] = b.last + 1;
  j["last_step"] = toJson(step);
  j["last_step_rows"] = r_step;
  j["half"] = toJson(half);
  j["half_rows"] = r_half;
  j["all"] = toJson(all);
  j["all_rows"] = r_all;
  out.report(
      "query_diff", j,
      fmt::format("diff p50 on a {}-stage episode: last step {:.0f} us ({} rows), half {:.0f} "
                  "us ({} rows), 0->last {:.0f} us ({} rows)",
                  b.last + 1, step.p50_us, r_step, half.p50_us, r_half, all.p50_us, r_all));
}

void benchHistory(const Context& ctx, Reporter& out) {
  Bench& b = setup(ctx);
  sqlite3* db = b.db->connection().handle();
  // The node with the most versions (a container opened and closed often).
  std::int64_t busy = scalar(
      db, fmt::format("SELECT node_id FROM node_version WHERE episode_id = {} GROUP BY node_id "
                      "ORDER BY count(*) DESC, node_id LIMIT 1",
                      b.long_ep));
  std::size_t rows_busy = 0;
  auto hb = measure(db, "SELECT * FROM history(?1, ?2)", {b.long_ep, busy}, 100, &rows_busy);
  // A quiet object (the first small object): few rows, the whole episode scanned.
  std::int64_t quiet =
      scalar(db, fmt::format("SELECT node FROM scene_at({}, 0) WHERE type = 'small_object' LIMIT 1",
                             b.long_ep));
  std::size_t rows_quiet = 0;
  auto hq = measure(db, "SELECT * FROM history(?1, ?2)", {b.long_ep, quiet}, 100, &rows_quiet);

  // A pick/place walk: objects change node ids; follow the most moved one.
  const auto& bp = b.db->blueprint(b.scene);
  auto grow_ep = b.db->createEpisode({.scene = b.scene}, startOf(bp));
  const int grow_n = std::min(ctx.stages, 2000);  // the scene grows by a node per place_to
  auto t0 = Clock::now();
  randomWalk(*b.db, grow_ep, grow_n, 5, true);
  double grow_build = micros(t0, Clock::now()) / 1e6;
  std::int64_t moved_uid = scalar(
      db, fmt::format("SELECT uid FROM robot_version WHERE episode_id = {} AND slot = 2 AND uid "
                      "!= 0 GROUP BY uid ORDER BY count(*) DESC, uid LIMIT 1",
                      grow_ep));
  std::size_t rows_moved = 0;
  Stats hm{};
  if (moved_uid > 0)
    hm = measure(db, "SELECT * FROM history WHERE episode = ?1 AND uid = ?2", {grow_ep, moved_uid},
                 100, &rows_moved);
  int grow_last = b.db->latestStage(grow_ep);
  nlohmann::ordered_json j;
  j["stages"] = b.last + 1;
  j["busy_object"] = busy;
  j["busy_rows"] = rows_busy;
  j["busy"] = toJson(hb);
  j["quiet_object"] = quiet;
  j["quiet_rows"] = rows_quiet;
  j["quiet"] = toJson(hq);
  j["pick_place_stages"] = grow_last + 1;
  j["pick_place_build_s"] = grow_build;
  j["moved_uid"] = moved_uid;
  j["moved_rows"] = rows_moved;
  j["moved"] = toJson(hm);
  out.report("query_history", j,
             fmt::format("history p50 on a {}-stage episode: busiest object {:.0f} us ({} rows), "
                         "quiet object {:.0f} us ({} rows); {}-stage pick/place walk, most moved "
                         "object {:.0f} us ({} rows)",
                         b.last + 1, hb.p50_us, rows_busy, hq.p50_us, rows_quiet, grow_last + 1,
                         hm.p50_us, rows_moved));
}

void benchScalar(const Context& ctx, Reporter& out) {
  Bench& b = setup(ctx);
  sqlite3* db = b.db->connection().handle();
  std::int64_t a = scalar(db, fmt::format("SELECT node FROM scene_at({}, 0) WHERE type = "
                                          "'small_object' ORDER BY node LIMIT 1",
                                          b.long_ep));
  std::int64_t z = scalar(db, fmt::format("SELECT node FROM scene_at({}, 0) WHERE type = "
                                          "'small_object' ORDER BY node DESC LIMIT 1",
                                          b.long_ep));
  auto room = measure(db, "SELECT room_of(?1, ?2, ?3)", {b.long_ep, b.last, a}, 300);
  auto path = measure(db, "SELECT path(?1, ?2, ?3, ?4)", {b.long_ep, b.last, a, z}, 300);
  auto all =
      measure(db, "SELECT room_of(?1, ?2, node) FROM scene_at(?1, ?2)", {b.long_ep, b.last}, 300);
  nlohmann::ordered_json j;
  j["room_of"] = toJson(room);
  j["path"] = toJson(path);
  j["room_of_every_node"] = toJson(all);
  out.report("query_scalar", j,
             fmt::format("p50: room_of {:.0f} us, path {:.0f} us, room_of over every node of a "
                         "stage {:.0f} us",
                         room.p50_us, path.p50_us, all.p50_us));
}

}  // namespace

SGDB_BENCH(query_scene_at, benchSceneAt)
SGDB_BENCH(query_diff, benchDiff)
SGDB_BENCH(query_history, benchHistory)
SGDB_BENCH(query_scalar, benchScalar)

}  // namespace sgdb::query::bench
