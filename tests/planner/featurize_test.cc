// Featurisation: node sentences, the embedding cache, tensors and masks, GRID loading.
#include <doctest/doctest.h>

#include <algorithm>

#include <torch/torch.h>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "planner/featurize.h"
#include "planner/text_encoder.h"
#include "storage/grid_io.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

namespace sgdb::planner {
namespace {

std::unique_ptr<TextEncoder> hashing(int dim = 16) {
  EncoderOptions o;
  o.kind = "hashing";
  o.hashing_dim = dim;
  return makeEncoder(o);
}

TEST_CASE("nodeSentence / slotSentence describe type, attributes, containment and room") {
  auto w = testing::tinyWorld();
  const auto& g = w.scene;
  CHECK(nodeSentence(g, g.getNode(0)) == "floor");
  CHECK(nodeSentence(g, g.getNode(1)) == "room kitchen");
  CHECK(nodeSentence(g, g.getNode(2)) == "large object white table in kitchen can place to");
  CHECK(nodeSentence(g, g.getNode(6)) ==
        "small object yellow mug in white table in kitchen can pick pour to");
  CHECK(nodeSentence(g, g.getNode(3)) ==
        "large object brown cabinet in kitchen can place to revolute open revolute close state "
        "revolute close");
  // The two white tables differ by their room.
  CHECK(nodeSentence(g, g.getNode(2)) != nodeSentence(g, g.getNode(8)));
  CHECK(nodeSentence(g, g.getNode(8)).find("bedroom") != std::string::npos);

  CHECK(slotSentence(w.robot, engine::Slot::kRobot) == "robot");
  CHECK(slotSentence(w.robot, engine::Slot::kNear) == "near large object white table can place to");
  CHECK(slotSentence(w.robot, engine::Slot::kHeld) == "holding nothing");
  CHECK(slotSentence(w.robot, engine::Slot::kRoom) == "in room kitchen");

  // After pick: the scene node is blank, the held slot names the object.
  const auto& p = engine::profile("grid");
  engine::apply(w, engine::Subtask::parse("move apple 5"), p);
  engine::apply(w, engine::Subtask::parse("pick apple 5"), p);
  CHECK(nodeSentence(w.scene, w.scene.getNode(5)) == "empty");
  CHECK(slotSentence(w.robot, engine::Slot::kHeld) == "holding small object red apple can pick");
  // After place_to: the new node sits in the target (placed-edge direction).
  engine::apply(w, engine::Subtask::parse("move table 8"), p);
  engine::apply(w, engine::Subtask::parse("place_to table 8"), p);
  const auto& placed = w.scene.nodes().back();
  CHECK(nodeSentence(w.scene, placed) == "small object red apple in white table in bedroom");
}

TEST_CASE("featurize: shapes, adjacency, targets, cache reuse") {
  auto enc = hashing(16);
  EmbeddingCache cache(*enc);
  auto w = testing::tinyWorld();
  auto f = featurize(w, "Put the red apple on the table in the bedroom.", cache);
  const auto n = static_cast<std::int64_t>(w.scene.nodes().size());
  CHECK(f.scene.sizes() == torch::IntArrayRef({n, 16}));
  CHECK(f.robot.sizes() == torch::IntArrayRef({4, 16}));
  CHECK(f.instr.sizes() == torch::IntArrayRef({16}));
  CHECK(f.words.size(0) == static_cast<std::int64_t>(
                               tokenize("Put the red apple on the table in the bedroom.").size()));
  CHECK(f.node_ids.size() == static_cast<std::size_t>(n));
  // Symmetric, self loops, one edge per `in` edge.
  CHECK(torch::equal(f.scene_adj, f.scene_adj.t()));
  CHECK(f.scene_adj.diagonal().all().item<bool>());
  CHECK(f.scene_adj.sum().item<std::int64_t>() ==
        n + 2 * static_cast<std::int64_t>(w.scene.edges().size()));
  CHECK(f.scene_adj[2][6].item<bool>());
  CHECK_FALSE(f.scene_adj[2][10].item<bool>());
  // The embedding of a node equals the encoder's sentence embedding.
  auto e = enc->encode(nodeSentence(w.scene, w.scene.getNode(6))).sentence;
  CHECK(torch::allclose(f.scene[6], torch::from_blob(e.data(), {16}).clone()));

  CHECK(setTarget(f, engine::Subtask::parse("pick mug 6")));
  CHECK(f.action == static_cast<std::int64_t>(engine::Action::kPick));
  CHECK(f.object == 6);
  CHECK_FALSE(setTarget(f, engine::Subtask::parse("pick ghost 99")));
  CHECK(f.object == -1);

  // A second step of the same world encodes nothing new; changing one node
  // re-encodes only that node's sentence.
  const auto misses = cache.misses();
  featurize(w, "Put the red apple on the table in the bedroom.", cache);
  CHECK(cache.misses() == misses);
  auto w2 = w;
  engine::Node mug = w2.scene.getNode(6);
  mug.color = "purple";
  w2.scene.replaceNode(mug);
  featurize(w2, "Put the red apple on the table in the bedroom.", cache);
  CHECK(cache.misses() == misses + 1);

  // Instruction truncation and an empty instruction.
  FeaturizeOptions fo;
  fo.max_words = 3;
  CHECK(featurize(w, "one two three four five", cache, fo).words.size(0) == 3);
  auto empty = featurize(w, "", cache);
  CHECK(empty.words.size(0) == 1);

  engine::World none;
  CHECK_THROWS_AS(featurize(none, "x", cache), engine::Error);
}

TEST_CASE("featurize: skip_blank leaves GRID's blank node of a placed object out") {
  auto enc = hashing(16);
  EmbeddingCache cache(*enc);
  auto w = testing::tinyWorld();
  const auto& grid = engine::profile("grid");
  // pick apple 5, then place it on the bedroom table: GRID blanks node 5 and
  // adds the apple as a new node.
  engine::apply(w, engine::Subtask::parse("pick apple 5"), grid, {.check_preconditions = false});
  engine::apply(w, engine::Subtask::parse("place_to table 8"), grid,
                {.check_preconditions = false});
  REQUIRE(w.scene.getNode(5).blank());
  const auto n = static_cast<std::int64_t>(w.scene.nodes().size());
  const std::string text = "Put the red apple on the table in the bedroom.";
  auto all = featurize(w, text, cache);
  CHECK(all.scene.size(0) == n);
  FeaturizeOptions fo;
  fo.skip_blank = true;
  auto f = featurize(w, text, cache, fo);
  CHECK(f.scene.size(0) == n - 1);
  CHECK(f.node_ids.size() == static_cast<std::size_t>(n - 1));
  CHECK(std::find(f.node_ids.begin(), f.node_ids.end(), 5) == f.node_ids.end());
  CHECK(f.scene_adj.size(0) == n - 1);
  // The rows left are the same tokens, and the adjacency follows the ids.
  for (std::size_t r = 0; r < f.node_ids.size(); ++r) {
    auto full_row =
        std::find(all.node_ids.begin(), all.node_ids.end(), f.node_ids[r]) - all.node_ids.begin();
    CHECK(torch::equal(f.scene[static_cast<std::int64_t>(r)], all.scene[full_row]));
  }
  const std::int64_t blank_edges =
      std::count_if(w.scene.edges().begin(), w.scene.edges().end(),
                    [](const engine::Edge& e) { return e.source == 5 || e.target == 5; });
  CHECK(f.scene_adj.sum().item<std::int64_t>() ==
        (n - 1) + 2 * (static_cast<std::int64_t>(w.scene.edges().size()) - blank_edges));
  CHECK(setTarget(f, engine::Subtask::parse("move table 8")));
  CHECK(f.node_ids[static_cast<std::size_t>(f.object)] == 8);
}

TEST_CASE("nodeFields / slotFields split identity, place and status") {
  auto w = testing::tinyWorld();
  const auto& g = w.scene;
  CHECK(nodeFields(g, g.getNode(6)) ==
        FieldSentences{"yellow mug", "in white table in kitchen", "small object can pick pour to"});
  CHECK(nodeFields(g, g.getNode(1)) == FieldSentences{"kitchen", "", "room"});
  CHECK(nodeFields(g, g.getNode(0)) == FieldSentences{"floor", "", "floor"});
  CHECK(slotFields(w.robot, engine::Slot::kRobot) == FieldSentences{"robot", "robot", ""});
  CHECK(slotFields(w.robot, engine::Slot::kNear) ==
        FieldSentences{"white table", "near", "large object can place to"});
  CHECK(slotFields(w.robot, engine::Slot::kHeld) == FieldSentences{"nothing", "holding", ""});
  CHECK(slotFields(w.robot, engine::Slot::kRoom) == FieldSentences{"kitchen", "in room", ""});
  const auto& p = engine::profile("grid");
  engine::apply(w, engine::Subtask::parse("move apple 5"), p);
  engine::apply(w, engine::Subtask::parse("pick apple 5"), p);
  CHECK(nodeFields(w.scene, w.scene.getNode(5)) == FieldSentences{"", "", "empty"});
  CHECK(slotFields(w.robot, engine::Slot::kHeld) ==
        FieldSentences{"red apple", "holding", "small object can pick"});
  // Without small objects' operations: a placed object (GRID writes it without
  // them) reads like any other; large objects keep theirs, states stay.
  CHECK(slotFields(w.robot, engine::Slot::kHeld, false) ==
        FieldSentences{"red apple", "holding", "small object"});
  CHECK(nodeFields(g, g.getNode(6), false) ==
        FieldSentences{"yellow mug", "in white table in kitchen", "small object"});
  CHECK(nodeFields(g, g.getNode(3), false) ==
        FieldSentences{
            "brown cabinet", "in kitchen",
            "large object can place to revolute open revolute close state revolute close"});
  engine::apply(w, engine::Subtask::parse("move table 8"), p);
  engine::apply(w, engine::Subtask::parse("place_to table 8"), p);
  const engine::Node& placed = w.scene.nodes().back();
  REQUIRE(placed.label == "apple");
  CHECK(placed.operations.empty());  // GRID's placed node
  CHECK(nodeFields(w.scene, placed)[2] == "small object");
  // The placed apple's status equals an unmoved object's only without operations.
  CHECK(nodeFields(w.scene, placed, false)[2] == nodeFields(w.scene, w.scene.getNode(7), false)[2]);
  CHECK(nodeFields(w.scene, placed, true)[2] != nodeFields(w.scene, w.scene.getNode(7), true)[2]);
}

TEST_CASE("featurize: three field sentences and mention profiles") {
  auto enc = hashing(16);
  EmbeddingCache cache(*enc);
  auto w = testing::tinyWorld();
  const std::string text = "Take the yellow mug to the brown cabinet.";
  FeaturizeOptions fo;
  fo.node_fields = 3;
  fo.max_words = 12;
  auto f = featurize(w, text, cache, fo);
  const auto n = static_cast<std::int64_t>(w.scene.nodes().size());
  CHECK(f.scene.sizes() == torch::IntArrayRef({n, 48}));
  CHECK(f.robot.sizes() == torch::IntArrayRef({4, 48}));
  auto sent = [&](const std::string& t) {
    auto e = enc->encode(t).sentence;
    return torch::from_blob(e.data(), {16}).clone();
  };
  CHECK(torch::allclose(f.scene[6].narrow(0, 0, 16), sent("yellow mug")));
  CHECK(torch::allclose(f.scene[6].narrow(0, 16, 16), sent("in white table in kitchen")));
  CHECK(torch::allclose(f.scene[6].narrow(0, 32, 16), sent("small object can pick pour to")));

  fo.mention_profiles = true;
  auto m = featurize(w, text, cache, fo);
  CHECK(m.scene.sizes() == torch::IntArrayRef({n, 48 + 24}));
  CHECK(m.robot.sizes() == torch::IntArrayRef({4, 48 + 24}));
  CHECK(torch::equal(m.scene.narrow(1, 0, 48), f.scene));
  // Tokens: take the yellow mug to the brown cabinet . -> "mug" is word 3, "yellow" word 2,
  // "cabinet" word 7, "brown" word 6.  The hashing encoder gives equal words equal vectors.
  auto label = m.scene[6].narrow(0, 48, 12), color = m.scene[6].narrow(0, 60, 12);
  CHECK(label[3].item<float>() == doctest::Approx(1.0).epsilon(1e-4));
  CHECK(color[2].item<float>() == doctest::Approx(1.0).epsilon(1e-4));
  CHECK(label.argmax().item<std::int64_t>() == 3);
  CHECK(m.scene[3].narrow(0, 48, 12).argmax().item<std::int64_t>() == 7);
  CHECK(m.scene[3].narrow(0, 60, 12).argmax().item<std::int64_t>() == 6);
  // Past the instruction's 9 tokens the profile is zero.
  CHECK(label.narrow(0, 9, 3).abs().sum().item<float>() == 0.0f);
  // The robot slot has no profile; the room slot's label is its room.
  CHECK(m.robot[0].narrow(0, 48, 24).abs().sum().item<float>() == 0.0f);
  // A two-word label is matched as a phrase: "dining table" scores 1 where the
  // instruction says "dining table", less where it says only "table".
  auto w2 = w;
  engine::Node dining = w2.scene.getNode(2);
  dining.label = "dining table";
  w2.scene.replaceNode(dining);
  auto t2 = featurize(w2, "Go to the dining table, not the table.", cache, fo);
  auto table = t2.scene[2].narrow(0, 48, 12);  // go to the dining table , not the table .
  CHECK(table[4].item<float>() == doctest::Approx(1.0).epsilon(1e-4));
  CHECK(table[8].item<float>() < 0.9f);
  CHECK(table.argmax().item<std::int64_t>() == 4);
  // The room profile: a third one, for the label of the node's room.  Two white
  // tables, node 2 in the kitchen and node 8 in the bedroom, differ only there.
  fo.room_profile = true;
  const std::string in_bedroom = "Put the mug on the white table in the bedroom.";
  auto r = featurize(w, in_bedroom, cache, fo);
  CHECK(r.scene.sizes() == torch::IntArrayRef({n, 48 + 36}));
  CHECK(r.robot.sizes() == torch::IntArrayRef({4, 48 + 36}));
  auto plain = featurize(w, in_bedroom, cache, [&] {
    auto o = fo;
    o.room_profile = false;
    return o;
  }());
  CHECK(torch::equal(r.scene.narrow(1, 0, 72), plain.scene));  // label and colour as before
  // put the mug on the white table in the bedroom . -> "bedroom" is word 9
  auto room8 = r.scene[8].narrow(0, 72, 12), room2 = r.scene[2].narrow(0, 72, 12);
  CHECK(room8[9].item<float>() == doctest::Approx(1.0).epsilon(1e-4));
  CHECK(room8.argmax().item<std::int64_t>() == 9);
  CHECK(room2[9].item<float>() < 0.9f);
  CHECK(torch::equal(r.scene[2].narrow(0, 48, 24), r.scene[8].narrow(0, 48, 24)));
  // A room node's room is itself; the small objects of the bedroom share its profile.
  CHECK(torch::equal(r.scene[4].narrow(0, 72, 12), room8));
  CHECK(torch::equal(r.scene[10].narrow(0, 72, 12), room8));
  // Robot slots carry no room profile.
  for (int i = 0; i < 4; ++i) CHECK(r.robot[i].narrow(0, 72, 12).abs().sum().item<float>() == 0.0f);
  fo.node_fields = 2;
  CHECK_THROWS_AS(featurize(w, text, cache, fo), engine::Error);
}

TEST_CASE("collate: padding and masks") {
  auto enc = hashing(8);
  EmbeddingCache cache(*enc);
  auto w1 = testing::tinyWorld();
  auto w2 = testing::tinyWorld();
  const auto& p = engine::profile("grid");
  for (auto s : {"move apple 5", "pick apple 5", "move table 8", "place_to table 8"})
    engine::apply(w2, engine::Subtask::parse(s), p);
  auto a = featurize(w1, "go", cache);
  auto b = featurize(w2, "put the apple on the bedroom table", cache);
  const auto na = a.scene.size(0), nb = b.scene.size(0);
  REQUIRE(nb == na + 1);
  Batch batch = collate({&a, &b});
  CHECK(batch.size() == 2);
  CHECK(batch.scene.sizes() == torch::IntArrayRef({2, nb, 8}));
  CHECK(batch.scene_pad[0][na].item<bool>());
  CHECK_FALSE(batch.scene_pad[0][na - 1].item<bool>());
  CHECK_FALSE(batch.scene_pad[1].any().item<bool>());
  CHECK(batch.word_pad[0].sum().item<std::int64_t>() == batch.words.size(1) - 1);
  CHECK(batch.scene[0][na].abs().sum().item<float>() == 0);
  // Padding rows of the adjacency have their self loop only.
  CHECK(batch.scene_adj[0][na].sum().item<std::int64_t>() == 1);
  CHECK(batch.scene_adj[0][na][na].item<bool>());
  CHECK(torch::equal(batch.robot_adj[0], robotAdjacency()));
  CHECK(robotAdjacency().sum().item<std::int64_t>() == 4 + 2 * 4);
  CHECK_THROWS_AS(collate({}), engine::Error);
}

TEST_CASE("loadGridSamples: every (task, stage) of a GRID directory") {
  testing::TempDir tmp;
  auto tasks = testing::tinyTasks();
  testing::writeTinyDataset(tmp.path(), 3, tasks);
  auto samples = loadGridSamples({tmp.path()});
  REQUIRE(samples.size() == tasks[0].subtasks.size() + tasks[1].subtasks.size());
  CHECK(samples[0].scene == 3);
  CHECK(samples[0].task == 0);
  CHECK(samples[0].task_length == 5);
  CHECK(samples[1].stage == 1);
  CHECK(samples[1].target.str() == "pick apple 5");
  CHECK(samples[5].task_key != samples[0].task_key);
  CHECK(samples[5].task_type == "move_RevOpen_pick_RevClose_finish");
  CHECK(samples[0].instruction == tasks[0].instruction);
  CHECK_THROWS_AS(loadGridSamples({tmp / "missing"}), engine::Error);
}

TEST_CASE("loadGridSamples + featurize on the shared GRID scene") {
  SGDB_REQUIRE_GRID_MINI(dir);
  auto samples = loadGridSamples({dir});
  std::size_t expected = 0;
  for (int scene : engine::grid::listScenes(dir))
    for (const auto& t : engine::grid::readTasks(engine::grid::tasksPath(dir, scene)))
      expected += t.subtasks.size();
  CHECK(samples.size() == expected);
  auto enc = hashing(32);
  EmbeddingCache cache(*enc);
  std::size_t with_target = 0;
  for (std::size_t i = 0; i < samples.size(); i += 7) {
    auto f = featurize(samples[i].world, samples[i].instruction, cache);
    CHECK(f.scene.size(0) == static_cast<std::int64_t>(samples[i].world.scene.nodes().size()));
    with_target += setTarget(f, samples[i].target);
  }
  // Every ground-truth object of the authors' data is a node of its stage.
  CHECK(with_target == (samples.size() + 6) / 7);
}

}  // namespace
}  // namespace sgdb::planner

