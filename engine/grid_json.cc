#include "engine/grid_json.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <regex>
#include <sstream>
#include <unordered_set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/json_internal.h"

namespace sgdb::engine::grid {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

namespace {

using json_input::bad;
using json_input::parseJson;

const json& field(const json& obj, const char* key, std::string_view where, std::string_view ctx) {
  auto it = obj.find(key);
  if (it == obj.end()) bad(where, fmt::format("{}: missing field \"{}\"", ctx, key));
  return *it;
}

std::int64_t getInt(const json& obj, const char* key, std::string_view where,
                    std::string_view ctx) {
  const json& v = field(obj, key, where, ctx);
  if (!v.is_number_integer()) bad(where, fmt::format("{}: \"{}\" must be an integer", ctx, key));
  return v.get<std::int64_t>();
}

std::string getString(const json& obj, const char* key, std::string_view where,
                      std::string_view ctx) {
  const json& v = field(obj, key, where, ctx);
  if (!v.is_string()) bad(where, fmt::format("{}: \"{}\" must be a string", ctx, key));
  return v.get<std::string>();
}

Node parseNode(const json& j, std::string_view where, std::size_t idx) {
  std::string ctx = fmt::format("nodes[{}]", idx);
  if (!j.is_object()) bad(where, ctx + " must be an object");
  Node n;
  n.id = getInt(j, "id", where, ctx);
  ctx = fmt::format("node {}", n.id);
  n.type = getString(j, "type", where, ctx);
  n.attr_mask = 0;
  auto ait = j.find("attributes");
  if (ait == j.end()) return n;
  const json& a = *ait;
  if (!a.is_object()) bad(where, ctx + ": \"attributes\" must be an object");
  if (a.contains("color")) {
    n.color = getString(a, "color", where, ctx);
    n.attr_mask |= kAttrColor;
  }
  if (a.contains("label")) {
    n.label = getString(a, "label", where, ctx);
    n.attr_mask |= kAttrLabel;
  }
  if (a.contains("position")) {
    const json& p = a["position"];
    if (!p.is_array()) bad(where, ctx + ": \"position\" must be an array");
    for (const auto& x : p) {
      if (!x.is_number()) bad(where, ctx + ": \"position\" must hold numbers");
      n.position.push_back(x.get<double>());
    }
    n.attr_mask |= kAttrPosition;
  }
  if (a.contains("operation")) {
    const json& o = a["operation"];
    if (!o.is_array()) bad(where, ctx + ": \"operation\" must be an array");
    for (const auto& x : o) {
      if (!x.is_string()) bad(where, ctx + ": \"operation\" must hold strings");
      n.operations.push_back(x.get<std::string>());
    }
    n.attr_mask |= kAttrOperation;
  }
  if (a.contains("state")) {
    n.state = getString(a, "state", where, ctx);
    n.attr_mask |= kAttrState;
  }
  return n;
}

ojson dumpNode(const Node& n) {
  ojson a = ojson::object();
  if (n.attr_mask & kAttrColor) a["color"] = n.color;
  if (n.attr_mask & kAttrLabel) a["label"] = n.label;
  if (n.attr_mask & kAttrPosition) a["position"] = n.position;
  if (n.attr_mask & kAttrOperation) a["operation"] = n.operations;
  if (n.attr_mask & kAttrState) a["state"] = n.state;
  ojson j = ojson::object();
  j["id"] = n.id;
  j["type"] = n.type;
  j["attributes"] = std::move(a);
  return j;
}

ojson dumpEdge(const Edge& e) {
  ojson j = ojson::object();
  j["id"] = e.id;
  j["type"] = e.type;
  j["source"] = e.source;
  j["target"] = e.target;
  j["attributes"] = ojson{{"label", e.label}};
  return j;
}

std::string dumpText(const ojson& j) {
  // Python's json.dump(indent=4): ASCII only, 4 spaces, no trailing newline.
  try {
    return j.dump(4, ' ', /*ensure_ascii=*/true);
  } catch (const ojson::exception& e) {  // type_error 316: a string that is not UTF-8
    throw Error(Code::kBadInput, fmt::format("cannot write GRID JSON: {}", e.what()));
  }
}

}  // namespace

void validateSceneGraph(const SceneGraph& g, std::string_view where) {
  // place_to numbers new nodes and edges max + 1: ids need headroom.
  for (const auto& n : g.nodes())
    if (n.id < 0 || n.id > kMaxGraphId)
      bad(where, fmt::format("node id {} is out of range (0..{})", n.id, kMaxGraphId));
  std::unordered_set<EdgeId> edge_ids;
  for (const auto& e : g.edges()) {
    if (e.id < 0 || e.id > kMaxGraphId)
      bad(where, fmt::format("edge id {} is out of range (0..{})", e.id, kMaxGraphId));
    if (!edge_ids.insert(e.id).second) bad(where, fmt::format("duplicate edge id {}", e.id));
    if (!g.hasNode(e.source))
      bad(where, fmt::format("edge {} has source {}, which is not a node", e.id, e.source));
    if (!g.hasNode(e.target))
      bad(where, fmt::format("edge {} has target {}, which is not a node", e.id, e.target));
  }
}

SceneGraph parseSceneGraph(std::string_view text, std::string_view where) {
  json j = parseJson(text, where);
  if (!j.is_object()) bad(where, "a scene graph must be a JSON object");
  SceneGraph g;
  g.version = j.contains("version") && j["version"].is_string() ? j["version"].get<std::string>()
                                                                : std::string();
  const json& nodes = field(j, "nodes", where, "graph");
  const json& edges = field(j, "edges", where, "graph");
  if (!nodes.is_array()) bad(where, "\"nodes\" must be an array");
  if (!edges.is_array()) bad(where, "\"edges\" must be an array");
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    Node n = parseNode(nodes[i], where, i);
    if (g.hasNode(n.id)) bad(where, fmt::format("duplicate node id {}", n.id));
    g.addNode(std::move(n));
  }
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const json& ej = edges[i];
    std::string ctx = fmt::format("edges[{}]", i);
    if (!ej.is_object()) bad(where, ctx + " must be an object");
    Edge e;
    e.id = getInt(ej, "id", where, ctx);
    e.type = getString(ej, "type", where, ctx);
    e.source = getInt(ej, "source", where, ctx);
    e.target = getInt(ej, "target", where, ctx);
    if (ej.contains("attributes")) {
      const json& a = ej["attributes"];
      if (!a.is_object()) bad(where, ctx + ": \"attributes\" must be an object");
      if (a.contains("label")) e.label = getString(a, "label", where, ctx);
    }
    g.addEdge(std::move(e));
  }
  validateSceneGraph(g, where);
  return g;
}

