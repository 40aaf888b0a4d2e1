// Crash safety: a child process runs the updater (sgdb_crash_writer crash)
// and is killed with SIGKILL at random points, 100 times.  After every kill:
//  * PRAGMA integrity_check is ok, foreign keys hold, no version row belongs
//    to a stage that does not exist (no partial stage);
//  * the stages in the database are exactly the ones the oracle log says
//    were committed, plus, at most, the one transaction that was announced
//    but not yet confirmed -- and that one is there entirely or not at all;
//  * every committed stage's snapshot has the hash the writer predicted
//    (each checked at least once; the newest stage of every episode always).
// The parent checks a COPY of the database files, so the next child starts
// from the crashed state itself and has to recover the WAL (kills during
// recovery are among the random points).
//
// SGDB_CRASH_ITERATIONS (default 100) and SGDB_CRASH_SEED (default 7) tune it.
#include <doctest/doctest.h>

#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "engine/error.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/reliability/process.h"
#include "tests/reliability/reliability_util.h"
#include "tests/test_util.h"

using namespace sgdb;
namespace fs = std::filesystem;
using Key = std::pair<storage::EpisodeId, int>;

namespace {

long envLong(const char* name, long def) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtol(v, nullptr, 10) : def;
}

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One announced transaction of the oracle log.
struct Block {
  std::size_t offset = 0;  // where its "T" line starts
  std::size_t announced = 0;
  std::vector<std::string> lines;
  bool committed = false;  // its "C" line is there
};

struct Oracle {
  std::map<Key, std::string> stages;  // committed stage -> hash
  std::set<storage::EpisodeId> episodes, finished;
  std::optional<Block> pending;  // the trailing block without "C"
  long commits = 0;

  void applyBlock(const Block& b) {
    for (const auto& l : b.lines) {
      std::istringstream in(l);
      char kind;
      storage::EpisodeId ep;
      in >> kind >> ep;
      if (kind == 'S') {
        int stage;
        std::string hash;
        in >> stage >> hash;
        stages[{ep, stage}] = hash;
      } else if (kind == 'N') {
        episodes.insert(ep);
      } else if (kind == 'F') {
        finished.insert(ep);
      }
    }
  }
  // The stage keys and episodes a block writes.
  static void keysOf(const Block& b, std::set<Key>& stages, std::set<storage::EpisodeId>& eps) {
    for (const auto& l : b.lines) {
      std::istringstream in(l);
      char kind;
      storage::EpisodeId ep;
      in >> kind >> ep;
      if (kind == 'S') {
        int stage;
        in >> stage;
        stages.insert({ep, stage});
      } else if (kind == 'N') {
        eps.insert(ep);
      }
    }
  }
};

// Parses the log; anything but a trailing unconfirmed block is an error.
Oracle readOracle(const fs::path& log) {
  Oracle o;
  std::string text = readAll(log);
  std::optional<Block> open;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break;  // a torn last line: part of the trailing block
    std::string line = text.substr(pos, nl - pos);
    if (line.rfind("T ", 0) == 0) {
      if (open)
        throw std::runtime_error("oracle log: unconfirmed block before offset " +
                                 std::to_string(pos));
      open = Block{pos, std::stoul(line.substr(2)), {}, false};
    } else if (line == "C") {
      if (!open || open->lines.size() != open->announced)
        throw std::runtime_error("oracle log: stray commit marker at offset " +
                                 std::to_string(pos));
      o.applyBlock(*open);
      ++o.commits;
      open.reset();
    } else {
      if (!open || open->lines.size() >= open->announced)
        throw std::runtime_error("oracle log: stray line '" + line + "'");
      open->lines.push_back(line);
    }
    pos = nl + 1;
  }
  if (open)
    o.pending = std::move(open);
  else if (pos < text.size())
    o.pending = Block{pos, 1, {}, false};  // torn "T" line
  return o;
}

std::int64_t scalar(storage::Store& db, const std::string& sql) {
  storage::Statement st(db.connection(), sql);
  REQUIRE(st.step());
  return st.integer(0);
}

class Verifier {
 public:
  explicit Verifier(std::uint64_t seed) : rng_(seed), home_(reliability::homeBlueprint()) {}

