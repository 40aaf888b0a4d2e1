#include "query/shell.h"
#include "query/sql_policy.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "engine/error.h"
#include "query/functions.h"
#include "query/sql_reader.h"

namespace sgdb::query {

using engine::Code;
using engine::Error;

OutputMode parseOutputMode(std::string_view s) {
  if (s == "table") return OutputMode::kTable;
  if (s == "csv") return OutputMode::kCsv;
  if (s == "json") return OutputMode::kJson;
  if (s == "list") return OutputMode::kList;
  throw Error(Code::kInvalidArgument,
              fmt::format("unknown output mode '{}' (table, csv, json, list)", s));
}

std::string_view outputModeName(OutputMode m) {
  switch (m) {
    case OutputMode::kTable:
      return "table";
    case OutputMode::kCsv:
      return "csv";
    case OutputMode::kJson:
      return "json";
    case OutputMode::kList:
      return "list";
  }
  return "?";
}

int terminalWidth() {
  winsize ws{};
  if (isatty(STDOUT_FILENO) && ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0)
    return ws.ws_col;
  if (const char* c = std::getenv("COLUMNS")) {
    int v = std::atoi(c);
    if (v > 0) return v;
  }
  return 0;
}

// ---- formatting -------------------------------------------------------------------

namespace {

// Display width: UTF-8 code points (continuation bytes do not count).
std::size_t displayWidth(std::string_view s) {
  std::size_t n = 0;
  for (unsigned char c : s)
    if ((c & 0xC0) != 0x80) ++n;
  return n;
}

// The first `w` display columns of s (w >= 1), with "…" when cut.
std::string fit(const std::string& s, std::size_t w) {
  if (displayWidth(s) <= w) return s;
  std::string out;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    if ((c & 0xC0) != 0x80) {
      if (n + 1 >= w) break;
      ++n;
    }
    out.push_back(s[i]);
  }
  return out + "\u2026";
}

std::string oneLine(const std::string& s) {
  if (s.find_first_of("\n\r\t") == std::string::npos) return s;
  std::string o;
  for (char c : s) {
    if (c == '\n')
      o += "\\n";
    else if (c == '\r')
      o += "\\r";
    else if (c == '\t')
      o += ' ';
    else
      o += c;
  }
  return o;
}

std::string csvField(const Cell& c) {
  if (c.type == SQLITE_NULL) return "";
  const std::string& s = c.text;
  bool quote = s.find_first_of(",\"\r\n") != std::string::npos ||
               (!s.empty() && (s.front() == ' ' || s.back() == ' '));
  if (!quote) return s;
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"')
      o += "\"\"";
    else
      o += ch;
  }
  return o + "\"";
}

std::string jsonValue(const Cell& c) {
  switch (c.type) {
    case SQLITE_NULL:
      return "null";
    case SQLITE_INTEGER:
      return c.text;
    case SQLITE_FLOAT: {
      // JSON has no inf/nan.
      if (c.text.find_first_of("nN") != std::string::npos ||
          c.text.find("Inf") != std::string::npos)
        return jsonString(c.text);
      return c.text;
    }
    default:
      return jsonString(c.text);
  }
}

