// The updater: preconditions and effects of subtasks on a World.
//
// An effect *profile* is a named rule set.  Profile "grid" implements the stage
// rules of docs/grid-format.md exactly (applied to stage S with subtask S they
// give stage S+1 of the authors' data).
//
//   const auto& p = engine::profile("grid");
//   ChangeSet cs = engine::apply(world, Subtask::parse("pick pear 45"), p);
//
// apply() is all-or-nothing: on a violated precondition it throws
// Error(kPrecondition) listing every violation, and `world` is unchanged.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/types.h"

namespace sgdb::engine {

class EffectProfile {
 public:
  virtual ~EffectProfile() = default;
  virtual std::string_view name() const = 0;
  // Every violated precondition of `s` in `w`, as sentences; empty = executable.
  virtual std::vector<std::string> violations(const World& w, const Subtask& s) const = 0;
  // Applies the effects without checking preconditions.  Throws
  // Error(kPrecondition) only when the effect cannot be formed at all
  // (the subtask names a node that does not exist).  REQUIRES: nothing else.
  virtual void applyUnchecked(World& w, const Subtask& s) const = 0;
};

// The built-in profiles: "grid".  Throws Error(kInvalidArgument) for another name.
const EffectProfile& profile(std::string_view name);
std::vector<std::string> profileNames();

struct ApplyOptions {
  bool check_preconditions = true;  // false: apply even when violated (dataset replay)
};

// Throws Error(kInvalidArgument) unless a finish subtask is written the one
// way GRID writes it, "finish floor 0".  Other subtasks pass.
void checkFinishArguments(const Subtask& s);

// Applies `s` to `w` and returns what changed.  On error `w` is unchanged.
// Checked or not, a finish must be "finish floor 0" and a pick or place_to
// that would make a containment cycle is refused (kPrecondition).
ChangeSet apply(World& w, const Subtask& s, const EffectProfile& p, ApplyOptions opt = {});

// The subtask for `action` on node `id` in `w`, with the label written the way
// GRID writes it (node label, or type for the floor).
Subtask makeSubtask(const World& w, Action action, NodeId id);

// A stage 0 for a blueprint: the robot near `near` (and in its room) and, when
// given, holding `holding` (its scene node blanked the way GRID's stage 0
// writes it).  Throws Error(kInvalidArgument) for an unknown or unsuitable node.
World startWorld(const SceneGraph& blueprint, std::optional<NodeId> near,
                 std::optional<NodeId> holding = std::nullopt);

// The robot-slot copy of a scene node (what `move` puts in the near slot).
Node slotCopy(const Node& n, Slot slot);

}  // namespace sgdb::engine
