// Scalar SQL functions of sgdb (see query/functions.h for the list).
//
//   latest_stage(episode)                    -> INTEGER
//   room_of(episode, stage, node)            -> TEXT: label of the node's room
//       (engine roomOf: follow containers up to a room; a room is its own room);
//       NULL for the floor or a node in no room.  scene_at's `room` column has the id.
//   path(episode, stage, from_node, to_node) -> TEXT: JSON array of room labels
//       The route between two nodes through the scene's containment links
//       (the `in` edges, taken undirected, so rooms connect through the floor
//       in GRID scenes), found with Boost.Graph's breadth-first search.  Each
//       node on the way is mapped to its room (roomOf) and consecutive repeats
//       are collapsed: path(e, s, apple, pen) = '["kitchen","bedroom"]'; two
//       objects in one room give '["kitchen"]'.  NULL when no route exists.
//   path_nodes(episode, stage, from_node, to_node) -> TEXT: JSON array of node ids
//       The same route, every node: '[5,2,1,0,4,9,10]'.
//   plan_step(episode, stage, instruction)   -> TEXT: next subtask "ACTION LABEL ID"
//       Calls the planner hook (query/functions.h); instruction NULL = the
//       episode's own.  Error "planner not available in this build" until set.
//
// In all of them, stage NULL = the episode's latest stage; unknown episode,
// stage or node is an SQL error naming the function and the valid range.
// A stage read is cached for the statement while the episode argument is
// constant (sqlite3_set_auxdata), so `room_of(1, 0, node)` over a whole
// scene_at(1, 0) reads the stage once.
#include <algorithm>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/breadth_first_search.hpp>

#include "engine/error.h"
#include "query/functions.h"
#include "query/sql_modules.h"
#include "query/sql_vtab.h"

namespace sgdb::query {
namespace {

using engine::Code;
using engine::Error;

// Per-statement cache: a reader with its statements and the last stage read.
struct FnCache {
  explicit FnCache(sqlite3* db) : reader(db) {}
  StageReader reader;
  bool have = false;
  EpisodeId ep = 0;
  StageIndex stage = 0;
  StageRows rows;
  std::unique_ptr<Containment> cont;

