// The instruction realiser: natural-language instructions for generated tasks.
//
// GRID's instructions were written by GPT-4; ours come from a hand-written
// grammar in the same style (datagen/realiser.cc): many phrasings per task
// type, verb synonyms, imperative / polite / question / declarative frames,
// "the object" for what the robot holds and "it" for what it has picked up,
// ordinal connectives for long tasks.
//
// Objects are named by referring expressions that are unambiguous in the
// scene: colour + label ("the red apple"), plus the room ("the white table in
// the kitchen") or the object it lies on or in ("the cup on the black desk")
// where colour + label alone would match another object.  Uniqueness is
// checked in every stage from the start of the task up to the stage where the
// object is first acted on (a placed object can create a look-alike later).
//
//   Realiser r;
//   Clause c{"move_pick_finish", {{'O', 42, 0}}};
//   auto text = r.realise({c}, stages, rng);   // nullopt: no unique reference
//
// Clause kinds are the 17 GRID task types and the go-to kind move_finish (one
// clause = a whole instruction) and the long-horizon goal kinds of longHorizonKinds() (several
// clauses joined with "First, ... After that, ... In the end, ...").
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/error.h"
#include "engine/rng.h"
#include "engine/types.h"

namespace sgdb::datagen {

// The engine's vocabulary, which the generator speaks throughout.
using engine::Action;
using engine::Code;
using engine::Edge;
using engine::EdgeId;
using engine::Error;
using engine::kAttrAll;
using engine::kAttrColor;
using engine::kAttrLabel;
using engine::kFloorId;
using engine::Node;
using engine::NodeId;
using engine::ObjectUid;
using engine::Rng;
using engine::SceneGraph;
using engine::Slot;
using engine::Subtask;
using engine::Task;
using engine::World;
namespace node_type = engine::node_type;

// One object named in an instruction, with the features its text uses.  An
// empty feature is not part of the expression.
struct Reference {
  char role = 0;        // the template role: 'O', 'T', 'C', ...
  NodeId node = 0;      // the node meant, in stages first_stage..last_stage
  int first_stage = 0;  // the expression must pick out `node` alone in all
  int last_stage = 0;   //   of these stages
  std::string text;     // as written in the instruction (without "the")
  std::string color;    // "" when the expression gives no colour
  std::string label;
  std::string room;  // "in the kitchen"
  // "in the bathroom with the bathtub": a large object in that room that
  // rooms of the same label lack (scenes with repeated room types).
  std::string room_landmark;
  bool is_room = false;         // the reference names a room ("go to the kitchen")
  std::string container_color;  // "on the black desk"
  std::string container_label;
  std::string container_room;  // "on the black desk in the kitchen"
};

// The nodes of `w` that `r` describes (non-blank nodes with r's features).
std::vector<NodeId> resolveReference(const World& w, const Reference& r);

struct RoleBinding {
  char role = 0;
  NodeId node = 0;    // node id in the stage-0 scene
  int use_stage = 0;  // the stage where the task first acts on it
};

struct Clause {
  std::string kind;  // a GRID task type or a long-horizon goal kind
  std::vector<RoleBinding> roles;
};

struct Realisation {
  std::string text;
  std::vector<Reference> references;
};

struct RealiserOptions {
  double article = 0.22;          // P("the") before a colour + label expression (GRID: ~0.2)
  double extra_room = 0.04;       // P(add the room although not needed)
  double extra_container = 0.04;  // P(add the container although not needed), small objects
  double label_only = 0.03;       // P(drop the colour when the label alone is unique)
  // P(name where the picked object lies: "take the teacup from the dining
  // table to ..."), for the kinds with such templates; > 0 also adds "Please
  // help me ..." frames.  0 (default) keeps the generated data as it was
  // before these wordings existed (the shipped model's training data).
  double from_source = 0;
  // P(one word of 3+ letters of the instruction has a typing slip: a letter
  // other than the first dropped, doubled or swapped with the next).  0 (default) draws nothing
  // extra.
  double typo = 0;
  // P(a room or container qualifier reads as a relative clause: "the cup that
  // is on the desk", "the towel sitting on the bench").  0 (default) draws
  // nothing extra.
  double relative = 0;
  // P(a one-clause instruction is terse, as people type to a robot: "Mug to
  // the sofa.", "Washstand.", "Butter into the fridge, then close it.").  0
  // (default) draws nothing extra.
  double terse = 0;
  // P(a one-clause instruction is said as people say it: a container kind
  // the goal first and the closing after ("put the mug in the drawer and
  // close it", "bring the milk from the fridge to the table; shut the
  // fridge"), a pick-and-place with one verb ("put the book on the bench")).
  // 0 (default) draws nothing extra.
  double people = 0;
  // P(a small object's support qualifier reads as nearness, as people say it
  // of things standing about: "the lamp by the desk", "the cup next to the
  // sink" for "the cup on the sink"); half as often a large object is said
  // by another of its room ("the chair by the table").  0 (default) draws
  // nothing extra.
  double nearness = 0;
  // P(a clause that names where O lies is said as people say it, with one
  // verb: "put the book from the shelf on the bench", "carry the can from the
  // potting table over to the plant shelf").  0 (default) draws nothing extra.
  double people_from = 0;
  // P(a delivery that ends with a go-to is said with one verb and "then go
  // to": "put the book on the bench, then go to the couch").  0 (default)
  // draws nothing extra.
  double then_goto = 0;
  // P(an object's expression starts with a size word, "the big table", and
  // half as often the neighbour a nearness qualifier names: "the lamp by the
  // small table").  The generator's scenes have no sizes: the word tells
  // nothing apart and changes no role.  0 (default) draws nothing extra.
  double size_words = 0;
  // P(a long task of deliveries only is said as people list them, one verb
  // at most and the rest left out: "put the mug on the shelf, the plate on
  // the table, and the spoon in the drawer", "the lamp goes on the big
  // table, and the other lamp on the desk").  0 (default) draws nothing extra.
  double listed = 0;
};

class Realiser {
 public:
  explicit Realiser(RealiserOptions opt = {});

  // The instruction for `clauses` (one clause: a GRID task; several: a
  // long-horizon task, in order).  `stages[s]` is the world before subtask s;
  // stage 0 is what the instruction describes.  Returns nullopt when some
  // object has no unambiguous expression.  Throws Error(kInvalidArgument) for
  // an unknown clause kind or a role its templates need but `roles` lacks.
  std::optional<Realisation> realise(const std::vector<Clause>& clauses,
                                     const std::vector<World>& stages, Rng& rng) const;

  // The clause kinds with templates.
  static std::vector<std::string> gridKinds();
  static std::vector<std::string> longHorizonKinds();

 private:
  RealiserOptions opt_;
};

// Lower-case word tokens of an instruction (letters, digits, apostrophes), the
// unit of the dataset statistics.
std::vector<std::string> instructionWords(std::string_view text);

}  // namespace sgdb::datagen