RobotGraph parseRobotGraph(std::string_view text, std::string_view where) {
  json j = parseJson(text, where);
  if (!j.is_object()) bad(where, "a robot graph must be a JSON object");
  const json& nodes = field(j, "nodes", where, "graph");
  const json& edges = field(j, "edges", where, "graph");
  if (!nodes.is_array() || nodes.size() != kSlotCount)
    bad(where, "a robot graph must have exactly 4 nodes (robot, near, held, room)");
  RobotGraph r;
  std::array<bool, kSlotCount> seen{};
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    Node n = parseNode(nodes[i], where, i);
    if (n.id < 0 || n.id >= kSlotCount)
      bad(where, fmt::format("robot graph node id {} is not a slot (0..3)", n.id));
    if (seen[n.id]) bad(where, fmt::format("duplicate node id {}", n.id));
    seen[n.id] = true;
    r.slots[n.id] = std::move(n);
  }
  if (!edges.is_array()) bad(where, "\"edges\" must be an array");
  std::vector<std::tuple<NodeId, std::string, NodeId>> got, want;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const json& ej = edges[i];
    std::string ctx = fmt::format("edges[{}]", i);
    if (!ej.is_object()) bad(where, ctx + " must be an object");
    got.emplace_back(getInt(ej, "source", where, ctx), getString(ej, "type", where, ctx),
                     getInt(ej, "target", where, ctx));
  }
  for (const auto& e : RobotGraph::fixedEdges()) want.emplace_back(e.source, e.type, e.target);
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  if (got != want)
    bad(where, "robot graph edges must be exactly: 1 near 0, 0 grasp 2, 0 in 3, 1 in 3");
  return r;
}

