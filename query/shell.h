// SQL output and the interactive shell of `sgdb sql` / `sgdb shell`.
//
//   query::OutputOptions o;            // table mode, fits o.width columns
//   query::runSql(db, "SELECT * FROM scene_at(1, 0)", std::cout, o);
//
//   query::Shell sh(db, std::cout, std::cerr);
//   while (auto line = readLine(sh.prompt())) if (!sh.feed(*line)) break;
//
// Output modes: table (boxed, numbers right-aligned, NULL shown as NULL,
// columns shrunk with "…" to fit `width`), csv (RFC 4180, header row, NULL
// empty), json (JSON lines: one object per row; duplicate column names get a
// _2, _3 suffix), list (values joined by '|', like the sqlite3 shell).
//
// The shell reads SQL until sqlite3_complete() says a statement is complete;
// lines starting with '.' are meta-commands in the sqlite3 shell's style (see
// Shell::help()).  SQL errors are printed and the shell goes on.
#pragma once

#include <sqlite3.h>

#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sgdb::query {

enum class OutputMode { kTable, kCsv, kJson, kList };
// "table" | "csv" | "json" | "list"; throws engine::Error(kInvalidArgument) otherwise.
OutputMode parseOutputMode(std::string_view s);
std::string_view outputModeName(OutputMode m);

struct OutputOptions {
  OutputMode mode = OutputMode::kTable;
  // Table mode: the widest a table may be, in characters (0 = no limit).
  int width = 0;
  // CSV and list modes: print the column names first.
  bool headers = true;
};

// The terminal's width (TIOCGWINSZ on stdout, else $COLUMNS, else 0 = no limit).
int terminalWidth();

// One result cell as text, with its SQLite type.
struct Cell {
  int type = SQLITE_NULL;
  std::string text;
};
struct ResultSet {
  std::vector<std::string> columns;
  std::vector<std::vector<Cell>> rows;
};

// Prints one result set in the chosen mode.
void printResult(const ResultSet& r, std::ostream& out, const OutputOptions& o);

// Runs every statement of `sql` in order, printing the rows of each one that
// returns rows.  Throws engine::Error(kInvalidArgument) with SQLite's message
// (and the failing statement) on the first error; earlier statements stay done.
// Returns the number of statements run.
int runSql(sqlite3* db, std::string_view sql, std::ostream& out, const OutputOptions& o);

class Shell {
 public:
  Shell(sqlite3* db, std::ostream& out, std::ostream& err);
  Shell(const Shell&) = delete;
  Shell& operator=(const Shell&) = delete;

  // Feeds one input line.  Returns false after .quit / .exit.
  bool feed(const std::string& line);
  // Runs what is left in the buffer (end of input).
  void finish();
  // "sgdb> " or "  ...> " while a statement is incomplete.
  std::string prompt() const;
  // Errors seen so far (SQL errors and bad meta-commands).
  int errors() const { return errors_; }
  OutputOptions& options() { return opts_; }
  static std::string help();
  // Drops a statement still being typed (Ctrl-C at the prompt).
  void cancel() { buffer_.clear(); }
  // Tab completion: the words that complete `prefix`, sorted: meta-commands
  // for a word starting with '.', else the database's tables and views, the
  // table-valued functions and the SQL functions (sgdb's included).
  std::vector<std::string> completions(std::string_view prefix) const;

 private:
  bool meta(const std::string& line);
  void runStatement(const std::string& sql);
  void query(const std::string& sql);  // prints, reports errors
  void error(const std::string& msg);

  sqlite3* db_;
  std::ostream& out_;
  std::ostream& err_;
  OutputOptions opts_;
  bool auto_width_ = true;
  bool timer_ = false;
  std::string buffer_;
  int errors_ = 0;
};

}  // namespace sgdb::query
