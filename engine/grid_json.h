// Reading and writing the GRID dataset layout (docs/grid-format.md).
//
//   DATASET/scene.N.scene_graph.json                 blueprint of scene N
//   DATASET/scene.N.instr.json                       {"commands": [task, ...]}
//   DATASET/scene.N.graphs/scene.N.instr.K.sg.S.json scene graph, task K, stage S
//   DATASET/scene.N.graphs/scene.N.instr.K.rg.S.json robot graph, task K, stage S
//
// Every reader validates what it reads and throws Error(kBadInput) naming the
// file and the problem (malformed JSON, wrong field type, duplicate node id,
// dangling edge, unknown action ...), or Error(kNotFound) for a missing file.
// Writers produce the authors' formatting (4-space indent, key order as theirs).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "engine/types.h"

namespace sgdb::engine::grid {

namespace fs = std::filesystem;

// Parse from text; `where` names the source in error messages.
SceneGraph parseSceneGraph(std::string_view json_text, std::string_view where);
RobotGraph parseRobotGraph(std::string_view json_text, std::string_view where);
std::vector<Task> parseTasks(std::string_view json_text, std::string_view where);

// Serialise (the authors' layout, byte-for-byte where the input was theirs).
std::string dumpSceneGraph(const SceneGraph& g);
std::string dumpRobotGraph(const RobotGraph& g);
std::string dumpTasks(const std::vector<Task>& tasks);

// The largest file readFile takes by default (64 MiB; a GRID stage file is
// tens of KB, a 500-object scene graph a few hundred).
inline constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{64} << 20;

// Whole-file helpers.  Throw Error(kNotFound) when the file is missing,
// Error(kBadInput) when it is not a regular file (a FIFO, a device, a
// directory; a symlink counts as what it points to) and Error(kTooLarge) when
// it is larger than `max_bytes`.  Nothing is read from a file that is refused.
std::string readFile(const fs::path& p, std::uintmax_t max_bytes = kMaxFileBytes);
// Writes via a temporary file + rename, so a reader never sees half a file.
void writeFile(const fs::path& p, std::string_view text);

SceneGraph readSceneGraph(const fs::path& p);
RobotGraph readRobotGraph(const fs::path& p);
std::vector<Task> readTasks(const fs::path& p);

// File names of the layout.
fs::path blueprintPath(const fs::path& dir, int scene);
fs::path tasksPath(const fs::path& dir, int scene);
fs::path graphsDir(const fs::path& dir, int scene);
fs::path stagePath(const fs::path& dir, int scene, std::int64_t task, int stage, bool robot);

// Scene numbers N with a scene.N.scene_graph.json in `dir`, ascending.
// Throws Error(kNotFound) if dir does not exist, Error(kBadInput) if it holds no scene.
std::vector<int> listScenes(const fs::path& dir);

// Largest node or edge id accepted (2^53 - 1, exact in JSON doubles too).
inline constexpr std::int64_t kMaxGraphId = (std::int64_t{1} << 53) - 1;

// Structural checks shared by readers and the store.
// Throws Error(kBadInput) "<where>: ..." on duplicate node ids, edges whose
// source/target is not a node, or node/edge ids outside 0..kMaxGraphId.
void validateSceneGraph(const SceneGraph& g, std::string_view where);

}  // namespace sgdb::engine::grid
