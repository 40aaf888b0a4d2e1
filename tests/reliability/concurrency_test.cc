// Concurrency: readers never see a torn stage or a half batch while a writer
// applies subtasks (WAL snapshot isolation), with threads (one Store each)
// and with a second process (sgdb_crash_writer walk).  Every stage a reader
// sees must hash to what the writer's deterministic plan predicts, the latest
// stage a reader sees must be a commit point (the end of a batch), and inside
// one read transaction the episode does not move.
#include <doctest/doctest.h>

#include <signal.h>

#include <atomic>
#include <mutex>
#include <thread>

#include "engine/error.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/reliability/process.h"
#include "tests/reliability/reliability_util.h"
#include "tests/test_util.h"

using namespace sgdb;
using engine::Code;
namespace fs = std::filesystem;

namespace {

// A database with the home scene and one episode at stage 0.
struct Setup {
  testing::TempDir dir;
  fs::path path = dir / "c.db";
  storage::EpisodeId ep = 0;
  engine::World start;
  Setup() {
    auto db = storage::Store::open(path.string());
    auto sc = db->createScene("home", reliability::homeBlueprint());
    reliability::Rng rng(5);
    start = reliability::randomStart(db->blueprint(sc), rng);
    ep = db->createEpisode({.scene = sc, .instruction = "concurrency"}, start);
  }
};

// What the readers found; checked on the main thread.
struct Findings {
  std::atomic<long> reads{0}, reads_while_writing{0}, txn_reads{0}, failures{0};
  std::mutex mu;
  std::string first_failure;
  void fail(const std::string& why) {
    if (failures++ == 0) {
      std::lock_guard<std::mutex> l(mu);
      first_failure = why;
    }
  }
};

// One reader: its own Store; reads until `done`, then once more.
void reader(const fs::path& path, storage::EpisodeId ep, const reliability::Plan& plan,
            const std::atomic<bool>& done, Findings& f, std::uint64_t seed) {
  try {
    auto db = storage::Store::open(path.string());
    reliability::Rng rng(seed);
    bool last_round = false;
    while (!last_round) {
      last_round = done.load();
      const int latest = db->latestStage(ep);
      if (!plan.commit_points.count(latest))
        f.fail("saw stage " + std::to_string(latest) + " as the latest: not a commit point");
      if (latest >= static_cast<int>(plan.hashes.size())) {
        f.fail("saw stage " + std::to_string(latest) + " beyond the plan");
        return;
      }
      if (reliability::worldHash(db->snapshot(ep, latest)) != plan.hashes[latest])
        f.fail("stage " + std::to_string(latest) + " is torn or wrong");
      const int old = static_cast<int>(rng() % static_cast<std::uint64_t>(latest + 1));
      if (reliability::worldHash(db->snapshot(ep, old)) != plan.hashes[old])
        f.fail("older stage " + std::to_string(old) + " changed");
      ++f.reads;
      if (!done.load()) ++f.reads_while_writing;
      // One read transaction: the episode stands still inside it.
      if (rng() % 4 == 0) {
        db->connection().exec("BEGIN");
        const int a = db->latestStage(ep);
        const std::string h1 = reliability::worldHash(db->snapshot(ep, a));
        std::this_thread::sleep_for(std::chrono::microseconds(500));
        const int b = db->latestStage(ep);
        const std::string h2 = reliability::worldHash(db->current(ep));
        db->connection().exec("COMMIT");
        if (a != b || h1 != h2)
          f.fail("the latest stage moved inside a read transaction (" + std::to_string(a) + " -> " +
                 std::to_string(b) + ")");
        if (a < static_cast<int>(plan.hashes.size()) && h1 != plan.hashes[a])
          f.fail("stage " + std::to_string(a) + " wrong inside a read transaction");
        ++f.txn_reads;
      }
    }
  } catch (const std::exception& e) {
    f.fail(std::string("reader error: ") + e.what());
  }
}

void applyPlan(storage::Store& db, storage::EpisodeId ep, const reliability::Plan& plan) {
  for (const auto& batch : plan.batches) {
    if (batch.size() == 1) {
      db.applySubtask(ep, batch[0]);
    } else {
      auto txn = db.beginWrite();
      for (const auto& s : batch) db.applySubtask(ep, s);
      txn.commit();
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

void checkFinal(const fs::path& path, storage::EpisodeId ep, const reliability::Plan& plan) {
  auto db = storage::Store::open(path.string());
  REQUIRE(db->latestStage(ep) == static_cast<int>(plan.hashes.size()) - 1);
  for (std::size_t s = 0; s < plan.hashes.size(); ++s)
    CHECK(reliability::worldHash(db->snapshot(ep, static_cast<int>(s))) == plan.hashes[s]);
  storage::Statement ic(db->connection(), "PRAGMA integrity_check");
  REQUIRE(ic.step());
  CHECK(ic.text(0) == "ok");
}

}  // namespace

TEST_CASE("threads: readers see whole stages and whole batches while a writer commits") {
  Setup s;
  const auto plan = reliability::makePlan(s.start, 42, 400, 6);
  std::atomic<bool> done{false};
  Findings f;
  std::vector<std::thread> readers;
  for (int i = 0; i < 3; ++i)
    readers.emplace_back(reader, s.path, s.ep, std::cref(plan), std::cref(done), std::ref(f),
                         100 + i);
  std::string writer_error;
  std::thread writer([&] {
    try {
      auto db = storage::Store::open(s.path.string());
      applyPlan(*db, s.ep, plan);
    } catch (const std::exception& e) {
      writer_error = e.what();
    }
    done = true;
  });
  writer.join();
  for (auto& t : readers) t.join();
  CHECK(writer_error == "");
  CHECK_MESSAGE(f.failures == 0, f.first_failure);
  MESSAGE(f.reads.load() << " reads (" << f.reads_while_writing.load() << " while writing, "
                         << f.txn_reads.load() << " in explicit read transactions)");
  CHECK(f.reads_while_writing > 0);
  checkFinal(s.path, s.ep, plan);
}

TEST_CASE("two processes: a writer process and reader threads in this one") {
  Setup s;
  const std::uint64_t seed = 77;
  const int steps = 300, max_batch = 5;
  // The child computes the same plan from the same stage 0.
  const auto plan = reliability::makePlan(s.start, seed, steps, max_batch);
  const fs::path out = s.dir / "writer.out";
  pid_t pid =
      reliability::spawnProcess({SGDB_CRASH_WRITER, "walk", "--db", s.path.string(), "--episode",
                                 std::to_string(s.ep), "--seed", std::to_string(seed), "--steps",
                                 std::to_string(steps), "--max-batch", std::to_string(max_batch)},
                                out.string());
  std::atomic<bool> done{false};
  Findings f;
  std::vector<std::thread> readers;
  for (int i = 0; i < 2; ++i)
    readers.emplace_back(reader, s.path, s.ep, std::cref(plan), std::cref(done), std::ref(f),
                         200 + i);
  const int status = reliability::waitProcess(pid);
  done = true;
  for (auto& t : readers) t.join();
  CHECK_MESSAGE((WIFEXITED(status) && WEXITSTATUS(status) == 0),
                "writer: " << reliability::describeStatus(status));
  CHECK_MESSAGE(f.failures == 0, f.first_failure);
  MESSAGE(f.reads.load() << " reads (" << f.reads_while_writing.load() << " while writing)");
  CHECK(f.reads_while_writing > 0);
  checkFinal(s.path, s.ep, plan);
}

TEST_CASE("two writers on one file (threads, own episodes): both finish, nothing interleaves") {
  Setup s;
  storage::EpisodeId ep2;
  {
    auto db = storage::Store::open(s.path.string());
    ep2 = db->createEpisode({.scene = db->episode(s.ep).scene}, s.start);
  }
  const auto p1 = reliability::makePlan(s.start, 1, 150, 4);
  const auto p2 = reliability::makePlan(s.start, 2, 150, 4);
  std::string e1, e2;
  auto run = [&](storage::EpisodeId ep, const reliability::Plan& p, std::string& err) {
    try {
      auto db = storage::Store::open(s.path.string());
      applyPlan(*db, ep, p);
    } catch (const std::exception& e) {
      err = e.what();
    }
  };
  std::thread a(run, s.ep, std::cref(p1), std::ref(e1));
  std::thread b(run, ep2, std::cref(p2), std::ref(e2));
  a.join();
  b.join();
  CHECK(e1 == "");
  CHECK(e2 == "");
  checkFinal(s.path, s.ep, p1);
  checkFinal(s.path, ep2, p2);
}

TEST_CASE("a writer blocked past its busy timeout gets kBusy and writes nothing") {
  Setup s;
  auto holder = storage::Store::open(s.path.string());
  storage::Options quick;
  quick.busy_timeout_ms = 50;
  auto other = storage::Store::open(s.path.string(), quick);
  const auto plan = reliability::makePlan(s.start, 9, 2, 1);
  {
    auto txn = holder->beginWrite();  // holds the write lock
    holder->applySubtask(s.ep, plan.batches[0][0]);
    try {
      other->applySubtask(s.ep, plan.batches[0][0]);
      FAIL("expected kBusy");
    } catch (const engine::Error& e) {
      CHECK(e.code() == Code::kBusy);
      CHECK(std::string(e.what()).find("locked") != std::string::npos);
    }
    // Readers are not blocked by the writer.
    CHECK(other->latestStage(s.ep) == 0);
    CHECK(reliability::worldHash(other->snapshot(s.ep, 0)) == plan.hashes[0]);
    txn.commit();
  }
  CHECK(other->latestStage(s.ep) == 1);
  other->applySubtask(s.ep, plan.batches[1][0]);
  CHECK(holder->latestStage(s.ep) == 2);
  CHECK(reliability::worldHash(holder->current(s.ep)) == plan.hashes[2]);
}
