// Disk full, I/O errors and read-only databases: each failure is a clear
// typed error, the failed write leaves no trace, every stage committed before
// it replays exactly, the file passes integrity_check, and the store (and the
// file) stay usable afterwards.  Faults come from SQLite itself
// (PRAGMA max_page_count, PRAGMA query_only, read-only connections) and from
// a VFS shim (fault_vfs.h) that fails the N-th write or sync.
#include <doctest/doctest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <map>

#include "engine/error.h"
#include "storage/grid_io.h"
#include "storage/sqlite.h"
#include "storage/store.h"
#include "tests/fixtures.h"
#include "tests/reliability/fault_vfs.h"
#include "tests/reliability/reliability_util.h"
#include "tests/test_util.h"

using namespace sgdb;
using engine::Code;
namespace fs = std::filesystem;

namespace {

bool contains(const std::string& s, std::string_view part) {
  return s.find(part) != std::string::npos;
}

std::string integrity(storage::Store& db) {
  storage::Statement st(db.connection(), "PRAGMA integrity_check");
  std::string out;
  while (st.step()) out += st.text(0);
  return out;
}

// Every row of every table, as text ("nothing changed" = equal dumps).
std::string dumpAll(storage::Store& s) {
  std::string out;
  storage::Statement tables(s.connection(),
                            "SELECT name FROM sqlite_schema WHERE type='table' ORDER BY name");
  std::vector<std::string> names;
  while (tables.step()) names.push_back(tables.text(0));
  for (const auto& t : names) {
    storage::Statement st(s.connection(), "SELECT * FROM " + t);
    out += "#" + t + "\n";
    while (st.step()) {
      int n = sqlite3_column_count(st.handle());
      for (int i = 0; i < n; ++i) out += st.text(i) + "|";
      out += "\n";
    }
  }
  return out;
}

// A database with the home scene and one episode, plus what each stage must be.
struct History {
  testing::TempDir dir;
  fs::path path = dir / "h.db";
  std::unique_ptr<storage::Store> db;
  storage::SceneId scene = 0;
  storage::EpisodeId ep = 0;
  engine::World world;              // the latest stage, as the updater predicts it
  std::vector<std::string> hashes;  // hashes[s] = stage s
  reliability::Rng rng{11};

  explicit History(int stages, storage::Options opt = {}) {
    db = storage::Store::open(path.string(), opt);
    scene = db->createScene("home", reliability::homeBlueprint());
    world = reliability::randomStart(db->blueprint(scene), rng);
    ep = db->createEpisode({.scene = scene, .instruction = "faults"}, world);
    hashes.push_back(reliability::worldHash(world));
    for (int i = 0; i < stages; ++i) applyNext();
  }
  // Picks the next subtask and predicts its stage (not yet applied to the db).
  std::pair<engine::Subtask, engine::World> next() {
    auto s = reliability::randomSubtask(world, rng);
    engine::World w = world;
    engine::apply(w, s, engine::profile("grid"));
    return {s, w};
  }
  void applyNext() {
    auto [s, w] = next();
    db->applySubtask(ep, s);
    accept(w);
  }
  void accept(const engine::World& w) {
    world = w;
    hashes.push_back(reliability::worldHash(w));
  }
  // Every committed stage, through `store` (default: the history's own).
  void checkIntact(storage::Store* store = nullptr) const {
    storage::Store& s = store ? *store : *db;
    REQUIRE(s.latestStage(ep) == static_cast<int>(hashes.size()) - 1);
    for (std::size_t i = 0; i < hashes.size(); ++i)
      CHECK_MESSAGE(reliability::worldHash(s.snapshot(ep, static_cast<int>(i))) == hashes[i],
                    "stage " << i);
    CHECK(integrity(s) == "ok");
  }
};

template <class F>
engine::Error expectError(F&& f) {
  try {
    f();
  } catch (const engine::Error& e) {
    return e;
  }
  FAIL("expected an sgdb error");
  return engine::Error(Code::kInternal, "unreachable");
}

}  // namespace

// ---- disk full -------------------------------------------------------------

