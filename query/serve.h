// The robot bridge's protocol (`sgdb serve`, docs/serve.md): one JSON request
// line in, one JSON response line out.  The transport (stdin/stdout, a TCP
// connection) lives in cli/cmd_serve.cc; this is the part a fuzzer and the
// tests drive directly.
//
//   query::ServeSession s("world.db", plan_handler);   // its own connection
//   s.respond(R"({"id": 1, "op": "ping"})");            // {"id":1,"ok":true,...}
//
// Ops: ping, scenes, open_episode, state, observe, apply, sql (read-only),
// plan_step and plan (through the PlanHandler).  A bad request is answered
// {"ok": false, "error": {"code": C, "message": M}} with an engine::Code name;
// "internal" would be a bug.  A request over a ServeLimits limit (a line too
// long, JSON nested too deep, an answer with too many rows or bytes, an sql
// request past its time budget) is refused the same way.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "engine/error.h"
#include "storage/store.h"

namespace sgdb::query {

// A plan_step (loop == false) or plan (loop == true) request, validated.
struct PlanCall {
  storage::EpisodeId episode = 0;
  storage::EpisodeInfo info;  // the episode, as read for this request
  std::string instruction;    // the request's, else the episode's own
  bool loop = false;
  int max_steps = 40;  // plan only
  // plan only: by search over snapshots (planner/search.h; the default), or
  // with the greedy loop and its rules ("greedy": true in the request).
  bool search = true;
};

// Answers a PlanCall with the response's fields as a JSON object text.
// Throws engine::Error for a request it cannot serve.
using PlanHandler = std::function<std::string(storage::Store& store, const PlanCall& call)>;

// What one request may cost.  Over a limit, a request is answered with
// {"code": "too large"} or {"code": "timeout"} naming the limit and its
// `sgdb serve` flag, and nothing is written.
struct ServeLimits {
  std::size_t max_line_bytes = 16 << 20;    // --max-line-bytes: one request line
  int max_depth = 64;                       // --max-depth: JSON nesting of a request
  std::int64_t max_rows = 100000;           // --max-rows: rows of one sql answer
  std::size_t max_result_bytes = 16 << 20;  // --max-result-bytes: one sql answer
  int time_budget_ms = 10000;               // --time-budget-ms: one sql request
};

// The response line refusing a request that could not be read as one (so it
// has no id): {"id": null, "ok": false, "error": {"code": C, "message": M}}.
// ServeSession answers bad requests this way; so does the transport, for a
// client it turns away.
std::string refusalLine(engine::Code code, const std::string& message);

class ServeSession {
 public:
  // Opens `db_path` (created if missing) on a connection of its own; "sql"
  // requests use a second, read-only one opened on first use, under the
  // read-only policy (query/sql_policy.h).  Without a `plan` handler,
  // plan_step and plan answer an invalid-argument error.  Throws the Store's
  // errors when the database cannot be opened.
  explicit ServeSession(const std::string& db_path, PlanHandler plan = {}, ServeLimits limits = {});

  // `gone()` is asked now and then while an sql request runs; when it says
  // true (the client went away) the request is stopped.
  void setCancelCheck(std::function<bool()> gone);
  ~ServeSession();
  ServeSession(const ServeSession&) = delete;
  ServeSession& operator=(const ServeSession&) = delete;

  // The response line (no newline) for one request line.  Never throws.
  std::string respond(std::string_view line);

  // The response to a request line that was longer than max_line_bytes and
  // was not read whole (the transport skips to its end).
  std::string refuseLongLine() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgdb::query
