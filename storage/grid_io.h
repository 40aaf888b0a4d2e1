// GRID-layout import and export (docs/grid-format.md) for a Store.
//
//   storage::importGrid(store, "datasets/grid-mini");   // all or nothing
//   storage::exportGrid(store, "out/", {});             // the same layout back
//
// Import reads every scene, task and stage file of the directory, validates
// them (malformed JSON, missing stage files, duplicate ids, dangling edges,
// unknown actions, a `low` entry naming a node absent from its stage) and
// stores them in ONE transaction: on any error nothing is written and the
// error names the file and the problem.  Each task becomes an episode
// (origin 'import') whose stages are stored as deltas.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>

#include "engine/grid_json.h"
#include "storage/store.h"

namespace sgdb::storage {

struct ImportOptions {
  // Parser threads for the stage files (0 = hardware concurrency), at most
  // kMaxImportThreads (more is Error(kInvalidArgument)).
  int threads = 0;
  // The largest file read (bytes); a larger one is Error(kTooLarge).  Only
  // regular files are read: a FIFO, a device or a directory where a file
  // should be is Error(kBadInput).
  std::uintmax_t max_file_bytes = engine::grid::kMaxFileBytes;
  // Called as tasks are read: (tasks done, tasks total).
  std::function<void(std::size_t, std::size_t)> progress;
};

inline constexpr int kMaxImportThreads = 256;

struct ImportReport {
  int scenes = 0;
  std::int64_t tasks = 0;
  std::int64_t stages = 0;
  // Ground-truth subtasks that name a node which is blank at their stage (the
  // authors' data has a few; docs/datasets.md): imported as written, counted.
  std::int64_t anomalies = 0;
  std::int64_t files = 0;
  std::int64_t json_bytes = 0;
};

ImportReport importGrid(Store& store, const std::filesystem::path& dir,
                        const ImportOptions& opt = {});

struct ExportOptions {
  std::optional<SceneId> scene;      // only this scene (default: all)
  std::optional<EpisodeId> episode;  // only this episode (its scene, one task)
  std::optional<StageIndex> stage;   // with episode: only this stage
  // Called with (tasks written, tasks to write) after each task when set.
  std::function<void(std::size_t, std::size_t)> progress;
};

struct ExportReport {
  std::int64_t files = 0;
  std::int64_t bytes = 0;
};

// Writes the GRID layout under `out` (created if needed).  Scenes are named
// scene.N with N their GRID number (or their scene id); an episode's task id
// K is its task's GRID id (or the episode id when it has no task).
ExportReport exportGrid(const Store& store, const std::filesystem::path& out,
                        const ExportOptions& opt = {});

}  // namespace sgdb::storage
