// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// The part of a large scene graph the network reads.  GRID's graph attention
// and its decoder's self-attention are dense over the scene's nodes (memory
// grows with the square of the node count: about 1 GB at 4,000 nodes), so a
// scene over PlannerOptions::max_nodes is cut, in one linear pass, to the
// nodes a step can need, up to that many:
//
//   1. the floor, every room, and the nodes the robot stands near, holds and
//      is in (with the containers above them);
//   2. the objects the instruction names (every word of the label in the
//      instruction, then any word of three letters or more), with their
//      containers;
//   3. large objects (the places things go), then small ones, in graph order.
//
// Node ids are kept, so a Prediction on the cut world is one on the whole (a
// node left out is simply not a choice, as a blank node is not).
#pragma once

#include <cstddef>
#include <string_view>

#include "engine/types.h"

namespace sgdb::planner {

// `w` itself when it has at most `max_nodes` scene nodes; else the cut world.
// Throws engine::Error(kTooLarge) when the nodes of step 1 alone are more.
engine::World candidateWorld(const engine::World& w, std::string_view instruction,
                             std::size_t max_nodes);

}  // namespace sgdb::planner