void printTable(const ResultSet& r, std::ostream& out, const OutputOptions& o) {
  const std::size_t n = r.columns.size();
  if (n == 0) return;
  std::vector<std::vector<std::string>> text(r.rows.size(), std::vector<std::string>(n));
  std::vector<std::size_t> w(n);
  for (std::size_t c = 0; c < n; ++c) w[c] = std::max<std::size_t>(1, displayWidth(r.columns[c]));
  for (std::size_t i = 0; i < r.rows.size(); ++i)
    for (std::size_t c = 0; c < n && c < r.rows[i].size(); ++c) {
      const Cell& cell = r.rows[i][c];
      text[i][c] = cell.type == SQLITE_NULL ? "NULL" : oneLine(cell.text);
      w[c] = std::max(w[c], displayWidth(text[i][c]));
    }
  if (o.width > 0) {
    auto total = [&] {
      std::size_t t = 1;
      for (auto x : w) t += x + 3;
      return t;
    };
    std::vector<std::size_t> min_w(n);
    for (std::size_t c = 0; c < n; ++c)
      min_w[c] = std::min<std::size_t>(
          w[c], std::max<std::size_t>(4, std::min<std::size_t>(displayWidth(r.columns[c]), 8)));
    while (total() > static_cast<std::size_t>(o.width)) {
      std::size_t best = n;
      for (std::size_t c = 0; c < n; ++c)
        if (w[c] > min_w[c] && (best == n || w[c] > w[best])) best = c;
      if (best == n) break;  // cannot shrink further: let it overflow
      --w[best];
    }
  }
  auto rule = [&] {
    std::string s = "+";
    for (auto x : w) s += std::string(x + 2, '-') + "+";
    out << s << "\n";
  };
  auto line = [&](const std::vector<std::string>& cells, const std::vector<bool>* right) {
    std::string s = "|";
    for (std::size_t c = 0; c < n; ++c) {
      std::string v = fit(cells[c], w[c]);
      std::size_t pad = w[c] - std::min(w[c], displayWidth(v));
      bool r_al = right && (*right)[c];
      s += " ";
      if (r_al) s += std::string(pad, ' ');
      s += v;
      if (!r_al) s += std::string(pad, ' ');
      s += " |";
    }
    out << s << "\n";
  };
  rule();
  line(r.columns, nullptr);
  rule();
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    std::vector<bool> right(n, false);
    for (std::size_t c = 0; c < n && c < r.rows[i].size(); ++c)
      right[c] = r.rows[i][c].type == SQLITE_INTEGER || r.rows[i][c].type == SQLITE_FLOAT;
    line(text[i], &right);
  }
  rule();
}

}  // namespace

void printResult(const ResultSet& r, std::ostream& out, const OutputOptions& o) {
  switch (o.mode) {
    case OutputMode::kTable:
      printTable(r, out, o);
      break;
    case OutputMode::kCsv: {
      if (o.headers) {
        for (std::size_t c = 0; c < r.columns.size(); ++c)
          out << (c ? "," : "") << csvField({SQLITE_TEXT, r.columns[c]});
        out << "\r\n";
      }
      for (const auto& row : r.rows) {
        for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << csvField(row[c]);
        out << "\r\n";
      }
      break;
    }
    case OutputMode::kJson: {
      std::vector<std::string> keys;
      std::map<std::string, int> seen;
      for (const auto& c : r.columns) {
        int k = ++seen[c];
        keys.push_back(jsonString(k == 1 ? c : fmt::format("{}_{}", c, k)));
      }
      for (const auto& row : r.rows) {
        std::string s = "{";
        for (std::size_t c = 0; c < row.size(); ++c) {
          if (c) s += ",";
          s += keys[c] + ":" + jsonValue(row[c]);
        }
        out << s << "}\n";
      }
      break;
    }
    case OutputMode::kList: {
      if (o.headers) {
        for (std::size_t c = 0; c < r.columns.size(); ++c) out << (c ? "|" : "") << r.columns[c];
        out << "\n";
      }
      for (const auto& row : r.rows) {
        for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "|" : "") << row[c].text;
        out << "\n";
      }
      break;
    }
  }
}

namespace {

Cell cellOf(sqlite3_stmt* st, int c) {
  Cell cell;
  cell.type = sqlite3_column_type(st, c);
  switch (cell.type) {
    case SQLITE_NULL:
      break;
    case SQLITE_INTEGER:
      cell.text = std::to_string(sqlite3_column_int64(st, c));
      break;
    case SQLITE_FLOAT:
      cell.text = fmt::format("{}", sqlite3_column_double(st, c));
      break;
    case SQLITE_BLOB: {
      const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(st, c));
      int nb = sqlite3_column_bytes(st, c);
      cell.text = "x'";
      for (int i = 0; i < nb; ++i) cell.text += fmt::format("{:02x}", p[i]);
      cell.text += "'";
      break;
    }
    default: {
      const unsigned char* t = sqlite3_column_text(st, c);
      cell.text.assign(t ? reinterpret_cast<const char*>(t) : "",
                       static_cast<std::size_t>(sqlite3_column_bytes(st, c)));
    }
  }
  return cell;
}

}  // namespace

