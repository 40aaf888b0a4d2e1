#include "query/render.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <fstream>
#include <map>
#include <set>
#include <vector>

#include <fmt/format.h>

#include "engine/error.h"
#include "query/sql_reader.h"

extern char** environ;

namespace sgdb::query {

using engine::Code;
using engine::Error;

std::string fillColor(const std::string& c) {
  static const std::map<std::string, std::string> kColors = {
      {"black", "gray20"},        {"blue", "royalblue"},  {"brown", "sienna"},
      {"green", "palegreen3"},    {"orange", "orange"},   {"pink", "pink"},
      {"purple", "mediumpurple"}, {"red", "tomato"},      {"white", "white"},
      {"yellow", "gold"},         {"gray", "gray70"},     {"grey", "gray70"},
      {"silver", "gray80"},       {"gold", "goldenrod"},  {"beige", "beige"},
      {"cyan", "cyan"},           {"magenta", "magenta"},
  };
  auto it = kColors.find(c);
  return it == kColors.end() ? "lightgray" : it->second;
}

namespace {

bool darkFill(const std::string& c) {
  return c == "black" || c == "blue" || c == "brown" || c == "purple";
}

// A DOT double-quoted string.
std::string q(std::string_view s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o += c;
  }
  return o + "\"";
}

std::string nodeName(const NodeRow& n) {
  if (!n.label.empty()) return n.label;
  if (!n.type.empty()) return n.type;
  return "(blank)";
}

// Appends the DOT of one stage's contents; every DOT id is prefixed by `p`.
// Rooms are laid out in a grid of `cols` columns (invisible edges push each
// room below the one `cols` places before it); only `only` rooms when given.
void emitStage(std::string& o, const StageRows& s, const std::string& p, const RenderOptions& opt,
               const std::string& indent, int cols, const std::set<NodeId>* only) {
  Containment c(s);
  const bool mark = opt.mark_changed && s.stage > 0;
  auto changed = [&](const NodeRow& n) { return mark && n.since == s.stage; };
  auto id = [&](NodeId n) { return q(fmt::format("{}n{}", p, n)); };
  const std::optional<NodeId> near = nodeOfSlot(s, static_cast<int>(engine::Slot::kNear));
  const std::optional<NodeId> robot_room = nodeOfSlot(s, static_cast<int>(engine::Slot::kRoom));

  // Which nodes are drawn, grouped by room (nullopt: outside any room).
  std::map<std::optional<NodeId>, std::vector<const NodeRow*>> by_room;
  std::set<NodeId> drawn;
  std::vector<const NodeRow*> rooms;
  for (const auto& n : s.nodes) {
    if (n.type == engine::node_type::kFloor) continue;
    if (n.type == engine::node_type::kRoom) {
      if (!only || only->count(n.id)) rooms.push_back(&n);
      continue;
    }
    if (n.blank() && !opt.show_blank && !changed(n)) continue;
    auto room = c.roomOf(n.id);
    if (only && room && !only->count(*room)) continue;
    by_room[room].push_back(&n);
    drawn.insert(n.id);
  }

  auto nodeLine = [&](const NodeRow& n, const std::string& ind) {
    std::vector<std::string> a;
    std::string label = nodeName(n);
    if (!n.state.empty()) {
      std::string st = n.state;
      auto u = st.find('_');
      label += "\n(" + (u == std::string::npos ? st : st.substr(u + 1)) + ")";
    }
    label += fmt::format("\n#{}", n.id);
    a.push_back("label=" + q(label));
    if (n.blank()) {
      a.push_back("style=\"rounded,dashed\"");
      a.push_back("fillcolor=white");
    } else {
      a.push_back("fillcolor=" + q(fillColor(n.color)));
      if (darkFill(n.color)) a.push_back("fontcolor=white");
    }
    if (n.type == engine::node_type::kSmall) a.push_back("shape=ellipse");
    if (near && *near == n.id) {
      a.push_back("color=blue");
      a.push_back("penwidth=3");
    }
    if (changed(n)) {
      a.push_back("peripheries=2");
      a.push_back(near && *near == n.id ? "color=\"red:blue\"" : "color=red");
      a.push_back("penwidth=2");
    }
    std::string joined;
    for (std::size_t i = 0; i < a.size(); ++i) joined += (i ? ", " : "") + a[i];
    o += fmt::format("{}{} [{}];\n", ind, id(n.id), joined);
  };

  const NodeRow& robot = s.robot[static_cast<std::size_t>(engine::Slot::kRobot)];
  const NodeRow& held = s.robot[static_cast<std::size_t>(engine::Slot::kHeld)];
  const NodeRow& room_slot = s.robot[static_cast<std::size_t>(engine::Slot::kRoom)];
  auto robotLines = [&](const std::string& ind) {
    std::string rl = "robot";
    if (!robot_room && !room_slot.label.empty()) rl += "\nin " + room_slot.label;
    o += fmt::format(
        "{}{} [label={}, shape=doubleoctagon, fillcolor=lightskyblue, color=blue, "
        "penwidth=2{}];\n",
        ind, q(p + "robot"), q(rl),
        mark && (robot.since == s.stage || held.since == s.stage) ? ", peripheries=3" : "");
    if (!held.blank()) {
      std::string hl = nodeName(held) + "\n(held)";
      o +=
          fmt::format("{}{} [label={}, shape=ellipse, fillcolor={}, color=blue, penwidth=3{}{}];\n",
                      ind, q(p + "held"), q(hl), q(fillColor(held.color)),
                      darkFill(held.color) ? ", fontcolor=white" : "",
                      mark && held.since == s.stage ? ", peripheries=2" : "");
      o += fmt::format("{}{} -> {} [label=\"holds\", color=blue, penwidth=2, arrowhead=normal];\n",
                       ind, q(p + "robot"), q(p + "held"));
    }
  };

  bool robot_placed = false;
  auto anchor = [&](NodeId room) { return q(fmt::format("{}anchor{}", p, room)); };
  for (const NodeRow* r : rooms) {
    o += fmt::format("{}subgraph {} {{\n", indent, q(fmt::format("cluster_{}room{}", p, r->id)));
    std::string in = indent + "  ";
    o += fmt::format("{}{} [label=\"\", shape=point, style=invis, width=0];\n", in, anchor(r->id));
    o += fmt::format("{}label={}; style=\"rounded\"; color=gray40; fontsize=12;\n", in,
                     q(fmt::format("{} #{}", nodeName(*r), r->id)));
    if (changed(*r)) o += in + "color=red; penwidth=2;\n";
    auto it = by_room.find(r->id);
    if (it != by_room.end())
      for (const NodeRow* n : it->second) nodeLine(*n, in);
    if (robot_room && *robot_room == r->id) {
      robotLines(in);
      robot_placed = true;
    }
    o += indent + "}\n";
  }
  // The grid: the anchor of room i sits below every node of room i - cols.
  if (cols > 0)
    for (std::size_t i = static_cast<std::size_t>(cols); i < rooms.size(); ++i) {
      const NodeRow* above = rooms[i - static_cast<std::size_t>(cols)];
      o += fmt::format("{}{} -> {} [style=invis];\n", indent, anchor(above->id),
                       anchor(rooms[i]->id));
      auto it = by_room.find(above->id);
      if (it != by_room.end())
        for (const NodeRow* n : it->second)
          o += fmt::format("{}{} -> {} [style=invis];\n", indent, id(n->id), anchor(rooms[i]->id));
      if (robot_room && *robot_room == above->id)
        o += fmt::format("{}{} -> {} [style=invis];\n", indent, q(p + "robot"),
                         anchor(rooms[i]->id));
      if (robot_room && *robot_room == above->id && !held.blank())
        o +=
            fmt::format("{}{} -> {} [style=invis];\n", indent, q(p + "held"), anchor(rooms[i]->id));
    }
  // Inside a room the anchor is on top.
  if (robot_placed)
    o += fmt::format("{}{} -> {} [style=invis];\n", indent, anchor(*robot_room), q(p + "robot"));
  for (const auto& [room, list] : by_room) {
    if (!room) continue;
    for (const NodeRow* n : list) {
      auto k = c.containerOf(n->id);
      if (k && *k == *room)
        o += fmt::format("{}{} -> {} [style=invis];\n", indent, anchor(*room), id(n->id));
    }
  }
  auto outside = by_room.find(std::nullopt);
  if (outside != by_room.end())
    for (const NodeRow* n : outside->second) nodeLine(*n, indent);
  if (!robot_placed) robotLines(indent);

  // Containment below the room level: content hangs under its container.
  for (const auto& [room, list] : by_room)
    for (const NodeRow* n : list) {
      auto k = c.containerOf(n->id);
      if (!k || !drawn.count(*k)) continue;
      o += fmt::format("{}{} -> {};\n", indent, id(*k), id(n->id));
    }
  if (near && drawn.count(*near))
    o += fmt::format(
        "{}{} -> {} [label=\"near\", style=dashed, color=blue, penwidth=2, constraint=false, "
        "arrowhead=normal];\n",
        indent, q(p + "robot"), id(*near));
}

std::string subtaskAt(StageReader& r, std::int64_t ep, StageIndex stage) {
  storage::Statement& st = r.stmt("SELECT subtask FROM stage WHERE episode_id = ?1 AND stage = ?2");
  st.bind(1, ep).bind(2, static_cast<std::int64_t>(stage));
  std::string s;
  if (st.step() && !st.isNull(0)) s = st.text(0);
  st.reset();
  return s;
}

const char* kHeader =
    "  graph [fontname=\"Helvetica\", fontsize=14, labelloc=t, newrank=true, nodesep=0.25, "
    "ranksep=0.35];\n"
    "  node [shape=box, style=\"rounded,filled\", fontname=\"Helvetica\", fontsize=10, "
    "margin=\"0.08,0.04\"];\n"
    "  edge [arrowhead=none, color=gray45];\n";

}  // namespace

