// Planner benchmarks for `sgdb bench` (built only with the planner):
//
//   encode        text encoding of node sentences: cold (GloVe), memory-cached and
//                 database-cached (a fresh CachedEncoder over the SQLite embedding table)
//   plan_step     one planning step (Planner::predict) on the benchmark scene with
//                 the instruction embedding cached: p50 / p99, 1 torch thread
//   plan_batch    batched prediction (Planner::predictBatch, 32 per batch,
//                 featurisation included, caches warm): samples/s at --threads (1)
//   closed_loop   a closed loop of 5 subtasks (predict, mask, apply, commit) on a
//                 fresh episode of the benchmark scene: wall time per loop
//   plan_search   a whole plan by search over snapshots (planner::search) for the
//                 generated long-horizon task nearest 20 subtasks on a 70-object
//                 scene: p50 wall time toward the goal read from the words (the
//                 default), toward its given goal and without a goal, 2 torch
//                 threads, with the plan length and the states expanded
//   train         training throughput (samples/s) of the shipped model's
//                 configuration on a generated 70-object scene (2 epochs)
//   scaling       scene size 30 / 70 / 150 / 300 / 500 objects (generated): snapshot of
//                 stage 100, apply + commit, one planning step, closed loop of 5 subtasks
//   plan_history  serve's plan_step (the step decoder's resume from the recorded
//                 history + the latest stage + one prediction) at stage 10 and at
//                 stage 100,000 of a long episode (--stages sets the long one)
//   big_scene     a 20,000-node scene given to the planner: the time to the refusal
//                 (PlannerOptions::max_nodes) and the peak RSS
//   peak RSS      every planner benchmark reports the process's peak resident
//                 memory so far (getrusage); run with --only NAME for one figure
//
// The model is --model or the shipped default (planner/models/grid-default.pt).
#include <sys/resource.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli/bench.h"
#include "datagen/generator.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "engine/goal.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "engine/rng.h"
#include "planner/closed_loop.h"
#include "planner/data_dir.h"
#include "planner/embedding_cache.h"
#include "planner/goal_reader.h"
#include "planner/planner.h"
#include "planner/search.h"
#include "planner/sqlite_embedding_store.h"
#include "planner/text_encoder.h"
#include "storage/store.h"

namespace sgdb::cli::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double peakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: KiB
}

// An instruction naming two objects of the scene (a large and a small one).
std::string benchInstruction(const engine::SceneGraph& bp) {
  std::string small, large;
  for (const auto& n : bp.nodes()) {
    if (small.empty() && n.type == engine::node_type::kSmall) small = n.color + " " + n.label;
    if (n.type == engine::node_type::kLarge) large = n.color + " " + n.label;
  }
  return fmt::format("Please pick up the {} and put it on the {}.", small, large);
}

std::unique_ptr<planner::Planner> loadPlanner(const Context& ctx, int threads) {
  planner::PlannerOptions po;
  po.model = ctx.model;
  po.threads = threads;
  return planner::Planner::load(po);
}

void benchEncode(const Context& ctx, Reporter& out) {
  std::shared_ptr<const planner::TextEncoder> glove;
  try {
    glove = planner::makeEncoder({});
  } catch (const engine::Error& e) {
    out.skip("encode", e.what());
    return;
  }
  auto bp = benchBlueprint(ctx);
  std::vector<std::string> texts;
  for (int rep = 0; rep < 10; ++rep)
    for (const auto& n : bp.nodes())
      texts.push_back(fmt::format("{} {} {} in room {} can {}", n.type, n.color, n.label, rep,
                                  n.operations.empty() ? "nothing" : n.operations[0]));
  auto time = [&](const planner::TextEncoder& enc) {
    std::vector<double> us;
    for (const auto& t : texts) {
      auto t0 = Clock::now();
      auto v = enc.encodeSentence(t);
      us.push_back(micros(t0, Clock::now()));
      if (v.empty()) throw engine::Error(engine::Code::kInternal, "empty encoding");
    }
    return summarize(us);
  };
  auto cold = time(*glove);
  auto db = storage::Store::open((ctx.tmp / "emb.db").string());
  auto table = std::make_shared<planner::SqliteEmbeddingStore>(*db);
  planner::CachedEncoder warm(glove, {.max_entries = 4096, .store = table});
  time(warm);             // fills memory and the table
  auto mem = time(warm);  // memory hits
  planner::CachedEncoder fresh(glove, {.max_entries = 4096, .store = table});
  auto stored = time(fresh);  // table hits (a new process would see these)
  out.report("encode",
             {{"texts", texts.size()},
              {"cold", toJson(cold)},
              {"memory_cached", toJson(mem)},
              {"db_cached", toJson(stored)}},
             fmt::format("node-sentence encoding p50: GloVe {:.1f} us, memory-cached {:.2f} us, "
                         "database-cached {:.1f} us ({} texts)",
                         cold.p50_us, mem.p50_us, stored.p50_us, texts.size()));
}