std::vector<Task> parseTasks(std::string_view text, std::string_view where) {
  json j = parseJson(text, where);
  if (!j.is_object()) bad(where, "a task file must be a JSON object");
  const json& cmds = field(j, "commands", where, "task file");
  if (!cmds.is_array()) bad(where, "\"commands\" must be an array");
  std::vector<Task> out;
  std::unordered_set<std::int64_t> ids;
  for (std::size_t i = 0; i < cmds.size(); ++i) {
    const json& c = cmds[i];
    std::string ctx = fmt::format("commands[{}]", i);
    if (!c.is_object()) bad(where, ctx + " must be an object");
    Task t;
    t.id = getInt(c, "id", where, ctx);
    ctx = fmt::format("task {}", t.id);
    if (!ids.insert(t.id).second) bad(where, fmt::format("duplicate task id {}", t.id));
    t.type = getString(c, "type", where, ctx);
    t.instruction = getString(c, "high", where, ctx);
    const json& low = field(c, "low", where, ctx);
    if (!low.is_array() || low.empty()) bad(where, ctx + ": \"low\" must be a non-empty array");
    for (std::size_t k = 0; k < low.size(); ++k) {
      if (!low[k].is_string()) bad(where, fmt::format("{}: low[{}] must be a string", ctx, k));
      try {
        t.subtasks.push_back(Subtask::parse(low[k].get<std::string>()));
      } catch (const Error& e) {
        bad(where, fmt::format("{}: low[{}]: {}", ctx, k, e.what()));
      }
    }
    out.push_back(std::move(t));
  }
  return out;
}

std::string dumpSceneGraph(const SceneGraph& g) {
  ojson j = ojson::object();
  if (!g.version.empty()) j["version"] = g.version;
  ojson nodes = ojson::array();
  for (const auto& n : g.nodes()) nodes.push_back(dumpNode(n));
  ojson edges = ojson::array();
  for (const auto& e : g.edges()) edges.push_back(dumpEdge(e));
  j["nodes"] = std::move(nodes);
  j["edges"] = std::move(edges);
  return dumpText(j);
}

std::string dumpRobotGraph(const RobotGraph& g) {
  ojson j = ojson::object();
  ojson nodes = ojson::array();
  for (const auto& n : g.slots) nodes.push_back(dumpNode(n));
  ojson edges = ojson::array();
  for (const auto& e : RobotGraph::fixedEdges()) edges.push_back(dumpEdge(e));
  j["nodes"] = std::move(nodes);
  j["edges"] = std::move(edges);
  return dumpText(j);
}

std::string dumpTasks(const std::vector<Task>& tasks) {
  ojson cmds = ojson::array();
  for (const auto& t : tasks) {
    ojson c = ojson::object();
    c["id"] = t.id;
    c["type"] = t.type;
    ojson low = ojson::array();
    for (const auto& s : t.subtasks) low.push_back(s.str());
    c["low"] = std::move(low);
    c["high"] = t.instruction;
    cmds.push_back(std::move(c));
  }
  ojson j = ojson::object();
  j["commands"] = std::move(cmds);
  return dumpText(j);
}

