// The sgdb command line's conventions (cli/main.cc): --version, help,
// unknown commands with a suggestion, and the exit-code scheme (0 ok, 2 bad
// input, argument errors included).
#include <doctest/doctest.h>

#include <string>

#include "tests/query/query_fixture.h"
#include "tests/test_util.h"

namespace sgdb::testing {
namespace {

std::string cli(const std::string& args) { return std::string(SGDB_CLI) + " " + args + " 2>&1"; }

TEST_CASE("sgdb --version and sgdb help") {
  auto v = runCommand(cli("--version"));
  CHECK(v.status == 0);
  CHECK(v.output.rfind("sgdb ", 0) == 0);

  auto h = runCommand(cli("help"));
  INFO(h.output);
  CHECK(h.status == 0);
  // Grouped, every group present, and the main commands listed.
  for (const char* s :
       {"Store:", "Query:", "Robot:", "Datasets:", "import ", "sql ", "serve ", "generate "})
    CHECK_MESSAGE(h.output.find(s) != std::string::npos, s);
  // Builds without the planner (SGDB_WITH_PLANNER=OFF) have no plan command.
  if (h.output.find("  plan ") != std::string::npos)
    CHECK(h.output.find("Planner:") != std::string::npos);

  auto hs = runCommand(cli("help sql"));
  CHECK(hs.status == 0);
  CHECK(hs.output.find("Usage: sql") != std::string::npos);
  CHECK(hs.output.find("--write") != std::string::npos);
}

TEST_CASE("an unknown command names the closest one and exits 2") {
  auto r = runCommand(cli("imprt --db x.db"));
  INFO(r.output);
  CHECK(r.status == 2);
  CHECK(r.output.find("unknown command 'imprt', did you mean 'import'?") != std::string::npos);

  auto far = runCommand(cli("frobnicate"));
  CHECK(far.status == 2);
  CHECK(far.output.find("unknown command 'frobnicate'") != std::string::npos);
  CHECK(far.output.find("did you mean") == std::string::npos);

  auto h = runCommand(cli("help gnerate"));
  CHECK(h.status == 2);
  CHECK(h.output.find("did you mean 'generate'?") != std::string::npos);
}

TEST_CASE("argument errors exit 2, as every bad input does") {
  auto missing = runCommand(cli("sql"));  // a required option missing
  CHECK(missing.status == 2);
  auto unknown = runCommand(cli("info --no-such-option"));
  CHECK(unknown.status == 2);
  auto none = runCommand(cli(""));  // no command at all
  CHECK(none.status == 2);
  auto help = runCommand(cli("sql --help"));
  CHECK(help.status == 0);
}

}  // namespace
}  // namespace sgdb::testing
