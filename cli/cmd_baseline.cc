// `sgdb baseline`: the GRID paper's LLM-as-planner comparison, without an LLM
// inside sgdb.  `prompts` writes one prompt per (task, stage) for a user to send
// to a language model; `score` reads the replies back and reports the metrics
// of `sgdb eval` (teacher-forced: every stage is prompted with its recorded graphs).
//
//   sgdb baseline prompts DATA --out prompts.jsonl
//     {"id": "scene.2.task.5.stage.1", "dataset": DATA, "scene": 2, "task": 5,
//      "stage": 1, "task_type": "...", "expected": "move washstand 6", "prompt": "..."}
//   sgdb baseline score DATA replies.jsonl [--json]
//     replies: {"id": "scene.2.task.5.stage.1", "response": "any text ... pick mug 6 ..."}
//
// The prompt follows the paper's structure: the planner's role, the output
// restriction, the scene graph's nodes and edges, the robot graph, the
// instruction, the task, and two worked examples.  A reply is parsed
// tolerantly: the first "ACTION NAME ID" in it (action names case-insensitive,
// NAME may have spaces, surrounding text ignored).  A missing or unparsable
// reply counts as wrong.
#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cctype>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "cli/registry.h"
#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/types.h"

namespace sgdb::cli {
namespace {

namespace fs = std::filesystem;
namespace grid = engine::grid;
using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;

struct Stage {
  int scene = 0;
  engine::Task task;
  int stage = 0;
  std::string id() const { return fmt::format("scene.{}.task.{}.stage.{}", scene, task.id, stage); }
  const engine::Subtask& expected() const { return task.subtasks[stage]; }
};

std::vector<Stage> stagesOf(const fs::path& dir) {
  std::vector<Stage> out;
  for (int sc : grid::listScenes(dir))
    for (const auto& t : grid::readTasks(grid::tasksPath(dir, sc)))
      for (int k = 0; k < static_cast<int>(t.subtasks.size()); ++k) out.push_back({sc, t, k});
  return out;
}

std::string nodeLine(const engine::Node& n) {
  if (n.blank()) return fmt::format("{}: (empty: the object that was here is held)", n.id);
  std::string s = fmt::format("{}: {}", n.id, n.type);
  if (!n.color.empty()) s += ", color " + n.color;
  if (!n.label.empty()) s += ", label " + n.label;
  if (!n.state.empty()) s += ", state " + n.state;
  std::string ops;
  for (const auto& o : n.operations)
    if (!o.empty()) ops += (ops.empty() ? "" : " ") + o;
  if (!ops.empty()) s += ", operations " + ops;
  return s;
}

std::string slotText(const engine::Node& n) {
  if (n.blank()) return "nothing";
  // Robot-graph nodes carry slot ids, not scene ids: name the object only.
  return fmt::format("{}{}{}", n.color, n.color.empty() ? "" : " ",
                     n.label.empty() ? n.type : n.label);
}

const char* const kExamples =
    "Example 1.\n"
    "Instruction: Go to the red apple and pick it up.\n"
    "Robot graph: the robot is near white table, holding nothing, in room kitchen.\n"
    "Scene: 5: small_object, color red, label apple, operations pick; 5 is in 2.\n"
    "Answer: move apple 5\n"
    "Example 2.\n"
    "Instruction: Put the mug you hold on the black desk.\n"
    "Robot graph: the robot is near black desk, holding yellow mug, in room office.\n"
    "Scene: 7: large_object, color black, label desk, operations place_to.\n"
    "Answer: place_to desk 7\n";

std::string promptOf(const engine::World& w, const engine::Task& t) {
  std::string p =
      "You are the task planner of a household robot with one arm. The robot completes an "
      "instruction by executing subtasks one at a time; after each subtask you see the updated "
      "scene and choose the next one.\n"
      "Output restriction: reply with exactly one subtask of the form ACTION NAME ID, where "
      "ACTION is one of move, pick, place_to, RevOpen, RevClose, LongOpen, LongClose, finish, "
      "and NAME and ID are the label and id of a scene node. When the instruction is complete, "
      "reply finish floor 0. Write nothing else.\n"
      "Actions: move (go next to an object), pick (pick up a small object next to you), "
      "place_to (put the held object on or into an object), RevOpen/RevClose (open/close a "
      "hinged door), LongOpen/LongClose (pull out/push in a drawer), finish.\n\n"
      "Scene graph nodes (id: type, attributes):\n";
  for (const auto& n : w.scene.nodes()) p += nodeLine(n) + "\n";
  p += "Scene graph edges (A is in B):\n";
  for (const auto& e : w.scene.edges()) p += fmt::format("{} is in {}\n", e.target, e.source);
  p += fmt::format("\nRobot graph: the robot is near {}, holding {}, in room {}.\n\n",
                   slotText(w.robot.slot(engine::Slot::kNear)),
                   slotText(w.robot.slot(engine::Slot::kHeld)),
                   slotText(w.robot.slot(engine::Slot::kRoom)));
  p += std::string(kExamples);
  p += fmt::format(
      "\nInstruction: {}\nTask: give the next subtask for this instruction in the "
      "current scene.\nAnswer:",
      t.instruction);
  return p;
}

// The first "ACTION NAME ID" in `reply`, tolerant of surrounding text.
std::optional<engine::Subtask> parseReply(const std::string& reply) {
  static const std::regex re(
      R"((move|pick|place_to|revopen|revclose|longopen|longclose|finish)\s+([A-Za-z][A-Za-z _'-]*?)\s*[:#(]?\s*(\d+))",
      std::regex::icase);
  std::smatch m;
  if (!std::regex_search(reply, m, re)) return std::nullopt;
  std::string a = m[1].str();
  static const std::map<std::string, std::string> canon = {
      {"move", "move"},           {"pick", "pick"},         {"place_to", "place_to"},
      {"revopen", "RevOpen"},     {"revclose", "RevClose"}, {"longopen", "LongOpen"},
      {"longclose", "LongClose"}, {"finish", "finish"}};
  for (auto& c : a) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto action = engine::parseAction(canon.at(a));
  if (!action) return std::nullopt;
  engine::Subtask s;
  s.action = *action;
  s.label = m[2].str();
  s.object = std::stoll(m[3].str());
  return s;
}

void runPrompts(const std::string& data, const std::string& out_path) {
  auto stages = stagesOf(data);
  std::ofstream out(out_path);
  if (!out) throw Error(Code::kInvalidArgument, fmt::format("{}: cannot write", out_path));
  for (const auto& s : stages) {
    engine::World w;
    w.scene = grid::readSceneGraph(grid::stagePath(data, s.scene, s.task.id, s.stage, false));
    w.robot = grid::readRobotGraph(grid::stagePath(data, s.scene, s.task.id, s.stage, true));
    json j;
    j["id"] = s.id();
    j["dataset"] = data;
    j["scene"] = s.scene;
    j["task"] = s.task.id;
    j["stage"] = s.stage;
    j["task_type"] = s.task.type;
    j["expected"] = s.expected().str();
    j["prompt"] = promptOf(w, s.task);
    out << j.dump() << "\n";
  }
  out.close();
  if (!out) throw Error(Code::kStorage, fmt::format("{}: write failed", out_path));
  fmt::print("{} prompts written to {}\n", stages.size(), out_path);
}

void runScore(const std::string& data, const std::string& replies_path, bool as_json) {
  auto stages = stagesOf(data);
  std::ifstream in(replies_path);
  if (!in) throw Error(Code::kNotFound, fmt::format("{}: no such file", replies_path));
  std::map<std::string, std::string> replies;
  std::string line;
  for (int no = 1; std::getline(in, line); ++no) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      throw Error(Code::kBadInput, fmt::format("{}:{}: not JSON ({})", replies_path, no, e.what()));
    }
    if (!j.is_object() || !j.contains("id") || !j["id"].is_string() || !j.contains("response") ||
        !j["response"].is_string())
      throw Error(Code::kBadInput,
                  fmt::format("{}:{}: expected {{\"id\": string, \"response\": string}}",
                              replies_path, no));
    replies[j["id"].get<std::string>()] = j["response"].get<std::string>();
  }
  std::int64_t n = 0, act = 0, obj_n = 0, obj = 0, sub = 0, missing = 0, unparsed = 0;
  std::map<std::string, bool> task_ok;
  for (const auto& s : stages) {
    ++n;
    const auto key = fmt::format("{}#{}", s.scene, s.task.id);
    auto it = replies.find(s.id());
    std::optional<engine::Subtask> got;
    if (it == replies.end())
      ++missing;
    else if (!(got = parseReply(it->second)))
      ++unparsed;
    const auto& want = s.expected();
    const bool finish = want.action == engine::Action::kFinish;
    const bool a_ok = got && got->action == want.action;
    const bool o_ok = got && got->object == want.object;
    act += a_ok;
    if (!finish) {
      ++obj_n;
      obj += o_ok;
    }
    const bool ok = a_ok && (finish || o_ok);
    sub += ok;
    auto [t, fresh] = task_ok.emplace(key, true);
    t->second = t->second && ok;
  }
  std::int64_t tasks_ok = 0;
  for (auto& [k, v] : task_ok) tasks_ok += v;
  auto frac = [](std::int64_t a, std::int64_t b) { return b ? static_cast<double>(a) / b : 0.0; };
  json j;
  j["samples"] = n;
  j["tasks"] = task_ok.size();
  j["action_acc"] = frac(act, n);
  j["object_acc"] = frac(obj, obj_n);
  j["subtask_acc"] = frac(sub, n);
  j["task_acc"] = frac(tasks_ok, static_cast<std::int64_t>(task_ok.size()));
  j["missing"] = missing;
  j["unparsed"] = unparsed;
  if (as_json) {
    std::cout << j.dump() << "\n";
    return;
  }
  fmt::print(
      "{} samples, {} tasks: action {:.1f}%  object {:.1f}%  subtask {:.1f}%  task {:.1f}%\n"
      "{} replies missing, {} unparsable\n",
      n, task_ok.size(), 100 * frac(act, n), 100 * frac(obj, obj_n), 100 * frac(sub, n),
      100 * frac(tasks_ok, static_cast<std::int64_t>(task_ok.size())), missing, unparsed);
}

void setup(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "baseline", "the paper's LLM-as-planner baseline: write prompts, score replies");
  sub->require_subcommand(1);
  struct O {
    std::string data, out, replies;
    bool json = false;
  };
  auto o = std::make_shared<O>();
  auto* pr = sub->add_subcommand("prompts", "one LLM prompt per (task, stage) as JSON lines");
  pr->add_option("DATASET_DIR", o->data, "GRID-layout directory")->required();
  pr->add_option("--out", o->out, "JSON-lines file to write")->required();
  pr->callback([o] { runPrompts(o->data, o->out); });
  auto* sc = sub->add_subcommand("score", "score LLM replies with the metrics of sgdb eval");
  sc->add_option("DATASET_DIR", o->data, "GRID-layout directory")->required();
  sc->add_option("REPLIES", o->replies, "JSON lines {\"id\", \"response\"}")->required();
  sc->add_flag("--json", o->json, "print JSON");
  sc->callback([o] { runScore(o->data, o->replies, o->json); });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(baseline, sgdb::cli::setup)
