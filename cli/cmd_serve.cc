// `sgdb serve`: the robot bridge.  A JSON-lines protocol over stdin/stdout or a
// loopback TCP port lets a ROS 2 node (or any process) use the store and the
// planner without linking C++.  Protocol reference: docs/serve.md.
//
//   sgdb serve --db world.db --stdio
//   sgdb serve --db world.db --port 7411            # 127.0.0.1 only (--bind to change)
//
// Hostile or broken clients (docs/bad-inputs.md): SIGPIPE is ignored and
// sockets written with MSG_NOSIGNAL, so a client that hangs up only ends its
// own connection; request lines are read in one linear pass and cut at
// --max-line-bytes; query::ServeLimits bound each request (query/serve.h); an sql
// request stops when its client goes away; at most --max-clients at once.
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
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "cli/planner_module.h"
#include "cli/registry.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "planner/planner.h"
#include "query/line_reader.h"
#include "query/serve.h"
#include "storage/store.h"

namespace sgdb::cli {
namespace {

using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;

struct ServeOptions {
  std::string db, model, bind = "127.0.0.1";
  int port = -1;
  bool stdio = false;
  query::ServeLimits limits;
  int max_clients = 32;
  std::size_t max_nodes = planner::PlannerOptions{}.max_nodes;  // 0 = no cap
};

// The plan ops, answered by the planner module (cli/planner_module.h): loaded
// on the first plan request, its planner shared by all sessions.
query::PlanHandler planHandler(const ServeOptions& o) {
  struct Lazy {
    std::once_flag once;
    query::PlanHandler handler;
  };
  auto lazy = std::make_shared<Lazy>();
  return [lazy, model = o.model, max_nodes = o.max_nodes](storage::Store& store,
                                                          const query::PlanCall& call) {
    std::call_once(lazy->once,
                   [&] { lazy->handler = plannerServices().serve_handler(model, max_nodes); });
    return lazy->handler(store, call);
  };
}

// Writes all of `out`; false when the peer is gone (EPIPE, reset).  SIGPIPE
// is ignored by serve and sockets are written with MSG_NOSIGNAL, so a client
// that hangs up is an error here, never a signal that ends the server.
bool writeAll(int fd, const std::string& out, bool socket) {
  for (std::size_t off = 0; off < out.size();) {
    ssize_t w = socket ? ::send(fd, out.data() + off, out.size() - off, MSG_NOSIGNAL)
                       : ::write(fd, out.data() + off, out.size() - off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    off += static_cast<std::size_t>(w);
  }
  return true;
}

// The client has hung up on `fd` (for a socket: it closed or reset; for the
// write end of a pipe: its reader is gone).
bool hungUp(int fd, short events) {
  pollfd p{fd, events, 0};
  if (::poll(&p, 1, 0) <= 0) return false;
  return (p.revents & (POLLHUP | POLLERR | POLLRDHUP)) != 0;
}

// Serves one client: request lines from `in`, responses to `out`.
void serveLines(query::ServeSession& s, int in, int out, bool socket, std::size_t max_line) {
  query::LineReader reader(query::fdReader(in), max_line);
  std::string line;
  for (;;) {
    auto got = reader.next(line);
    if (got == query::LineReader::Got::kEnd) return;
    std::string resp;
    if (got == query::LineReader::Got::kTooLong) {
      resp = s.refuseLongLine();
    } else {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      resp = s.respond(line);
    }
    resp += '\n';
    if (!writeAll(out, resp, socket)) return;
  }
}

void serveStdio(const ServeOptions& o, const query::PlanHandler& plan) {
  query::ServeSession s(o.db, plan, o.limits);
  // Not stdin: a client may send all its requests and close its end at once.
  s.setCancelCheck([] { return hungUp(STDOUT_FILENO, POLLOUT); });
  serveLines(s, STDIN_FILENO, STDOUT_FILENO, /*socket=*/false, o.limits.max_line_bytes);
}

void serveClient(int fd, const ServeOptions& o, const query::PlanHandler& plan) {
  try {
    query::ServeSession s(o.db, plan, o.limits);
    s.setCancelCheck([fd] { return hungUp(fd, POLLRDHUP); });
    serveLines(s, fd, fd, /*socket=*/true, o.limits.max_line_bytes);
  } catch (const std::exception& e) {
    fmt::print(stderr, "sgdb serve: connection closed: {}\n", e.what());
  }
  ::close(fd);
}

bool isLoopback(const sockaddr* a) {
  if (a->sa_family == AF_INET)
    return (ntohl(reinterpret_cast<const sockaddr_in*>(a)->sin_addr.s_addr) >> 24) == 127;
  if (a->sa_family == AF_INET6) {
    const auto& in6 = reinterpret_cast<const sockaddr_in6*>(a)->sin6_addr;
    if (IN6_IS_ADDR_LOOPBACK(&in6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&in6) && in6.s6_addr[12] == 127;
  }
  return false;
}

std::string addressText(const sockaddr* a) {
  char host[INET6_ADDRSTRLEN] = "?";
  std::uint16_t port = 0;
  if (a->sa_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(a);
    inet_ntop(AF_INET, &v4->sin_addr, host, sizeof host);
    port = ntohs(v4->sin_port);
    return fmt::format("{}:{}", host, port);
  }
  const auto* v6 = reinterpret_cast<const sockaddr_in6*>(a);
  inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof host);
  port = ntohs(v6->sin6_port);
  return fmt::format("[{}]:{}", host, port);
}

// A listening socket on --bind (an IPv4 or IPv6 address, or a host name
// such as localhost) and --port.
int listenOn(const ServeOptions& o) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* res = nullptr;
  const std::string port = std::to_string(o.port);
  if (int rc = ::getaddrinfo(o.bind.c_str(), port.c_str(), &hints, &res); rc != 0)
    throw Error(Code::kInvalidArgument, fmt::format("--bind {}: not an address or host name ({})",
                                                    o.bind, gai_strerror(rc)));
  int fd = -1;
  std::string tried;
  for (addrinfo* ai = res; ai && fd < 0; ai = ai->ai_next) {
    int s = ::socket(ai->ai_family, ai->ai_socktype | SOCK_CLOEXEC, ai->ai_protocol);
    if (s < 0) continue;
    int one = 1;
    setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(s, ai->ai_addr, ai->ai_addrlen) == 0 && ::listen(s, 64) == 0) {
      fd = s;
      if (!isLoopback(ai->ai_addr))
        fmt::print(stderr,
                   "sgdb serve: WARNING: {} is not a loopback address. Every host that can reach "
                   "it can read and write {} and run the planner: the bridge has no "
                   "authentication. Use --bind 127.0.0.1 (or ::1, localhost) unless this is "
                   "what you want.\n",
                   o.bind, o.db);
    } else {
      tried += fmt::format(" {}", addressText(ai->ai_addr));
      ::close(s);
    }
  }
  ::freeaddrinfo(res);
  if (fd < 0)
    throw Error(Code::kBusy,
                fmt::format("cannot listen on {} port {} (tried{})", o.bind, o.port, tried));
  return fd;
}

void serveTcp(const ServeOptions& o, const query::PlanHandler& plan) {
  const int fd = listenOn(o);
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  fmt::print(stderr, "sgdb serve: listening on {} (database {}, at most {} clients)\n",
             addressText(reinterpret_cast<sockaddr*>(&addr)), o.db, o.max_clients);
  std::fflush(stderr);
  auto clients = std::make_shared<std::atomic<int>>(0);
  for (;;) {
    int c = ::accept4(fd, nullptr, nullptr, SOCK_CLOEXEC);
    if (c < 0) {
      if (errno == EMFILE || errno == ENFILE || errno == ENOMEM || errno == ENOBUFS)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));  // no busy loop
      continue;
    }
    if (clients->fetch_add(1) >= o.max_clients) {
      clients->fetch_sub(1);
      writeAll(c,
               query::refusalLine(Code::kBusy, fmt::format("the server has {} clients already "
                                                           "(--max-clients); try again later",
                                                           o.max_clients)) +
                   "\n",
               /*socket=*/true);
      ::close(c);
      continue;
    }
    try {
      std::thread([c, &o, &plan, clients] {
        serveClient(c, o, plan);
        clients->fetch_sub(1);
      }).detach();
    } catch (const std::system_error&) {  // no thread to be had: refuse this client
      clients->fetch_sub(1);
      ::close(c);
    }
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
  sub->add_option("--bind", o->bind,
                  "address to listen on: 127.0.0.1, ::1, localhost, or (with a loud warning) "
                  "any other")
      ->capture_default_str();
  sub->add_option("--model", o->model, "planner checkpoint (default: the shipped model)");
  auto& l = o->limits;
  sub->add_option("--max-line-bytes", l.max_line_bytes, "longest request line")
      ->capture_default_str();
  sub->add_option("--max-depth", l.max_depth, "deepest JSON nesting of a request")
      ->capture_default_str();
  sub->add_option("--max-rows", l.max_rows, "most rows in one sql answer")->capture_default_str();
  sub->add_option("--max-result-bytes", l.max_result_bytes, "largest sql answer (bytes)")
      ->capture_default_str();
  sub->add_option("--time-budget-ms", l.time_budget_ms, "time budget of one sql request")
      ->capture_default_str();
  sub->add_option("--max-clients", o->max_clients, "most TCP clients served at once")
      ->capture_default_str();
  sub->add_option(
         "--max-nodes", o->max_nodes,
         "most scene nodes the network reads; a larger scene is read through its candidates "
         "(rooms, the robot's nodes, what the instruction names, furniture); 0 = no cap")
      ->capture_default_str();
  sub->callback([o] {
    if (o->stdio == (o->port >= 0))
      throw Error(Code::kInvalidArgument, "say how to serve: --stdio or --port P");
    if (o->port > 65535) throw Error(Code::kInvalidArgument, "--port must be 0..65535");
    const auto& l = o->limits;
    if (l.max_line_bytes < 64 || l.max_depth < 2 || l.max_rows < 1 || l.max_result_bytes < 64 ||
        l.time_budget_ms < 1 || o->max_clients < 1)
      throw Error(Code::kInvalidArgument,
                  "the limits must be positive (--max-line-bytes and --max-result-bytes at least "
                  "64, --max-depth at least 2)");
    // A client that hangs up must not end the server: write errors instead.
    std::signal(SIGPIPE, SIG_IGN);
    const query::PlanHandler plan = planHandler(*o);
    if (o->stdio)
      serveStdio(*o, plan);
    else
      serveTcp(*o, plan);
  });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(serve, sgdb::cli::setup)
