// sgdb_crash_writer: the child process of the reliability tests.
//
//   sgdb_crash_writer crash --db FILE --log FILE --seed N [--durable] [--max-commits N]
//       Runs the updater until killed (or N commits): random single subtasks,
//       batches, and finish + new episode, over the bundled home scene.  Each
//       write transaction is announced in the oracle log BEFORE its commit and
//       confirmed AFTER it:
//           T <n>                 n lines follow, then the commit marker
//           S <episode> <stage> <hash>   a stage this transaction writes
//           N <episode>           an episode this transaction creates
//           F <episode>           an episode this transaction finishes
//           C                     committed
//       With --durable the store uses synchronous=FULL and the log is
//       fdatasync'd after each write (a SIGKILL never loses page-cache data,
//       so without it the O_APPEND writes alone are crash-safe for this test).
//
//   sgdb_crash_writer walk --db FILE --episode E --seed N --steps N --max-batch N
//       Applies makePlan(current stage of E, seed, steps, max-batch) batch by
//       batch, each batch one transaction (the two-process concurrency test).
//
// Exit status: 0 done, 2 an sgdb error (printed), 3 an oracle mismatch, 64 usage.
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "engine/error.h"
#include "storage/store.h"
#include "tests/reliability/reliability_util.h"

using namespace sgdb;
using reliability::Rng;

namespace {

struct Args {
  std::string mode, db, log;
  std::uint64_t seed = 1;
  bool durable = false;
  long max_commits = 0;  // 0 = until killed
  storage::EpisodeId episode = 0;
  int steps = 0;
  int max_batch = 1;
};

[[noreturn]] void usage() {
  std::fprintf(stderr,
               "usage: sgdb_crash_writer crash --db F --log F --seed N [--durable] "
               "[--max-commits N]\n"
               "       sgdb_crash_writer walk --db F --episode E --seed N --steps N "
               "--max-batch N\n");
  std::exit(64);
}

Args parseArgs(int argc, char** argv) {
  if (argc < 2) usage();
  Args a;
  a.mode = argv[1];
  for (int i = 2; i < argc; ++i) {
    std::string k = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) usage();
      return argv[++i];
    };
    if (k == "--db")
      a.db = val();
    else if (k == "--log")
      a.log = val();
    else if (k == "--seed")
      a.seed = std::stoull(val());
    else if (k == "--durable")
      a.durable = true;
    else if (k == "--max-commits")
      a.max_commits = std::stol(val());
    else if (k == "--episode")
      a.episode = std::stoll(val());
    else if (k == "--steps")
      a.steps = std::stoi(val());
    else if (k == "--max-batch")
      a.max_batch = std::stoi(val());
    else
      usage();
  }
  if (a.db.empty()) usage();
  return a;
}

[[noreturn]] void mismatch(const std::string& what) {
  std::fprintf(stderr, "crash_writer: oracle mismatch: %s\n", what.c_str());
  std::exit(3);
}

class OracleLog {
 public:
  OracleLog(const std::string& path, bool sync) : sync_(sync) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
    if (fd_ < 0) {
      std::perror(path.c_str());
      std::exit(2);
    }
  }
  ~OracleLog() { ::close(fd_); }
  void intent(const std::vector<std::string>& lines) {
    std::string block = "T " + std::to_string(lines.size()) + "\n";
    for (const auto& l : lines) block += l + "\n";
    put(block);
  }
  void committed() { put("C\n"); }

 private:
  void put(const std::string& s) {
    // One write(2): O_APPEND makes it one piece in the file.
    if (::write(fd_, s.data(), s.size()) != static_cast<ssize_t>(s.size())) {
      std::perror("oracle log");
      std::exit(2);
    }
    if (sync_) ::fdatasync(fd_);
  }
  int fd_;
  bool sync_;
};

std::string stageLine(storage::EpisodeId ep, int stage, const engine::World& w) {
  return "S " + std::to_string(ep) + " " + std::to_string(stage) + " " + reliability::worldHash(w);
}