void benchPlanStep(const Context& ctx, Reporter& out) {
  auto p = loadPlanner(ctx, 1);
  auto bp = benchBlueprint(ctx);
  auto w = startOf(bp);
  const auto text = benchInstruction(bp);
  for (int i = 0; i < 20; ++i) p->predict(w, text);  // warm the caches
  std::vector<double> us;
  for (int i = 0; i < 300; ++i) {
    auto t0 = Clock::now();
    p->predict(w, text);
    us.push_back(micros(t0, Clock::now()));
  }
  auto st = summarize(us);
  out.report("plan_step",
             {{"nodes", w.scene.nodes().size()},
              {"model", p->info().path},
              {"latency", toJson(st)},
              {"peak_rss_mib", peakRssMiB()}},
             fmt::format("planning step ({} nodes, 1 thread): p50 {:.2f} ms, p99 {:.2f} ms; peak "
                         "RSS {:.0f} MiB",
                         w.scene.nodes().size(), st.p50_us / 1e3, st.p99_us / 1e3, peakRssMiB()));
}

void benchPlanBatch(const Context& ctx, Reporter& out) {
  auto p = loadPlanner(ctx, ctx.threads);
  auto bp = benchBlueprint(ctx);
  // 32 different worlds: the robot near each large object in turn.
  std::vector<engine::World> worlds;
  for (const auto& n : bp.nodes())
    if (n.type == engine::node_type::kLarge && worlds.size() < 32)
      worlds.push_back(engine::startWorld(bp, n.id));
  while (worlds.size() < 32) worlds.push_back(worlds.empty() ? startOf(bp) : worlds[0]);
  const auto text = benchInstruction(bp);
  std::vector<std::pair<const engine::World*, std::string>> q;
  for (const auto& w : worlds) q.emplace_back(&w, text);
  p->predictBatch(q);  // warm
  const int batches = 20;
  auto t0 = Clock::now();
  for (int i = 0; i < batches; ++i) p->predictBatch(q);
  const double s = micros(t0, Clock::now()) / 1e6;
  const double rate = batches * 32 / s;
  out.report("plan_batch",
             {{"batch", 32},
              {"threads", ctx.threads},
              {"samples_per_s", rate},
              {"peak_rss_mib", peakRssMiB()}},
             fmt::format("batched planning (32 per batch, {} thread(s), featurisation included): "
                         "{:.0f} samples/s",
                         ctx.threads, rate));
}

void benchClosedLoop(const Context& ctx, Reporter& out) {
  auto p = loadPlanner(ctx, 1);
  auto bp = benchBlueprint(ctx);
  auto db = storage::Store::open((ctx.tmp / "loop.db").string());
  auto sc = db->createScene("bench", bp);
  const auto text = benchInstruction(bp);
  planner::LoopOptions lo;
  lo.max_steps = 5;
  lo.detect_loops = false;
  std::vector<double> us;
  std::size_t steps = 0;
  for (int i = 0; i < 21; ++i) {
    auto ep = db->createEpisode({.scene = sc, .instruction = text}, startOf(bp));
    auto t0 = Clock::now();
    auto r = planner::runLoop(*db, ep, *p, text, lo);
    if (i > 0) us.push_back(micros(t0, Clock::now()));  // the first run warms the caches
    steps = std::max(steps, r.steps.size());
  }
  auto st = summarize(us);
  out.report(
      "closed_loop",
      {{"max_steps", 5}, {"steps", steps}, {"latency", toJson(st)}, {"peak_rss_mib", peakRssMiB()}},
      fmt::format("closed loop of up to 5 subtasks (predict + mask + apply + commit): p50 "
                  "{:.1f} ms per loop ({} steps)",
                  st.p50_us / 1e3, steps));
}