std::string stageDot(sqlite3* db, std::int64_t episode, std::optional<std::int64_t> stage,
                     const RenderOptions& opt) {
  StageReader r(db);
  StageRows s = r.read(episode, stage);
  std::string sub = subtaskAt(r, episode, s.stage);
  std::string title =
      fmt::format("episode {} stage {} of 0..{}", episode, s.stage, s.episode.latest);
  if (!sub.empty()) title += "  |  next: " + sub;
  if (!s.episode.instruction.empty()) title += "\n" + s.episode.instruction;
  std::string o = "digraph sgdb {\n";
  o += kHeader;
  o += "  label=" + q(title) + ";\n";
  int rooms = 0;
  for (const auto& n : s.nodes) rooms += n.type == engine::node_type::kRoom;
  int cols = 1;
  while (cols * cols < rooms) ++cols;
  emitStage(o, s, "", opt, "  ", cols, nullptr);
  o += "}\n";
  return o;
}

std::string stripDot(sqlite3* db, std::int64_t episode, std::optional<std::int64_t> from,
                     std::optional<std::int64_t> to, const RenderOptions& opt) {
  StageReader r(db);
  EpisodeMeta m = r.episode(episode);
  StageIndex a = from ? r.resolveStage(m, from) : 0;
  StageIndex b = r.resolveStage(m, to);
  if (a > b)
    throw Error(Code::kInvalidArgument,
                fmt::format("strip: from stage {} is after to stage {}", a, b));
  if (opt.max_stages > 0 && b - a + 1 > opt.max_stages) b = a + opt.max_stages - 1;
  std::string o = "digraph sgdb {\n";
  o += kHeader;
  std::string title = fmt::format("episode {}: stages {}..{}", episode, a, b);
  if (!m.instruction.empty()) title += "\n" + m.instruction;
  o += "  label=" + q(title) + ";\n";
  // The rooms worth showing: where the robot is, where the subtasks act and
  // where something changes, at any stage of the strip (all rooms with
  // show_all_rooms or when that leaves none).
  std::set<NodeId> involved;
  StageRows s;
  for (StageIndex k = a; k <= b && !opt.show_all_rooms; ++k) {
    r.read(m, k, s);
    Containment c(s);
    auto add = [&](NodeId n) {
      if (auto room = c.roomOf(n)) involved.insert(*room);
    };
    if (auto rr = nodeOfSlot(s, static_cast<int>(engine::Slot::kRoom))) involved.insert(*rr);
    if (auto nn = nodeOfSlot(s, static_cast<int>(engine::Slot::kNear))) add(*nn);
    for (const auto& n : s.nodes)
      if (k > a && n.since == k) add(n.id);
    std::string sub = subtaskAt(r, episode, k);
    if (!sub.empty()) {
      try {
        auto st = engine::Subtask::parse(sub);
        if (st.action != engine::Action::kFinish && s.find(st.object)) add(st.object);
      } catch (const Error&) {
      }
    }
  }
  const std::set<NodeId>* only = involved.empty() ? nullptr : &involved;
  for (StageIndex k = a; k <= b; ++k) {
    r.read(m, k, s);
    std::string sub = subtaskAt(r, episode, k);
    std::string p = fmt::format("s{}_", k);
    o += fmt::format("  subgraph {} {{\n", q(fmt::format("cluster_stage{}", k)));
    o += fmt::format("    label={}; style=\"rounded,bold\"; color=gray20; fontsize=13;\n",
                     q(fmt::format("stage {}{}", k, sub.empty() ? "" : ": " + sub)));
    emitStage(o, s, p, opt, "    ", 0, only);
    o += "  }\n";
  }
  o += "}\n";
  return o;
}

