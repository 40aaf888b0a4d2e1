#include "query/serve.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>
#include <utility>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/goal.h"
#include "engine/grid_json.h"
#include "query/sql_policy.h"
#include "query/sql_session.h"
#include "storage/sqlite.h"

namespace sgdb::query {
namespace {

using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;

std::int64_t needInt(const json& r, const char* key) {
  if (!r.contains(key) || !r[key].is_number_integer())
    throw Error(Code::kInvalidArgument, fmt::format("'{}' (an integer) is required", key));
  // JSON numbers above INT64_MAX arrive unsigned: refuse them, don't wrap.
  if (r[key].is_number_unsigned() &&
      r[key].get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))
    throw Error(Code::kInvalidArgument, fmt::format("'{}' is {}, out of range (at most {})", key,
                                                    r[key].get<std::uint64_t>(), INT64_MAX));
  return r[key].get<std::int64_t>();
}

// True when `text`, read as JSON, nests arrays and objects deeper than
// `limit` (brackets inside strings do not count).  Checked before parsing, so
// a hostile line costs one pass and no recursion anywhere.
bool nestsDeeperThan(std::string_view text, int limit) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > limit) return true;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return false;
}

std::string needString(const json& r, const char* key) {
  if (!r.contains(key) || !r[key].is_string())
    throw Error(Code::kInvalidArgument, fmt::format("'{}' (a string) is required", key));
  return r[key].get<std::string>();
}

std::optional<std::int64_t> optInt(const json& r, const char* key) {
  if (!r.contains(key) || r[key].is_null()) return std::nullopt;
  return needInt(r, key);
}

std::string optString(const json& r, const char* key, std::string fallback = {}) {
  if (!r.contains(key) || r[key].is_null()) return fallback;
  return needString(r, key);
}

}  // namespace

struct ServeSession::Impl {
  Impl(const std::string& path, PlanHandler plan, ServeLimits limits)
      : limits_(limits), path_(path), store_(storage::Store::open(path)), plan_(std::move(plan)) {}

  ServeLimits limits_;
  std::function<bool()> gone_;

  json handle(const json& r) {
    const std::string op = needString(r, "op");
    if (op == "ping") return {{"schema_version", store_->schemaVersion()}};
    if (op == "scenes") return scenes();
    if (op == "open_episode") return openEpisode(r);
    if (op == "state") return state(r);
    if (op == "observe") return observe(r);
    if (op == "apply") return apply(r);
    if (op == "sql") return sql(r);
    if (op == "plan_step" || op == "plan") return plan(r, op == "plan");
    throw Error(Code::kInvalidArgument,
                fmt::format("unknown op '{}' (ping, scenes, open_episode, state, observe, "
                            "plan_step, apply, plan, sql)",
                            op));
  }

 private:
  json scenes() {
    json out = json::array();
    for (const auto& s : store_->scenes())
      out.push_back({{"id", s.id}, {"name", s.name}, {"nodes", s.nodes}, {"episodes", s.episodes}});
    return {{"scenes", out}};
  }

  storage::SceneId sceneOf(const json& r) {
    if (r.contains("scene") && r["scene"].is_number_integer()) {
      auto id = r["scene"].get<std::int64_t>();
      if (!store_->hasScene(id)) throw Error(Code::kNotFound, fmt::format("no scene {}", id));
      return id;
    }
    auto name = needString(r, "scene");
    auto sc = store_->findScene(name);
    if (!sc) throw Error(Code::kNotFound, fmt::format("no scene '{}'", name));
    return *sc;
  }

  json openEpisode(const json& r) {
    storage::NewEpisode ne;
    ne.scene = sceneOf(r);
    ne.instruction = optString(r, "instruction");
    ne.origin = "serve";
    ne.profile = optString(r, "profile", "grid");
    auto w0 =
        engine::startWorld(store_->blueprint(ne.scene), optInt(r, "near"), optInt(r, "holding"));
    auto ep = store_->createEpisode(ne, w0);
    return {{"episode", ep}, {"stage", 0}};
  }

  json state(const json& r) {
    const auto ep = needInt(r, "episode");
    auto info = store_->episode(ep);
    const auto stage = optInt(r, "stage").value_or(info.latest);
    if (stage < 0 || stage > info.latest)
      throw Error(Code::kNotFound,
                  fmt::format("episode {} has stages 0..{}, not {}", ep, info.latest, stage));
    auto w = store_->snapshot(ep, static_cast<engine::StageIndex>(stage));
    return {{"episode", ep},
            {"stage", stage},
            {"latest", info.latest},
            {"finished", info.finished},
            {"robot_graph", json::parse(engine::grid::dumpRobotGraph(w.robot))},
            {"scene_graph", json::parse(engine::grid::dumpSceneGraph(w.scene))}};
  }