void benchPlanSearch(const Context& ctx, Reporter& out) {
  auto p = loadPlanner(ctx, 2);
  datagen::GeneratorOptions g;
  g.out = ctx.tmp / "long-data";
  g.scene.objects = 70;
  g.tasks.long_horizon = true;
  g.tasks_per_scene = 40;
  g.seed = 20;
  datagen::generateDataset(g, {});
  namespace grid = engine::grid;
  auto tasks = grid::readTasks(grid::tasksPath(g.out, 0));
  auto nearest = std::min_element(tasks.begin(), tasks.end(), [](const auto& a, const auto& b) {
    auto d = [](const engine::Task& t) {
      return std::abs(static_cast<int>(t.subtasks.size()) - 21);
    };
    return d(a) < d(b);  // 20 subtasks and the finish
  });
  if (nearest == tasks.end()) throw engine::Error(engine::Code::kInternal, "no generated task");
  const engine::Task& task = *nearest;
  auto bp = grid::readSceneGraph(grid::blueprintPath(g.out, 0));
  engine::assignBlueprintUids(bp);
  engine::World w0;
  w0.scene = grid::readSceneGraph(grid::stagePath(g.out, 0, task.id, 0, false));
  w0.robot = grid::readRobotGraph(grid::stagePath(g.out, 0, task.id, 0, true));
  engine::assignStageUids(w0, bp);
  engine::World end = w0;
  for (const auto& st : task.subtasks)
    engine::apply(end, st, engine::profile("grid"), {.check_preconditions = false});
  const engine::Goal goal = engine::goalBetween(w0, end);
  const engine::GoalTest test(goal, w0);
  // `reader`: the goal read from the words first (timed with the search).
  auto time = [&](const engine::GoalTest* t, const planner::GoalReader* reader) {
    std::vector<double> us;
    planner::SearchResult r;
    for (int i = 0; i < 6; ++i) {
      auto t0 = Clock::now();
      std::optional<engine::GoalTest> read;
      if (reader) read.emplace(reader->read(task.instruction, w0), w0);
      r = planner::search(*p, w0, task.instruction, engine::profile("grid"), read ? &*read : t);
      if (i > 0) us.push_back(micros(t0, Clock::now()));  // the first run warms the caches
    }
    return std::make_pair(summarize(us), r);
  };
  auto [with_goal, rg] = time(&test, nullptr);
  const auto reader = planner::GoalReader::load();
  auto [read, rr] = time(nullptr, reader.get());
  auto [words, rw] = time(nullptr, nullptr);
  auto row = [](const Stats& st, const planner::SearchResult& r) {
    return nlohmann::ordered_json{{"found", r.found},
                                  {"plan_subtasks", r.plan.size()},
                                  {"expansions", r.expansions},
                                  {"latency", toJson(st)}};
  };
  out.report("plan_search",
             {{"nodes", w0.scene.nodes().size()},
              {"task_subtasks", task.subtasks.size()},
              {"threads", 2},
              {"toward_given_goal", row(with_goal, rg)},
              {"toward_read_goal", row(read, rr)},
              {"without_goal", row(words, rw)},
              {"peak_rss_mib", peakRssMiB()}},
             fmt::format("whole plan by search ({} nodes, a {}-subtask task, 2 threads), p50: "
                         "toward the goal read from the words {:.0f} ms ({} subtasks, {} "
                         "states); toward its given goal {:.0f} ms ({}, {}); without a goal "
                         "{:.0f} ms ({}, {})",
                         w0.scene.nodes().size(), task.subtasks.size(), read.p50_us / 1e3,
                         rr.plan.size(), rr.expansions, with_goal.p50_us / 1e3, rg.plan.size(),
                         rg.expansions, words.p50_us / 1e3, rw.plan.size(), rw.expansions));
}

