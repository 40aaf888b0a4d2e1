// Benchmarks of the query layer (sgdb bench --only query_scene_at,query_diff,...).
// Use --scene-dir ../shared/datasets/grid-mini for GRID's 81-node scene (the
// default is the bundled 41-node home scene).  Episodes built:
//   short   10 random stages;
//   random  --stages (10,000) random stages without pick/place (scene size fixed);
//   toggle  one container opened and closed --stages times (its history has a
//           row per stage);
//   grow    --stages random stages with pick/place (GRID re-numbers a placed
//           object and a placed object cannot be picked again, so the scene
//           grows by at most its number of small objects).
//
//   query_scene_at   SELECT * FROM scene_at(E, S): short at stage 10 vs random at
//                    10 / mid / last; target < 1 ms and last within 2x of short.
//   query_diff       diff(E, from, to): the last step, half, and 0 -> last on
//                    random, toggle and grow; target < 10 ms.
//   query_history    history(E, object) for the busiest and a quiet object of
//                    random, the toggled container and, on grow, the object
//                    placed last (its node id changed);
//                    target < 10 ms.
//   query_scalar     room_of and path (one call each, a fresh statement run) and
//                    room_of over every node of a stage.
//
// Each measurement prepares the statement once, then re-runs it (bind, step
// every row reading every column in its own type, reset): the cost of the
// query itself.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/bench.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "query/functions.h"
#include "storage/sqlite.h"
#include "storage/store.h"

namespace sgdb::cli::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct Bench {
  std::unique_ptr<storage::Store> db;
  storage::SceneId scene = 0;
  storage::EpisodeId short_ep = 0, long_ep = 0, toggle_ep = 0, grow_ep = 0;
  int last = 0;
  double build_s = 0, toggle_build_s = 0, grow_build_s = 0;
  engine::NodeId toggled = -1;  // -1: the scene has no container
};

// Opens and closes one container n times (after moving to it).
engine::NodeId toggleWalk(storage::Store& db, storage::EpisodeId ep, int n) {
  engine::World w = db.current(ep);
  const auto& p = engine::profile("grid");
  for (const auto& node : w.scene.nodes()) {
    auto move = engine::makeSubtask(w, engine::Action::kMove, node.id);
    if (!p.violations(w, move).empty()) continue;
    engine::World t = w;
    engine::apply(t, move, p);
    for (auto a : {engine::Action::kRevOpen, engine::Action::kRevClose, engine::Action::kLongOpen,
                   engine::Action::kLongClose}) {
      auto s = engine::makeSubtask(t, a, node.id);
      if (!p.violations(t, s).empty()) continue;
      // Found a closed (or open) container: alternate a and its opposite.
      auto opposite = [](engine::Action x) {
        switch (x) {
          case engine::Action::kRevOpen:
            return engine::Action::kRevClose;
          case engine::Action::kRevClose:
            return engine::Action::kRevOpen;
          case engine::Action::kLongOpen:
            return engine::Action::kLongClose;
          default:
            return engine::Action::kLongOpen;
        }
      };
      auto txn = db.beginWrite();
      db.applySubtask(ep, move);
      engine::Action cur = a;
      for (int i = 1; i < n; ++i) {
        db.applySubtask(ep, engine::makeSubtask(t, cur, node.id));
        cur = opposite(cur);
      }
      txn.commit();
      return node.id;
    }
  }
  return -1;
}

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
  b->toggle_ep = b->db->createEpisode({.scene = sc}, startOf(bp));
  t0 = Clock::now();
  b->toggled = toggleWalk(*b->db, b->toggle_ep, ctx.stages);
  b->toggle_build_s = micros(t0, Clock::now()) / 1e6;
  b->grow_ep = b->db->createEpisode({.scene = sc}, startOf(bp));
  t0 = Clock::now();
  randomWalk(*b->db, b->grow_ep, ctx.stages, 4, true);
  b->grow_build_s = micros(t0, Clock::now()) / 1e6;
  query::registerFunctions(b->db->connection().handle());
  return *b;
}