TEST_CASE("disk full (max_page_count): kFull, nothing half-written, the store keeps working") {
  History h(20);
  // max_page_count cannot go below the current size: this pins it there.
  h.db->connection().exec("PRAGMA max_page_count = 1");
  storage::Statement pc(h.db->connection(), "PRAGMA max_page_count");
  REQUIRE(pc.step());
  const auto pinned = pc.integer(0);
  CHECK(pinned > 1);

  std::optional<engine::Error> full;
  for (int i = 0; i < 5000 && !full; ++i) {
    auto [s, w] = h.next();
    const std::string before = dumpAll(*h.db);
    try {
      h.db->applySubtask(h.ep, s);
      h.accept(w);
    } catch (const engine::Error& e) {
      full = e;
      CHECK(dumpAll(*h.db) == before);  // the failed subtask left no trace
    }
  }
  REQUIRE_MESSAGE(full.has_value(), "the database never filled up");
  CHECK(full->code() == Code::kFull);
  CHECK(contains(full->what(), "full"));
  CHECK_FALSE(h.db->connection().inTransaction());
  h.checkIntact();

  // Room again (on the same Store): writing resumes where it stopped.
  h.db->connection().exec("PRAGMA max_page_count = 1073741823");
  h.applyNext();
  h.applyNext();
  h.checkIntact();
  h.db.reset();
  auto again = storage::Store::open(h.path.string());
  h.checkIntact(again.get());
}

TEST_CASE("disk full inside a batch: the batch is all or nothing") {
  History h(5);
  const int committed = h.db->latestStage(h.ep);
  h.db->connection().exec("PRAGMA max_page_count = 1");  // pinned at the current size
  const std::string before = dumpAll(*h.db);
  std::optional<engine::Error> full;
  {
    auto txn = h.db->beginWrite();
    engine::World w = h.world;
    for (int i = 0; i < 5000 && !full; ++i) {
      auto s = reliability::randomSubtask(w, h.rng);
      try {
        h.db->applySubtask(h.ep, s);
        engine::apply(w, s, engine::profile("grid"));
      } catch (const engine::Error& e) {
        full = e;
      }
    }
    // The caller gives up: destroying the batch rolls all of it back.
  }
  REQUIRE(full.has_value());
  CHECK(full->code() == Code::kFull);
  CHECK_FALSE(h.db->connection().inTransaction());
  CHECK(h.db->latestStage(h.ep) == committed);
  CHECK(dumpAll(*h.db) == before);
  h.checkIntact();
}

TEST_CASE("disk full while committing a batch: commit throws kFull and nothing is kept") {
  reliability::FaultVfs vfs;
  History h(3);
  const std::string before = dumpAll(*h.db);
  engine::World w = h.world;
  {
    auto txn = h.db->beginWrite();
    for (int i = 0; i < 50; ++i) {
      auto s = reliability::randomSubtask(w, h.rng);
      h.db->applySubtask(h.ep, s);
      engine::apply(w, s, engine::profile("grid"));
    }
    // The batch's pages are still in the page cache: the COMMIT writes them.
    const auto writes = vfs.writes();
    vfs.failWritesAfter(0, SQLITE_FULL);
    auto e = expectError([&] { txn.commit(); });
    vfs.clear();
    CHECK(vfs.writes() > writes);
    CHECK(e.code() == Code::kFull);
    CHECK(contains(e.what(), "commit"));
  }
  CHECK_FALSE(h.db->connection().inTransaction());
  CHECK(dumpAll(*h.db) == before);
  h.checkIntact();
  // The same batch again, with room: all 50 stages.
  h.db->connection().exec("PRAGMA max_page_count = 1073741823");
  {
    auto txn = h.db->beginWrite();
    for (int i = 0; i < 50; ++i) h.applyNext();
    txn.commit();
  }
  h.checkIntact();
}