void benchTrain(const Context& ctx, Reporter& out) {
  datagen::GeneratorOptions g;
  g.out = ctx.tmp / "train-data";
  g.scene.objects = 70;
  g.tasks_per_scene = 60;
  g.seed = 11;
  datagen::generateDataset(g, {});
  planner::TrainRequest r;
  r.data = {g.out.string()};
  r.out = (ctx.tmp / "train.pt").string();
  const fs::path cfg = planner::dataFiles().models / "grid-default.json";
  if (fs::exists(cfg)) r.config = cfg.string();
  r.epochs = 2;
  r.progress = false;
  const planner::TrainSummary sum = planner::runTraining(r);
  double rate = 0;
  for (const auto& e : sum.epochs) rate = std::max(rate, e.samples_per_s);
  out.report(
      "train",
      {{"config", r.config},
       {"train_samples", sum.train_samples},
       {"samples_per_s", rate},
       {"peak_rss_mib", peakRssMiB()}},
      fmt::format("training ({}): {:.0f} samples/s; peak RSS {:.0f} MiB",
                  r.config.empty() ? "default config" : "grid-default.json", rate, peakRssMiB()));
}

void benchScaling(const Context& ctx, Reporter& out) {
  auto p = loadPlanner(ctx, 1);
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  std::string line = "p50 by scene size:";
  for (int objects : {30, 70, 150, 300, 500}) {
    datagen::SceneOptions so;
    so.objects = objects;
    engine::Rng rng(static_cast<std::uint64_t>(objects));
    auto bp = datagen::generateScene(so, rng);
    auto db = storage::Store::open((ctx.tmp / fmt::format("scale-{}.db", objects)).string());
    auto sc = db->createScene("scale", bp);
    auto ep = db->createEpisode({.scene = sc}, startOf(bp));
    randomWalk(*db, ep, 100, 5, false);
    std::vector<double> snap, step, loop, apply;
    for (int i = 0; i < 50; ++i) {
      auto t0 = Clock::now();
      auto w = db->snapshot(ep, 100);
      snap.push_back(micros(t0, Clock::now()));
    }
    auto w = db->current(ep);
    const auto text = benchInstruction(bp);
    for (int i = 0; i < 5; ++i) p->predict(w, text);
    for (int i = 0; i < 50; ++i) {
      auto t0 = Clock::now();
      p->predict(w, text);
      step.push_back(micros(t0, Clock::now()));
    }
    planner::LoopOptions lo;
    lo.max_steps = 5;
    lo.detect_loops = false;
    for (int i = 0; i < 11; ++i) {
      auto e2 = db->createEpisode({.scene = sc, .instruction = text}, startOf(bp));
      auto t0 = Clock::now();
      auto r = planner::runLoop(*db, e2, *p, text, lo);
      if (i > 0)
        loop.push_back(micros(t0, Clock::now()) / std::max<std::size_t>(1, r.steps.size()));
    }
    // apply + commit: moves between large objects on a fresh episode.
    auto e3 = db->createEpisode({.scene = sc}, startOf(bp));
    std::vector<engine::NodeId> larges;
    for (const auto& n : bp.nodes())
      if (n.type == engine::node_type::kLarge) larges.push_back(n.id);
    for (int i = 0; i < 100; ++i) {
      auto cur = db->current(e3);
      auto s = engine::makeSubtask(cur, engine::Action::kMove,
                                   larges[static_cast<std::size_t>(i) % larges.size()]);
      auto t0 = Clock::now();
      db->applySubtask(e3, s);
      apply.push_back(micros(t0, Clock::now()));
    }
    auto sn = summarize(snap), st = summarize(step), lp = summarize(loop), ap = summarize(apply);
    rows.push_back({{"objects", objects},
                    {"nodes", bp.nodes().size()},
                    {"snapshot_us", sn.p50_us},
                    {"apply_commit_us", ap.p50_us},
                    {"plan_step_ms", st.p50_us / 1e3},
                    {"loop_step_ms", lp.p50_us / 1e3}});
    line += fmt::format(
        " | {} obj ({} nodes): snapshot {:.0f} us, apply {:.0f} us, step {:.2f} ms, "
        "loop step {:.2f} ms",
        objects, bp.nodes().size(), sn.p50_us, ap.p50_us, st.p50_us / 1e3, lp.p50_us / 1e3);
  }
  out.report("scaling", {{"sizes", rows}, {"peak_rss_mib", peakRssMiB()}}, line);
}