  json observe(const json& r) {
    const auto ep = needInt(r, "episode");
    auto w = store_->current(ep);
    if (r.contains("scene_graph"))
      w.scene = engine::grid::parseSceneGraph(r["scene_graph"].dump(), "observe: scene_graph");
    if (r.contains("robot_graph"))
      w.robot = engine::grid::parseRobotGraph(r["robot_graph"].dump(), "observe: robot_graph");
    if (!r.contains("scene_graph") && !r.contains("robot_graph"))
      throw Error(Code::kInvalidArgument, "observe needs 'scene_graph' and/or 'robot_graph'");
    return {{"stage", store_->observe(ep, w)}};
  }

  json apply(const json& r) {
    const auto ep = needInt(r, "episode");
    auto s = engine::Subtask::parse(needString(r, "subtask"));
    auto res = store_->applySubtask(ep, s);
    return {{"stage", res.stage},
            {"finished", res.finished},
            {"changed_nodes", res.changes.nodes.size()}};
  }

  // SQLite's progress handler on the reader: stops a statement past its
  // time budget or when the client has gone away.
  static int progress(void* self) {
    auto* me = static_cast<Impl*>(self);
    if (std::chrono::steady_clock::now() > me->deadline_) {
      me->stop_ = Stop::kTimeout;
      return 1;
    }
    if (me->gone_ && (++me->polls_ % 64) == 0 && me->gone_()) {
      me->stop_ = Stop::kGone;
      return 1;
    }
    return 0;
  }

  json sql(const json& r) {
    const std::string text = needString(r, "query");
    std::int64_t max_rows = limits_.max_rows;
    if (auto m = optInt(r, "max_rows")) {
      if (*m < 1)
        throw Error(Code::kInvalidArgument,
                    fmt::format("'max_rows' must be 1 or more, not {}", *m));
      max_rows = std::min(max_rows, *m);
    }
    if (!reader_) {
      reader_ = openForQuery(path_, /*read_only=*/true);
      sqlite3* h = reader_->connection().handle();
      PolicyLimits pl;
      pl.max_value_bytes =
          static_cast<int>(std::min<std::size_t>(limits_.max_result_bytes, INT32_MAX));
      ReadOnlyPolicy::install(h, pl);
      sqlite3_progress_handler(h, 1000, &Impl::progress, this);
    }
    sqlite3* h = reader_->connection().handle();
    deadline_ =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(limits_.time_budget_ms);
    stop_ = Stop::kNone;
    try {
      return runSql(text, max_rows);
    } catch (const Error& e) {
      if (e.code() != Code::kStorage) throw;  // the request's own checks
      const int rc = sqlite3_errcode(h) & 0xff;
      if (rc == SQLITE_INTERRUPT && stop_ == Stop::kTimeout)
        throw Error(Code::kTimeout,
                    fmt::format("sql: stopped after the time budget of {} ms (--time-budget-ms)",
                                limits_.time_budget_ms));
      if (rc == SQLITE_INTERRUPT && stop_ == Stop::kGone)
        throw Error(Code::kTimeout, "sql: stopped, the client went away");
      Error p = policyError(h, rc, e);
      if (p.code() != e.code()) throw p;
      // SQLITE_ERROR is the query's fault (syntax, an sgdb function's argument
      // check), not the store's: an invalid argument of the request.
      if (rc == SQLITE_ERROR) throw Error(Code::kInvalidArgument, fmt::format("sql: {}", e.what()));
      throw;
    }
  }

  json runSql(const std::string& text, std::int64_t max_rows) {
    storage::Statement st(reader_->connection(), text);
    if (st.rest().find_first_not_of(" \t\r\n;") != std::string_view::npos) {
      // More text: refuse a second statement (comments alone are fine).
      bool more = true;
      try {
        storage::Statement next(reader_->connection(), st.rest());
      } catch (const Error& e) {
        more = e.code() != Code::kInvalidArgument;
      }
      if (more) throw Error(Code::kInvalidArgument, "sql: one statement per request");
    }
    if (!sqlite3_stmt_readonly(st.handle()))
      throw Error(Code::kReadOnly, "sql: only read-only statements are served");
    const int n = sqlite3_column_count(st.handle());
    json cols = json::array(), rows = json::array();
    for (int i = 0; i < n; ++i) cols.push_back(sqlite3_column_name(st.handle(), i));
    std::size_t bytes = 0;  // about what the answer's JSON will take
    while (st.step()) {
      if (static_cast<std::int64_t>(rows.size()) >= max_rows)
        throw Error(Code::kTooLarge,
                    fmt::format("sql: the answer has more than {} rows (max_rows; add a LIMIT, or "
                                "raise --max-rows)",
                                max_rows));
      json row = json::array();
      for (int i = 0; i < n; ++i) {
        switch (sqlite3_column_type(st.handle(), i)) {
          case SQLITE_INTEGER:
            row.push_back(st.integer(i));
            bytes += 21;
            break;
          case SQLITE_FLOAT:
            row.push_back(st.real(i));
            bytes += 25;
            break;
          case SQLITE_NULL:
            row.push_back(nullptr);
            bytes += 5;
            break;
          default:
            bytes += static_cast<std::size_t>(sqlite3_column_bytes(st.handle(), i)) + 3;
            if (bytes > limits_.max_result_bytes) break;
            row.push_back(st.text(i));
        }
      }
      if (bytes > limits_.max_result_bytes)
        throw Error(Code::kTooLarge,
                    fmt::format("sql: the answer is larger than {} bytes (--max-result-bytes; ask "
                                "for fewer rows or columns)",
                                limits_.max_result_bytes));
      rows.push_back(std::move(row));
    }
    return {{"columns", cols}, {"rows", rows}};
  }

