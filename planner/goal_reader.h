// Reading a task's goal from its words: which object must end in or on which
// node, which object the robot must end holding, where it must end (a go-to),
// which container it must leave open.
//
//   auto reader = planner::GoalReader::load();            // models/goal-reader.pt
//   engine::Goal g = reader->read("Take the mug to the desk, then fetch the pear.", world);
//   // g.facts: in(mug 12, desk 4); holds(pear 30); others_unchanged
//
// A small learned model, trained on the generated datasets' tasks (sgdb train
// --goal-reader): every mention of an object's label in an instruction part
// (planner::partsToPlan) is classed as the object moved, its destination, the
// object fetched (held at the end), the go-to target, the container opened and
// left open ("open the wardrobe and leave it open"), or none of those, from
// the words around it (GloVe), the object's kind (small or large), the
// mention's place in the part, and the whole part read both ways by a small
// GRU (what the words next to a mention cannot say: "put the book on the
// bench" against "the book on the bench"; "shut the drawer and leave the
// whisk on the counter").  The robot's held object is a mention too
// where the part speaks of it without its label ("put the object inside the
// drawer", "put it down").  The labels of a part's moved object and
// destination are then grounded to nodes (a label shared by several nodes: by
// the colour word before it; what it stands near, "the lamp by the small
// table", and its size, "the big table", where the scene has boxes (a
// converted DSG), else the room of what it stands near; a room qualified by
// what it holds, "the towel rail in the bathroom with the bathtub"; then the
// room or container named after it) and become facts; a later part's fact on the same object
// replaces an earlier one.  The goal keeps others_unchanged: what the words do not move stays.
//
// Labels come from each task's ground-truth subtasks: the (held object,
// target) pair of every place_to, the object held at the end, the target of
// a final move, and each container closed at the start and open at the end.
// Several classifiers trained alike from different seeds are averaged
// (GoalReaderOptions::members).  The roles read are the likeliest assignment of
// roles the mentions' nodes can take (only a small object is moved or fetched,
// only a large one is a destination, only a closed container is opened) in
// which every moved object has a destination and every destination a moved
// object.  The hand-written suite (tests/data/ood) is never trained on.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/goal.h"
#include "engine/types.h"

namespace sgdb::planner {

struct GoalReaderOptions {
  int epochs = 20;
  double lr = 3e-3;
  int hidden = 64;
  std::uint64_t seed = 1;
  double val_fraction = 0.1;  // tasks held out to report accuracy
  // Classifiers trained alike (member k from seed + k) whose role
  // probabilities are averaged: one alone swings with its seed on wordings
  // the data lacks.  make-default.sh ships 5.
  int members = 1;
};

struct GoalReaderSummary {
  std::string out;
  std::int64_t tasks = 0, mentions = 0;
  double train_acc = 0, val_acc = 0;  // mention classes
  double val_goal_acc = 0;            // held-out tasks whose read goal equals the reference one
  double seconds = 0;
};

class GoalReader {
 public:
  // `path` "" = models/goal-reader.pt of planner::dataFiles(); `glove` "" =
  // the GloVe cache the planner uses.  Throws engine::Error: kNotFound (no
  // such file), kModel (not a goal reader, or trained with other vectors).
  static std::unique_ptr<GoalReader> load(const std::string& path = "",
                                          const std::string& glove = "");
  // models/goal-reader.pt of planner::dataFiles(): the shipped reader.
  static std::string defaultPath();
  // The reader a caller's choice names: "none" = no reader (null); "" = the
  // shipped one where it is installed (null where not); else that file (load).
  static std::unique_ptr<GoalReader> choose(const std::string& choice);
  // Trains on the tasks of GRID-layout datasets and writes the reader to
  // `out`.  Throws engine::Error(kInvalidArgument) when the data has no task.
  static GoalReaderSummary train(const std::vector<std::string>& datasets, const std::string& out,
                                 const GoalReaderOptions& o = {}, const std::string& glove = "");
  ~GoalReader();
  GoalReader(const GoalReader&) = delete;
  GoalReader& operator=(const GoalReader&) = delete;

  // How often the read goal's facts are those of referenceGoal (a room go-to
  // counting as the reference's move to one of the room's objects),
  // on the tasks of GRID-layout datasets (tasks, exact share in val_goal_acc;
  // mention accuracy in val_acc).  `mismatch`, when set, gets each task read
  // wrongly: its instruction, the goal read and the reference, as text.
  GoalReaderSummary evaluate(const std::vector<std::string>& datasets,
                             const std::function<void(const std::string&, const std::string&,
                                                      const std::string&)>& mismatch = {}) const;

  // The goal `instruction` asks for from world `w` (its facts name w's node
  // ids; kHeldNode for the object in hand).  Empty when the words name no
  // goal the reader is sure of.
  engine::Goal read(std::string_view instruction, const engine::World& w) const;
  const std::string& path() const;

 private:
  GoalReader();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The goal a task's ground-truth subtasks ask for, in the reader's terms: an
// in fact per object moved (its last place_to), holds for the object held at
// the end, near for the target of a final move, state(open) for each
// container opened and left open; others_unchanged.  Facts
// name `start`'s node ids.  What GoalReader::read is trained to give.
engine::Goal referenceGoal(const engine::World& start,
                           const std::vector<engine::Subtask>& subtasks);

}  // namespace sgdb::planner