// serve's plan_step on an episode: StepDecoder::resume from the history, the
// latest stage, one prediction and the decoder's choice; and its parts.
struct StepParts {
  Stats total, resume, current, predict;
};
StepParts servePlanStep(const planner::Planner& p, storage::Store& db, storage::EpisodeId ep,
                        const std::string& text) {
  std::vector<double> total, resume, current, predict;
  for (int i = 0; i < 60; ++i) {
    auto t0 = Clock::now();
    planner::StepDecoder decoder(engine::profile("grid"));
    decoder.resume(db, ep);
    auto t1 = Clock::now();
    auto w = db.current(ep);
    auto t2 = Clock::now();
    auto pred = p.predict(w, text);
    auto t3 = Clock::now();
    auto c = decoder.choose(pred, w);
    (void)c;
    if (i < 10) continue;  // the first ones warm the caches
    total.push_back(micros(t0, Clock::now()));
    resume.push_back(micros(t0, t1));
    current.push_back(micros(t1, t2));
    predict.push_back(micros(t2, t3));
  }
  return {summarize(total), summarize(resume), summarize(current), summarize(predict)};
}

void benchPlanHistory(const Context& ctx, Reporter& out) {
  auto p = loadPlanner(ctx, 1);
  auto bp = benchBlueprint(ctx);
  auto db = storage::Store::open((ctx.tmp / "history.db").string());
  auto sc = db->createScene("bench", bp);
  const auto text = benchInstruction(bp);
  const int long_stages = std::max(ctx.stages, 100000);
  auto short_ep = db->createEpisode({.scene = sc, .instruction = text}, startOf(bp));
  randomWalk(*db, short_ep, 10, 21, false);
  auto long_ep = db->createEpisode({.scene = sc, .instruction = text}, startOf(bp));
  auto t0 = Clock::now();
  randomWalk(*db, long_ep, long_stages, 22, false);
  const double build_s = micros(t0, Clock::now()) / 1e6;
  // The moves since the last non-move subtask: what resume reads back.
  auto leg = [&](storage::EpisodeId ep) {
    const auto last = db->latestStage(ep);
    auto st = db->stages(ep, last > 1000 ? last - 1000 : 0, last);
    int n = 0;
    for (std::size_t i = st.size(); i-- > 1; ++n)
      if (!st[i - 1].subtask || st[i - 1].subtask->action != engine::Action::kMove) break;
    return n;
  };
  auto a = servePlanStep(*p, *db, short_ep, text);
  auto b = servePlanStep(*p, *db, long_ep, text);
  const double ratio = b.total.p50_us / std::max(1.0, a.total.p50_us);
  auto parts = [](const StepParts& x) {
    return nlohmann::ordered_json{{"total", toJson(x.total)},
                                  {"resume_p50_us", x.resume.p50_us},
                                  {"current_p50_us", x.current.p50_us},
                                  {"predict_p50_us", x.predict.p50_us}};
  };
  out.report("plan_history",
             {{"short_stage", db->latestStage(short_ep)},
              {"long_stage", db->latestStage(long_ep)},
              {"short", parts(a)},
              {"long", parts(b)},
              {"ratio_p50", ratio},
              {"short_leg", leg(short_ep)},
              {"long_leg", leg(long_ep)},
              {"build_s", build_s}},
             fmt::format("serve plan_step p50: stage {} {:.2f} ms, stage {} {:.2f} ms ({:.2f}x; "
                         "target within 2x; legs of {} / {} moves); of which resume {:.0f} / "
                         "{:.0f} us, latest stage "
                         "{:.0f} / {:.0f} us, prediction {:.2f} / {:.2f} ms",
                         db->latestStage(short_ep), a.total.p50_us / 1e3, db->latestStage(long_ep),
                         b.total.p50_us / 1e3, ratio, leg(short_ep), leg(long_ep), a.resume.p50_us,
                         b.resume.p50_us, a.current.p50_us, b.current.p50_us,
                         a.predict.p50_us / 1e3, b.predict.p50_us / 1e3));
}

