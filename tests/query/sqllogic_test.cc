// Data-driven SQL tests in the spirit of sqllogictest: tests/query/*.test.
//
// A .test file is a sequence of records separated by blank lines:
//
//   # a comment
//   database tiny            the database the following records run on:
//                            tiny (tests/query/query_fixture.h) or grid (the
//                            shared GRID scene; the rest of the file is skipped
//                            with a message when it is absent)
//
//   query [rowsort]          SQL up to "----", then the expected rows, one per
//   SELECT ...               line, columns joined by '|', NULL as NULL;
//   ----                     rowsort compares the rows sorted
//   1|kitchen
//
//   error <text>             the SQL must fail with a message containing <text>
//   SELECT ...
//
//   statement ok             the SQL must succeed (rows ignored)
//   UPDATE ...
//
// Each file runs on a fresh copy of its database, so statements may write.
#include <doctest/doctest.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include "tests/query/query_fixture.h"

using namespace sgdb;
namespace fs = std::filesystem;

namespace {

struct Record {
  int line = 0;
  std::string kind;  // query | error | statement | database
  std::string arg;
  std::string sql;
  std::vector<std::string> expected;
};

std::vector<Record> parse(const fs::path& file) {
  std::ifstream in(file);
  REQUIRE_MESSAGE(in.good(), "cannot read " << file.string());
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    lines.push_back(l);
  }
  std::vector<Record> out;
  std::size_t i = 0;
  while (i < lines.size()) {
    const std::string& l = lines[i];
    if (l.empty() || l[0] == '#') {
      ++i;
      continue;
    }
    Record r;
    r.line = static_cast<int>(i + 1);
    auto sp = l.find(' ');
    r.kind = l.substr(0, sp);
    r.arg = sp == std::string::npos ? "" : l.substr(sp + 1);
    ++i;
    if (r.kind == "database") {
      out.push_back(r);
      continue;
    }
    bool rows = false;
    for (; i < lines.size() && !lines[i].empty(); ++i) {
      if (r.kind == "query" && lines[i] == "----") {
        rows = true;
        continue;
      }
      if (rows)
        r.expected.push_back(lines[i]);
      else
        r.sql += lines[i] + "\n";
    }
    if (r.kind != "query" && r.kind != "error" && r.kind != "statement")
      FAIL(file.filename().string() << ":" << r.line << ": unknown record '" << r.kind << "'");
    if (r.kind == "query" && !rows)
      FAIL(file.filename().string() << ":" << r.line << ": query without ----");
    out.push_back(std::move(r));
  }
  return out;
}

std::string joinLines(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += "  " + x + "\n";
  return s;
}

void runFile(const std::string& name) {
  fs::path file = fs::path(SGDB_QUERY_TEST_DIR) / name;
  auto records = parse(file);
  std::unique_ptr<testing::SqlDb> db;
  testing::TempDir copy_dir;
  int checked = 0;
  for (const auto& r : records) {
    std::string where = name + ":" + std::to_string(r.line);
    if (r.kind == "database") {
      std::string src = r.arg == "tiny"   ? testing::tinyDbPath()
                        : r.arg == "grid" ? testing::gridDbPath()
                                          : "?";
      REQUIRE_MESSAGE(src != "?", where << ": unknown database '" << r.arg << "'");
      if (src.empty()) {
        MESSAGE("skipped the rest of " << name
                                       << ": ../shared/datasets/grid-mini not found "
                                          "(set SGDB_GRID_MINI)");
        return;
      }
      db.reset();
      fs::path dst = copy_dir / (r.arg + ".db");
      // The fixture is closed or checkpointed: copy the main file and any WAL.
      fs::copy_file(src, dst, fs::copy_options::overwrite_existing);
      for (const char* ext : {"-wal", "-shm"}) {
        std::error_code ec;
        fs::remove(dst.string() + ext, ec);
        if (fs::exists(src + ext)) fs::copy_file(src + ext, dst.string() + ext);
      }
      db = std::make_unique<testing::SqlDb>(dst.string());
      continue;
    }
    REQUIRE_MESSAGE(db, where << ": no 'database' line before the first record");
    std::string err;
    auto got = testing::rowsOf(db->get(), r.sql, &err);
    ++checked;
    if (r.kind == "error") {
      CHECK_MESSAGE(!err.empty(), where << ": expected an error containing '" << r.arg
                                        << "' but the SQL succeeded:\n"
                                        << r.sql);
      if (!err.empty())
        CHECK_MESSAGE(err.find(r.arg) != std::string::npos,
                      where << ": error '" << err << "' does not contain '" << r.arg << "'");
      continue;
    }
    if (!err.empty()) {
      CHECK_MESSAGE(false, where << ": unexpected error: " << err << "\n" << r.sql);
      continue;
    }
    if (r.kind == "statement") continue;
    auto want = r.expected;
    if (r.arg == "rowsort") {
      std::sort(got.begin(), got.end());
      std::sort(want.begin(), want.end());
    }
    CHECK_MESSAGE(got == want, where << ":\n"
                                     << r.sql << "expected:\n"
                                     << joinLines(want) << "got:\n"
                                     << joinLines(got));
  }
  CHECK(checked > 0);
}

const std::vector<std::string>& testFiles() {
  static const std::vector<std::string> k = {
      "tiny_scene.test", "tiny_diff.test", "tiny_history.test", "tiny_functions.test",
      "tiny_views.test", "errors.test",    "grid.test",
  };
  return k;
}

}  // namespace

TEST_CASE("sql: every tests/query/*.test file is run") {
  std::set<std::string> listed(testFiles().begin(), testFiles().end()), found;
  for (const auto& e : fs::directory_iterator(SGDB_QUERY_TEST_DIR))
    if (e.path().extension() == ".test") found.insert(e.path().filename().string());
  CHECK(listed == found);
}

TEST_CASE("sql: tiny_scene.test") { runFile("tiny_scene.test"); }
TEST_CASE("sql: tiny_diff.test") { runFile("tiny_diff.test"); }
TEST_CASE("sql: tiny_history.test") { runFile("tiny_history.test"); }
TEST_CASE("sql: tiny_functions.test") { runFile("tiny_functions.test"); }
TEST_CASE("sql: tiny_views.test") { runFile("tiny_views.test"); }
TEST_CASE("sql: errors.test") { runFile("errors.test"); }
TEST_CASE("sql: grid.test") { runFile("grid.test"); }