  const StageRows& get(EpisodeId e, std::optional<std::int64_t> s) {
    EpisodeMeta m = reader.episode(e);
    StageIndex st = reader.resolveStage(m, s);
    if (!have || ep != e || stage != st) {
      have = false;
      cont.reset();
      reader.read(m, st, rows);
      cont = std::make_unique<Containment>(rows);
      ep = e;
      stage = st;
      have = true;
    }
    return rows;
  }
};

void deleteCache(void* p) { delete static_cast<FnCache*>(p); }

// Runs `body(cache)` with the statement's cache, mapping exceptions to SQL errors.
template <class F>
void withCache(sqlite3_context* ctx, const char* fn, const F& body) {
  auto* cache = static_cast<FnCache*>(sqlite3_get_auxdata(ctx, 0));
  bool fresh = cache == nullptr;
  try {
    if (fresh) cache = new FnCache(sqlite3_context_db_handle(ctx));
    body(*cache);
  } catch (const std::bad_alloc&) {
    sqlite3_result_error_nomem(ctx);
  } catch (const std::exception& e) {
    std::string msg = fmt::format("{}: {}", fn, e.what());
    sqlite3_result_error(ctx, msg.c_str(), static_cast<int>(msg.size()));
  }
  if (fresh && cache) sqlite3_set_auxdata(ctx, 0, cache, deleteCache);  // may free it at once
}

const NodeRow& requireNode(const StageRows& s, sqlite3_value* v, const char* what) {
  auto id = vtab::intArg(v, what, false);
  const NodeRow* n = s.find(*id);
  if (!n) {
    NodeId lo = 0, hi = 0;
    for (std::size_t i = 0; i < s.nodes.size(); ++i) {
      lo = i ? std::min(lo, s.nodes[i].id) : s.nodes[i].id;
      hi = i ? std::max(hi, s.nodes[i].id) : s.nodes[i].id;
    }
    throw Error(Code::kNotFound,
                fmt::format("{} {} does not exist at stage {} of episode {} ({} nodes, ids {}..{})",
                            what, *id, s.stage, s.episode.id, s.nodes.size(), lo, hi));
  }
  return *n;
}

void latestStage(sqlite3_context* ctx, int, sqlite3_value** argv) {
  withCache(ctx, "latest_stage", [&](FnCache& c) {
    auto ep = vtab::intArg(argv[0], "episode", false);
    sqlite3_result_int64(ctx, c.reader.episode(*ep).latest);
  });
}

void roomOf(sqlite3_context* ctx, int, sqlite3_value** argv) {
  withCache(ctx, "room_of", [&](FnCache& c) {
    auto ep = vtab::intArg(argv[0], "episode", false);
    auto st = vtab::intArg(argv[1], "stage", true);
    const StageRows& s = c.get(*ep, st);
    const NodeRow& n = requireNode(s, argv[2], "node");
    auto room = c.cont->roomOf(n.id);
    const NodeRow* r = room ? s.find(*room) : nullptr;
    if (!r) {
      sqlite3_result_null(ctx);
      return;
    }
    sqlite3_result_text(ctx, r->label.data(), static_cast<int>(r->label.size()), SQLITE_TRANSIENT);
  });
}

// The route from `from` to `to` over undirected `in` edges (node ids), empty
// when there is none.
std::vector<NodeId> route(const StageRows& s, NodeId from, NodeId to) {
  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS>;
  std::unordered_map<NodeId, std::size_t> vid;
  vid.reserve(s.nodes.size());
  for (std::size_t i = 0; i < s.nodes.size(); ++i) vid.emplace(s.nodes[i].id, i);
  Graph g(s.nodes.size());
  for (const auto& e : s.edges) {
    if (e.type != "in") continue;
    auto a = vid.find(e.source), b = vid.find(e.target);
    if (a == vid.end() || b == vid.end() || a->second == b->second) continue;
    boost::add_edge(a->second, b->second, g);
  }
  const std::size_t src = vid.at(from), dst = vid.at(to);
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<std::size_t> pred(s.nodes.size(), kNone);
  pred[src] = src;
  boost::breadth_first_search(g, boost::vertex(src, g),
                              boost::visitor(boost::make_bfs_visitor(
                                  boost::record_predecessors(pred.data(), boost::on_tree_edge()))));
  if (pred[dst] == kNone) return {};
  std::vector<NodeId> out;
  for (std::size_t v = dst;; v = pred[v]) {
    out.push_back(s.nodes[v].id);
    if (v == src) break;
  }
  std::reverse(out.begin(), out.end());
  return out;
}

void pathFn(sqlite3_context* ctx, sqlite3_value** argv, bool rooms) {
  const char* fn = rooms ? "path" : "path_nodes";
  withCache(ctx, fn, [&](FnCache& c) {
    auto ep = vtab::intArg(argv[0], "episode", false);
    auto st = vtab::intArg(argv[1], "stage", true);
    const StageRows& s = c.get(*ep, st);
    const NodeRow& a = requireNode(s, argv[2], "from_node");
    const NodeRow& b = requireNode(s, argv[3], "to_node");
    std::vector<NodeId> r = route(s, a.id, b.id);
    if (r.empty()) {
      sqlite3_result_null(ctx);
      return;
    }
    std::string out = "[";
    bool first = true;
    if (rooms) {
      std::optional<NodeId> last;
      for (NodeId n : r) {
        auto room = c.cont->roomOf(n);
        if (!room || room == last) continue;
        last = room;
        if (!first) out += ",";
        first = false;
        out += jsonString(s.find(*room)->label);
      }
    } else {
      for (NodeId n : r) {
        if (!first) out += ",";
        first = false;
        out += std::to_string(n);
      }
    }
    out += "]";
    sqlite3_result_text(ctx, out.data(), static_cast<int>(out.size()), SQLITE_TRANSIENT);
  });
}

void pathRooms(sqlite3_context* ctx, int, sqlite3_value** argv) { pathFn(ctx, argv, true); }
void pathNodes(sqlite3_context* ctx, int, sqlite3_value** argv) { pathFn(ctx, argv, false); }

void planStep(sqlite3_context* ctx, int, sqlite3_value** argv) {
  withCache(ctx, "plan_step", [&](FnCache& c) {
    auto ep = vtab::intArg(argv[0], "episode", false);
    auto st = vtab::intArg(argv[1], "stage", true);
    auto instr = vtab::textArg(argv[2], "instruction", true);
    EpisodeMeta m = c.reader.episode(*ep);
    StageIndex stage = c.reader.resolveStage(m, st);
    if (!planStepAvailable()) throw Error(Code::kModel, "planner not available in this build");
    PlanRequest r;
    r.episode = m.id;
    r.stage = stage;
    r.profile = m.profile;
    r.instruction = instr ? *instr : m.instruction;
    if (r.instruction.empty())
      throw Error(
          Code::kInvalidArgument,
          fmt::format("episode {} has no instruction; pass one as the third argument", m.id));
    const StageRows& s = c.get(m.id, stage);
    engine::World w = toWorld(s);
    r.world = &w;
    std::string out = callPlanStep(r);
    sqlite3_result_text(ctx, out.data(), static_cast<int>(out.size()), SQLITE_TRANSIENT);
  });
}

}  // namespace

int registerScalars(sqlite3* db) {
  struct Fn {
    const char* name;
    int args;
    void (*fn)(sqlite3_context*, int, sqlite3_value**);
  };
  static const Fn kFns[] = {
      {"latest_stage", 1, latestStage}, {"room_of", 3, roomOf},     {"path", 4, pathRooms},
      {"path_nodes", 4, pathNodes},     {"plan_step", 3, planStep},
  };
  for (const auto& f : kFns) {
    int rc = sqlite3_create_function_v2(db, f.name, f.args, SQLITE_UTF8, nullptr, f.fn, nullptr,
                                        nullptr, nullptr);
    if (rc != SQLITE_OK) return rc;
  }
  return SQLITE_OK;
}

}  // namespace sgdb::query