  // Checks database `db_path` against the oracle log; then settles the
  // log's trailing block (confirmed when it was committed, cut otherwise).
  void check(const fs::path& db_path, const fs::path& log, bool every_stage) {
    Oracle o = readOracle(log);
    auto db = storage::Store::open(db_path.string());

    {
      storage::Statement ic(db->connection(), "PRAGMA integrity_check");
      REQUIRE(ic.step());
      CHECK(ic.text(0) == "ok");
      storage::Statement fk(db->connection(), "PRAGMA foreign_key_check");
      CHECK_FALSE(fk.step());
    }
    // No version row without its stage (a half-written stage), and every
    // episode's stage 0 has all four robot slots.
    for (const char* table : {"node_version", "edge_version", "robot_version"}) {
      CHECK_MESSAGE(scalar(*db, std::string("SELECT count(*) FROM ") + table +
                                    " v WHERE NOT EXISTS (SELECT 1 FROM stage s WHERE "
                                    "s.episode_id = v.episode_id AND s.stage = v.stage_from)") == 0,
                    table);
    }
    CHECK(scalar(*db,
                 "SELECT count(*) FROM episode e WHERE (SELECT count(*) FROM robot_version r "
                 "WHERE r.episode_id = e.episode_id AND r.stage_from = 0) != 4") == 0);
    if (auto sc = db->findScene("crash")) CHECK(db->blueprint(*sc).sameAs(home_));

    std::set<Key> actual;
    {
      storage::Statement st(db->connection(), "SELECT episode_id, stage FROM stage");
      while (st.step()) actual.insert({st.integer(0), static_cast<int>(st.integer(1))});
    }
    std::set<storage::EpisodeId> actual_eps, actual_finished;
    for (const auto& e : db->episodes()) {
      actual_eps.insert(e.id);
      if (e.finished) actual_finished.insert(e.id);
    }

    // The announced-but-unconfirmed transaction: all of it or none of it.
    bool pending_applied = false;
    if (o.pending && o.pending->lines.size() == o.pending->announced && o.pending->announced) {
      std::set<Key> keys;
      std::set<storage::EpisodeId> eps;
      Oracle::keysOf(*o.pending, keys, eps);
      std::size_t present = 0;
      for (const auto& k : keys) present += actual.count(k);
      for (auto e : eps) present += actual_eps.count(e);
      const std::size_t total = keys.size() + eps.size();
      CHECK_MESSAGE((present == 0 || present == total),
                    "a transaction is partly visible: " << present << " of " << total);
      pending_applied = present == total;
      if (pending_applied) {
        o.applyBlock(*o.pending);
        ++unconfirmed_applied_;
      }
    }

    std::set<Key> expected;
    for (const auto& [k, h] : o.stages) expected.insert(k);
    if (actual != expected) {
      std::ostringstream d;
      for (const auto& k : actual)
        if (!expected.count(k)) d << " extra " << k.first << ":" << k.second;
      for (const auto& k : expected)
        if (!actual.count(k)) d << " lost " << k.first << ":" << k.second;
      FAIL_CHECK("stages differ from the oracle:" << d.str());
    }
    CHECK(actual_eps == o.episodes);
    CHECK(actual_finished == o.finished);

    std::map<storage::EpisodeId, int> latest;
    for (const auto& [k, h] : o.stages) latest[k.first] = std::max(latest[k.first], k.second);
    for (const auto& [ep, last] : latest)
      if (actual_eps.count(ep)) CHECK(db->latestStage(ep) == last);
    for (const auto& [k, h] : o.stages) {
      if (!actual.count(k)) continue;
      bool must = every_stage || !verified_.count(k) || latest[k.first] == k.second;
      if (!must && rng_() % 64 != 0) continue;
      std::string got = reliability::worldHash(db->snapshot(k.first, k.second));
      if (got != h)
        FAIL_CHECK("episode " << k.first << " stage " << k.second << " replays as " << got
                              << ", oracle says " << h);
      verified_.insert(k);
      ++snapshots_checked_;
    }
    stages_ = o.stages.size();
    commits_ = o.commits + (pending_applied ? 1 : 0);
    episodes_ = o.episodes.size();
    db.reset();

    // Settle the log for the next child.
    if (o.pending) {
      if (pending_applied) {
        std::ofstream(log, std::ios::app) << "C\n";
      } else {
        fs::resize_file(log, o.pending->offset);
        ++unconfirmed_dropped_;
      }
    }
  }

