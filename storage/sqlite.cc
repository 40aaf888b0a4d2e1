#include "storage/sqlite.h"

#include <fmt/format.h>

#include "engine/error.h"

namespace sgdb::storage {

using engine::Code;
using engine::Error;

void throwSqlite(sqlite3* db, int rc, std::string_view context) {
  int primary = rc & 0xff;
  Code code = Code::kStorage;
  if (primary == SQLITE_FULL)
    code = Code::kFull;
  else if (primary == SQLITE_READONLY)
    code = Code::kReadOnly;
  else if (primary == SQLITE_BUSY || primary == SQLITE_LOCKED)
    code = Code::kBusy;
  else if (primary == SQLITE_CONSTRAINT)
    code = Code::kInvalidArgument;
  std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  if (primary == SQLITE_FULL) msg += " (disk or database full)";
  throw Error(code, context.empty() ? fmt::format("sqlite: {}", msg)
                                    : fmt::format("{}: sqlite: {}", context, msg));
}

Connection::Connection(const std::string& path, const Options& opt) : path_(path) {
  int flags = SQLITE_OPEN_NOMUTEX;
  if (opt.read_only)
    flags |= SQLITE_OPEN_READONLY;
  else
    flags |= SQLITE_OPEN_READWRITE | (opt.create ? SQLITE_OPEN_CREATE : 0);
  int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    db_ = nullptr;
    if ((rc & 0xff) == SQLITE_CANTOPEN)
      throw Error(opt.read_only || !opt.create ? Code::kNotFound : Code::kStorage,
                  fmt::format("{}: cannot open database ({})", path, msg));
    throw Error(Code::kStorage, fmt::format("{}: cannot open database ({})", path, msg));
  }
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, opt.busy_timeout_ms);
}

Connection::Connection(sqlite3* borrowed) : db_(borrowed), owned_(false) {
  const char* f = sqlite3_db_filename(borrowed, "main");
  path_ = f ? f : "";
}

Connection::~Connection() {
  if (owned_ && db_) sqlite3_close_v2(db_);
}

void Connection::exec(std::string_view sql, std::string_view context) {
  std::string s(sql);
  char* err = nullptr;
  int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string m = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    (void)m;
    throwSqlite(db_, rc, context.empty() ? std::string_view("exec") : context);
  }
}

Statement::Statement(const Connection& c, std::string_view sql) : db_(c.handle()) {
  const char* tail = nullptr;
  int rc = sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                              SQLITE_PREPARE_PERSISTENT, &st_, &tail);
  if (rc != SQLITE_OK) throwSqlite(db_, rc, fmt::format("prepare \"{}\"", sql.substr(0, 80)));
  if (!st_)
    throw Error(Code::kInvalidArgument,
                fmt::format("no SQL statement in \"{}\"", sql.substr(0, 80)));
  if (tail) rest_ = sql.substr(static_cast<std::size_t>(tail - sql.data()));
}

Statement::~Statement() {
  if (st_) sqlite3_finalize(st_);
}

Statement& Statement::bind(int i, std::int64_t v) {
  int rc = sqlite3_bind_int64(st_, i, v);
  if (rc != SQLITE_OK) throwSqlite(db_, rc, "bind");
  return *this;
}
Statement& Statement::bind(int i, double v) {
  int rc = sqlite3_bind_double(st_, i, v);
  if (rc != SQLITE_OK) throwSqlite(db_, rc, "bind");
  return *this;
}
Statement& Statement::bind(int i, std::string_view v) {
  // A default string_view has data() == nullptr, which SQLite would bind as NULL.
  int rc = sqlite3_bind_text(st_, i, v.data() ? v.data() : "", static_cast<int>(v.size()),
                             SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) throwSqlite(db_, rc, "bind");
  return *this;
}
Statement& Statement::bindBlob(int i, const void* data, int bytes) {
  int rc = sqlite3_bind_blob(st_, i, data, bytes, SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) throwSqlite(db_, rc, "bind");
  return *this;
}
Statement& Statement::bindNull(int i) {
  int rc = sqlite3_bind_null(st_, i);
  if (rc != SQLITE_OK) throwSqlite(db_, rc, "bind");
  return *this;
}

bool Statement::step() {
  int rc = sqlite3_step(st_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  std::string sql = sqlite3_sql(st_) ? sqlite3_sql(st_) : "";
  sqlite3_reset(st_);
  throwSqlite(db_, rc, fmt::format("\"{}\"", sql.substr(0, 80)));
}

void Statement::run() {
  while (step()) {
  }
  reset();
}

void Statement::reset() {
  sqlite3_reset(st_);
  sqlite3_clear_bindings(st_);
}

std::string Statement::text(int col) const { return std::string(textView(col)); }

std::string_view Statement::textView(int col) const {
  const unsigned char* p = sqlite3_column_text(st_, col);
  if (!p) return {};
  return {reinterpret_cast<const char*>(p),
          static_cast<std::size_t>(sqlite3_column_bytes(st_, col))};
}

Transaction::Transaction(Connection& c, bool immediate) : c_(c) {
  c_.exec(immediate ? "BEGIN IMMEDIATE" : "BEGIN", "begin transaction");
}

Transaction::~Transaction() {
  if (!done_) sqlite3_exec(c_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  c_.exec("COMMIT", "commit");
  done_ = true;
}

}  // namespace sgdb::storage
