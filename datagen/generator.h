// The dataset generator: random GRID-style scenes, tasks with ground truth
// and instructions, written in the GRID layout (docs/grid-format.md).
//
//   engine::GeneratorOptions o;
//   o.out = "data/gen70"; o.scene.objects = 70; o.scenes = 40; o.tasks_per_scene = 500;
//   auto rep = engine::generateDataset(o);          // throws Error(kInvalidArgument) on bad
//   options
//
// Scenes (generateScene) are trees floor -> rooms -> large objects -> small
// objects drawn from datagen/vocabulary.h; openable containers start closed
// (revolute_close / longitudinal_close) as in the GRID data.
//
// Tasks (TaskGenerator) are the 17 task types of the GRID data, drawn in
// GRID's proportions, each a program of subtasks instantiated on objects that
// satisfy it (e.g. pick_place_to_finish only where the robot starts near the
// object and the target is in the same room), or long-horizon tasks chaining
// 2-4 goals across >= 3 rooms, ordered by a search over the world model.
// Every task is applied with the updater (engine::apply, preconditions
// checked) to produce its stages, and its goal is checked on the last stage.
//
// Determinism: the output depends only on the options (seed included), never
// on the platform: the PRNG is engine/rng.h, and every scene and task list
// draws from its own stream derived from (seed, scene number).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "datagen/realiser.h"
#include "engine/rng.h"
#include "engine/types.h"

namespace sgdb::datagen {

// ---- Scenes ------------------------------------------------------------------

struct SceneOptions {
  // Large + small objects in the scene (the floor and rooms not counted).
  // REQUIRES: objects >= max(8, 4 * rooms) (each room holds >= 2 large and >= 2
  // small objects); at most 5000.
  int objects = 70;
  // Rooms; 0 = from `objects`: clamp(round(objects / 10.5), 3, 16), as GRID's
  // 73-object scene has 7 rooms.  At most 20 (the room vocabulary).
  int rooms = 0;
  // Draw object labels from the held-out vocabulary as well, and never use a
  // label of `exclude_labels` (scenes with an unseen object vocabulary).
  bool unseen_vocabulary = false;
  std::set<std::string> exclude_labels;
  // Probability that a large object copies the label and colour of one in
  // another room ("the white table" in the office and in the laboratory), so
  // that only the room tells them apart.  Colours are otherwise drawn freely,
  // which makes such look-alikes rare (a few per 70-object scene at most).
  // 0 (default) draws nothing extra: the output is as before this option.
  double look_alikes = 0;
  // Probability that a scene is a workplace (datagen/vocabulary.h: laboratory,
  // office, meeting room ...; tables, workbenches, paper cups) instead of a
  // home.  0 (default) draws nothing extra: the output is as before this
  // option; 1 gives workplace scenes only.
  double workplace = 0;
  // Probability that a scene carries no colours at all (every node's colour
  // is empty, as in perception output and hand-made house annotations); its
  // objects are then told apart by label, room and container only.  0
  // (default) draws nothing extra: the output is as before this option.
  double no_colors = 0;
  // Probability that a drawn room type stays available for the next room, so
  // that a house may hold two bathrooms or three bedrooms (told apart only by
  // what they hold).  0 (default) draws nothing extra.
  double repeat_rooms = 0;
};

// The room count generateScene uses for `o` (o.rooms, or the default).
int roomCount(const SceneOptions& o);

// Throws Error(kInvalidArgument) naming the problem when `o` is unusable.
void validateSceneOptions(const SceneOptions& o);

// A random scene: node 0 the floor, then rooms each followed by its first large
// objects, the other large objects, then the small objects (GRID's order);
// one `in` edge per node, container -> content.
SceneGraph generateScene(const SceneOptions& o, Rng& rng);

// Layout identity, for unseen-scene sets: a room's layout is its label with
// the sorted "colour label" of its large objects, each with the sorted
// "colour label" of what lies on or in it; a scene's layout is its sorted room
// layouts.  Two scenes with the same layout differ only in node numbering.
std::string roomLayout(const SceneGraph& g, NodeId room);
std::vector<std::string> roomLayouts(const SceneGraph& g);
std::string sceneLayout(const SceneGraph& g);

// ---- Tasks -------------------------------------------------------------------

// The 17 task types of the GRID data, in the order of its instr file, with the
// number of tasks of each type in the shared GRID scene (530 in all).
struct TaskTypeInfo {
  std::string_view name;
  int grid_count;
};
const std::vector<TaskTypeInfo>& gridTaskTypes();

struct TaskOptions {
  // GRID task types to draw from (empty = all 17), in GRID's proportions
  // renormalised over the chosen ones.
  std::vector<std::string> task_types;
  // Long-horizon tasks instead: 2-4 goals (deliveries, put-aways, a final
  // fetch or visit) across >= min_rooms rooms with >= min_subtasks subtasks
  // before `finish`.
  bool long_horizon = false;
  int min_goals = 2;
  int max_goals = 4;
  int min_subtasks = 12;
  int min_rooms = 3;
  // false (GRID's behaviour): plain pick / place_to tasks may pick from or
  // place into a closed container without opening it; the tasks then pass the
  // "grid" profile.  true: they never do, and tasks pass the "strict" profile.
  bool respect_closure = false;
  // Probability that a task GRID starts "near nothing" starts near a random
  // large object instead (one its subtasks do not name), in that object's room.
  // GRID never starts a task near a large object with an empty hand, so a
  // network trained on its start states can take "near a large object, hand
  // empty" for "the task is done" (wrong once a task has a second goal).
  // 0 (default) draws nothing extra: the output is GRID's.
  double start_near = 0;
  // Probability that a task GRID starts near the small object it picks first,
  // hand empty (pick_place_to, pick_move_place_to, pick_move_place_to_move,
  // pick_move_place_to_move_pick), starts near a random large object instead
  // (not the object's container, not one its subtasks name), with a leading
  // `move` to the object.  GRID's deliveries never start that way, so
  // `start_near` alone leaves a network answering `finish` to a delivery when
  // it stands near a large object with an empty hand.  0 (default) draws
  // nothing extra.
  double start_away = 0;
  // Share of the tasks that are go-to tasks (type move_finish: "go to the
  // couch"; GRID has none): one move to a large object, then finish.  0
  // (default) draws nothing extra.  Not with long_horizon.
  double go_to = 0;
  // Share of the go-to tasks whose target is a small object ("walk over to
  // the candlestick"), the hand empty.  0 (default) draws nothing extra.
  double go_to_small = 0;
  // Share of the tasks that open a closed container and leave it open (type
  // move_RevOpen_finish or move_LongOpen_finish: "open the wardrobe and leave
  // it open"; GRID has none).  0 (default) draws nothing extra.  Not with
  // long_horizon.
  double leave_open = 0;
  // Share of the deliveries whose target has the label of what the object
  // lies on, where the scene has such a look-alike ("take the lamp by the
  // table in the study to the table in the hall"): the label said twice, the
  // second time as the destination.  0 (default) draws nothing extra.
  double same_label_target = 0;
  RealiserOptions realiser;
};

// Throws Error(kInvalidArgument) for an unknown task type or bad goal bounds.
void validateTaskOptions(const TaskOptions& o);

struct GeneratedTask {
  Task task;                          // id, type, instruction ("high"), subtasks ("low")
  std::vector<World> stages;          // stages[s] = input of subtask s; one per subtask
  std::vector<Reference> references;  // the referring expressions in the instruction
};

// Draws tasks for one scene.  Non-copyable (holds its decks and PRNG).
class TaskGenerator {
 public:
  // REQUIRES: `blueprint` is a scene as generateScene makes them (any GRID
  // blueprint with rooms, placeable large objects and small objects works;
  // task types the scene cannot support are skipped).
  // Throws Error(kInvalidArgument) for bad options or when the scene supports
  // none of the requested task types.
  TaskGenerator(const SceneGraph& blueprint, TaskOptions opt, std::uint64_t seed);
  ~TaskGenerator();
  TaskGenerator(const TaskGenerator&) = delete;
  TaskGenerator& operator=(const TaskGenerator&) = delete;

