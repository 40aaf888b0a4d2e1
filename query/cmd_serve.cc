// `sgdb serve`: the robot bridge.  A JSON-lines protocol over stdin/stdout or a
// loopback TCP port lets a ROS 2 node (or any process) use the store and the
// planner without linking C++.  Protocol reference: docs/serve.md.
//
//   sgdb serve --db world.db --stdio
//   sgdb serve --db world.db --port 7411            # 127.0.0.1 only (--bind to change)
//
// One request per line, one response line per request, in order:
//   {"id": 1, "op": "open_episode", "scene": "home", "near": 20, "instruction": "..."}
//   {"id": 1, "ok": true, "episode": 3, "stage": 0}
//   {"id": 2, "op": "plan_step", "episode": 3}
//   {"id": 2, "ok": true, "subtask": "move teacup 3", "network_choice": "move teacup 3", ...}
//   {"id": 9, "op": "nope"}
//   {"id": 9, "ok": false, "error": {"code": "invalid argument", "message": "unknown op 'nope'"}}
//
// Every TCP connection has its own database connection: readers (state, sql)
// run concurrently with a writer (SQLite WAL); writes are serialised by SQLite
// and each is one transaction.  The planner is loaded once, on first use, and
// shared.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "engine/effects.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "query/cli.h"
#include "query/sql_session.h"
#include "storage/sqlite.h"
#include "storage/store.h"

#ifdef SGDB_HAVE_PLANNER
#include "planner/closed_loop.h"
#include "planner/planner.h"
#endif

namespace sgdb::query {
namespace {

using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;

struct ServeOptions {
  std::string db, model, bind = "127.0.0.1";
  int port = -1;
  bool stdio = false;
};

#ifdef SGDB_HAVE_PLANNER
// The planner, loaded on first use and shared by all sessions.
class SharedPlanner {
 public:
  explicit SharedPlanner(std::string model) : model_(std::move(model)) {}
  const planner::Planner& get() {
    std::lock_guard<std::mutex> lock(mu_);
    if (!p_) {
      planner::PlannerOptions po;
      po.model = model_;
      po.threads = 1;
      p_ = planner::Planner::load(po);
    }
    return *p_;
  }

