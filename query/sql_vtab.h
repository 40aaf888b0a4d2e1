// Internal to query/: not installed (public headers: cmake/SgdbInstall.cmake).
// Plumbing shared by the query layer's table-valued functions
// (query/vtab_*.cc): a materialising cursor, argument parsing and the
// C++-exception-to-SQLite-error boundary.
//
// Each table-valued function is an eponymous-only virtual table: a class T with
//   static constexpr const char* kName;     // the SQL name
//   static constexpr const char* kSchema;   // CREATE TABLE x(...) with HIDDEN argument columns
//   explicit T(sqlite3* db);
//   int bestIndex(sqlite3_index_info* info);          // SQLITE_OK / SQLITE_CONSTRAINT
//   void filter(int idx_num, sqlite3_value** argv, RowSet& out);  // throws engine::Error
// and registerModule<T>(db) registers it.  filter() produces all rows of one
// call (the row counts here are scene-sized), and the cursor walks them.
#pragma once

#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include <fmt/format.h>

#include "engine/error.h"
#include "query/sql_reader.h"

namespace sgdb::query::vtab {

// One result cell; text lives in the RowSet's arena or in SharedText (cells
// stay small and trivially copyable: a 10,000-row history is a few MB, reused
// between runs).
struct Value {
  enum Kind : unsigned char { kNull, kInt, kReal, kText, kShared } kind = kNull;
  // kText, kShared: the bytes are followed by a NUL and contain none, so
  // SQLite is told "up to the NUL" and marks the value terminated (else
  // sqlite3_column_text copies it once more to add a terminator: measured
  // 25 % of a 10,000-row history() read).
  bool zt = false;
  std::uint32_t len = 0;  // kText, kShared: bytes
  union {
    std::int64_t i = 0;  // kInt
    double d;            // kReal
    std::uint64_t off;   // kText: arena offset
    const char* shared;  // kShared: a SharedText string
  };
};
static_assert(sizeof(Value) == 16, "a result cell stays two words");

// Process-wide, never-freed copies of low-cardinality result text (labels,
// colours, states, types, room names).  SQLite may keep pointing at a
// SQLITE_STATIC result for as long as the statement runs -- min()/max()
// keep the Mem they were given, across re-filters of a nested loop -- so a
// result passed without a copy must live in constant space: these strings
// are never changed or freed.  Capped at kMaxBytes (then callers copy as
// before).  Thread-safe.
class SharedText {
 public:
  static constexpr std::size_t kMaxBytes = 8u << 20;
  // A stable copy of `s`, or nullptr when the pool is full.
  static const std::string* intern(std::string_view s) {
    static SharedText pool;
    std::lock_guard<std::mutex> lock(pool.mu_);
    auto it = pool.set_.find(s);
    if (it != pool.set_.end()) return &*it;
    if (pool.bytes_ + s.size() + 32 > kMaxBytes) return nullptr;
    pool.bytes_ += s.size() + 32;
    return &*pool.set_.emplace(s).first;
  }

 private:
  struct Hash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
  };
  std::mutex mu_;
  std::unordered_set<std::string, Hash, std::equal_to<>> set_;  // node-based: stable addresses
  std::size_t bytes_ = 0;
};