int runCrash(const Args& a) {
  if (a.log.empty()) usage();
  storage::Options opt;
  opt.durable = a.durable;
  auto db = storage::Store::open(a.db, opt);
  OracleLog log(a.log, a.durable);
  Rng rng(a.seed);
  const auto& prof = engine::profile("grid");

  // The scene: created once, in its own transaction (the parent checks it is whole).
  storage::SceneId sc;
  if (auto found = db->findScene("crash"))
    sc = *found;
  else
    sc = db->createScene("crash", reliability::homeBlueprint());
  const engine::SceneGraph bp = db->blueprint(sc);

  // Continue the newest unfinished episode, from what the store holds (the
  // parent has just checked it against the oracle).
  std::optional<storage::EpisodeId> ep;
  for (const auto& e : db->episodes(sc))
    if (!e.finished) ep = e.id;
  engine::World w;
  int latest = 0;
  if (ep) {
    latest = db->latestStage(*ep);
    w = db->snapshot(*ep, latest);
  }
  const int episode_len = 40 + static_cast<int>(rng() % 160);

  for (long commits = 0; a.max_commits == 0 || commits < a.max_commits; ++commits) {
    std::vector<std::string> lines;
    const auto dice = rng() % 10;
    if (!ep || latest >= episode_len) {
      // finish the old episode + create a new one + a few subtasks, all in one.
      auto txn = db->beginWrite();
      if (ep) {
        auto r = db->applySubtask(*ep, engine::makeSubtask(w, engine::Action::kFinish, 0));
        if (!r.finished) mismatch("finish did not finish");
        lines.push_back("F " + std::to_string(*ep));
      }
      engine::World s0 = reliability::randomStart(bp, rng);
      storage::EpisodeId ne = db->createEpisode({.scene = sc, .instruction = "crash test"}, s0);
      lines.push_back("N " + std::to_string(ne));
      lines.push_back(stageLine(ne, 0, s0));
      w = s0;
      latest = 0;
      const int k = static_cast<int>(rng() % 4);
      for (int i = 0; i < k; ++i) {
        auto s = reliability::randomSubtask(w, rng);
        engine::apply(w, s, prof);
        auto r = db->applySubtask(ne, s);
        if (r.stage != ++latest) mismatch("stage number");
        lines.push_back(stageLine(ne, latest, w));
      }
      log.intent(lines);
      txn.commit();
      log.committed();
      ep = ne;
    } else if (dice < 7) {
      // one subtask, applySubtask's own transaction
      auto s = reliability::randomSubtask(w, rng);
      engine::World next = w;
      engine::apply(next, s, prof);
      log.intent({stageLine(*ep, latest + 1, next)});
      auto r = db->applySubtask(*ep, s);
      log.committed();
      if (r.stage != latest + 1) mismatch("stage number");
      w = std::move(next);
      ++latest;
    } else {
      // a batch of 2..8 subtasks in one transaction
      auto txn = db->beginWrite();
      const int k = 2 + static_cast<int>(rng() % 7);
      for (int i = 0; i < k; ++i) {
        auto s = reliability::randomSubtask(w, rng);
        engine::apply(w, s, prof);
        auto r = db->applySubtask(*ep, s);
        if (r.stage != ++latest) mismatch("stage number");
        lines.push_back(stageLine(*ep, latest, w));
      }
      log.intent(lines);
      txn.commit();
      log.committed();
    }
  }
  return 0;
}

int runWalk(const Args& a) {
  if (a.episode <= 0 || a.steps <= 0 || a.max_batch <= 0) usage();
  auto db = storage::Store::open(a.db);
  engine::World start = db->current(a.episode);
  auto plan = reliability::makePlan(start, a.seed, a.steps, a.max_batch);
  for (const auto& batch : plan.batches) {
    if (batch.size() == 1) {
      db->applySubtask(a.episode, batch[0]);
    } else {
      auto txn = db->beginWrite();
      for (const auto& s : batch) db->applySubtask(a.episode, s);
      txn.commit();
    }
    // Leave the readers some room between commits.
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a = parseArgs(argc, argv);
  try {
    if (a.mode == "crash") return runCrash(a);
    if (a.mode == "walk") return runWalk(a);
    usage();
  } catch (const engine::Error& e) {
    std::fprintf(stderr, "crash_writer: %s: %s\n", std::string(engine::codeName(e.code())).c_str(),
                 e.what());
    return 2;
  }
}
