// The containment rule: what a node is in or on, from the scene's `in` edges.
// One rule, used by engine::SceneGraph (containerOf, containerMap, roomOf) and
// by the SQL layer over stored rows (query/sql_reader.h), so that a room_of()
// in SQL and a roomOf() in C++ can never disagree.
//
//   rank: floor 0, room 1, large object 2, small object 3, anything else
//         (blank, unknown) 4; a container ranks below its content.
//   container of N: among the other ends of the `in` edges touching N, in the
//         scene's edge order, the one of lowest rank below N's own (the first
//         on ties); failing that, the source of the first edge whose target
//         is N (the blueprint's direction).
//   room of N: follow the containers up to a node of type room.
//
//   containment::Pick pick(containment::rank(node.type));
//   for (each `in` edge touching node) pick.consider(other, edge.target == node, other_type);
//   std::optional<NodeId> c = pick.result();
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

#include "engine/types.h"

namespace sgdb::engine::containment {

constexpr int rank(std::string_view type) {
  if (type == node_type::kFloor) return 0;
  if (type == node_type::kRoom) return 1;
  if (type == node_type::kLarge) return 2;
  if (type == node_type::kSmall) return 3;
  return 4;
}

// The container of one node, fed the node's `in` edges in the scene's order.
class Pick {
 public:
  explicit Pick(int self_rank) : best_rank_(self_rank) {}
  // `other`: the edge's other end; `edge_targets_self`: the edge points at the
  // node (blueprint direction); `other_type`: nullptr when `other` is absent.
  void consider(NodeId other, bool edge_targets_self, const std::string_view* other_type) {
    if (edge_targets_self && !blueprint_dir_) blueprint_dir_ = other;
    if (!other_type) return;
    const int r = rank(*other_type);
    if (r < best_rank_) {
      best_rank_ = r;
      best_ = other;
    }
  }
  std::optional<NodeId> result() const { return best_ ? best_ : blueprint_dir_; }

 private:
  int best_rank_;
  std::optional<NodeId> best_, blueprint_dir_;
};

// The room of `id`: containers followed up to a node whose type is room.
// `typeOf(id)` gives a node's type (nullopt when absent); `containerOf(id)`
// its container.  At most `node_count` steps (a cycle gives nullopt).
template <class TypeOf, class ContainerOf>
std::optional<NodeId> roomOf(NodeId id, std::size_t node_count, const TypeOf& typeOf,
                             const ContainerOf& containerOf) {
  std::optional<NodeId> cur = id;
  for (std::size_t guard = 0; cur && guard <= node_count; ++guard) {
    const std::optional<std::string_view> t = typeOf(*cur);
    if (!t) return std::nullopt;
    if (*t == node_type::kRoom) return cur;
    cur = containerOf(*cur);
  }
  return std::nullopt;
}

}  // namespace sgdb::engine::containment