int runSql(sqlite3* db, std::string_view sql, std::ostream& out, const OutputOptions& o) {
  std::string all(sql);
  const char* p = all.c_str();
  const char* end = p + all.size();
  int count = 0;
  bool printed = false;
  while (p < end) {
    sqlite3_stmt* st = nullptr;
    const char* tail = nullptr;
    int rc = sqlite3_prepare_v2(db, p, static_cast<int>(end - p), &st, &tail);
    if (rc != SQLITE_OK) {
      std::string msg = sqlite3_errmsg(db);
      throw policyError(db, rc, Error(Code::kInvalidArgument, msg));
    }
    if (!st) {  // whitespace or a comment
      p = tail;
      continue;
    }
    std::string text(p, static_cast<std::size_t>(tail - p));
    p = tail;
    ResultSet r;
    int nc = sqlite3_column_count(st);
    for (int c = 0; c < nc; ++c) r.columns.emplace_back(sqlite3_column_name(st, c));
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
      std::vector<Cell> row;
      row.reserve(static_cast<std::size_t>(nc));
      for (int c = 0; c < nc; ++c) row.push_back(cellOf(st, c));
      r.rows.push_back(std::move(row));
    }
    if (rc != SQLITE_DONE) {
      std::string msg = sqlite3_errmsg(db);
      sqlite3_finalize(st);
      throw policyError(db, rc, Error(Code::kInvalidArgument, msg));
    }
    sqlite3_finalize(st);
    ++count;
    if (nc > 0) {
      if (printed && o.mode == OutputMode::kTable) out << "\n";
      printResult(r, out, o);
      printed = true;
    }
  }
  out.flush();
  return count;
}

// ---- the shell ----------------------------------------------------------------------

Shell::Shell(sqlite3* db, std::ostream& out, std::ostream& err) : db_(db), out_(out), err_(err) {}

std::string Shell::prompt() const { return buffer_.empty() ? "sgdb> " : "  ...> "; }

std::string Shell::help() {
  std::string h =
      ".episodes [N|all]      list episodes (first N, default 20)\n"
      ".exit / .quit          leave the shell\n"
      ".functions             the sgdb SQL functions, tables and views\n"
      ".headers on|off        column names in csv and list modes\n"
      ".help                  this text\n"
      ".mode table|csv|json|list  output mode\n"
      ".read FILE             run the SQL in FILE\n"
      ".schema [NAME]         CREATE statements (of NAME, or all)\n"
      ".stage E [S]           robot and scene of stage S (default latest) of episode E\n"
      ".tables                tables and views\n"
      ".timer on|off          print how long each statement took\n"
      ".width N|auto          table width limit (auto = the terminal)\n"
      "Anything else is SQL, run when it ends with ';'.  Example:\n"
      "  SELECT node, label, room_label FROM scene_at(1, 0) WHERE type = 'small_object';\n";
  return h;
}

void Shell::error(const std::string& msg) {
  ++errors_;
  err_ << "Error: " << msg << "\n";
  err_.flush();
}

void Shell::query(const std::string& sql) {
  OutputOptions o = opts_;
  if (auto_width_ && o.mode == OutputMode::kTable) o.width = terminalWidth();
  auto t0 = std::chrono::steady_clock::now();
  try {
    runSql(db_, sql, out_, o);
  } catch (const Error& e) {
    error(e.what());
  }
  if (timer_) {
    double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    out_ << fmt::format("Run Time: {:.3f} ms\n", ms);
  }
  out_.flush();
}

void Shell::runStatement(const std::string& sql) { query(sql); }

