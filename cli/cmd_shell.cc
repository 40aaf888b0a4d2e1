// sgdb shell --db FILE [--readonly]
//
// Interactive SQL over a database with the sgdb functions: line editing and
// history (libedit, ~/.sgdb_history), Tab completion of meta-commands, tables
// and functions, Ctrl-C cancelling the line or the running statement, meta-commands in the sqlite3
// shell's style (.help lists them: .tables .schema .episodes .stage .mode ...), and tables that fit
// the terminal.  Reading from a pipe, it runs the input as a script (no prompts) and exits 1 if any
// statement failed.
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <vector>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <editline/readline.h>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cli/registry.h"
#include "query/shell.h"
#include "query/sql_session.h"
#include "storage/sqlite.h"

namespace sgdb::cli {
namespace {

struct Options {
  std::string db;
  bool readonly = false;
};

// Ctrl-C: cancels the statement being typed, or interrupts the one running
// (sqlite3_interrupt, which the statement reports as "interrupted"); the
// shell and its session go on.  Only .quit, .exit or end of input leave.
volatile std::sig_atomic_t g_interrupted = 0;
sqlite3* g_db = nullptr;
extern "C" void onInterrupt(int) {
  g_interrupted = 1;
  if (g_db) sqlite3_interrupt(g_db);
}

query::Shell* g_shell = nullptr;
// libedit's completion: meta-commands, tables, views and functions.
char* completionEntry(const char* text, int state) {
  static std::vector<std::string> words;
  static std::size_t next = 0;
  if (state == 0) {
    words = g_shell ? g_shell->completions(text) : std::vector<std::string>{};
    next = 0;
  }
  return next < words.size() ? strdup(words[next++].c_str()) : nullptr;
}
char** complete(const char* text, int, int) {
  rl_attempted_completion_over = 1;  // no file-name completion
  return rl_completion_matches(text, completionEntry);
}

std::string historyFile() {
  const char* home = std::getenv("HOME");
  if (!home || !*home) return {};
  return (std::filesystem::path(home) / ".sgdb_history").string();
}

void run(const Options& o) {
  auto store = query::openForQuery(o.db, o.readonly);
  query::Shell sh(store->connection().handle(), std::cout, std::cerr);
  const bool tty = isatty(STDIN_FILENO) && isatty(STDOUT_FILENO);
  if (!tty) {
    std::string line;
    while (std::getline(std::cin, line))
      if (!sh.feed(line)) break;
    sh.finish();
    if (sh.errors() > 0) cli::setExitCode(1);
    return;
  }
  fmt::print("sgdb shell on {} (.help for commands, .quit to leave; Tab completes)\n", o.db);
  std::string hist = historyFile();
  using_history();
  if (!hist.empty()) read_history(hist.c_str());
  g_shell = &sh;
  g_db = store->connection().handle();
  rl_attempted_completion_function = complete;
  rl_basic_word_break_characters = const_cast<char*>(" \t\n\"'`(),;=<>");
  struct sigaction sa {};
  sa.sa_handler = onInterrupt;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_sa {};
  sigaction(SIGINT, &sa, &old_sa);
  for (;;) {
    g_interrupted = 0;
    char* l = readline(sh.prompt().c_str());
    if (g_interrupted) {  // Ctrl-C at the prompt: drop the line and what was typed before
      std::free(l);
      sh.cancel();
      std::cout << "^C\n";
      continue;
    }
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
  sigaction(SIGINT, &old_sa, nullptr);
  g_shell = nullptr;
  g_db = nullptr;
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
}  // namespace sgdb::cli

SGDB_COMMAND(shell, sgdb::cli::setup)