// Runs `op` with the VFS failing its n-th write (or sync), for n = 0, 1, 2,
// ... until it succeeds without a fault: each failure must be `code` and leave
// the database exactly as it was; each success must be complete.
TEST_CASE("every write failure point of applySubtask: a typed error or a whole stage") {
  reliability::FaultVfs vfs;
  struct Mode {
    std::string name;
    int rc;
    Code code;
    const char* words;
  };
  for (Mode m : {Mode{"disk full", SQLITE_FULL, Code::kFull, "full"},
                 Mode{"I/O error", SQLITE_IOERR_WRITE, Code::kStorage, "I/O error"}}) {
    CAPTURE(m.name);
    History h(10);
    // Checkpoint often so that failures also hit checkpoints, not just WAL appends.
    h.db->connection().exec("PRAGMA wal_autocheckpoint = 8");
    int failures = 0, successes = 0;
    for (int n = 0; n < 400 && successes < 40; ++n) {
      auto [s, w] = h.next();
      const std::string before = dumpAll(*h.db);
      const auto failed_before = vfs.failures();
      vfs.failWritesAfter(n % 40, m.rc);
      bool ok = true;
      try {
        h.db->applySubtask(h.ep, s);
      } catch (const engine::Error& e) {
        ok = false;
        ++failures;
        CHECK(e.code() == m.code);
        CHECK_MESSAGE(contains(e.what(), m.words), std::string(e.what()));
      }
      vfs.clear();
      if (ok) {
        ++successes;
        h.accept(w);
        CHECK(reliability::worldHash(h.db->current(h.ep)) == h.hashes.back());
      } else {
        CHECK(vfs.failures() > failed_before);
        CHECK_FALSE(h.db->connection().inTransaction());
        CHECK(dumpAll(*h.db) == before);
      }
      if (n % 10 == 9) h.checkIntact();
    }
    MESSAGE(m.name << ": " << failures << " injected failures, " << successes << " successes");
    CHECK(failures > 0);
    CHECK(successes > 0);
    h.checkIntact();
    h.db.reset();
    auto again = storage::Store::open(h.path.string());
    h.checkIntact(again.get());
  }
}

TEST_CASE("a failing fsync (durable store): kStorage, and every committed stage survives") {
  reliability::FaultVfs vfs;
  storage::Options opt;
  opt.durable = true;
  History h(4, opt);
  int failures = 0;
  std::string failed_hash;  // the stage of the last failed call
  for (int n = 0; n < 6; ++n) {
    auto [s, w] = h.next();
    vfs.failSyncsAfter(n % 3);
    try {
      h.db->applySubtask(h.ep, s);
      vfs.clear();
      h.accept(w);
      failed_hash.clear();
    } catch (const engine::Error& e) {
      vfs.clear();
      ++failures;
      failed_hash = reliability::worldHash(w);
      CHECK(e.code() == Code::kStorage);
      CHECK(contains(e.what(), "I/O error"));
    }
  }
  CHECK(failures > 0);
  // An fsync failure after the WAL append may leave the stage committed in
  // this process's view; what matters is that what the store reports is what
  // a fresh connection sees.
  h.db.reset();
  auto again = storage::Store::open(h.path.string());
  CHECK(integrity(*again) == "ok");
  const int last = again->latestStage(h.ep);
  const int known = static_cast<int>(h.hashes.size()) - 1;
  CHECK(last >= known);
  CHECK(last <= known + 1);
  for (int i = 0; i <= known; ++i)
    CHECK(reliability::worldHash(again->snapshot(h.ep, i)) == h.hashes[i]);
  if (last == known + 1) {
    // Its WAL frames were written before the failed fsync: after reopening,
    // SQLite recovers them; the stage is then exactly the one that was asked for.
    MESSAGE("the stage whose fsync failed was recovered on reopen");
    CHECK(reliability::worldHash(again->snapshot(h.ep, last)) == failed_hash);
  }
}

TEST_CASE("import on a full disk is all or nothing, at every failure point") {
  testing::TempDir dir;
  const fs::path data = dir / "data";
  testing::writeTinyDataset(data, 3, testing::tinyTasks());
  reliability::FaultVfs vfs;
  const fs::path dbp = dir / "import.db";
  auto db = storage::Store::open(dbp.string());
  const std::string empty = dumpAll(*db);
  // How many writes a whole import takes.
  std::int64_t needed = 0;
  {
    testing::TempDir probe_dir;
    auto probe = storage::Store::open((probe_dir / "p.db").string());
    const auto w0 = vfs.writes();
    storage::importGrid(*probe, data, {.threads = 1});
    needed = vfs.writes() - w0;
  }
  REQUIRE(needed > 0);
  int failures = 0;
  for (std::int64_t n = 0; n < needed; n += std::max<std::int64_t>(1, needed / 12)) {
    CAPTURE(n);
    vfs.failWritesAfter(n, SQLITE_FULL);
    try {
      storage::importGrid(*db, data, {.threads = 1});
      vfs.clear();
      // It fitted (the last writes were a checkpoint): the import is complete.
      CHECK(db->scenes().size() == 1);
      break;
    } catch (const engine::Error& e) {
      vfs.clear();
      ++failures;
      CHECK(e.code() == Code::kFull);
      CHECK(contains(e.what(), "full"));
      CHECK(dumpAll(*db) == empty);
      CHECK(integrity(*db) == "ok");
    }
  }
  CHECK(failures > 0);
  if (db->scenes().empty()) {
    auto rep = storage::importGrid(*db, data, {.threads = 1});
    CHECK(rep.tasks == 2);
  }
  CHECK(db->scenes().size() == 1);
  CHECK(integrity(*db) == "ok");
}