// Rows of `ncol` cells each, stored flat.
class RowSet {
 public:
  explicit RowSet(int ncol = 0) : ncol_(ncol) {}
  // Drops the rows, keeping the memory for the next call.
  void reset(int ncol) {
    ncol_ = ncol;
    cells_.clear();
    text_.clear();
  }
  // Columns the query reads (xBestIndex's colUsed; bit 63 = 63 and above):
  // setters skip the others, so unused text is never copied.
  void setUsed(std::uint64_t mask) { used_ = mask; }
  bool used(int col) const { return (used_ >> std::min(col, 63)) & 1; }
  // Appends a row of NULLs and returns its index.
  std::size_t addRow() {
    cells_.resize(cells_.size() + static_cast<std::size_t>(ncol_));
    return rows() - 1;
  }
  std::size_t rows() const { return ncol_ ? cells_.size() / static_cast<std::size_t>(ncol_) : 0; }
  const Value& at(std::size_t row, int col) const {
    return cells_[row * static_cast<std::size_t>(ncol_) + static_cast<std::size_t>(col)];
  }
  void setInt(std::size_t row, int col, std::int64_t v) {
    if (!used(col)) return;
    Value& c = cell(row, col);
    c.kind = Value::kInt;
    c.i = v;
  }
  void setText(std::size_t row, int col, std::string_view v) {
    if (!used(col)) return;
    Value& c = cell(row, col);
    c.kind = Value::kText;
    c.off = text_.size();
    c.len = static_cast<std::uint32_t>(v.size());
    c.zt = v.find('\0') == std::string_view::npos;
    text_.append(v.data(), v.size());
    text_.push_back('\0');
  }
  // Text from a small set of values (labels, colours, states ...): handed to
  // SQLite without a copy (SharedText); a copy into the arena when the pool
  // is full.
  void setSharedText(std::size_t row, int col, std::string_view v) {
    if (!used(col)) return;
    // Consecutive rows mostly repeat a column's value, or alternate between
    // two (a door opened and closed): a two-entry cache per column saves the
    // pool's lock and hash.
    if (last_.size() < static_cast<std::size_t>(ncol_))
      last_.resize(static_cast<std::size_t>(ncol_));
    auto& last = last_[static_cast<std::size_t>(col)];
    const std::string* p;
    if (last[0] && *last[0] == v) {
      p = last[0];
    } else if (last[1] && *last[1] == v) {
      p = last[1];
      std::swap(last[0], last[1]);
    } else {
      p = SharedText::intern(v);
      if (!p) return setText(row, col, v);
      last[1] = last[0];
      last[0] = p;
    }
    Value& c = cell(row, col);
    c.kind = Value::kShared;
    c.shared = p->c_str();
    c.len = static_cast<std::uint32_t>(p->size());
    c.zt = p->find('\0') == std::string::npos;
  }
  void setOptInt(std::size_t row, int col, const std::optional<std::int64_t>& v) {
    if (v) setInt(row, col, *v);
  }
  int columns() const { return ncol_; }

  void result(sqlite3_context* ctx, std::size_t row, int col) const {
    const Value& v = at(row, col);
    switch (v.kind) {
      case Value::kNull:
        sqlite3_result_null(ctx);
        break;
      case Value::kInt:
        sqlite3_result_int64(ctx, v.i);
        break;
      case Value::kReal:
        sqlite3_result_double(ctx, v.d);
        break;
      case Value::kText:
        sqlite3_result_text(ctx, text_.data() + v.off, v.zt ? -1 : static_cast<int>(v.len),
                            SQLITE_TRANSIENT);
        break;
      case Value::kShared:
        sqlite3_result_text(ctx, v.shared, v.zt ? -1 : static_cast<int>(v.len), SQLITE_STATIC);
        break;
    }
  }

 private:
  Value& cell(std::size_t row, int col) {
    return cells_[row * static_cast<std::size_t>(ncol_) + static_cast<std::size_t>(col)];
  }
  int ncol_;
  std::uint64_t used_ = ~std::uint64_t{0};
  std::vector<Value> cells_;
  std::string text_;
  // setSharedText's per-column cache (pool strings, most recent first).
  std::vector<std::array<const std::string*, 2>> last_;
};

// ---- arguments ------------------------------------------------------------------

inline std::string describeValue(sqlite3_value* v) {
  switch (sqlite3_value_type(v)) {
    case SQLITE_NULL:
      return "NULL";
    case SQLITE_INTEGER:
      return std::to_string(sqlite3_value_int64(v));
    case SQLITE_FLOAT:
      return fmt::format("{}", sqlite3_value_double(v));
    case SQLITE_BLOB:
      return fmt::format("a {}-byte blob", sqlite3_value_bytes(v));
    default: {
      const unsigned char* t = sqlite3_value_text(v);
      std::string s = t ? reinterpret_cast<const char*>(t) : "";
      if (s.size() > 40) s = s.substr(0, 40) + "...";
      return fmt::format("'{}'", s);
    }
  }
}

