// Internal to storage/: not installed (public headers: cmake/SgdbInstall.cmake).
// The rule that makes one stage out of the versioned tables, shared by
// storage::Store::snapshot (engine::World) and query::StageReader (the SQL
// functions' rows, which keep operations/position as stored JSON text).
//
//   node (edge) valid at stage S = the blueprint's, overridden by the
//   episode's version with the largest stage_from <= S (present = 0: gone);
//   order = blueprint order, then the nodes (edges) only the episode has, by id;
//   robot slot k = its version with the largest stage_from <= S.
//
// The SQL reads exactly the versions valid at S through the primary keys
// (schema/001_init.sql), so a stage costs the same at stage 10 and 10,000.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "storage/sqlite.h"

namespace sgdb::storage::stage_rule {

// stage_to of a version that is still valid (schema/001_init.sql).
inline constexpr std::int64_t kOpenStage = 2147483647;

// ?1 = episode, ?2 = stage.  Columns: node_id, present, stage_from, type,
// color, label, state, operations, position, attr_mask, uid.
inline constexpr const char* kNodeVersionsAt =
    "SELECT v.node_id, v.present, v.stage_from, v.type, v.color, v.label, v.state, "
    "v.operations, v.position, v.attr_mask, v.uid FROM episode_node en JOIN node_version v"
    " ON v.episode_id = en.episode_id AND v.node_id = en.node_id AND v.stage_from ="
    " (SELECT max(stage_from) FROM node_version x WHERE x.episode_id = en.episode_id AND"
    "  x.node_id = en.node_id AND x.stage_from <= ?2)"
    " WHERE en.episode_id = ?1";
inline constexpr int kNodeCols = 3;  // first of type, color, label, state, operations, position,
                                     // attr_mask, uid

// ?1 = episode, ?2 = stage.  Columns: edge_id, present, stage_from, type,
// source, target, label.
inline constexpr const char* kEdgeVersionsAt =
    "SELECT v.edge_id, v.present, v.stage_from, v.type, v.source, v.target, v.label"
    " FROM episode_edge ee JOIN edge_version v"
    " ON v.episode_id = ee.episode_id AND v.edge_id = ee.edge_id AND v.stage_from ="
    " (SELECT max(stage_from) FROM edge_version x WHERE x.episode_id = ee.episode_id AND"
    "  x.edge_id = ee.edge_id AND x.stage_from <= ?2)"
    " WHERE ee.episode_id = ?1";

// ?1 = episode, ?2 = slot, ?3 = stage.  Columns: stage_from, type, color,
// label, state, operations, position, attr_mask, uid.
inline constexpr const char* kRobotSlotAt =
    "SELECT stage_from, type, color, label, state, operations, position, attr_mask, uid"
    " FROM robot_version WHERE episode_id = ?1 AND slot = ?2 AND stage_from <= ?3"
    " ORDER BY stage_from DESC LIMIT 1";
inline constexpr int kRobotCols = 1;  // first of type ... uid

// Runs `st` (kNodeVersionsAt or kEdgeVersionsAt, bound) and collects its
// rows: id -> `read(st)` for a present version, nullopt for a removed one.
// Resets `st`.
template <class T, class Read>
std::unordered_map<std::int64_t, std::optional<T>> versionsAt(Statement& st, const Read& read) {
  std::unordered_map<std::int64_t, std::optional<T>> out;
  while (st.step()) {
    const std::int64_t id = st.integer(0);
    if (st.integer(1))
      out.emplace(id, read(st));
    else
      out.emplace(id, std::nullopt);
  }
  st.reset();
  return out;
}

// Applies the ordering rule: `emit` gets every item valid at the stage, in
// snapshot order.  `blueprint` is in blueprint order; `over` maps an id to
// its episode version at the stage (nullopt: removed) and is consumed;
// `idOf(item)` gives an item's id.
template <class T, class IdOf, class Emit>
void merge(const std::vector<T>& blueprint,
           std::unordered_map<std::int64_t, std::optional<T>>& over, const IdOf& idOf,
           const Emit& emit) {
  for (const T& b : blueprint) {
    auto it = over.find(idOf(b));
    if (it == over.end()) {
      emit(T(b));
      continue;
    }
    if (it->second) emit(std::move(*it->second));
    over.erase(it);  // what stays in `over` is not in the blueprint
  }
  std::vector<T> extra;
  for (auto& [id, v] : over)
    if (v) extra.push_back(std::move(*v));
  std::sort(extra.begin(), extra.end(), [&](const T& a, const T& b) { return idOf(a) < idOf(b); });
  for (T& x : extra) emit(std::move(x));
}

}  // namespace sgdb::storage::stage_rule
