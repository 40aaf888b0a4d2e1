// sgdb bench [--only NAME[,NAME...]] [--scene-dir DIR] [--stages N] [--json]
//
// Speed targets are measured here, never by timed test assertions.  Each
// sub-benchmark prints one JSON object (with the machine's cores) per line
// under --json, or a table row otherwise.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <random>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/bench.h"
#include "cli/planner_module.h"
#include "cli/registry.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "storage/grid_io.h"
#include "storage/sqlite.h"
#include "storage/store.h"

namespace sgdb::cli::bench {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::vector<std::pair<std::string, BenchFn>>& benchRegistry() {
  static std::vector<std::pair<std::string, BenchFn>> r;
  return r;
}
BenchRegistrar::BenchRegistrar(const char* name, BenchFn fn) {
  benchRegistry().emplace_back(name, std::move(fn));
}

Stats summarize(std::vector<double> us) {
  Stats s;
  if (us.empty()) return s;
  std::sort(us.begin(), us.end());
  auto pct = [&](double p) {
    std::size_t i = static_cast<std::size_t>(p * static_cast<double>(us.size() - 1) + 0.5);
    return us[std::min(i, us.size() - 1)];
  };
  s.n = us.size();
  s.p50_us = pct(0.5);
  s.p99_us = pct(0.99);
  s.min_us = us.front();
  double sum = 0;
  for (double v : us) sum += v;
  s.mean_us = sum / static_cast<double>(us.size());
  return s;
}

nlohmann::ordered_json toJson(const Stats& s) {
  return {{"n", s.n},
          {"p50_us", s.p50_us},
          {"p99_us", s.p99_us},
          {"min_us", s.min_us},
          {"mean_us", s.mean_us}};
}

double micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

engine::SceneGraph benchBlueprint(const Context& ctx) {
  if (!ctx.scene_dir.empty()) {
    auto scenes = engine::grid::listScenes(ctx.scene_dir);
    return engine::grid::readSceneGraph(engine::grid::blueprintPath(ctx.scene_dir, scenes[0]));
  }
  return engine::grid::readSceneGraph(fs::path(SGDB_SOURCE_DIR) /
                                      "examples/data/home/scene.1.scene_graph.json");
}

// Appends `n` random executable subtasks to episode `ep` (one batch).
engine::World startOf(const engine::SceneGraph& bp) {
  for (const auto& n : bp.nodes())
    if (n.type == engine::node_type::kLarge) return engine::startWorld(bp, n.id);
  return engine::startWorld(bp, std::nullopt);
}

void randomWalk(storage::Store& db, storage::EpisodeId ep, int n, std::uint64_t seed, bool grow) {
  std::mt19937_64 rng(seed);
  engine::World w = db.current(ep);
  const auto& p = engine::profile("grid");
  auto txn = db.beginWrite();
  for (int i = 0; i < n; ++i) {
    std::vector<engine::Subtask> options;
    for (const auto& node : w.scene.nodes())
      for (int a = 0; a < engine::kActionCount - 1; ++a) {
        auto act = static_cast<engine::Action>(a);
        if (!grow && (act == engine::Action::kPick || act == engine::Action::kPlaceTo)) continue;
        auto s = engine::makeSubtask(w, act, node.id);
        if (p.violations(w, s).empty()) options.push_back(s);
      }
    if (options.empty()) break;
    auto s = options[rng() % options.size()];
    auto r = db.applySubtask(ep, s);
    engine::apply(w, s, p);
    (void)r;
  }
  txn.commit();
}

namespace {

void benchImport(const Context& ctx, Reporter& out) {
  fs::path dir = ctx.scene_dir;
  if (dir.empty()) {
    out.skip("import", "needs --scene-dir (a GRID-layout directory)");
    return;
  }
  std::vector<double> secs;
  storage::ImportReport rep;
  for (int i = 0; i < 3; ++i) {
    fs::path db = ctx.tmp / fmt::format("import{}.db", i);
    auto t0 = Clock::now();
    {
      auto s = storage::Store::open(db.string());
      rep = storage::importGrid(*s, dir);
    }
    secs.push_back(micros(t0, Clock::now()));
    fs::remove(db);
  }
  auto st = summarize(secs);
  nlohmann::ordered_json j;
  j["files"] = rep.files;
  j["json_mb"] = static_cast<double>(rep.json_bytes) / 1e6;
  j["import_s"] = toJson(st);
  j["p50_s"] = st.p50_us / 1e6;
  out.report("import", j,
             fmt::format("{} files in {:.2f} s (p50 of 3)", rep.files, st.p50_us / 1e6));
}

void benchApply(const Context& ctx, Reporter& out) {
  fs::path dbp = ctx.tmp / "apply.db";
  auto db = storage::Store::open(dbp.string());
  auto bp = benchBlueprint(ctx);
  auto sc = db->createScene("bench", bp);
  auto ep = db->createEpisode({.scene = sc}, startOf(bp));
  std::mt19937_64 rng(1);
  const auto& p = engine::profile("grid");
  std::vector<double> us;
  engine::World w = db->current(ep);
  for (int i = 0; i < 300; ++i) {
    std::vector<engine::Subtask> options;
    for (const auto& node : w.scene.nodes())
      for (int a = 0; a < engine::kActionCount - 1; ++a) {
        auto s = engine::makeSubtask(w, static_cast<engine::Action>(a), node.id);
        if (p.violations(w, s).empty()) options.push_back(s);
      }
    auto s = options[rng() % options.size()];
    auto t0 = Clock::now();
    db->applySubtask(ep, s);  // its own transaction, committed (WAL, synchronous=NORMAL)
    us.push_back(micros(t0, Clock::now()));
    engine::apply(w, s, p);
  }
  auto st = summarize(us);
  out.report("apply_commit", {{"nodes", bp.nodes().size()}, {"latency", toJson(st)}},
             fmt::format("apply subtask + commit: p50 {:.0f} us, p99 {:.0f} us ({} nodes)",
                         st.p50_us, st.p99_us, bp.nodes().size()));
}

void benchSnapshot(const Context& ctx, Reporter& out) {
  fs::path dbp = ctx.tmp / "snapshot.db";
  auto db = storage::Store::open(dbp.string());
  auto bp = benchBlueprint(ctx);
  auto sc = db->createScene("bench", bp);
  auto short_ep = db->createEpisode({.scene = sc}, startOf(bp));
  randomWalk(*db, short_ep, 10, 2, false);
  auto long_ep = db->createEpisode({.scene = sc}, startOf(bp));
  auto t0 = Clock::now();
  // Moves and open/close only: the scene keeps its size while its history
  // grows (every place_to would add a node, as in GRID).
  randomWalk(*db, long_ep, ctx.stages, 3, false);
  double build_s = micros(t0, Clock::now()) / 1e6;
  const int reps = 300;
  auto measure = [&](storage::EpisodeId ep, int stage) {
    std::vector<double> us;
    for (int i = 0; i < reps; ++i) {
      auto a = Clock::now();
      auto w = db->snapshot(ep, stage);
      us.push_back(micros(a, Clock::now()));
      if (w.scene.nodes().empty()) throw engine::Error(engine::Code::kInternal, "empty snapshot");
    }
    return summarize(us);
  };
  int last = db->latestStage(long_ep);
  auto s10 = measure(short_ep, 10);
  auto l10 = measure(long_ep, 10);
  auto lend = measure(long_ep, last);
  auto lmid = measure(long_ep, last / 2);
  nlohmann::ordered_json j;
  j["nodes"] = db->snapshot(long_ep, last).scene.nodes().size();
  j["stages"] = last + 1;
  j["build_s"] = build_s;
  j["short_episode_stage_10"] = toJson(s10);
  j["long_episode_stage_10"] = toJson(l10);
  j["long_episode_stage_mid"] = toJson(lmid);
  j["long_episode_stage_last"] = toJson(lend);
  j["ratio_last_vs_short"] = lend.p50_us / s10.p50_us;
  out.report("snapshot", j,
             fmt::format("snapshot p50: 10-stage episode {:.0f} us; {}-stage episode at 10 {:.0f} "
                         "us, mid {:.0f} us, last {:.0f} us (x{:.2f})",
                         s10.p50_us, last + 1, l10.p50_us, lmid.p50_us, lend.p50_us,
                         lend.p50_us / s10.p50_us));
}

}  // namespace

SGDB_BENCH(import, benchImport)
SGDB_BENCH(apply_commit, benchApply)
SGDB_BENCH(snapshot, benchSnapshot)

void Reporter::report(const std::string& name, nlohmann::ordered_json j, const std::string& line) {
  if (json) {
    nlohmann::ordered_json o;
    o["bench"] = name;
    o["cores"] = std::thread::hardware_concurrency();
    for (auto& [k, v] : j.items()) o[k] = v;
    std::cout << o.dump() << std::endl;
  } else {
    fmt::print("{:<16} {}\n", name, line);
  }
}

void Reporter::skip(const std::string& name, const std::string& why) {
  if (json) {
    std::cout << nlohmann::ordered_json{{"bench", name}, {"skipped", why}}.dump() << std::endl;
  } else {
    fmt::print("{:<16} skipped: {}\n", name, why);
  }
}

namespace {

void setup(CLI::App& app) {
  struct O {
    std::string only;
    Context ctx;
    bool json = false;
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand("bench", "measure speed targets (JSON lines with --json)");
  sub->add_option("--only", o->only, "comma-separated benchmark names");
  sub->add_option("--scene-dir", o->ctx.scene_dir,
                  "GRID-layout directory to use (e.g. ../shared/datasets/grid-mini)");
  sub->add_option("--stages", o->ctx.stages, "stages of the long episode")->capture_default_str();
  sub->add_option("--threads", o->ctx.threads, "torch threads of plan_batch")
      ->capture_default_str();
  sub->add_option("--model", o->ctx.model, "planner model (default: the shipped one)");
  sub->add_flag("--json", o->json, "one JSON object per benchmark");
  sub->add_flag("--list", o->ctx.list, "list the benchmarks");
  sub->callback([o] {
    auto& reg = benchRegistry();
    if (o->ctx.list) {
      for (auto& [n, f] : reg) fmt::print("{}\n", n);
      return;
    }
    std::set<std::string> only;
    for (std::size_t a = 0; a < o->only.size();) {
      auto b = o->only.find(',', a);
      if (b == std::string::npos) b = o->only.size();
      only.insert(o->only.substr(a, b - a));
      a = b + 1;
    }
    for (const auto& n : only) {
      bool known = std::any_of(reg.begin(), reg.end(), [&](auto& p) { return p.first == n; });
      if (!known)
        throw engine::Error(engine::Code::kInvalidArgument,
                            fmt::format("unknown benchmark '{}' (see sgdb bench --list)", n));
    }
    o->ctx.tmp = fs::temp_directory_path() / fmt::format("sgdb-bench-{}", ::getpid());
    fs::create_directories(o->ctx.tmp);
    Reporter rep{o->json};
    // The planner's benchmarks come with the planner module (loaded by main).
    if (!loadPlannerModule()) {
      try {
        plannerServices();
      } catch (const engine::Error& e) {
        rep.skip("planner benchmarks", e.what());
      }
    }
    try {
      for (auto& [name, fn] : reg)
        if (only.empty() || only.count(name)) fn(o->ctx, rep);
    } catch (...) {
      fs::remove_all(o->ctx.tmp);
      throw;
    }
    fs::remove_all(o->ctx.tmp);
  });
}

}  // namespace
}  // namespace sgdb::cli::bench

SGDB_COMMAND(bench, sgdb::cli::bench::setup)