double threadCpuMicros() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) / 1e3;
}

// Runs `sql` with integer binds `reps` times; returns wall-clock latencies and
// the row count, and in *cpu_out the thread CPU time per run (which does not
// count the time other processes hold the core: the machine is shared).
// Reads a column as a client does: in its own type (a text conversion of
// every integer would measure sqlite3's number formatting, not the query).
void readColumn(sqlite3_stmt* st, int c) {
  switch (sqlite3_column_type(st, c)) {
    case SQLITE_INTEGER:
      (void)sqlite3_column_int64(st, c);
      break;
    case SQLITE_FLOAT:
      (void)sqlite3_column_double(st, c);
      break;
    case SQLITE_TEXT:
      (void)sqlite3_column_text(st, c);
      (void)sqlite3_column_bytes(st, c);
      break;
    case SQLITE_BLOB:
      (void)sqlite3_column_blob(st, c);
      (void)sqlite3_column_bytes(st, c);
      break;
    default:
      break;
  }
}

Stats measure(sqlite3* db, const std::string& sql, const std::vector<std::int64_t>& binds, int reps,
              std::size_t* rows_out = nullptr, Stats* cpu_out = nullptr) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK)
    throw engine::Error(engine::Code::kInternal, fmt::format("bench: {}", sqlite3_errmsg(db)));
  std::vector<double> us, cpu;
  std::size_t rows = 0;
  for (int i = 0; i < reps + 3; ++i) {  // 3 warm-up runs
    auto a = Clock::now();
    const double c0 = threadCpuMicros();
    for (std::size_t k = 0; k < binds.size(); ++k)
      sqlite3_bind_int64(st, static_cast<int>(k + 1), binds[k]);
    rows = 0;
    int rc;
    const int nc = sqlite3_column_count(st);
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
      ++rows;
      for (int c = 0; c < nc; ++c) readColumn(st, c);
    }
    if (rc != SQLITE_DONE) {
      std::string m = sqlite3_errmsg(db);
      sqlite3_finalize(st);
      throw engine::Error(engine::Code::kInternal, fmt::format("bench: {}", m));
    }
    sqlite3_reset(st);
    if (i >= 3) {
      us.push_back(micros(a, Clock::now()));
      cpu.push_back(threadCpuMicros() - c0);
    }
  }
  sqlite3_finalize(st);
  if (rows_out) *rows_out = rows;
  if (cpu_out) *cpu_out = summarize(cpu);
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
  Stats llast_cpu;
  auto llast = measure(db, q, {b.long_ep, b.last}, 500, nullptr, &llast_cpu);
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
  j["long_episode_stage_last_cpu"] = toJson(llast_cpu);
  out.report("query_scene_at", j,
             fmt::format("scene_at p50 ({} nodes): 10-stage episode {:.0f} us; {}-stage episode at "
                         "10 {:.0f} us, mid {:.0f} us, last {:.0f} us (x{:.2f}; cpu {:.0f} us), "
                         "now-form {:.0f} us",
                         nodes, s10.p50_us, b.last + 1, l10.p50_us, lmid.p50_us, llast.p50_us,
                         llast.p50_us / s10.p50_us, llast_cpu.p50_us, lnow.p50_us));
}

