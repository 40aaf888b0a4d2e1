// Object identity and dataset replay.
//
// Identity: every physical object of a scene has an ObjectUid (blueprint node
// id + 1).  GRID re-numbers an object when it is placed; the updater carries
// the uid through pick (held slot) and place_to (the new node), and the
// functions here recover uids for graphs read from files.
//
// Replay (`sgdb check-effects`): apply every task's ground-truth subtasks from
// its stage 0 with an effect profile and compare each produced stage with the
// dataset's file under the normalised comparison.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "engine/effects.h"
#include "engine/types.h"

namespace sgdb::engine {

inline ObjectUid blueprintUid(NodeId id) { return id + 1; }

// Gives the blueprint's own nodes their uids (in place).
void assignBlueprintUids(SceneGraph& blueprint);

// Stage 0 of a task read from files: scene nodes keep the blueprint uid when
// they are the same object; the held slot takes the uid of the blueprint object
// that is blank in this stage; near/room slots take the uid of the unique
// scene node they copy (0 when ambiguous).
void assignStageUids(World& w, const SceneGraph& blueprint);

// A later stage read from files: take uids from `predicted` (the updater's
// result for the same transition) where nodes agree, else as assignStageUids.
void inheritUids(World& observed, const World& predicted, const SceneGraph& blueprint);

struct Mismatch {
  int scene = 0;
  std::int64_t task = 0;
  int stage = 0;  // the produced stage that differs from the file
  std::string subtask;
  std::string detail;
};

struct ReplayReport {
  std::int64_t tasks = 0;
  std::int64_t transitions = 0;  // stage pairs compared
  std::int64_t matched = 0;
  std::int64_t violations = 0;                 // ground-truth subtasks whose preconditions fail
  std::vector<Mismatch> mismatches;            // first 100
  std::vector<std::string> violation_samples;  // first 100, "scene N task K stage S: ..."
};

// Replays every task of every scene in a GRID-layout directory.
// `progress(done, total)` is called after each task when given.
ReplayReport checkEffects(const std::filesystem::path& dataset_dir, const EffectProfile& p,
                          const std::function<void(std::size_t, std::size_t)>& progress = {});

// Human-readable difference between two worlds ("" when equal under the
// normalised comparison).
std::string describeDifference(const World& produced, const World& expected);

}  // namespace sgdb::engine
