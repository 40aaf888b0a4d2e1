// Thin RAII layer over the SQLite C API: connection, prepared statement,
// transaction.  Every SQLite failure becomes engine::Error here (this is the
// SQLite boundary): SQLITE_FULL -> kFull, SQLITE_READONLY -> kReadOnly,
// SQLITE_BUSY/LOCKED -> kBusy, everything else -> kStorage, each with the
// SQLite message and what was being done.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace sgdb::storage {

[[noreturn]] void throwSqlite(sqlite3* db, int rc, std::string_view context);

// An open SQLite connection.  Non-copyable; owns the handle.
class Connection {
 public:
  struct Options {
    bool read_only = false;
    bool create = true;  // create the file if missing (ignored when read_only)
    int busy_timeout_ms = 5000;
  };
  Connection(const std::string& path, const Options& opt);
  // Wraps a handle owned elsewhere (a virtual table's connection); not closed here.
  explicit Connection(sqlite3* borrowed);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }
  // Runs one or more statements without results.
  void exec(std::string_view sql, std::string_view context = {});
  std::int64_t lastInsertRowid() const { return sqlite3_last_insert_rowid(db_); }
  int changes() const { return sqlite3_changes(db_); }
  bool inTransaction() const { return sqlite3_get_autocommit(db_) == 0; }

 private:
  sqlite3* db_ = nullptr;
  bool owned_ = true;
  std::string path_;
};

// A prepared statement.  Bind indices are 1-based, column indices 0-based.
class Statement {
 public:
  // Compiles the first statement of `sql`.  Throws Error(kInvalidArgument)
  // when `sql` holds none (empty, only comments), and SQLite's error otherwise.
  Statement(const Connection& c, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&& o) noexcept : db_(o.db_), st_(o.st_), rest_(o.rest_) { o.st_ = nullptr; }

  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, double v);
  Statement& bind(int i, std::string_view v);
  Statement& bind(int i, const char* v) { return bind(i, std::string_view(v)); }
  Statement& bindBlob(int i, const void* data, int bytes);
  Statement& bindNull(int i);
  Statement& bind(int i, const std::optional<std::int64_t>& v) {
    return v ? bind(i, *v) : bindNull(i);
  }

  // Steps once: true when a row is available.
  bool step();
  // Steps to completion, expecting no rows.
  void run();
  void reset();  // resets and clears bindings

  std::int64_t integer(int col) const { return sqlite3_column_int64(st_, col); }
  double real(int col) const { return sqlite3_column_double(st_, col); }
  std::string text(int col) const;
  std::string_view textView(int col) const;
  bool isNull(int col) const { return sqlite3_column_type(st_, col) == SQLITE_NULL; }
  const void* blob(int col) const { return sqlite3_column_blob(st_, col); }
  int bytes(int col) const { return sqlite3_column_bytes(st_, col); }
  sqlite3_stmt* handle() const { return st_; }
  // The text after the first statement (whitespace, comments or more
  // statements), a view into the `sql` passed to the constructor.
  std::string_view rest() const { return rest_; }

 private:
  sqlite3* db_;
  sqlite3_stmt* st_ = nullptr;
  std::string_view rest_;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back in the destructor unless committed.
// REQUIRES: no transaction open on the connection.
class Transaction {
 public:
  explicit Transaction(Connection& c, bool immediate = true);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Connection& c_;
  bool done_ = false;
};

}  // namespace sgdb::storage