  std::size_t stages_ = 0, episodes_ = 0, snapshots_checked_ = 0;
  long commits_ = 0, unconfirmed_applied_ = 0, unconfirmed_dropped_ = 0;

 private:
  reliability::Rng rng_;
  engine::SceneGraph home_;
  std::set<Key> verified_;
};

// Counts "C" lines appended to the log since the last call.
class CommitCounter {
 public:
  explicit CommitCounter(fs::path p) : path_(std::move(p)) {}
  long poll() {
    std::ifstream in(path_, std::ios::binary);
    if (!in) return count_;
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (char c : chunk) {
      if (c == '\n') {
        if (line_ == "C") ++count_;
        line_.clear();
      } else {
        line_ += c;
      }
    }
    offset_ += chunk.size();
    return count_;
  }

 private:
  fs::path path_;
  std::size_t offset_ = 0;
  std::string line_;
  long count_ = 0;
};

void copyDatabase(const fs::path& from, const fs::path& to) {
  for (const char* suffix : {"", "-wal"}) {
    fs::path src = from.string() + suffix, dst = to.string() + suffix;
    fs::remove(dst);
    fs::remove(to.string() + "-shm");
    if (fs::exists(src)) fs::copy_file(src, dst);
  }
}

}  // namespace

TEST_CASE(
    "crash safety: SIGKILL at random points never loses, changes or tears a committed stage") {
  const long iterations = envLong("SGDB_CRASH_ITERATIONS", 100);
  const auto seed = static_cast<std::uint64_t>(envLong("SGDB_CRASH_SEED", 7));
  testing::TempDir tmp;
  const fs::path db = tmp / "crash.db", copy = tmp / "check.db", log = tmp / "oracle.log",
                 out = tmp / "child.out";
  reliability::Rng rng(seed);
  Verifier verifier(seed + 1);
  CommitCounter counter(log);
  const auto t0 = std::chrono::steady_clock::now();

  for (long it = 0; it < iterations; ++it) {
    CAPTURE(it);
    const bool durable = it % 3 == 2;
    // Let the child make `commits` commits (0: kill it while it opens and
    // recovers the database), then a random 0..3 ms more.
    const long commits = rng() % 6 == 0 ? 0 : static_cast<long>(rng() % 60);
    const auto extra = std::chrono::microseconds(rng() % 3000);
    std::vector<std::string> argv = {
        SGDB_CRASH_WRITER, "crash",      "--db",   db.string(),
        "--log",           log.string(), "--seed", std::to_string(rng())};
    if (durable) argv.push_back("--durable");
    const long before = counter.poll();
    pid_t pid = reliability::spawnProcess(argv, out.string());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    int status = 0;
    bool exited = false;
    while (counter.poll() - before < commits) {
      if (reliability::tryWaitProcess(pid, &status)) {
        exited = true;
        break;
      }
      if (std::chrono::steady_clock::now() > deadline) break;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (!exited) {
      std::this_thread::sleep_for(extra);
      ::kill(pid, SIGKILL);
      status = reliability::waitProcess(pid);
    }
    if (!(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)) {
      FAIL("the writer ended by itself (" << reliability::describeStatus(status)
                                          << "): " << readAll(out));
    }
    copyDatabase(db, copy);
    verifier.check(copy, log, /*every_stage=*/false);
  }
  // At the end: the database itself, every stage.
  verifier.check(db, log, /*every_stage=*/true);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  MESSAGE(iterations << " kills in " << secs << " s: " << verifier.commits_ << " commits, "
                     << verifier.stages_ << " stages in " << verifier.episodes_ << " episodes, "
                     << verifier.snapshots_checked_ << " snapshots checked; unconfirmed "
                     << "transactions found committed " << verifier.unconfirmed_applied_
                     << ", not committed " << verifier.unconfirmed_dropped_);
  // The workload itself must have happened (counts, not time).
  CHECK(verifier.stages_ >= static_cast<std::size_t>(10 * iterations));
  CHECK(verifier.episodes_ >= 2);
}