TEST_CASE("creating a scene or an episode on a full disk: kFull, no half scene or episode") {
  reliability::FaultVfs vfs;
  History h(2);
  const std::string before = dumpAll(*h.db);
  vfs.failWritesAfter(0, SQLITE_FULL);
  // Enough rows that they cannot stay in the page cache until commit.
  auto e1 = expectError([&] { h.db->createScene("home2", reliability::homeBlueprint()); });
  vfs.clear();
  CHECK(e1.code() == Code::kFull);
  CHECK(dumpAll(*h.db) == before);
  CHECK_FALSE(h.db->findScene("home2"));
  vfs.failWritesAfter(0, SQLITE_FULL);
  auto e2 = expectError([&] { h.db->createEpisode({.scene = h.scene}, h.world); });
  vfs.clear();
  CHECK(e2.code() == Code::kFull);
  CHECK(dumpAll(*h.db) == before);
  CHECK(h.db->episodes().size() == 1);
  // And afterwards both work.
  auto sc2 = h.db->createScene("home2", reliability::homeBlueprint());
  auto ep2 = h.db->createEpisode({.scene = sc2}, h.world);
  CHECK(h.db->latestStage(ep2) == 0);
  h.checkIntact();
}

// ---- read-only ---------------------------------------------------------------

TEST_CASE("a read-only store (Options.read_only): kReadOnly on every write, reads work") {
  History h(6);
  const std::string before = dumpAll(*h.db);
  h.db.reset();
  storage::Options ro;
  ro.read_only = true;
  auto db = storage::Store::open(h.path.string(), ro);
  h.checkIntact(db.get());
  auto sw = h.next();  // (not a structured binding: the lambdas below capture s)
  const engine::Subtask& s = sw.first;
  const engine::World& w = sw.second;
  (void)w;
  auto e = expectError([&] { db->applySubtask(h.ep, s); });
  CHECK(e.code() == Code::kReadOnly);
  CHECK(contains(e.what(), "readonly"));
  CHECK(expectError([&] { db->createScene("x", testing::tinyBlueprint()); }).code() ==
        Code::kReadOnly);
  CHECK(expectError([&] { db->createEpisode({.scene = h.scene}, h.world); }).code() ==
        Code::kReadOnly);
  CHECK(expectError([&] { db->observe(h.ep, h.world); }).code() == Code::kReadOnly);
  testing::TempDir data;
  testing::writeTinyDataset(data.path(), 3, testing::tinyTasks());
  CHECK(expectError([&] { storage::importGrid(*db, data.path()); }).code() == Code::kReadOnly);
  CHECK(dumpAll(*db) == before);
  h.checkIntact(db.get());
  db.reset();
  // Nothing was lost: the file opens for writing again.
  h.db = storage::Store::open(h.path.string());
  h.applyNext();
  h.checkIntact();
}

TEST_CASE("read-only open of a missing file is kNotFound naming the file") {
  testing::TempDir d;
  storage::Options ro;
  ro.read_only = true;
  auto e = expectError([&] { storage::Store::open((d / "missing.db").string(), ro); });
  CHECK(e.code() == Code::kNotFound);
  CHECK(contains(e.what(), "missing.db"));
  CHECK_FALSE(fs::exists(d / "missing.db"));
  storage::Options no_create;
  no_create.create_if_missing = false;
  CHECK(expectError([&] { storage::Store::open((d / "missing.db").string(), no_create); }).code() ==
        Code::kNotFound);
}

TEST_CASE("PRAGMA query_only: kReadOnly, nothing written") {
  History h(3);
  h.db->connection().exec("PRAGMA query_only = ON");
  const std::string before = dumpAll(*h.db);
  auto sw = h.next();  // (not a structured binding: the lambdas below capture s)
  const engine::Subtask& s = sw.first;
  const engine::World& w = sw.second;
  (void)w;
  auto e = expectError([&] { h.db->applySubtask(h.ep, s); });
  CHECK(e.code() == Code::kReadOnly);
  CHECK(dumpAll(*h.db) == before);
  h.db->connection().exec("PRAGMA query_only = OFF");
  h.applyNext();
  h.checkIntact();
}

