// World states as text keys: what the loop's repeated-state detection, its
// no-op and undo rules, and the search's de-duplication compare.
#pragma once

#include <map>
#include <string>
#include <utility>

#include "engine/types.h"

namespace sgdb::planner {

// Every object (uid, not blank) -> (the uid of its container, its state).
std::map<engine::ObjectUid, std::pair<engine::ObjectUid, std::string>> placementMap(
    const engine::World& w);

// The placement of every object (by uid: its container object and state) and
// what the robot holds, as text; where the robot is (near, room) is left out.
// Two worlds with equal keys differ only in the robot's position.
std::string placementKey(const engine::World& w);

// The whole world state as text (every node's id, uid, type, attributes and
// state, the robot's slots by what fills them (near one of two look-alike
// chairs is not near the other), the edges; normalised as the GRID comparison
// counts): what loop detection, the no-op rule and the search's
// de-duplication compare.
std::string stateKey(const engine::World& w);

}  // namespace sgdb::planner
