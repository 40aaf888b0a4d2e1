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

#include <fmt/format.h>
#include <CLI/CLI.hpp>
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
#include "query/cli.h"
#include "query/serve.h"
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

// The plan ops: the shared planner, the loop's step decoder and the loop.
PlanHandler planHandler(SharedPlanner& shared) {
#ifdef SGDB_HAVE_PLANNER
  return [&shared](storage::Store& store, const PlanCall& call) -> std::string {
    const auto& info = call.info;
    const std::string& text = call.instruction;
    const auto& p = shared.get();
    if (call.loop) {
      planner::LoopOptions lo;
      lo.max_steps = call.max_steps;
      return planner::runLoop(store, call.episode, p, text, lo).json();
    }
    if (info.finished)
      throw Error(Code::kInvalidArgument, fmt::format("episode {} is finished", call.episode));
    auto w = store.current(call.episode);
    // The loop's safe decoding (planner::StepDecoder), its undo memory taken
    // from the episode's recorded history.
    planner::StepDecoder decoder(engine::profile(info.profile));
    decoder.resume(store, call.episode);
    auto c = decoder.choose(p.predict(w, text), w);
    if (!c.subtask)
      throw Error(Code::kPrecondition, "no executable subtask among the network's choices");
    return json{{"stage", info.latest},
                {"subtask", c.subtask->str()},
                {"network_choice", c.network_choice.str()},
                {"masked", c.masked()},
                {"undo_avoided", c.undo_avoided},
                {"noop_avoided", c.noop_avoided},
                {"revisit_avoided", c.revisit_avoided},
                {"moved_first", c.moved_first}}
        .dump();
  };
#else
  (void)shared;
  return {};
#endif
}

void serveStdio(const ServeOptions& o, SharedPlanner& planner) {
  ServeSession s(o.db, planHandler(planner));
  std::string line;
  while (std::getline(std::cin, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::cout << s.respond(line) << "\n" << std::flush;
  }
}

void serveClient(int fd, const std::string& db, SharedPlanner& planner) {
  try {
    ServeSession s(db, planHandler(planner));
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
        std::string out = s.respond(line) + "\n";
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
  fmt::print(stderr, "sgdb serve: listening on {}:{} (database {})\n", o.bind, ntohs(addr.sin_port),
             o.db);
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
      "serve",
      "robot bridge: a JSON-lines protocol (open episode, observe, plan step, apply, "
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