// A scene of `total` nodes: floor, 20 rooms, 50 large objects per room, the
// rest small objects spread over the large ones.
engine::SceneGraph bigScene(int total) {
  engine::SceneGraph g;
  auto node = [&](engine::NodeId id, std::string_view type, std::string label) {
    engine::Node n;
    n.id = id;
    n.type = std::string(type);
    n.label = std::move(label);
    g.addNode(std::move(n));
  };
  engine::EdgeId e = 0;
  auto in = [&](engine::NodeId container, engine::NodeId x) {
    g.addEdge({e++, "in", container, x, ""});
  };
  node(0, engine::node_type::kFloor, "");
  engine::NodeId id = 1;
  std::vector<engine::NodeId> larges;
  for (int r = 0; r < 20 && id < total; ++r) {
    const engine::NodeId room = id++;
    node(room, engine::node_type::kRoom, fmt::format("room {}", r));
    in(0, room);
    for (int l = 0; l < 50 && id < total; ++l, ++id) {
      node(id, engine::node_type::kLarge, "table");
      in(room, id);
      larges.push_back(id);
    }
  }
  for (std::size_t i = 0; id < total; ++id, ++i) {
    node(id, engine::node_type::kSmall, "cup");
    in(larges[i % larges.size()], id);
  }
  return g;
}

void benchBigScene(const Context& ctx, Reporter& out) {
  auto p = loadPlanner(ctx, 1);
  const std::size_t cap = planner::PlannerOptions{}.max_nodes;
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  std::string line;
  // A scene at the cap, one four times the cap (read whole without it), and one
  // far over it.
  for (int total : {static_cast<int>(cap), 4000, 20000}) {
    auto g = bigScene(total);
    auto w = engine::startWorld(g, 2);  // near the first large object (node 1 is a room)
    auto t0 = Clock::now();
    std::string answer;
    try {
      p->predict(w, "bring the cup to the table");
      answer = "planned";
    } catch (const engine::Error& err) {
      answer = fmt::format("{}: {}", engine::codeName(err.code()), err.what());
    }
    const double ms = micros(t0, Clock::now()) / 1e3;
    rows.push_back({{"nodes", g.nodes().size()},
                    {"answer", answer},
                    {"ms", ms},
                    {"peak_rss_mib", peakRssMiB()}});
    line +=
        fmt::format("{}{} nodes: {} after {:.1f} ms, peak RSS {:.0f} MiB", line.empty() ? "" : "; ",
                    g.nodes().size(), answer.substr(0, answer.find(';')), ms, peakRssMiB());
  }
  out.report("big_scene", {{"max_nodes", cap}, {"scenes", rows}}, line);
}

}  // namespace
}  // namespace sgdb::cli::bench

SGDB_BENCH(encode, sgdb::cli::bench::benchEncode)
SGDB_BENCH(plan_step, sgdb::cli::bench::benchPlanStep)
SGDB_BENCH(plan_batch, sgdb::cli::bench::benchPlanBatch)
SGDB_BENCH(closed_loop, sgdb::cli::bench::benchClosedLoop)
SGDB_BENCH(plan_search, sgdb::cli::bench::benchPlanSearch)
SGDB_BENCH(train, sgdb::cli::bench::benchTrain)
SGDB_BENCH(scaling, sgdb::cli::bench::benchScaling)
SGDB_BENCH(plan_history, sgdb::cli::bench::benchPlanHistory)
SGDB_BENCH(big_scene, sgdb::cli::bench::benchBigScene)