void writeGraph(const std::string& dot, const std::filesystem::path& out) {
  std::string ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  auto writeText = [&](const std::filesystem::path& p) {
    std::ofstream f(p, std::ios::binary);
    if (!f) throw Error(Code::kStorage, fmt::format("{}: cannot write", p.string()));
    f << dot;
    f.close();
    if (!f) throw Error(Code::kStorage, fmt::format("{}: write failed", p.string()));
  };
  if (ext == ".dot" || ext == ".gv") {
    writeText(out);
    return;
  }
  if (ext != ".svg" && ext != ".png" && ext != ".pdf")
    throw Error(Code::kInvalidArgument,
                fmt::format("{}: unknown picture format '{}' (.svg, .png, .pdf or .dot)",
                            out.string(), ext));
  std::filesystem::path tmp = out;
  tmp += fmt::format(".{}.tmp.dot", ::getpid());
  writeText(tmp);
  std::string fmtArg = "-T" + ext.substr(1);
  std::string in = tmp.string(), dst = out.string(), oarg = "-o" + dst;
  // -q: no layout warnings on the user's terminal (spline routing notes).
  std::vector<char*> argv = {const_cast<char*>("dot"),
                             const_cast<char*>("-q"),
                             fmtArg.data(),
                             oarg.data(),
                             in.data(),
                             nullptr};
  pid_t pid = 0;
  int rc = posix_spawnp(&pid, "dot", nullptr, nullptr, argv.data(), environ);
  if (rc != 0) {
    std::filesystem::remove(tmp);
    throw Error(Code::kNotFound,
                "Graphviz 'dot' was not found on PATH (install graphviz, or write a .dot file)");
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::filesystem::remove(tmp);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(Code::kStorage, fmt::format("Graphviz 'dot {}' failed for {} (status {})", fmtArg,
                                            dst, WIFEXITED(status) ? WEXITSTATUS(status) : -1));
}

}  // namespace sgdb::query