  json plan(const json& r, bool loop) {
    PlanCall call;
    call.episode = needInt(r, "episode");
    call.info = store_->episode(call.episode);  // kNotFound for an unknown episode
    call.instruction = optString(r, "instruction");
    if (call.instruction.empty()) call.instruction = call.info.instruction;
    call.loop = loop;
    if (loop) {
      const auto steps = optInt(r, "max_steps").value_or(40);
      if (steps < 1 || steps > 10000)
        throw Error(Code::kInvalidArgument,
                    fmt::format("'max_steps' must be 1..10000, not {}", steps));
      call.max_steps = static_cast<int>(steps);
      if (r.contains("greedy") && !r["greedy"].is_null()) {
        if (!r["greedy"].is_boolean())
          throw Error(Code::kInvalidArgument, "'greedy' must be true or false");
        call.search = !r["greedy"].get<bool>();
      }
    }
    if (!plan_) throw Error(Code::kInvalidArgument, "this sgdb was built without the planner");
    // "goal" (plan only): stored with the episode first (checked against the
    // latest stage; SQL goal_of(episode)), and the answer says if it was met.
    if (loop && r.contains("goal")) {
      if (call.info.finished)
        throw Error(
            Code::kInvalidArgument,
            fmt::format("episode {} is already finished; start a new episode", call.episode));
      const engine::World now = store_->current(call.episode);
      store_->setGoal(call.episode, engine::Goal::fromJson(r["goal"].dump(), &now), std::nullopt,
                      "caller");
    }
    json out = json::parse(plan_(*store_, call));
    if (!out.is_object()) throw Error(Code::kInternal, "the plan handler did not answer an object");
    if (loop) {
      if (auto g = store_->goal(call.episode)) {
        engine::GoalTest test(g->goal, store_->snapshot(call.episode, g->stage));
        json unmet = json::array();
        for (const auto& u : test.unmet(store_->current(call.episode))) unmet.push_back(u.text);
        out["goal"] = {{"met", unmet.empty()}, {"unmet", unmet}};
      }
    }
    return out;
  }

  enum class Stop { kNone, kTimeout, kGone };
  std::string path_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<storage::Store> reader_;
  PlanHandler plan_;
  std::chrono::steady_clock::time_point deadline_{};
  Stop stop_ = Stop::kNone;
  unsigned polls_ = 0;
};

ServeSession::ServeSession(const std::string& db_path, PlanHandler plan, ServeLimits limits)
    : impl_(std::make_unique<Impl>(db_path, std::move(plan), limits)) {}
ServeSession::~ServeSession() = default;

void ServeSession::setCancelCheck(std::function<bool()> gone) { impl_->gone_ = std::move(gone); }

std::string refusalLine(Code code, const std::string& message) {
  return json{{"id", nullptr},
              {"ok", false},
              {"error", {{"code", engine::codeName(code)}, {"message", message}}}}
      .dump();
}

std::string ServeSession::refuseLongLine() const {
  return refusalLine(Code::kTooLarge,
                     fmt::format("the request line is longer than {} bytes (--max-line-bytes); "
                                 "it was skipped",
                                 impl_->limits_.max_line_bytes));
}

std::string ServeSession::respond(std::string_view line) {
  if (line.size() > impl_->limits_.max_line_bytes) return refuseLongLine();
  if (nestsDeeperThan(line, impl_->limits_.max_depth))
    return refusalLine(Code::kTooLarge,
                       fmt::format("the request nests arrays or objects deeper than {} "
                                   "(--max-depth)",
                                   impl_->limits_.max_depth));
  json id = nullptr, out;
  try {
    json r;
    try {
      r = json::parse(line);
    } catch (const json::exception& e) {
      throw Error(Code::kBadInput, fmt::format("request is not JSON: {}", e.what()));
    }
    if (!r.is_object()) throw Error(Code::kBadInput, "a request is a JSON object");
    if (r.contains("id")) id = r["id"];
    out = impl_->handle(r);
    out["ok"] = true;
  } catch (const Error& e) {
    out = {{"ok", false}, {"error", {{"code", engine::codeName(e.code())}, {"message", e.what()}}}};
  } catch (const std::exception& e) {
    out = {{"ok", false}, {"error", {{"code", "internal"}, {"message", e.what()}}}};
  }
  json resp = {{"id", id}, {"ok", out["ok"]}};
  for (auto& [k, v] : out.items())
    if (k != "ok") resp[k] = v;
  // Replace invalid UTF-8 (echoed ids, SQL text) rather than throw.
  return resp.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace sgdb::query
