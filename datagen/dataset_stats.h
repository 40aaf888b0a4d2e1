// Statistics of a GRID-layout dataset: what the paper's dataset table reports
// (subtasks per action, tasks per type, stages) and the instruction language
// (distinct instructions, word types, mean length).
//
//   auto st = datagen::datasetStats("datasets/grid-mini");
//   fmt::print("{} tasks, {} word types\n", st.tasks, st.word_types);
//
// Reads only the blueprints and instr files (not the stage graphs).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

namespace sgdb::datagen {

struct DatasetStats {
  int scenes = 0;
  std::int64_t tasks = 0;
  std::int64_t subtasks = 0;                       // = stages: one (rg, sg) pair per subtask
  std::map<std::string, std::int64_t> per_action;  // "move" -> count ...
  std::map<std::string, std::int64_t> per_type;    // task type -> tasks
  std::map<int, std::int64_t> per_length;          // subtasks per task -> tasks
  std::int64_t distinct_instructions = 0;
  std::int64_t word_types = 0;  // distinct lower-case words of all instructions
  std::int64_t words = 0;       // word tokens of all instructions
  double mean_words = 0;        // per instruction
  double mean_subtasks = 0;     // per task
  // Scenes: objects = large + small nodes of the blueprint.
  int min_objects = 0;
  int max_objects = 0;
  double mean_objects = 0;
  double mean_rooms = 0;
  std::int64_t object_labels = 0;  // distinct labels of large and small objects
};

// Throws Error(kNotFound) when `dir` does not exist, Error(kBadInput) for
// malformed files (as the grid_json readers do).
DatasetStats datasetStats(const std::filesystem::path& dir);

}  // namespace sgdb::datagen
