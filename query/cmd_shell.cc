// sgdb shell --db FILE [--readonly]
//
// Interactive SQL over a database with the sgdb functions: line editing and
// history (libedit, ~/.sgdb_history), meta-commands in the sqlite3 shell's
// style (.help lists them: .tables .schema .episodes .stage .mode ...), and
// tables that fit the terminal.  Reading from a pipe, it runs the input as a
// script (no prompts) and exits 1 if any statement failed.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <editline/readline.h>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "query/cli.h"
#include "query/shell.h"
#include "query/sql_session.h"
#include "storage/sqlite.h"

namespace sgdb::query {
namespace {

struct Options {
  std::string db;
  bool readonly = false;
};

std::string historyFile() {
  const char* home = std::getenv("HOME");
  if (!home || !*home) return {};
  return (std::filesystem::path(home) / ".sgdb_history").string();
}

void run(const Options& o) {
  auto store = openForQuery(o.db, o.readonly);
  Shell sh(store->connection().handle(), std::cout, std::cerr);
  const bool tty = isatty(STDIN_FILENO) && isatty(STDOUT_FILENO);
  if (!tty) {
    std::string line;
    while (std::getline(std::cin, line))
      if (!sh.feed(line)) break;
    sh.finish();
    if (sh.errors() > 0) cli::setExitCode(1);
    return;
  }
  fmt::print("sgdb shell on {} (.help for commands, .quit to leave)\n", o.db);
  std::string hist = historyFile();
  using_history();
  if (!hist.empty()) read_history(hist.c_str());
  for (;;) {
    char* l = readline(sh.prompt().c_str());
    if (!l) {
      std::cout << "\n";
      break;
    }
    std::string line(l);
    std::free(l);
    if (line.find_first_not_of(" \t") != std::string::npos) add_history(line.c_str());
    if (!sh.feed(line)) break;
  }
  sh.finish();
  if (!hist.empty()) {
    write_history(hist.c_str());
    history_truncate_file(hist.c_str(), 2000);
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("shell", "interactive SQL shell with the sgdb functions");
  sub->add_option("--db", o->db, "database file")->required();
  sub->add_flag("--readonly", o->readonly, "open the database read-only");
  sub->callback([o] { run(*o); });
}

}  // namespace
}  // namespace sgdb::query

SGDB_COMMAND(shell, sgdb::query::setup)
