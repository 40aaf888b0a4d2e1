// Training, evaluation and the Planner facade, end to end on a small generated
// GRID-layout dataset (seconds): split by task, schedule, reproducibility,
// resume, accuracy well above chance, metrics, planning with masking.
#include <doctest/doctest.h>

#include <cstdlib>

#include <torch/torch.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/error.h"
#include "planner/checkpoint.h"
#include "planner/closed_loop.h"
#include "planner/closed_loop_eval.h"
#include "planner/embedding_cache.h"
#include "planner/evaluate.h"
#include "planner/planner.h"
#include "planner/train.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

namespace sgdb::planner {
namespace {

using testing::mkTask;

// 30 "go to X" tasks (6 targets x 5 phrasings) and 10 "pick up X" tasks over the tiny scene.
std::vector<engine::Task> generatedTasks() {
  struct Target {
    const char* words;
    const char* label;
    int id;
  };
  const Target go[] = {{"white table in the kitchen", "table", 2},
                       {"brown cabinet", "cabinet", 3},
                       {"white table in the bedroom", "table", 8},
                       {"black drawer", "drawer", 9},
                       {"red apple", "apple", 5},
                       {"yellow mug", "mug", 6}};
  const char* go_t[] = {"Go to the {}.", "Please walk over to the {}.", "Move to the {} now.",
                        "Can you approach the {}?", "Head to the {}."};
  const Target pick[] = {{"red apple", "apple", 5}, {"yellow mug", "mug", 6}};
  const char* pick_t[] = {"Pick up the {}.", "Grab the {}.", "Please take the {}.",
                          "Could you get the {}?", "Fetch the {}."};
  std::vector<engine::Task> tasks;
  std::int64_t id = 0;
  for (const auto& t : go)
    for (const char* tmpl : go_t)
      tasks.push_back(mkTask(id++, "move_finish", fmt::format(fmt::runtime(tmpl), t.words),
                             {fmt::format("move {} {}", t.label, t.id), "finish floor 0"}));
  for (const auto& t : pick)
    for (const char* tmpl : pick_t)
      tasks.push_back(mkTask(id++, "move_pick_finish", fmt::format(fmt::runtime(tmpl), t.words),
                             {fmt::format("move {} {}", t.label, t.id),
                              fmt::format("pick {} {}", t.label, t.id), "finish floor 0"}));
  return tasks;
}

// A small network and a fast schedule for the generated data.
void smallSetup(TrainConfig& c) {
  c.encoder.kind = "hashing";
  c.encoder.hashing_dim = 100;
  c.model.d_model = 32;
  c.model.nhead = 4;
  c.model.num_encoder_layers = 2;
  c.model.num_decoder_layers = 2;
  c.model.dim_feedforward = 64;
  c.model.enhancer_layers = 2;
  c.model.enhancer_heads = 4;
  c.model.gat_hidden = 64;
  c.model.gat_out = 32;
  c.epochs = 80;
  c.batch_size = 8;
  c.max_lr = 5e-3;
  c.reg_scale = 0;
  c.threads = 1;
  // The shipped model's token layout (planner/models/grid-default.json).
  c.model.node_fields = 3;
  c.model.mention_profiles = true;
  c.model.gat_skip = true;
  c.model.skip_blank = true;
  c.model.small_object_operations = false;
  // SGDB_TRAIN_TEST_SEED=N re-runs the training tests with another seed (robustness checks).
  if (const char* seed = std::getenv("SGDB_TRAIN_TEST_SEED"))
    c.seed = std::strtoull(seed, nullptr, 10);
}

TrainOptions options(const testing::TempDir& tmp, const std::string& out) {
  TrainOptions o;
  o.data = {tmp / "data"};
  o.out = tmp / out;
  o.progress = false;
  static std::ostringstream sink;
  o.log = &sink;
  o.adjust = smallSetup;
  return o;
}

TEST_CASE("seededPermutation, splitTasks, oneCycleLr") {
  auto p = seededPermutation(50, 7);
  CHECK(p == seededPermutation(50, 7));
  CHECK(p != seededPermutation(50, 8));
  CHECK(std::set<std::size_t>(p.begin(), p.end()).size() == 50);

  std::vector<std::int64_t> keys;
  for (int t = 0; t < 100; ++t)
    for (int s = 0; s < 1 + t % 4; ++s) keys.push_back(t);  // several stages per task
  auto [tr, va] = splitTasks(keys, 0.2, 3);
  CHECK(va.size() == 20);
  CHECK(tr.size() == 80);
  std::set<std::int64_t> all(tr.begin(), tr.end());
  for (auto k : va) CHECK(all.insert(k).second);  // disjoint
  CHECK(all.size() == 100);
  CHECK(splitTasks(keys, 0.2, 3).second == va);
  CHECK(splitTasks(keys, 0.2, 4).second != va);
  CHECK(splitTasks({1, 2}, 0.01, 0).second.size() == 1);

  TrainConfig c;
  const std::int64_t total = 1000;
  CHECK(oneCycleLr(c, 0, total) == doctest::Approx(c.max_lr / c.div_factor));
  CHECK(oneCycleLr(c, 299, total) == doctest::Approx(c.max_lr));
  CHECK(oneCycleLr(c, 999, total) == doctest::Approx(c.max_lr / c.div_factor / c.final_div_factor));
  CHECK(oneCycleLr(c, 150, total) < c.max_lr);
  CHECK(oneCycleLr(c, 600, total) < oneCycleLr(c, 400, total));

  auto j = TrainConfig::fromJson(
      R"({"epochs": 3, "model": {"use_gat": false}, "encoder": {"kind": "hashing"}})");
  CHECK(j.epochs == 3);
  CHECK(j.model.variant() == "no-gat");
  CHECK(TrainConfig::fromJson(j.toJson()).toJson() == j.toJson());
  CHECK_THROWS_AS(TrainConfig::fromJson(R"({"epoch": 3})"), engine::Error);
  CHECK_THROWS_AS(TrainConfig::fromJson(R"({"batch_size": 1})"), engine::Error);
  // Each bad config is an invalid-argument error naming the config and the key.
  auto message = [](const char* text) -> std::string {
    try {
      TrainConfig::fromJson(text);
    } catch (const engine::Error& e) {
      CHECK(e.code() == engine::Code::kInvalidArgument);
      return e.what();
    }
    return "(no error)";
  };
  CHECK(message(R"({"epoch": 3})").find("train config: unknown key 'epoch'") != std::string::npos);
  CHECK(message(R"({"epochs": "3"})").find("train config: key 'epochs' has the wrong type") !=
        std::string::npos);
  CHECK(message(R"({"epochs": 3)").find("train config: bad JSON") != std::string::npos);
  CHECK(message("[1]").find("train config: not a JSON object") != std::string::npos);
  CHECK(message(R"({"encoder": {"kind": "glove", "dim": 3}})")
            .find("train config: encoder: unknown key 'dim'") != std::string::npos);
  CHECK(message(R"({"encoder": {"path": 7}})")
            .find("train config: encoder: key 'path' has the wrong type") != std::string::npos);
  CHECK(message(R"({"model": {"d_modle": 64}})").find("model config: unknown key 'd_modle'") !=
        std::string::npos);
  CHECK(message(R"({"model": {"d_model": "64"}})")
            .find("model config: key 'd_model' has the wrong type") != std::string::npos);
}

TEST_CASE("train + evaluate + plan end to end on generated data") {
  testing::TempDir tmp;
  auto tasks = generatedTasks();
  testing::writeTinyDataset(tmp / "data", 1, tasks);

  auto o = options(tmp, "m.pt");
  TrainResult r = train(o);
  CHECK(r.train_tasks + r.val_tasks == static_cast<std::int64_t>(tasks.size()));
  CHECK(r.val_tasks == 8);
  CHECK(r.train_samples + r.val_samples == 30 * 2 + 10 * 3);
  REQUIRE(r.epochs.size() == 80);
  CHECK(r.epochs.back().loss < 0.5 * r.epochs.front().loss);
  // Always answering the most common subtask scores at most 40/90 here; chance
  // over (action, object) far less.  The model must be clearly better on the
  // held-out tasks.
  CHECK(r.epochs.back().val_subtask_acc >= 0.75);
  CHECK(r.epochs.back().val_object_acc >= 0.6);

  // Evaluate: metrics consistent with per-sample outcomes.
  EvalOptions eo;
  eo.model = (tmp / "m.pt").string();
  eo.datasets = {tmp / "data"};
  eo.threads = 1;
  EvalReport rep = evaluate(eo);
  CHECK(rep.all.samples == 90);
  CHECK(rep.all.tasks == 40);
  CHECK(rep.all.subtask_acc <= rep.all.action_acc);
  CHECK(rep.all.task_acc <= rep.all.subtask_acc + 1e-9);
  CHECK(rep.all.subtask_acc > 0.75);
  CHECK(rep.by_length.size() == 2);
  CHECK(rep.by_length.at(2).tasks == 30);
  CHECK(rep.by_type.at("move_pick_finish").tasks == 10);
  CHECK(rep.samples_per_s > 0);
  CHECK(!rep.model.empty());
  eo.variant = "no-gat";
  CHECK_THROWS_AS(evaluate(eo), engine::Error);

  // The facade: scores, argmax, feasible choice.
  PlannerOptions po;
  po.model = (tmp / "m.pt").string();
  auto planner = Planner::load(po);
  CHECK(planner->info().variant == "full");
  auto w = testing::tinyWorld();
  Prediction p = planner->predict(w, "Grab the yellow mug.");
  CHECK(p.object_scores.size() == w.scene.nodes().size());
  double total = 0;
  for (auto& [id, s] : p.object_scores) total += std::exp(s);
  CHECK(total == doctest::Approx(1.0).epsilon(1e-3));
  double atotal = 0;
  for (float s : p.action_scores) atotal += std::exp(s);
  CHECK(atotal == doctest::Approx(1.0).epsilon(1e-3));
  CHECK(p.subtask.str() == "move mug 6");
  const auto& prof = engine::profile("grid");
  auto best = bestFeasible(p, w, prof);
  REQUIRE(best.has_value());
  CHECK(prof.violations(w, *best).empty());
  auto batch =
      planner->predictBatch({{&w, "Grab the yellow mug."}, {&w, "Go to the black drawer."}});
  REQUIRE(batch.size() == 2);
  CHECK(batch[0].subtask == p.subtask);
  CHECK(batch[0].action_scores[0] == doctest::Approx(p.action_scores[0]).epsilon(1e-4));
  CHECK(batch[1].subtask.str() == "move drawer 9");

  // The closed loop: plan, apply, record, until finish; every stage stored.
  {
    auto store = storage::Store::open((tmp / "loop.db").string());
    auto sc = store->createScene("tiny", testing::tinyBlueprint());
    auto ep = store->createEpisode({.scene = sc, .instruction = "Grab the yellow mug."},
                                   testing::tinyWorld());
    std::vector<std::string> seen;
    LoopOptions lo;
    lo.on_step = [&](const LoopStep& st) { seen.push_back(st.subtask.str()); };
    LoopResult lr = runLoop(*store, ep, *planner, "Grab the yellow mug.", lo);
    CHECK(lr.finished);
    CHECK(lr.reason == StopReason::kFinished);
    REQUIRE(lr.steps.size() == 3);
    CHECK(lr.steps[0].subtask.str() == "move mug 6");
    CHECK(lr.steps[1].subtask.str() == "pick mug 6");
    CHECK(lr.steps[2].subtask.action == engine::Action::kFinish);
    CHECK(seen.size() == 3);
    // Stages 0, 1, 2; the subtask executed at each is recorded with it (finish at 2).
    CHECK(store->latestStage(ep) == 2);
    CHECK(store->episode(ep).finished);
    auto stages = store->stages(ep);
    REQUIRE(stages.size() == 3);
    CHECK(stages[0].subtask->str() == "move mug 6");
    CHECK(stages[1].subtask->str() == "pick mug 6");
    CHECK(stages[2].subtask->action == engine::Action::kFinish);
    CHECK(store->current(ep).robot.slot(engine::Slot::kHeld).label == "mug");
    auto lj = nlohmann::json::parse(lr.json());
    CHECK(lj["finished"] == true);
    CHECK(lj["subtasks"].size() == 3);
    // Every emitted subtask is executable; a finished episode refuses another loop.
    CHECK_THROWS_AS(runLoop(*store, ep, *planner, "Grab the yellow mug."), engine::Error);
    // A step limit stops a plan with a clear reason.
    auto ep2 = store->createEpisode({.scene = sc, .instruction = "Grab the yellow mug."},
                                    testing::tinyWorld());
    LoopOptions one;
    one.max_steps = 1;
    LoopResult cut = runLoop(*store, ep2, *planner, "Grab the yellow mug.", one);
    CHECK_FALSE(cut.finished);
    CHECK(cut.reason == StopReason::kStepLimit);
    CHECK(cut.steps.size() == 1);
    CHECK(store->latestStage(ep2) == 1);
    // An observed change between steps: planning continues from the observation.
    auto w = store->current(ep2);
    engine::apply(w, engine::Subtask::parse("pick mug 6"), engine::profile("grid"),
                  {.check_preconditions = false});
    store->observe(ep2, w);
    LoopResult after = runLoop(*store, ep2, *planner, "Grab the yellow mug.");
    CHECK(after.finished);
    REQUIRE_FALSE(after.steps.empty());
    CHECK(after.steps.front().subtask.action == engine::Action::kFinish);

    // Closed-loop evaluation over the data set: goal states, not subtask matches.
    ClosedLoopRequest cr;
    cr.datasets = {(tmp / "data").string()};
    std::vector<ClosedLoopFailure> failures;
    cr.on_failure = [&](const ClosedLoopFailure& f) { failures.push_back(f); };
    const ClosedLoopReport rep = runClosedLoopEvaluation(*planner, cr);
    CHECK(rep.all.tasks == 40);
    CHECK(rep.all.successRate() >= 0.75);
    CHECK(rep.all.success <= rep.finished);
    CHECK(rep.by_length.count(3) == 1);
    // One failure record per failed task, naming what was expected and planned.
    CHECK(static_cast<std::int64_t>(failures.size()) == rep.all.tasks - rep.all.success);
    for (const auto& f : failures) {
      CHECK_FALSE(f.instruction.empty());
      CHECK_FALSE(f.expected.empty());
      CHECK(f.expected != f.planned);
      CHECK((!f.finished || !f.why.empty()));
    }
  }

  // With a persistent embedding store: the same predictions, and the store is filled.
  {
    auto mem = std::make_shared<MemoryEmbeddingStore>();
    PlannerOptions pe = po;
    pe.embedding_store = mem;
    auto cached = Planner::load(pe);
    auto q = cached->predict(w, "Grab the yellow mug.");
    CHECK(q.subtask == p.subtask);
    CHECK(q.action_scores[0] == doctest::Approx(p.action_scores[0]).epsilon(1e-5));
    CHECK(mem->size() > w.scene.nodes().size());
    const auto filled = mem->size();
    Planner::load(pe)->predict(w, "Grab the yellow mug.");  // a second run reads the store
    CHECK(mem->size() == filled);
  }

  PlannerOptions missing;
  missing.model = (tmp / "nope.pt").string();
  try {
    Planner::load(missing);
    FAIL("no throw");
  } catch (const engine::Error& e) {
    CHECK(e.code() == engine::Code::kNotFound);
    CHECK(std::string(e.what()).find("nope.pt") != std::string::npos);
  }
}

TEST_CASE("train: reproducible with a seed, resume continues exactly") {
  testing::TempDir tmp;
  testing::writeTinyDataset(tmp / "data", 1, generatedTasks());
  auto shortRun = [](TrainConfig& c) {
    smallSetup(c);
    c.epochs = 3;
    c.model.gat_hidden = 16;
    c.model.gat_out = 16;
  };
  auto a = options(tmp, "a.pt");
  a.adjust = shortRun;
  auto b = options(tmp, "b.pt");
  b.adjust = shortRun;
  auto ra = train(a);
  auto rb = train(b);
  CHECK(ra.epochs.back().loss == rb.epochs.back().loss);

  // Interrupted after 2 of 3 epochs, then resumed.
  auto c = options(tmp, "c.pt");
  c.adjust = shortRun;
  c.stop_after = 2;
  train(c);
  CHECK(readCheckpointMeta(tmp / "c.pt").epoch == 2);
  auto d = options(tmp, "c.pt");
  d.adjust = nullptr;
  d.resume = tmp / "c.pt";
  auto rd = train(d);
  REQUIRE(rd.epochs.size() == 1);
  CHECK(rd.epochs.back().epoch == 3);

  GridNet na = loadCheckpoint(tmp / "a.pt"), nc = loadCheckpoint(tmp / "c.pt");
  auto pa = na->named_parameters(), pc = nc->named_parameters();
  REQUIRE(pa.size() == pc.size());
  for (const auto& item : pa) {
    CAPTURE(item.key());
    CHECK(torch::allclose(item.value(), pc[item.key()], 1e-6, 1e-6));
  }

  // A different seed gives a different model.
  auto e = options(tmp, "e.pt");
  e.adjust = shortRun;
  e.seed = 5;
  CHECK(train(e).epochs.back().loss != ra.epochs.back().loss);
}

TEST_CASE("eval's by_reference classes: how the object differs from its look-alikes") {
  // tiny: white tables 2 (kitchen) and 8 (bedroom) share label and colour;
  // the apple is the only apple; add a red table to make label-only sharing.
  planner::Sample s;
  s.world = testing::tinyWorld();
  s.task_key = 1;
  s.target = engine::Subtask::parse("move table 8");
  CHECK(planner::referenceClass(s) == "shared label and colour");
  s.target = engine::Subtask::parse("pick apple 5");
  CHECK(planner::referenceClass(s) == "unique label");
  s.target = engine::Subtask::parse("finish floor 0");
  CHECK(planner::referenceClass(s).empty());
  s.target = engine::Subtask::parse("move shelf 99");  // not in the stage
  CHECK(planner::referenceClass(s).empty());
  planner::Sample red = s;
  engine::Node t = red.world.scene.getNode(8);
  t.color = "red";
  red.world.scene.replaceNode(t);
  red.target = engine::Subtask::parse("move table 8");
  red.task_key = 2;
  CHECK(planner::referenceClass(red) == "shared label");
  // aggregate() counts each class; finish samples are left out.
  std::vector<planner::Sample> samples = {red, s};
  samples[1].target = engine::Subtask::parse("pick apple 5");
  planner::SampleOutcome right, wrong;
  right.action_ok = right.object_ok = right.subtask_ok = true;
  auto r = planner::aggregate(samples, {wrong, right});
  REQUIRE(r.by_reference.size() == 2);
  CHECK(r.by_reference.at("shared label").samples == 1);
  CHECK(r.by_reference.at("shared label").subtask_acc == 0.0);
  CHECK(r.by_reference.at("unique label").subtask_acc == 1.0);
}

}  // namespace
}  // namespace sgdb::planner
