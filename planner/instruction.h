// Reading an instruction against a scene: splitting a long one into the parts
// the network can read, and the objects it names (what a plan must touch).
#pragma once

#include <cstddef>
#include <functional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "engine/types.h"

namespace sgdb::planner {

// Splits an instruction of more than `max_tokens` tokens (text_encoder's
// tokenize) into parts the network can read: sentences, and a sentence still
// too long at its clause connectives (", then", ", next", ", and finally", ...;
// the connective starts the next part).  A part may still be too long when no
// connective splits it.  An instruction that fits is returned whole.
std::vector<std::string> splitInstruction(std::string_view text, int max_tokens);

// Whether `text` names an object of the scene (not a room): some node label
// occurs in it as whole words (case-insensitive).
bool namesAnObject(std::string_view text, const engine::SceneGraph& scene);

// The labels of the scene's objects (not rooms, not blank) that `text` names:
// the label as whole words, case-insensitive, a label inside a longer named
// label's words not counted again ("table" in "the kitchen table" is the
// kitchen table).  Each label once, in order of first mention.
std::vector<std::string> namedObjects(std::string_view text, const engine::SceneGraph& scene);

// Where `labels` (object labels, already tokenized: text_encoder's tokenize)
// are mentioned in `tokens`, left to right, a longer label first where
// several start at a token ("kitchen table" before "table").  A label is
// mentioned by its words as whole tokens, or, as people write them:
//   * with one typing slip in a word of 4+ letters (a letter dropped, added,
//     changed, or two neighbours swapped: "towl", "lmap", "dubble bed") where
//     the token is no word of `known` ("place" is never "plate");
//   * by its last word alone ("the counter" for "kitchen counter") where that
//     word is the last word of no other label and no label itself;
//   * with its last word plural ("the two chairs", "both lamps").
// `label` indexes `labels`; tokens [begin, end); `plural`, said plural.
struct LabelMention {
  std::size_t label = 0, begin = 0, end = 0;
  bool plural = false;
};
std::vector<LabelMention> findLabels(const std::vector<std::string>& tokens,
                                     const std::vector<std::vector<std::string>>& labels,
                                     const std::function<bool(const std::string&)>& known);

// Whether `a` and `b` differ by one typing slip: a letter dropped or added,
// changed, or two neighbouring letters swapped.
bool oneSlip(const std::string& a, const std::string& b);

// LoopResult::untouched for any planner: the objects the instruction names
// (namedObjects) that no executed subtask touched (named the object, or an
// object it was in or on: a "from X" source).
class UntouchedObjects {
 public:
  UntouchedObjects(std::string_view instruction, const engine::SceneGraph& scene);
  // `s` was executed at world `before`.
  void executed(const engine::World& before, const engine::Subtask& s);
  std::vector<std::string> remaining() const;
  // remaining().size(), without building the list.
  int remainingCount() const;
  // The labels the instruction names (namedObjects).
  const std::vector<std::string>& named() const { return named_; }

 private:
  std::vector<std::string> named_;
  std::set<std::string> touched_;
};

// The parts the loop plans, from splitInstruction's, given the scene: leading
// parts that name no object of the scene are a preamble ("I have some tasks
// for you.", "Here is the plan.") and are dropped; a later part that names
// none ("then close it.") is joined to the part before it, whose goal it
// finishes.  Planned alone, such a part makes the network act on an object of
// its own choosing, or finish the previous goal early.  Parts of which none
// names an object are returned as they are.
std::vector<std::string> partsToPlan(const std::vector<std::string>& parts,
                                     const engine::SceneGraph& scene);

}  // namespace sgdb::planner