 private:
  std::string model_;
  std::mutex mu_;
  std::unique_ptr<planner::Planner> p_;
};
#else
struct SharedPlanner {
  explicit SharedPlanner(std::string) {}
};
#endif

std::int64_t needInt(const json& r, const char* key) {
  if (!r.contains(key) || !r[key].is_number_integer())
    throw Error(Code::kInvalidArgument, fmt::format("'{}' (an integer) is required", key));
  return r[key].get<std::int64_t>();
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

// One client: its own database connection.
class Session {
 public:
  Session(const std::string& path, SharedPlanner& planner)
      : path_(path), store_(storage::Store::open(path)), planner_(planner) {}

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
    ne.instruction = r.value("instruction", std::string());
    ne.origin = "serve";
    ne.profile = r.value("profile", std::string("grid"));
    auto w0 = engine::startWorld(store_->blueprint(ne.scene), optInt(r, "near"), optInt(r, "holding"));
    auto ep = store_->createEpisode(ne, w0);
    return {{"episode", ep}, {"stage", 0}};
  }

  json state(const json& r) {
    const auto ep = needInt(r, "episode");
    auto info = store_->episode(ep);
    const auto stage = optInt(r, "stage").value_or(info.latest);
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
    return {{"stage", res.stage}, {"finished", res.finished}, {"changed_nodes", res.changes.nodes.size()}};
  }

  json sql(const json& r) {
    if (!reader_) reader_ = openForQuery(path_, /*read_only=*/true);
    storage::Statement st(reader_->connection(), needString(r, "query"));
    if (!sqlite3_stmt_readonly(st.handle()))
      throw Error(Code::kReadOnly, "sql: only read-only statements are served");
    const int n = sqlite3_column_count(st.handle());
    json cols = json::array(), rows = json::array();
    for (int i = 0; i < n; ++i) cols.push_back(sqlite3_column_name(st.handle(), i));
    while (st.step()) {
      json row = json::array();
      for (int i = 0; i < n; ++i) {
        switch (sqlite3_column_type(st.handle(), i)) {
          case SQLITE_INTEGER: row.push_back(st.integer(i)); break;
          case SQLITE_FLOAT: row.push_back(st.real(i)); break;
          case SQLITE_NULL: row.push_back(nullptr); break;
          default: row.push_back(st.text(i));
        }
      }
      rows.push_back(std::move(row));
    }
    return {{"columns", cols}, {"rows", rows}};
  }

  json plan(const json& r, bool loop) {
#ifdef SGDB_HAVE_PLANNER
    const auto ep = needInt(r, "episode");
    auto info = store_->episode(ep);
    const std::string text = r.value("instruction", info.instruction);
    const auto& p = planner_.get();
    if (loop) {
      planner::LoopOptions lo;
      lo.max_steps = static_cast<int>(optInt(r, "max_steps").value_or(40));
      return json::parse(planner::runLoop(*store_, ep, p, text, lo).json());
    }
    if (info.finished) throw Error(Code::kInvalidArgument, fmt::format("episode {} is finished", ep));
    auto w = store_->current(ep);
    auto pred = p.predict(w, text);
    auto best = planner::bestFeasible(pred, w, engine::profile(info.profile));
    if (!best)
      throw Error(Code::kPrecondition, "no executable subtask among the network's choices");
    return {{"stage", info.latest},
            {"subtask", best->str()},
            {"network_choice", pred.subtask.str()},
            {"masked", !(*best == pred.subtask)}};
#else
    (void)r;
    (void)loop;
    throw Error(Code::kInvalidArgument, "this sgdb was built without the planner");
#endif
  }

  std::string path_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<storage::Store> reader_;
  SharedPlanner& planner_;
};

// One response line for one request line; never throws.
std::string respond(Session& s, const std::string& line) {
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
    out = s.handle(r);
    out["ok"] = true;
  } catch (const Error& e) {
    out = {{"ok", false}, {"error", {{"code", engine::codeName(e.code())}, {"message", e.what()}}}};
  } catch (const std::exception& e) {
    out = {{"ok", false}, {"error", {{"code", "internal"}, {"message", e.what()}}}};
  }
  json resp = {{"id", id}, {"ok", out["ok"]}};
  for (auto& [k, v] : out.items())
    if (k != "ok") resp[k] = v;
  return resp.dump();
}

void serveStdio(const ServeOptions& o, SharedPlanner& planner) {
  Session s(o.db, planner);
  std::string line;
  while (std::getline(std::cin, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::cout << respond(s, line) << "\n" << std::flush;
  }
}

void serveClient(int fd, const std::string& db, SharedPlanner& planner) {
  try {
    Session s(db, planner);
    std::string buf;
    char chunk[4096];
    for (;;) {
      ssize_t n = ::read(fd, chunk, sizeof chunk);
      if (n <= 0) break;
      buf.append(chunk, static_cast<std::size_t>(n));
      for (std::size_t nl; (nl = buf.find('\n')) != std::string::npos;) {
        std::string line = buf.substr(0, nl);
        buf.erase(0, nl + 1);
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        std::string out = respond(s, line) + "\n";
        for (std::size_t off = 0; off < out.size();) {
          ssize_t w = ::write(fd, out.data() + off, out.size() - off);
          if (w <= 0) throw Error(Code::kStorage, "client went away");
          off += static_cast<std::size_t>(w);
        }
      }
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "sgdb serve: connection closed: {}\n", e.what());
  }
  ::close(fd);
}

void serveTcp(const ServeOptions& o, SharedPlanner& planner) {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw Error(Code::kStorage, "socket() failed");
  int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(o.port));
  if (inet_pton(AF_INET, o.bind.c_str(), &addr.sin_addr) != 1)
    throw Error(Code::kInvalidArgument, fmt::format("--bind {}: not an IPv4 address", o.bind));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 16) != 0) {
    ::close(fd);
    throw Error(Code::kBusy, fmt::format("cannot listen on {}:{}", o.bind, o.port));
  }
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  fmt::print(stderr, "sgdb serve: listening on {}:{} (database {})\n", o.bind, ntohs(addr.sin_port), o.db);
  std::fflush(stderr);
  for (;;) {
    int c = ::accept(fd, nullptr, nullptr);
    if (c < 0) continue;
    std::thread(serveClient, c, o.db, std::ref(planner)).detach();
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  auto* sub = app.add_subcommand(
      "serve", "robot bridge: a JSON-lines protocol (open episode, observe, plan step, apply, "
               "query) on stdin/stdout or a loopback TCP port; see docs/serve.md");
  sub->add_option("--db", o->db, "database file (created if missing)")->required();
  sub->add_option("--port", o->port, "TCP port (0 = any free port, printed on stderr)");
  sub->add_flag("--stdio", o->stdio, "serve on stdin/stdout");
  sub->add_option("--bind", o->bind, "address to listen on")->capture_default_str();
  sub->add_option("--model", o->model, "planner checkpoint (default: the shipped model)");
  sub->callback([o] {
    if (o->stdio == (o->port >= 0))
      throw Error(Code::kInvalidArgument, "say how to serve: --stdio or --port P");
    if (o->port > 65535) throw Error(Code::kInvalidArgument, "--port must be 0..65535");
    SharedPlanner planner(o->model);
    if (o->stdio)
      serveStdio(*o, planner);
    else
      serveTcp(*o, planner);
  });
}

}  // namespace
}  // namespace sgdb::query

SGDB_COMMAND(serve, sgdb::query::setup)
