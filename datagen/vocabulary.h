// The object vocabulary of the dataset generator (datagen/generator.h).
//
// It contains everything that occurs in the GRID authors' public scene (7 room
// types, 31 large objects, 42 small objects, 10 colours, revolute and
// longitudinal joints, the operations pick / place_to / pour_to and the
// GRID quirks: a window with operation [""], books and notebooks offering
// revolute_open / revolute_close without a state) and more of the same kind.
//
// A second domain, the workplace (a campus building: laboratory, office,
// meeting room, corridor ...; tables, workbenches, paper cups, multimeters),
// holds the rooms and objects of the GRID paper's real-robot demo and more of
// that kind.  The generator draws a scene from one domain
// (SceneOptions::workplace); a label may occur in both (mug, desk, cabinet).
//
// Entries come in two partitions:
//   main      used by ordinary generation;
//   held-out  used only for scenes with an unseen object vocabulary
//             (GeneratorOptions::unseen_vocabulary), so that such scenes carry
//             labels the training set never contained.
//
// The tables are plain data, fixed at compile time: the generator's output
// depends on their order, so append new entries at the end of a table.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace sgdb::datagen::vocab {

enum class Joint { kNone, kRevolute, kLongitudinal };

enum class Domain { kHome, kWorkplace };

struct RoomKind {
  std::string_view label;
  // Occurs in the GRID scene (home) or the paper's campus demo (workplace);
  // the generator prefers such rooms.
  bool in_grid;
};

struct LargeKind {
  std::string_view label;
  Joint joint = Joint::kNone;
  bool placeable = true;  // offers place_to (GRID's window does not)
  bool in_grid = false;
  bool held_out = false;
  // Rooms where it is at home ("" = anywhere); the generator prefers them.
  std::vector<std::string_view> rooms;
  // Objects lie *in* it rather than *on* it (basket, box, drawer ...).
  bool contains = false;
};

struct SmallKind {
  std::string_view label;
  std::vector<std::string_view> operations;  // in GRID's order, e.g. {"pick", "pour_to"}
  std::vector<std::string_view> colors;      // natural colours; empty = any of kColors
  bool in_grid = false;
  bool held_out = false;
};

// The 10 colours of the GRID data.
const std::vector<std::string_view>& colors();
// The tables of a domain; each domain has 20 room kinds.
const std::vector<RoomKind>& rooms(Domain d = Domain::kHome);
const std::vector<LargeKind>& largeKinds(Domain d = Domain::kHome);
const std::vector<SmallKind>& smallKinds(Domain d = Domain::kHome);
// Both domains, home first.
const std::vector<Domain>& domains();

// GRID's operation and state names for a joint.
std::string_view openOperation(Joint j);   // "revolute_open" | "longitudinal_open"
std::string_view closeOperation(Joint j);  // "revolute_close" | "longitudinal_close"
std::string_view closedState(Joint j);     // == closeOperation(j)

}  // namespace sgdb::datagen::vocab