TEST_CASE("a database file that cannot be written (read-only file system): kReadOnly") {
  reliability::FaultVfs vfs;
  History h(4);
  h.db.reset();
  vfs.setReadOnly(true);  // works for root too, unlike chmod
  std::unique_ptr<storage::Store> db;
  try {
    db = storage::Store::open(h.path.string());
  } catch (const engine::Error& e) {
    // Refusing to open is acceptable too, as long as it says why.
    CHECK(e.code() == Code::kReadOnly);
    MESSAGE("open refused: " << std::string(e.what()));
  }
  if (db) {
    h.checkIntact(db.get());
    auto sw = h.next();  // (not a structured binding: the lambdas below capture s)
    const engine::Subtask& s = sw.first;
    const engine::World& w = sw.second;
    (void)w;
    auto e = expectError([&] { db->applySubtask(h.ep, s); });
    CHECK(e.code() == Code::kReadOnly);
    CHECK(contains(e.what(), "readonly"));
    db.reset();
  }
  vfs.clear();
  h.db = storage::Store::open(h.path.string());
  h.checkIntact();
  h.applyNext();
  h.checkIntact();
}

TEST_CASE("chmod 0444 database file: kReadOnly on write (skipped as root)") {
  if (::geteuid() == 0) {
    MESSAGE("skipped: running as root, file permissions do not apply");
    return;
  }
  History h(4);
  h.db.reset();
  ::chmod(h.path.c_str(), 0444);
  std::unique_ptr<storage::Store> db;
  try {
    db = storage::Store::open(h.path.string());
  } catch (const engine::Error& e) {
    CHECK(e.code() == Code::kReadOnly);
  }
  if (db) {
    auto sw = h.next();  // (not a structured binding: the lambdas below capture s)
    const engine::Subtask& s = sw.first;
    const engine::World& w = sw.second;
    (void)w;
    CHECK(expectError([&] { db->applySubtask(h.ep, s); }).code() == Code::kReadOnly);
    db.reset();
  }
  ::chmod(h.path.c_str(), 0644);
  h.db = storage::Store::open(h.path.string());
  h.checkIntact();
}

TEST_CASE("an I/O error that rolls a batch back: the rest of the batch is refused, nothing kept") {
  // SQLite may roll the whole transaction back after an I/O error (it does
  // when a page cache spill fails).  The store must then refuse the batch's
  // later writes rather than commit each of them on its own.
  reliability::FaultVfs vfs;
  History h(3);
  const std::string before = dumpAll(*h.db);
  h.db->connection().exec("PRAGMA cache_size = 2");  // spill to the WAL mid-batch
  std::optional<engine::Error> first;
  int accepted_after = 0, refused_after = 0;
  {
    auto txn = h.db->beginWrite();
    engine::World w = h.world;
    for (int i = 0; i < 60; ++i) {
      if (i == 20) vfs.failWritesAfter(0, SQLITE_IOERR_WRITE);
      auto s = reliability::randomSubtask(w, h.rng);
      try {
        h.db->applySubtask(h.ep, s);
        engine::apply(w, s, engine::profile("grid"));
        if (first) ++accepted_after;
      } catch (const engine::Error& e) {
        vfs.clear();
        if (!first) {
          first = e;
          CHECK(e.code() == Code::kStorage);
          CHECK(contains(e.what(), "I/O error"));
        } else {
          ++refused_after;
          CHECK(e.code() == Code::kStorage);
          CHECK_MESSAGE(contains(e.what(), "batch"), std::string(e.what()));
        }
      }
    }
    if (first && !h.db->connection().inTransaction()) {
      auto e = expectError([&] { txn.commit(); });
      CHECK(e.code() == Code::kStorage);
      CHECK(contains(e.what(), "rolled back"));
    }
  }
  vfs.clear();
  REQUIRE(first.has_value());
  MESSAGE("first failure: " << std::string(first->what()) << "; later: " << accepted_after
                            << " accepted, " << refused_after << " refused");
  // Either SQLite kept the transaction (then the batch went on and was
  // rolled back when dropped), or it did not (then the store refused the rest).
  CHECK((accepted_after == 0 || refused_after == 0));
  CHECK(dumpAll(*h.db) == before);
  h.checkIntact();
  h.db.reset();
  auto again = storage::Store::open(h.path.string());
  h.checkIntact(again.get());
}
