// Internal to datagen/: not installed (public headers: cmake/SgdbInstall.cmake).
// What the scene, task and dataset parts of the generator share.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "datagen/generator.h"
#include "datagen/vocabulary.h"
#include "engine/effects.h"
#include "engine/grid_json.h"

namespace sgdb::datagen {

// Names the generator's files use throughout.
namespace fs = std::filesystem;
namespace grid = engine::grid;
using engine::EffectProfile;
using engine::profile;
using vocab::Joint;

}  // namespace sgdb::datagen

namespace sgdb::datagen::internal {

inline constexpr int kMaxObjects = 5000;
inline constexpr std::uint64_t kTaskStream = 0x7461736b73ULL;  // "tasks": the task RNG stream

// The object kinds a scene may draw from (SceneOptions' exclusions and
// held-out labels applied).
struct VocabView {
  std::vector<const vocab::RoomKind*> rooms;
  std::vector<const vocab::LargeKind*> large;
  std::vector<const vocab::SmallKind*> small;
};
VocabView vocabFor(const SceneOptions& o, vocab::Domain d);
// Throws Error(kInvalidArgument) when too few kinds are left to make a scene.
void checkVocab(const VocabView& v);
// Throws Error(kInvalidArgument) "FLAG must be in [0, 1], not V" unless 0 <= v <= 1.
void requireShare(const char* flag, double v);

}  // namespace sgdb::datagen::internal
