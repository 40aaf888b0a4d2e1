// Shared by the reliability tests and their helper process (crash_writer.cc):
// a canonical hash of a World (the oracle's currency), random executable
// subtasks, and deterministic write plans.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "engine/effects.h"
#include "engine/grid_json.h"
#include "engine/types.h"

namespace sgdb::reliability {

using Rng = std::mt19937_64;

// Everything a stage holds, in a canonical order (nodes and edges by id):
// scene version, nodes (all attributes, mask and uid), edges, robot slots.
inline std::string canonicalText(const engine::World& w) {
  auto node = [](std::string& out, const engine::Node& n) {
    char num[64];
    out +=
        std::to_string(n.id) + '|' + n.type + '|' + n.color + '|' + n.label + '|' + n.state + "|[";
    for (const auto& o : n.operations) out += o + ',';
    out += "]|[";
    for (double p : n.position) {
      std::snprintf(num, sizeof num, "%.17g,", p);
      out += num;
    }
    out += "]|" + std::to_string(n.attr_mask) + '|' + std::to_string(n.uid) + '\n';
  };
  std::string out = "v" + w.scene.version + '\n';
  std::vector<const engine::Node*> nodes;
  for (const auto& n : w.scene.nodes()) nodes.push_back(&n);
  std::sort(nodes.begin(), nodes.end(), [](auto* a, auto* b) { return a->id < b->id; });
  for (const auto* n : nodes) node(out, *n);
  std::vector<const engine::Edge*> edges;
  for (const auto& e : w.scene.edges()) edges.push_back(&e);
  std::sort(edges.begin(), edges.end(), [](auto* a, auto* b) { return a->id < b->id; });
  for (const auto* e : edges)
    out += "e" + std::to_string(e->id) + '|' + e->type + '|' + std::to_string(e->source) + '|' +
           std::to_string(e->target) + '|' + e->label + '\n';
  out += "robot\n";
  for (const auto& s : w.robot.slots) node(out, s);
  return out;
}

// FNV-1a 64 of the canonical text, as 16 hex digits.
inline std::string worldHash(const engine::World& w) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : canonicalText(w)) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// The bundled home scene (41 nodes): big enough for realistic deltas, small
// enough for thousands of stages per second.
inline engine::SceneGraph homeBlueprint() {
  return engine::grid::readSceneGraph(std::filesystem::path(SGDB_SOURCE_DIR) /
                                      "examples/data/home/scene.1.scene_graph.json");
}

// Every executable subtask of `w` under profile grid, finish excluded;
// grow = false leaves out pick and place_to (the scene keeps its node count).
inline std::vector<engine::Subtask> executableSubtasks(const engine::World& w, bool grow = true) {
  const auto& p = engine::profile("grid");
  std::vector<engine::Subtask> out;
  for (const auto& n : w.scene.nodes())
    for (int a = 0; a < engine::kActionCount - 1; ++a) {
      auto act = static_cast<engine::Action>(a);
      if (!grow && (act == engine::Action::kPick || act == engine::Action::kPlaceTo)) continue;
      auto s = engine::makeSubtask(w, act, n.id);
      if (p.violations(w, s).empty()) out.push_back(std::move(s));
    }
  return out;
}

// A random executable subtask; prefers the state-changing ones (pick, place,
// open/close) so that walks exercise every kind of delta.
inline engine::Subtask randomSubtask(const engine::World& w, Rng& rng, bool grow = true) {
  auto all = executableSubtasks(w, grow);
  if (all.empty()) return engine::makeSubtask(w, engine::Action::kFinish, 0);
  std::vector<engine::Subtask> changing;
  for (const auto& s : all)
    if (s.action != engine::Action::kMove) changing.push_back(s);
  if (!changing.empty() && rng() % 3 != 0) return changing[rng() % changing.size()];
  return all[rng() % all.size()];
}

// A stage 0 with the robot near a random large object of `bp`.
inline engine::World randomStart(const engine::SceneGraph& bp, Rng& rng) {
  std::vector<engine::NodeId> large;
  for (const auto& n : bp.nodes())
    if (n.type == engine::node_type::kLarge) large.push_back(n.id);
  if (large.empty()) return engine::startWorld(bp, std::nullopt);
  return engine::startWorld(bp, large[rng() % large.size()]);
}

// A deterministic sequence of write transactions over one episode: batches
// of 1..max_batch subtasks, and the hash every stage must have.
struct Plan {
  std::vector<std::vector<engine::Subtask>> batches;
  std::vector<std::string> hashes;  // hashes[s] = hash of stage s (hashes[0] = start)
  std::set<int> commit_points;      // the stages a reader may see as the latest
};

inline Plan makePlan(engine::World w, std::uint64_t seed, int steps, int max_batch) {
  Rng rng(seed);
  Plan p;
  p.hashes.push_back(worldHash(w));
  p.commit_points.insert(0);
  const auto& prof = engine::profile("grid");
  int done = 0;
  while (done < steps) {
    int n = 1 + static_cast<int>(rng() % static_cast<std::uint64_t>(max_batch));
    n = std::min(n, steps - done);
    std::vector<engine::Subtask> batch;
    for (int i = 0; i < n; ++i) {
      auto s = randomSubtask(w, rng);
      engine::apply(w, s, prof);
      p.hashes.push_back(worldHash(w));
      batch.push_back(std::move(s));
    }
    done += n;
    p.commit_points.insert(done);
    p.batches.push_back(std::move(batch));
  }
  return p;
}

}  // namespace sgdb::reliability
