#include "datagen/dataset_stats.h"

#include <set>
#include <unordered_set>

#include "datagen/realiser.h"
#include "engine/grid_json.h"

namespace sgdb::datagen {

namespace grid = engine::grid;

DatasetStats datasetStats(const std::filesystem::path& dir) {
  DatasetStats st;
  std::unordered_set<std::string> instructions, words;
  std::set<std::string> labels;
  std::int64_t objects_sum = 0, rooms_sum = 0;
  for (int n : grid::listScenes(dir)) {
    SceneGraph g = grid::readSceneGraph(grid::blueprintPath(dir, n));
    int objects = 0, rooms = 0;
    for (const auto& nd : g.nodes()) {
      if (nd.type == node_type::kLarge || nd.type == node_type::kSmall) {
        ++objects;
        labels.insert(nd.label);
      }
      rooms += nd.type == node_type::kRoom;
    }
    st.min_objects = st.scenes == 0 ? objects : std::min(st.min_objects, objects);
    st.max_objects = std::max(st.max_objects, objects);
    objects_sum += objects;
    rooms_sum += rooms;
    ++st.scenes;
    std::error_code ec;
    if (!std::filesystem::exists(grid::tasksPath(dir, n), ec)) continue;
    for (const auto& t : grid::readTasks(grid::tasksPath(dir, n))) {
      ++st.tasks;
      st.subtasks += static_cast<std::int64_t>(t.subtasks.size());
      ++st.per_type[t.type];
      ++st.per_length[static_cast<int>(t.subtasks.size())];
      for (const auto& s : t.subtasks) ++st.per_action[std::string(actionName(s.action))];
      instructions.insert(t.instruction);
      auto w = instructionWords(t.instruction);
      st.words += static_cast<std::int64_t>(w.size());
      for (auto& x : w) words.insert(std::move(x));
    }
  }
  st.distinct_instructions = static_cast<std::int64_t>(instructions.size());
  st.word_types = static_cast<std::int64_t>(words.size());
  st.object_labels = static_cast<std::int64_t>(labels.size());
  if (st.tasks) {
    st.mean_words = static_cast<double>(st.words) / st.tasks;
    st.mean_subtasks = static_cast<double>(st.subtasks) / st.tasks;
  }
  if (st.scenes) {
    st.mean_objects = static_cast<double>(objects_sum) / st.scenes;
    st.mean_rooms = static_cast<double>(rooms_sum) / st.scenes;
  }
  return st;
}

}  // namespace sgdb::datagen