namespace sgdb::planner {
namespace {

TEST_CASE("loadGridSamples reads a GRID directory and the same tasks from an sgdb database") {
  testing::TempDir tmp;
  testing::writeTinyDataset(tmp / "data", 1, testing::tinyTasks());
  {
    auto store = storage::Store::open((tmp / "t.db").string());
    storage::importGrid(*store, tmp / "data");
  }
  auto from_dir = loadGridSamples({tmp / "data"});
  auto from_db = loadGridSamples({tmp / "t.db"});
  REQUIRE(from_dir.size() == 10);
  REQUIRE(from_db.size() == from_dir.size());
  for (std::size_t i = 0; i < from_dir.size(); ++i) {
    CAPTURE(i);
    const auto &a = from_dir[i], &b = from_db[i];
    CHECK(a.task == b.task);
    CHECK(a.stage == b.stage);
    CHECK(a.instruction == b.instruction);
    CHECK(a.task_type == b.task_type);
    CHECK(a.target == b.target);
    CHECK(engine::grid::dumpSceneGraph(a.world.scene) ==
          engine::grid::dumpSceneGraph(b.world.scene));
    CHECK(engine::grid::dumpRobotGraph(a.world.robot) ==
          engine::grid::dumpRobotGraph(b.world.robot));
  }
  CHECK(from_db.front().task_key != from_db.back().task_key);
  // Not a database: a typed error naming the file.
  engine::grid::writeFile(tmp / "junk.db", "not sqlite");
  CHECK_THROWS_AS(loadGridSamples({tmp / "junk.db"}), engine::Error);
}

}  // namespace
}  // namespace sgdb::planner