bool Shell::feed(const std::string& line) {
  if (buffer_.empty()) {
    std::string t = line;
    t.erase(0, t.find_first_not_of(" \t"));
    if (t.empty()) return true;
    if (t[0] == '.') return meta(t);
  }
  buffer_ += line;
  buffer_ += "\n";
  if (sqlite3_complete(buffer_.c_str())) {
    std::string sql;
    sql.swap(buffer_);
    runStatement(sql);
  }
  return true;
}

std::vector<std::string> Shell::completions(std::string_view prefix) const {
  std::set<std::string> out;
  auto add = [&](std::string w) {
    if (w.size() >= prefix.size() && w.compare(0, prefix.size(), prefix) == 0)
      out.insert(std::move(w));
  };
  if (!prefix.empty() && prefix[0] == '.') {
    const std::string h = help();
    for (std::size_t b = 0; b < h.size();) {
      std::size_t e = h.find('\n', b);
      if (e == std::string::npos) e = h.size();
      if (h[b] == '.') {  // ".exit / .quit          leave the shell": the words before the gap
        const std::string head = h.substr(b, std::min(h.find("  ", b), e) - b);
        std::istringstream words(head);
        for (std::string w; words >> w;)
          if (w.size() > 1 && w[0] == '.') add(w);
      }
      b = e + 1;
    }
    return {out.begin(), out.end()};
  }
  for (const char* sql :
       {"SELECT name FROM sqlite_schema WHERE type IN ('table', 'view')",
        "SELECT name FROM pragma_module_list", "SELECT DISTINCT name FROM pragma_function_list"}) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db_, sql, -1, &st, nullptr) != SQLITE_OK) {
      sqlite3_finalize(st);
      continue;
    }
    while (sqlite3_step(st) == SQLITE_ROW)
      if (auto* t = sqlite3_column_text(st, 0)) add(reinterpret_cast<const char*>(t));
    sqlite3_finalize(st);
  }
  return {out.begin(), out.end()};
}

void Shell::finish() {
  if (buffer_.find_first_not_of(" \t\r\n") == std::string::npos) {
    buffer_.clear();
    return;
  }
  std::string sql;
  sql.swap(buffer_);
  runStatement(sql);
}

namespace {
std::vector<std::string> words(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string w;
  while (in >> w) out.push_back(w);
  return out;
}
std::string quoteSql(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'')
      o += "''";
    else
      o += c;
  }
  return o + "'";
}
bool isInteger(const std::string& s) {
  if (s.empty()) return false;
  std::size_t i = s[0] == '-' ? 1 : 0;
  if (i == s.size()) return false;
  return std::all_of(s.begin() + static_cast<long>(i), s.end(),
                     [](char c) { return c >= '0' && c <= '9'; });
}
}  // namespace