void benchDiff(const Context& ctx, Reporter& out) {
  Bench& b = setup(ctx);
  sqlite3* db = b.db->connection().handle();
  const std::string q = "SELECT * FROM diff(?1, ?2, ?3)";
  nlohmann::ordered_json j;
  std::string line;
  double worst = 0;
  for (auto [name, ep] : {std::pair<const char*, storage::EpisodeId>{"random", b.long_ep},
                          {"toggle", b.toggle_ep},
                          {"grow", b.grow_ep}}) {
    int last = b.db->latestStage(ep);
    if (last < 2) continue;
    std::size_t r_step = 0, r_half = 0, r_all = 0;
    auto step = measure(db, q, {ep, last - 1, last}, 100, &r_step);
    auto half = measure(db, q, {ep, last / 2, last}, 100, &r_half);
    Stats all_cpu;
    auto all = measure(db, q, {ep, 0, last}, 100, &r_all, &all_cpu);
    auto& e = j[name];
    e["stages"] = last + 1;
    e["nodes_last"] = scalar(db, fmt::format("SELECT count(*) FROM scene_at({})", ep));
    e["last_step"] = toJson(step);
    e["last_step_rows"] = r_step;
    e["half"] = toJson(half);
    e["half_rows"] = r_half;
    e["all"] = toJson(all);
    e["all_rows"] = r_all;
    e["all_cpu"] = toJson(all_cpu);
    worst = std::max({worst, step.p50_us, half.p50_us, all.p50_us});
    line += fmt::format(
        "{}{} ({} stages, {} nodes): step {:.0f} us, half {:.0f} us, 0->last "
        "{:.0f} us (cpu {:.0f} us, {} rows)",
        line.empty() ? "" : "; ", name, last + 1, e["nodes_last"].get<std::int64_t>(), step.p50_us,
        half.p50_us, all.p50_us, all_cpu.p50_us, r_all);
  }
  j["worst_p50_us"] = worst;
  out.report("query_diff", j, "diff p50: " + line);
}

void benchHistory(const Context& ctx, Reporter& out) {
  Bench& b = setup(ctx);
  sqlite3* db = b.db->connection().handle();
  const std::string q = "SELECT * FROM history(?1, ?2)";
  // random: the node with the most versions, and a quiet small object.
  std::int64_t busy = scalar(
      db, fmt::format("SELECT node_id FROM node_version WHERE episode_id = {} AND node_id IN "
                      "(SELECT node FROM scene_at({}, 0)) GROUP BY node_id ORDER BY count(*) "
                      "DESC, node_id LIMIT 1",
                      b.long_ep, b.long_ep));
  std::int64_t quiet =
      scalar(db, fmt::format("SELECT node FROM scene_at({}, 0) WHERE type = 'small_object' LIMIT 1",
                             b.long_ep));
  struct Case {
    const char* name;
    storage::EpisodeId ep;
    std::int64_t object;
  };
  std::vector<Case> cases = {{"random_busiest", b.long_ep, busy},
                             {"random_quiet", b.long_ep, quiet}};
  if (b.toggled >= 0) cases.push_back({"toggled_container", b.toggle_ep, b.toggled});
  // grow: the object placed last (a node added by place_to, resolved to its uid).
  std::int64_t placed = scalar(
      db, fmt::format("SELECT node_id FROM node_version WHERE episode_id = {} AND present = 1 "
                      "AND uid != 0 AND node_id NOT IN (SELECT node FROM scene_at({}, 0)) "
                      "ORDER BY stage_from DESC LIMIT 1",
                      b.grow_ep, b.grow_ep));
  if (placed >= 0) cases.push_back({"grow_placed_object", b.grow_ep, placed});
  nlohmann::ordered_json j;
  std::string line;
  double worst = 0;
  for (const auto& c : cases) {
    if (c.object < 0) continue;
    std::size_t rows = 0;
    Stats cpu;
    auto st = measure(db, q, {c.ep, c.object}, 50, &rows, &cpu);
    auto& e = j[c.name];
    e["stages"] = b.db->latestStage(c.ep) + 1;
    e["object"] = c.object;
    e["rows"] = rows;
    e["latency"] = toJson(st);
    e["cpu"] = toJson(cpu);
    worst = std::max(worst, st.p50_us);
    line += fmt::format("{}{} {:.0f} us (cpu {:.0f} us, {} rows)", line.empty() ? "" : "; ", c.name,
                        st.p50_us, cpu.p50_us, rows);
  }
  j["worst_p50_us"] = worst;
  j["toggle_build_s"] = b.toggle_build_s;
  j["grow_build_s"] = b.grow_build_s;
  out.report("query_history", j,
             fmt::format("history p50 on {}-stage episodes: {}", b.last + 1, line));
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

}  // namespace sgdb::cli::bench