// An integer argument: an INTEGER, a REAL with an integral value or TEXT
// holding an integer literal.  NULL gives nullopt when null_ok, else an error.
inline std::optional<std::int64_t> intArg(sqlite3_value* v, std::string_view what, bool null_ok) {
  using engine::Code;
  using engine::Error;
  switch (sqlite3_value_type(v)) {
    case SQLITE_INTEGER:
      return sqlite3_value_int64(v);
    case SQLITE_NULL:
      if (null_ok) return std::nullopt;
      throw Error(Code::kInvalidArgument, fmt::format("{} must not be NULL", what));
    case SQLITE_FLOAT: {
      double d = sqlite3_value_double(v);
      // Range first: converting inf, NaN or |d| >= 2^63 to an integer is undefined.
      if (d > -9e18 && d < 9e18 && d == static_cast<double>(static_cast<std::int64_t>(d)))
        return static_cast<std::int64_t>(d);
      break;
    }
    case SQLITE_TEXT: {
      const char* t = reinterpret_cast<const char*>(sqlite3_value_text(v));
      std::string s = t ? t : "";
      std::size_t pos = 0;
      try {
        long long x = std::stoll(s, &pos, 10);
        if (pos == s.size() && !s.empty()) return x;
      } catch (...) {
      }
      break;
    }
    default:
      break;
  }
  throw Error(Code::kInvalidArgument,
              fmt::format("{} must be an integer, got {}", what, describeValue(v)));
}

inline std::optional<std::string> textArg(sqlite3_value* v, std::string_view what, bool null_ok) {
  using engine::Code;
  using engine::Error;
  int t = sqlite3_value_type(v);
  if (t == SQLITE_NULL) {
    if (null_ok) return std::nullopt;
    throw Error(Code::kInvalidArgument, fmt::format("{} must not be NULL", what));
  }
  if (t == SQLITE_BLOB)
    throw Error(Code::kInvalidArgument, fmt::format("{} must be text, got a blob", what));
  const unsigned char* p = sqlite3_value_text(v);
  return std::string(p ? reinterpret_cast<const char*>(p) : "",
                     static_cast<std::size_t>(sqlite3_value_bytes(v)));
}

// The (episode [, stage]) arguments of scene_at / edges_at / robot_at: bit 0
// of `mask` = episode given, bit 1 = stage given (argv in that order).  A
// missing or NULL stage means the episode's latest stage.
inline void readStageArgs(StageReader& reader, int mask, sqlite3_value** argv,
                          std::string_view signature, StageRows& out) {
  using engine::Code;
  using engine::Error;
  if (!(mask & 1))
    throw Error(Code::kInvalidArgument,
                fmt::format("the episode argument is required: {}", signature));
  auto ep = intArg(argv[0], "episode", false);
  std::optional<std::int64_t> stage;
  if (mask & 2) stage = intArg(argv[1], "stage", true);
  EpisodeMeta m = reader.episode(*ep);
  reader.read(m, reader.resolveStage(m, stage), out);
}

// ---- xBestIndex helper ----------------------------------------------------------