bool Shell::meta(const std::string& line) {
  auto w = words(line);
  const std::string& cmd = w[0];
  auto arg = [&](std::size_t i) -> std::string { return i < w.size() ? w[i] : std::string(); };
  if (cmd == ".quit" || cmd == ".exit") return false;
  if (cmd == ".help") {
    out_ << help();
  } else if (cmd == ".mode") {
    if (w.size() < 2) {
      out_ << "current output mode: " << outputModeName(opts_.mode) << "\n";
    } else {
      try {
        opts_.mode = parseOutputMode(arg(1));
      } catch (const Error& e) {
        error(e.what());
      }
    }
  } else if (cmd == ".headers") {
    if (arg(1) == "on")
      opts_.headers = true;
    else if (arg(1) == "off")
      opts_.headers = false;
    else
      error("usage: .headers on|off");
  } else if (cmd == ".timer") {
    if (arg(1) == "on")
      timer_ = true;
    else if (arg(1) == "off")
      timer_ = false;
    else
      error("usage: .timer on|off");
  } else if (cmd == ".width") {
    if (arg(1) == "auto") {
      auto_width_ = true;
    } else if (isInteger(arg(1)) && std::stoi(arg(1)) >= 0) {
      auto_width_ = false;
      opts_.width = std::stoi(arg(1));
    } else {
      error("usage: .width N|auto  (0 = no limit)");
    }
  } else if (cmd == ".tables") {
    query(
        "SELECT name, type FROM sqlite_schema WHERE type IN ('table','view') AND name NOT "
        "LIKE 'sqlite_%' ORDER BY type, name;");
  } else if (cmd == ".schema") {
    std::string sql = "SELECT sql || ';' AS sql FROM sqlite_schema WHERE sql IS NOT NULL";
    if (w.size() > 1) sql += " AND name = " + quoteSql(arg(1));
    sql += " ORDER BY type = 'view', name;";
    OutputOptions saved = opts_;
    opts_.mode = OutputMode::kList;
    opts_.headers = false;
    query(sql);
    opts_ = saved;
  } else if (cmd == ".functions") {
    ResultSet r;
    r.columns = {"name", "kind", "signature", "summary"};
    for (const auto& f : sqlSurface())
      r.rows.push_back({{SQLITE_TEXT, f.name},
                        {SQLITE_TEXT, f.kind},
                        {SQLITE_TEXT, f.signature},
                        {SQLITE_TEXT, f.summary}});
    OutputOptions o = opts_;
    if (auto_width_ && o.mode == OutputMode::kTable) o.width = terminalWidth();
    printResult(r, out_, o);
  } else if (cmd == ".episodes") {
    std::string limit = "20";
    if (w.size() > 1) {
      if (arg(1) == "all")
        limit = "-1";
      else if (isInteger(arg(1)))
        limit = arg(1);
      else {
        error("usage: .episodes [N|all]");
        return true;
      }
    }
    query(
        "SELECT episode_id, scene_name, task_type, stages, finished, instruction FROM "
        "v_episodes ORDER BY episode_id LIMIT " +
        limit + ";");
    if (limit != "-1") {
      sqlite3_stmt* st = nullptr;
      if (sqlite3_prepare_v2(db_, "SELECT count(*) FROM episode", -1, &st, nullptr) == SQLITE_OK &&
          sqlite3_step(st) == SQLITE_ROW) {
        long long total = sqlite3_column_int64(st, 0);
        long long shown = std::stoll(limit);
        if (total > shown)
          out_ << fmt::format("({} of {} episodes; .episodes all lists every one)\n", shown, total);
      }
      sqlite3_finalize(st);
    }
  } else if (cmd == ".stage") {
    if (w.size() < 2 || w.size() > 3 || !isInteger(arg(1)) ||
        (w.size() == 3 && !isInteger(arg(2)))) {
      error("usage: .stage EPISODE [STAGE]");
      return true;
    }
    std::string e = arg(1), s = w.size() == 3 ? arg(2) : "NULL";
    // Check the episode and stage once (one clear error, not three).
    std::string check = "SELECT count(*) FROM robot_at(" + e + ", " + s + ")";
    sqlite3_stmt* st = nullptr;
    int rc = sqlite3_prepare_v2(db_, check.c_str(), -1, &st, nullptr);
    if (rc == SQLITE_OK) rc = sqlite3_step(st);
    if (rc != SQLITE_ROW) {
      error(sqlite3_errmsg(db_));
      sqlite3_finalize(st);
      return true;
    }
    sqlite3_finalize(st);
    query("SELECT stage, cause, subtask FROM v_stages WHERE episode_id = " + e +
          " AND stage = coalesce(" + s + ", latest_stage(" + e + "));");
    query("SELECT name, type, label, color, state, node FROM robot_at(" + e + ", " + s + ");");
    query(
        "SELECT node, type, label, color, state, container_label AS container, room_label AS "
        "room, since FROM scene_at(" +
        e + ", " + s + ") WHERE type <> '';");
  } else if (cmd == ".read") {
    if (w.size() != 2) {
      error("usage: .read FILE");
      return true;
    }
    std::ifstream in(arg(1));
    if (!in) {
      error(fmt::format("cannot open '{}'", arg(1)));
      return true;
    }
    std::string l;
    while (std::getline(in, l))
      if (!feed(l)) return false;
    finish();
  } else {
    error(fmt::format("unknown command '{}' (.help lists them)", cmd));
  }
  out_.flush();
  return true;
}

}  // namespace sgdb::query