  // The next task, numbered `id`.  Throws Error(kInternal) if no valid task
  // could be built after many attempts (a bug or a degenerate scene).
  GeneratedTask next(std::int64_t id);

  // The updater profile the tasks satisfy: "grid" or "strict".
  std::string_view profileName() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- Datasets ----------------------------------------------------------------

struct GeneratorOptions {
  std::filesystem::path out;  // REQUIRED: output directory (created if missing)
  SceneOptions scene;
  TaskOptions tasks;
  int scenes = 1;             // 1..100000
  int tasks_per_scene = 100;  // 1..1000000
  std::uint64_t seed = 1;
  int first_scene = 0;  // scene numbers first_scene .. first_scene + scenes - 1
  // GRID-layout training sets: no generated scene and no generated room has
  // a layout that occurs in any of them; with scene.unseen_vocabulary, no
  // object label of them is used either.
  std::vector<std::filesystem::path> unseen_from;
  bool force = false;  // overwrite a directory that already holds a GRID dataset
};

struct GenerateReport {
  int scenes = 0;
  std::int64_t tasks = 0;
  std::int64_t subtasks = 0;
  std::int64_t files = 0;
  std::map<std::string, std::int64_t> per_action;
  std::map<std::string, std::int64_t> per_type;
  std::int64_t layout_rejections = 0;  // scenes/rooms redrawn for --unseen-from
  double seconds = 0;
};

// Throws Error(kInvalidArgument) naming the bad option.
void validateOptions(const GeneratorOptions& o);

// Generates and writes the dataset.  `progress(done, total)` is called after
// every task.  Throws Error(kInvalidArgument) for bad options, Error(kNotFound
// / kBadInput) for an unreadable --unseen-from set, and the grid_json write
// errors.
GenerateReport generateDataset(
    const GeneratorOptions& o,
    const std::function<void(std::int64_t, std::int64_t)>& progress = {});

}  // namespace sgdb::datagen
