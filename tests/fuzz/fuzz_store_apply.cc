// Fuzz target: the store's write path with arbitrary subtasks.  Input: lines,
// each a subtask ("ACTION LABEL ID") optionally prefixed by
//   '!'  apply without checking preconditions (dataset replay mode)
//   '?'  write the updater's own prediction as an observation (observe())
//   '#'  read back an earlier stage: "#N"
// applied to an episode of the tiny scene inside one batch that is rolled
// back at the end of the input (the database stays the same between inputs).
// Oracle: an in-memory World updated with engine::apply alongside.  A failed
// call must throw an input error and change nothing; a successful one must
// leave the store's latest stage equal to the oracle.  Any other exception
// (kStorage, kInternal, std::...) is a bug.
#include <memory>
#include <random>

#include "engine/effects.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/reliability/reliability_util.h"

namespace {

using namespace sgdb;
using engine::Code;

struct Db {
  std::unique_ptr<storage::Store> store = storage::Store::open(":memory:");
  storage::SceneId scene = store->createScene("tiny", testing::tinyBlueprint());
  storage::EpisodeId ep = store->createEpisode({.scene = scene}, testing::tinyWorld());
  engine::World stage0 = store->snapshot(ep, 0);
};
Db& db() {
  static Db d;
  return d;
}

void seeds(fuzz::Seeds& s) {
  for (const auto& t : testing::tinyTasks()) {
    std::string text;
    for (const auto& st : t.subtasks) text += st.str() + "\n";
    s.add("task" + std::to_string(t.id), text);
  }
  // Random executable walks, some with unchecked and observed steps.
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    reliability::Rng rng(seed);
    engine::World w = testing::tinyWorld();
    std::string text;
    for (int i = 0; i < 20; ++i) {
      auto st = reliability::randomSubtask(w, rng);
      engine::apply(w, st, engine::profile("grid"));
      const auto r = rng() % 10;
      text += (r == 0   ? "!"
               : r == 1 ? "?"
               : r == 2 ? "#" + std::to_string(i / 2) + "\n"
                        : "") +
              st.str() + "\n";
    }
    s.add("walk" + std::to_string(seed), text);
  }
  s.add("violations",
        "pick apple 5\nplace_to table 8\nRevOpen drawer 9\nmove floor 0\n"
        "!place_to table 8\n!pick floor 0\nmove apple 5\n!finish floor 0\n"
        "move apple 5\n");
}

constexpr int kMaxSteps = 24;  // lines per input (keeps executions fast)

const std::initializer_list<Code> kInputErrors = {Code::kBadInput, Code::kPrecondition,
                                                  Code::kInvalidArgument, Code::kNotFound};

}  // namespace

SGDB_FUZZ_SEEDS(seeds)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Db& d = db();
  storage::Store& store = *d.store;
  std::string_view text(reinterpret_cast<const char*>(data), size);
  engine::World oracle = d.stage0;
  std::vector<std::string> hashes = {reliability::worldHash(oracle)};
  bool finished = false;
  {
    auto txn = store.beginWrite();
    int steps = 0;
    for (std::size_t pos = 0; pos < text.size() && steps < kMaxSteps; ++steps) {
      std::size_t nl = text.find('\n', pos);
      if (nl == std::string_view::npos) nl = text.size();
      std::string_view line = text.substr(pos, nl - pos);
      pos = nl + 1;
      if (!line.empty() && line[0] == '#') {
        int stage = 0;
        for (char c : line.substr(1))
          if (c >= '0' && c <= '9' && stage < 100000) stage = stage * 10 + (c - '0');
        bool ok = fuzz::guard(
            [&] {
              auto w = store.snapshot(d.ep, stage);
              fuzz::require(stage < static_cast<int>(hashes.size()) &&
                                reliability::worldHash(w) == hashes[stage],
                            "stage " + std::to_string(stage) + " reads back differently");
            },
            {Code::kNotFound});
        fuzz::require(ok == (stage < static_cast<int>(hashes.size())),
                      "stage " + std::to_string(stage) + " existence is wrong");
        continue;
      }
      engine::ApplyOptions opt;
      bool observe = false;
      if (!line.empty() && line[0] == '!') {
        opt.check_preconditions = false;
        line.remove_prefix(1);
      } else if (!line.empty() && line[0] == '?') {
        observe = true;
        line.remove_prefix(1);
      }
      engine::Subtask s;
      if (!fuzz::guard([&] { s = engine::Subtask::parse(line); })) continue;
      const int latest = static_cast<int>(hashes.size()) - 1;
      engine::World next = oracle;
      // kInvalidArgument: a finish not written "finish floor 0".
      bool predicted = fuzz::guard([&] { engine::apply(next, s, engine::profile("grid"), opt); },
                                   {Code::kPrecondition, Code::kInvalidArgument});
      if (observe) {
        if (!predicted) continue;
        fuzz::guard(
            [&] {
              int q = store.observe(d.ep, next);
              fuzz::require(q == latest + 1, "observe wrote the wrong stage");
            },
            {});
        // observe() may give uid-less nodes the uid of the same node before;
        // everything else must be as observed.
        engine::World got = store.current(d.ep);
        fuzz::require(got.scene.sameAs(next.scene) && got.robot.sameAs(next.robot),
                      "the observed stage reads back differently");
        finished = false;
        oracle = got;
        hashes.push_back(reliability::worldHash(oracle));
        continue;
      }
      storage::ApplyResult r;
      bool applied = fuzz::guard([&] { r = store.applySubtask(d.ep, s, opt); }, kInputErrors);
      if (finished) {
        fuzz::require(!applied, "a subtask after finish was accepted");
      } else {
        fuzz::require(applied == predicted, "store and updater disagree on '" + s.str() + "'");
      }
      if (applied) {
        if (s.action == engine::Action::kFinish) {
          finished = true;
          fuzz::require(r.finished && r.stage == latest, "finish wrote a stage");
        } else {
          fuzz::require(r.stage == latest + 1, "applySubtask wrote the wrong stage");
          oracle = next;
          hashes.push_back(reliability::worldHash(oracle));
        }
      }
      fuzz::require(store.latestStage(d.ep) == static_cast<int>(hashes.size()) - 1,
                    "latest stage is wrong after '" + s.str() + "'");
      if (applied || steps % 8 == 0)
        fuzz::require(reliability::worldHash(store.current(d.ep)) == hashes.back(),
                      "the latest stage differs from the updater after '" + s.str() + "'");
    }
    fuzz::require(reliability::worldHash(store.current(d.ep)) == hashes.back(),
                  "the latest stage differs from the updater at the end");
    // txn is rolled back here.
  }
  fuzz::require(store.latestStage(d.ep) == 0, "the rolled-back batch left stages behind");
  fuzz::require(!store.episode(d.ep).finished, "the rolled-back batch left the episode finished");
  return 0;
}
