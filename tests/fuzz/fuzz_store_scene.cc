// Fuzz target: the store with arbitrary scene graphs.  Input: a scene graph
// file (JSON).  When it parses, it becomes a blueprint (createScene), an
// episode starts on it (createEpisode), a few subtasks chosen from the input
// are applied (applySubtask, checked and unchecked), all in one batch that is
// rolled back.  The store must reject what it cannot take with an input
// error, and whatever it accepts must read back exactly (blueprint, stage 0,
// every applied stage against the in-memory updater).
#include <memory>

#include "engine/effects.h"
#include "engine/grid_json.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/reliability/reliability_util.h"

namespace {

using namespace sgdb;
using engine::Code;
namespace grid = engine::grid;
namespace fs = std::filesystem;

storage::Store& store() {
  static std::unique_ptr<storage::Store> s = storage::Store::open(":memory:");
  return *s;
}

void seeds(fuzz::Seeds& s) {
  s.add("tiny.scene_graph.json", grid::dumpSceneGraph(testing::tinyBlueprint()));
  s.add("tiny.stage0.json", grid::dumpSceneGraph(testing::tinyWorld().scene));
  s.add("one-room.json",
        R"({"nodes": [{"id": 0, "type": "floor"}, {"id": 1, "type": "room", "attributes": )"
        R"({"label": "hall"}}, {"id": 2, "type": "large_object", "attributes": {"label": "box", )"
        R"("operation": ["place_to"]}}], "edges": [{"id": 0, "type": "in", "source": 0, )"
        R"("target": 1}, {"id": 1, "type": "in", "source": 1, "target": 2}]})");
  s.link(fs::path(SGDB_SOURCE_DIR) / "examples/data/home/scene.1.scene_graph.json");
  fs::path g = fuzz::gridMini();
  if (g.empty()) return;
  for (int scene : grid::listScenes(g)) {
    s.link(grid::blueprintPath(g, scene));
    s.link(grid::stagePath(g, scene, 0, 2, false));
  }
}

const std::initializer_list<Code> kInputErrors = {Code::kBadInput, Code::kInvalidArgument,
                                                  Code::kPrecondition, Code::kNotFound};

}  // namespace

SGDB_FUZZ_SEEDS(seeds)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  engine::SceneGraph g;
  if (!fuzz::guard([&] { g = grid::parseSceneGraph(text, "fuzz.json"); })) return 0;
  storage::Store& db = store();
  {
    auto txn = db.beginWrite();
    storage::SceneId sc = 0;
    if (!fuzz::guard([&] { sc = db.createScene("fuzz", g); }, kInputErrors)) return 0;
    const engine::SceneGraph& bp = db.blueprint(sc);
    fuzz::require(bp.sameAs(g), "the blueprint reads back differently");
    for (const auto& n : bp.nodes())
      fuzz::require(n.blank() || n.uid != 0, "a blueprint node has no uid");

    // Stage 0: near the first object that can be a start, else nowhere.
    reliability::Rng rng(size);
    for (unsigned char c : text.substr(0, 64)) rng.seed(rng() ^ c);
    engine::World w;
    bool started = false;
    for (const auto& n : bp.nodes())
      if (!started &&
          fuzz::guard([&] { w = engine::startWorld(bp, n.id); }, {Code::kInvalidArgument}))
        started = true;
    if (!started) w = engine::startWorld(bp, std::nullopt);
    storage::EpisodeId ep = 0;
    if (!fuzz::guard([&] { ep = db.createEpisode({.scene = sc}, w); }, kInputErrors)) return 0;
    fuzz::require(reliability::worldHash(db.snapshot(ep, 0)) == reliability::worldHash(w),
                  "stage 0 reads back differently");

    for (int i = 0; i < 8; ++i) {
      engine::Subtask s;
      engine::ApplyOptions opt;
      if (rng() % 4 == 0 && !w.scene.nodes().empty()) {
        // Any action on any node, unchecked (what a dataset replay may do).
        const auto& n = w.scene.nodes()[rng() % w.scene.nodes().size()];
        s = engine::makeSubtask(w, static_cast<engine::Action>(rng() % (engine::kActionCount - 1)),
                                n.id);
        opt.check_preconditions = rng() % 2 == 0;
      } else {
        auto all = reliability::executableSubtasks(w);
        if (all.empty()) break;
        s = all[rng() % all.size()];
      }
      engine::World next = w;
      bool predicted = fuzz::guard([&] { engine::apply(next, s, engine::profile("grid"), opt); },
                                   {Code::kPrecondition});
      // The store also refuses a stage whose new node or edge id is out of range.
      if (predicted) predicted = fuzz::guard([&] { grid::validateSceneGraph(next.scene, "next"); });
      bool applied = fuzz::guard([&] { db.applySubtask(ep, s, opt); }, kInputErrors);
      fuzz::require(applied == predicted, "store and updater disagree on '" + s.str() + "'");
      if (applied) w = next;
      fuzz::require(reliability::worldHash(db.current(ep)) == reliability::worldHash(w),
                    "the latest stage differs from the updater after '" + s.str() + "'");
    }
    // rolled back here
  }
  fuzz::require(db.scenes().empty(), "the rolled-back batch left a scene behind");
  return 0;
}