std::string readFile(const fs::path& p, std::uintmax_t max_bytes) {
  // open + fstat on the same descriptor: what is checked is what is read.
  // O_NONBLOCK so that opening a FIFO does not wait for a writer.
  const int fd = ::open(p.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT || err == ENOTDIR)
      throw Error(Code::kNotFound, fmt::format("{}: no such file", p.string()));
    throw Error(Code::kBadInput, fmt::format("{}: cannot be read ({})", p.string(),
                                             std::generic_category().message(err)));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw Error(Code::kBadInput, fmt::format("{}: cannot be read", p.string()));
  if (!S_ISREG(st.st_mode)) {
    const char* what = S_ISDIR(st.st_mode)    ? "a directory"
                       : S_ISFIFO(st.st_mode) ? "a FIFO"
                       : S_ISCHR(st.st_mode)  ? "a character device"
                       : S_ISBLK(st.st_mode)  ? "a block device"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a plain file";
    throw Error(Code::kBadInput,
                fmt::format("{}: is {}, not a regular file; only regular files are read",
                            p.string(), what));
  }
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes)
    throw Error(Code::kTooLarge, fmt::format("{}: {} bytes, over the limit of {} bytes per file",
                                             p.string(), size, max_bytes));
  std::string out;
  out.resize(static_cast<std::size_t>(size));
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = ::read(fd, out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw Error(Code::kBadInput, fmt::format("{}: read failed", p.string()));
    if (n == 0) break;  // the file shrank while it was read
    got += static_cast<std::size_t>(n);
  }
  out.resize(got);
  return out;
}

void writeFile(const fs::path& p, std::string_view text) {
  fs::path tmp = p;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(Code::kInvalidArgument, fmt::format("{}: cannot be written", p.string()));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw Error(Code::kFull, fmt::format("{}: write failed (disk full?)", p.string()));
  }
  std::error_code ec;
  fs::rename(tmp, p, ec);
  if (ec) throw Error(Code::kInvalidArgument, fmt::format("{}: {}", p.string(), ec.message()));
}

SceneGraph readSceneGraph(const fs::path& p) { return parseSceneGraph(readFile(p), p.string()); }
RobotGraph readRobotGraph(const fs::path& p) { return parseRobotGraph(readFile(p), p.string()); }
std::vector<Task> readTasks(const fs::path& p) { return parseTasks(readFile(p), p.string()); }

fs::path blueprintPath(const fs::path& dir, int scene) {
  return dir / fmt::format("scene.{}.scene_graph.json", scene);
}
fs::path tasksPath(const fs::path& dir, int scene) {
  return dir / fmt::format("scene.{}.instr.json", scene);
}
fs::path graphsDir(const fs::path& dir, int scene) {
  return dir / fmt::format("scene.{}.graphs", scene);
}
fs::path stagePath(const fs::path& dir, int scene, std::int64_t task, int stage, bool robot) {
  return graphsDir(dir, scene) /
         fmt::format("scene.{}.instr.{}.{}.{}.json", scene, task, robot ? "rg" : "sg", stage);
}

std::vector<int> listScenes(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw Error(Code::kNotFound, fmt::format("{}: no such dataset directory", dir.string()));
  static const std::regex kRe(R"(scene\.(\d+)\.scene_graph\.json)");
  std::vector<int> out;
  for (const auto& ent : fs::directory_iterator(dir)) {
    std::smatch m;
    std::string name = ent.path().filename().string();
    if (!std::regex_match(name, m, kRe)) continue;
    int n = 0;
    std::string digits = m[1].str();
    auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
    if (ec != std::errc() || end != digits.data() + digits.size())
      bad(dir.string(), fmt::format("{}: scene number {} is out of range", name, digits));
    out.push_back(n);
  }
  std::sort(out.begin(), out.end());
  if (out.empty())
    throw Error(
        Code::kBadInput,
        fmt::format("{}: no scene.N.scene_graph.json found (not a GRID dataset?)", dir.string()));
  return out;
}

}  // namespace sgdb::engine::grid
