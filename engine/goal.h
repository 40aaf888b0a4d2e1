// Goals as data: what a task must reach, grounded to the nodes of one stage.
//
//   Goal g = Goal::fromJson(R"({"facts": [{"fact": "in", "object": 45, "target": 37},
//                                         {"fact": "state", "object": 36, "state": "closed"}]})");
//   GoalTest t(g, world_at_stage_0);        // resolves node ids to object uids
//   t.satisfied(later_world);               // every fact holds, nothing else disturbed
//   for (auto& u : t.unmet(later_world)) std::cout << u.text << "\n";
//
// A fact names nodes by their id in the *reference* world (the stage the goal
// was made for); GoalTest resolves them to object uids, so a fact still holds
// after GRID re-numbers a placed object.  The object the robot holds in the
// reference world (blank in the scene) is named kHeldNode ("held" in JSON).
//
// Facts:
//   in(object, target)   the object ends in or on `target`
//   holds(object)        the robot ends holding the object
//   hand_empty           the robot ends holding nothing
//   state(object, s)     a container ends in state s ("open" / "closed", or
//                        a GRID state such as "revolute_close")
//   near(object)         the robot ends near the object
//   room(room)           the robot ends in the room
// With `others_unchanged` (the default) the goal also asks that every object no
// fact moves stays where it was, every container no fact names keeps its
// state, and a held object no fact names stays in hand: the comparison the
// closed-loop evaluation makes against a ground-truth final stage.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/types.h"

namespace sgdb::engine {

// The object the robot holds in the reference world, in a fact.
inline constexpr NodeId kHeldNode = -1;

enum class FactKind { kIn, kHolds, kHandEmpty, kState, kNear, kRoom };
std::string_view factName(FactKind k);  // "in", "holds", "hand_empty", "state", "near", "room"

struct GoalFact {
  FactKind kind = FactKind::kIn;
  NodeId object = 0;  // kIn, kHolds, kState, kNear, kRoom: the node (kHeldNode allowed for kIn)
  NodeId target = 0;  // kIn: the container or support
  std::string state;  // kState: "open", "closed" or a GRID state
  int part = -1;      // the instruction part that asks for it (-1: not known)
  bool operator==(const GoalFact& o) const {
    return kind == o.kind && object == o.object && target == o.target && state == o.state;
  }
};

struct Goal {
  std::vector<GoalFact> facts;
  bool others_unchanged = true;

  bool empty() const { return facts.empty(); }
  // {"facts": [{"fact": "in", "object": 45, "target": 37, "label": ..., "target_label": ...,
  //   "part": 0}, ...], "others_unchanged": true}.  With `w`, labels are written
  // beside the ids (for people; fromJson checks them when present).
  std::string toJson(const World* w = nullptr) const;
  // Throws Error(kInvalidArgument) naming the fact and field that is wrong.
  // With `w`, every node must exist there (kNotFound otherwise) and a given
  // "label" must be that node's label.
  static Goal fromJson(std::string_view json, const World* w = nullptr);
  // One line for people: "in(pear 45, desk 37); state(dresser 36, closed)".
  std::string str(const World& w) const;
};

// The goal a ground-truth final world reaches from `reference`: an in fact
// for every object whose container changed, holds / hand_empty for the
// robot's hand when it changed, a state fact for every container whose state
// changed; with `with_near`, where the robot ends (near).  Objects are
// matched by uid.  The facts' part is -1.
Goal goalBetween(const World& reference, const World& final_world, bool with_near = false);

// uid -> (container uid, state) of every non-blank object with a uid, sorted
// by uid: the placement comparison of goals and of the closed loop.
struct Placement {
  ObjectUid uid = 0;
  ObjectUid container = 0;
  std::string state;
};
std::vector<Placement> placements(const World& w);

// One unmet part of a goal in a world.
struct Unmet {
  int fact = -1;     // index into Goal::facts; -1 for an others_unchanged breach
  std::string text;  // "pear 45 is on table 12, not on desk 37"
};

// A goal resolved against its reference world; cheap to evaluate on many
// candidate worlds (the search runs it on each).
class GoalTest {
 public:
  // Throws Error(kNotFound) when a fact names a node the reference world lacks
  // (or kHeldNode while the hand is empty), Error(kInvalidArgument) for a state
  // fact on a node without a state.
  GoalTest(const Goal& goal, const World& reference);

  bool satisfied(const World& w) const { return unmetCount(w) == 0; }
  // How many facts (and frame breaches, counted once each) are not met.
  int unmetCount(const World& w) const;
  // Whether fact i holds in w.
  bool holds(const World& w, std::size_t i) const;
  std::vector<Unmet> unmet(const World& w) const;

  const Goal& goal() const { return goal_; }
  // The uid fact i is about (its object), 0 when none.
  ObjectUid subject(std::size_t i) const { return facts_[i].uid; }
  // The labels of fact i's object and (kIn) target in the reference world
  // ("" when none).
  const std::string& subjectLabel(std::size_t i) const { return facts_[i].label; }
  const std::string& targetLabel(std::size_t i) const { return facts_[i].target_label; }

 private:
  struct Resolved {
    FactKind kind;
    ObjectUid uid = 0;         // the object (kNear/kRoom: the node)
    ObjectUid target_uid = 0;  // kIn
    std::string state;
    std::string label;  // for messages
    std::string target_label;
  };
  bool holdsResolved(const World& w, const std::vector<Placement>& now, const Resolved& r) const;
  int frameBreaches(const World& w, const std::vector<Placement>& now,
                    std::vector<Unmet>* out) const;

  Goal goal_;
  std::vector<Resolved> facts_;
  // Reference placements for others_unchanged: uid -> (container uid, state, label).
  struct Place {
    ObjectUid container = 0;
    std::string state;
    std::string label;
  };
  std::vector<std::pair<ObjectUid, Place>> frame_;  // objects no fact moves or sets
  ObjectUid held_ = 0;                              // reference hand, 0 = empty
  bool hand_named_ = false;                         // some fact decides the hand
};

// Whether a GRID state matches a goal state ("open" matches revolute_open and
// longitudinal_open, "closed" the two *_close states; otherwise equality).
bool stateMatches(std::string_view actual, std::string_view wanted);

}  // namespace sgdb::engine