// The common plan of a table-valued function whose arguments are the hidden
// columns `arg_columns` (in argument order): bit i of idxNum is set when an
// equality constraint on argument column i is usable, and that value is
// passed to xFilter as the next argv entry (argv order = bit order).
// Equality on an argument column that is present but not usable makes this
// plan SQLITE_CONSTRAINT (the planner then picks one where it is usable).
// A plan lacking a `required` argument is priced out; xFilter then reports
// the missing argument by name.
inline int bestIndexArgs(sqlite3_index_info* info, std::initializer_list<int> arg_columns,
                         int required_mask, double cost_with_args, std::int64_t rows) {
  const int n = static_cast<int>(arg_columns.size());
  int chosen[16];
  for (int i = 0; i < n; ++i) chosen[i] = -1;
  int unusable = 0;
  for (int c = 0; c < info->nConstraint; ++c) {
    const auto& k = info->aConstraint[c];
    if (k.op != SQLITE_INDEX_CONSTRAINT_EQ) continue;
    int a = 0;
    for (int col : arg_columns) {
      if (k.iColumn == col) break;
      ++a;
    }
    if (a >= n) continue;
    if (!k.usable) {
      unusable |= 1 << a;
      continue;
    }
    if (chosen[a] < 0) chosen[a] = c;
  }
  int mask = 0;
  int argv = 0;
  for (int a = 0; a < n; ++a) {
    if (chosen[a] < 0) continue;
    mask |= 1 << a;
    info->aConstraintUsage[chosen[a]].argvIndex = ++argv;
    info->aConstraintUsage[chosen[a]].omit = 1;
  }
  if (unusable & ~mask) return SQLITE_CONSTRAINT;
  info->idxNum = mask;
  if ((mask & required_mask) != required_mask) {
    info->estimatedCost = 1e300;
    info->estimatedRows = 1000000000;
  } else {
    info->estimatedCost = cost_with_args;
    info->estimatedRows = rows;
  }
  return SQLITE_OK;
}

// ---- the module ------------------------------------------------------------------

// Row buffers kept by a table between calls, so that a repeated query does
// not allocate (and page in) its result memory again.
struct RowSetPool {
  std::vector<std::unique_ptr<RowSet>> free;
  RowSet* take() {
    if (free.empty()) return new RowSet(0);
    RowSet* r = free.back().release();
    free.pop_back();
    return r;
  }
  void give(RowSet* r) {
    if (free.size() >= 2) {
      delete r;
      return;
    }
    r->reset(0);
    free.emplace_back(r);
  }
};

template <class T>
struct Table {
  sqlite3_vtab base;  // first: SQLite sees a sqlite3_vtab*
  T* impl;
  RowSetPool* pool;
};

struct Cursor {
  sqlite3_vtab_cursor base;  // first
  RowSet* rows;
  std::size_t row;
};

template <class T>
int setError(sqlite3_vtab* vt, const std::string& msg) {
  sqlite3_free(vt->zErrMsg);
  vt->zErrMsg = sqlite3_mprintf("%s: %s", T::kName, msg.c_str());
  return SQLITE_ERROR;
}

template <class T>
struct Module {
  static int connect(sqlite3* db, void*, int, const char* const*, sqlite3_vtab** out, char** err) {
    int rc = sqlite3_declare_vtab(db, T::kSchema);
    if (rc != SQLITE_OK) return rc;
    sqlite3_vtab_config(db, SQLITE_VTAB_INNOCUOUS);
    auto* t = static_cast<Table<T>*>(sqlite3_malloc(sizeof(Table<T>)));
    if (!t) return SQLITE_NOMEM;
    t->base = sqlite3_vtab{};
    t->impl = nullptr;
    t->pool = nullptr;
    try {
      t->impl = new T(db);
      t->pool = new RowSetPool;
    } catch (const std::exception& e) {
      delete t->impl;
      sqlite3_free(t);
      *err = sqlite3_mprintf("%s: %s", T::kName, e.what());
      return SQLITE_ERROR;
    }
    *out = &t->base;
    return SQLITE_OK;
  }
  static int disconnect(sqlite3_vtab* vt) {
    auto* t = reinterpret_cast<Table<T>*>(vt);
    delete t->impl;
    delete t->pool;
    sqlite3_free(t);
    return SQLITE_OK;
  }
  // idxNum: bits 0..7 are the table's own plan bits (its argument mask); bits
  // 8..30 carry colUsed for columns 0..22 (a column from 22 up sets bit 30,
  // which then stands for "22 and above").
  static int bestIndex(sqlite3_vtab* vt, sqlite3_index_info* info) {
    try {
      int rc = reinterpret_cast<Table<T>*>(vt)->impl->bestIndex(info);
      if (rc == SQLITE_OK) {
        std::uint64_t used = info->colUsed;
        std::uint64_t bits = used & ((std::uint64_t{1} << 22) - 1);
        if (used >> 22) bits |= std::uint64_t{1} << 22;
        info->idxNum = (info->idxNum & 0xFF) | static_cast<int>(bits << 8);
      }
      return rc;
    } catch (const std::exception& e) {
      return setError<T>(vt, e.what());
    }
  }
  static int open(sqlite3_vtab* vt, sqlite3_vtab_cursor** out) {
    auto* c = static_cast<Cursor*>(sqlite3_malloc(sizeof(Cursor)));
    if (!c) return SQLITE_NOMEM;
    c->base = sqlite3_vtab_cursor{};
    c->row = 0;
    try {
      c->rows = reinterpret_cast<Table<T>*>(vt)->pool->take();
    } catch (const std::bad_alloc&) {
      sqlite3_free(c);
      return SQLITE_NOMEM;
    }
    *out = &c->base;
    return SQLITE_OK;
  }
  static int close(sqlite3_vtab_cursor* cur) {
    auto* c = reinterpret_cast<Cursor*>(cur);
    try {
      reinterpret_cast<Table<T>*>(cur->pVtab)->pool->give(c->rows);
    } catch (...) {
      delete c->rows;
    }
    sqlite3_free(c);
    return SQLITE_OK;
  }
  static int filter(sqlite3_vtab_cursor* cur, int idx_num, const char*, int, sqlite3_value** argv) {
    auto* c = reinterpret_cast<Cursor*>(cur);
    auto* t = reinterpret_cast<Table<T>*>(cur->pVtab);
    c->row = 0;
    try {
      c->rows->reset(0);
      std::uint64_t used = static_cast<std::uint64_t>(idx_num) >> 8;
      if (used & (std::uint64_t{1} << 22)) used |= ~((std::uint64_t{1} << 22) - 1);
      c->rows->setUsed(used);
      t->impl->filter(idx_num & 0xFF, argv, *c->rows);
      return SQLITE_OK;
    } catch (const std::bad_alloc&) {
      c->rows->reset(0);
      return SQLITE_NOMEM;
    } catch (const std::exception& e) {
      c->rows->reset(0);
      return setError<T>(cur->pVtab, e.what());
    }
  }
  static int next(sqlite3_vtab_cursor* cur) {
    ++reinterpret_cast<Cursor*>(cur)->row;
    return SQLITE_OK;
  }
  static int eof(sqlite3_vtab_cursor* cur) {
    auto* c = reinterpret_cast<Cursor*>(cur);
    return c->row >= c->rows->rows();
  }
  static int column(sqlite3_vtab_cursor* cur, sqlite3_context* ctx, int col) {
    auto* c = reinterpret_cast<Cursor*>(cur);
    if (col < 0 || col >= c->rows->columns()) {
      sqlite3_result_null(ctx);
      return SQLITE_OK;
    }
    c->rows->result(ctx, c->row, col);
    return SQLITE_OK;
  }
  static int rowid(sqlite3_vtab_cursor* cur, sqlite_int64* out) {
    *out = static_cast<sqlite_int64>(reinterpret_cast<Cursor*>(cur)->row);
    return SQLITE_OK;
  }

  static const sqlite3_module* get() {
    static const sqlite3_module m = [] {
      sqlite3_module x{};
      x.iVersion = 0;
      x.xCreate = nullptr;  // eponymous-only: no CREATE VIRTUAL TABLE
      x.xConnect = connect;
      x.xBestIndex = bestIndex;
      x.xDisconnect = disconnect;
      x.xDestroy = disconnect;
      x.xOpen = open;
      x.xClose = close;
      x.xFilter = filter;
      x.xNext = next;
      x.xEof = eof;
      x.xColumn = column;
      x.xRowid = rowid;
      return x;
    }();
    return &m;
  }
};

template <class T>
int registerModule(sqlite3* db) {
  return sqlite3_create_module_v2(db, T::kName, Module<T>::get(), nullptr, nullptr);
}

}  // namespace sgdb::query::vtab
