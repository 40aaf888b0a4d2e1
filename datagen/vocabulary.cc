#include "datagen/vocabulary.h"

namespace sgdb::datagen::vocab {

namespace {

using Rooms = std::vector<std::string_view>;

enum Flags : unsigned { kGrid = 1, kHeldOut = 2, kIn = 4, kNoPlace = 8 };

LargeKind large(std::string_view label, Joint j, Rooms rooms, unsigned flags = 0) {
  LargeKind k;
  k.label = label;
  k.joint = j;
  k.placeable = !(flags & kNoPlace);
  k.in_grid = flags & kGrid;
  k.held_out = flags & kHeldOut;
  k.rooms = std::move(rooms);
  k.contains = (flags & kIn) || j != Joint::kNone;
  return k;
}
LargeKind surface(std::string_view l, Rooms r, unsigned f = 0) {
  return large(l, Joint::kNone, std::move(r), f);
}
LargeKind rev(std::string_view l, Rooms r, unsigned f = 0) {
  return large(l, Joint::kRevolute, std::move(r), f);
}
LargeKind lng(std::string_view l, Rooms r, unsigned f = 0) {
  return large(l, Joint::kLongitudinal, std::move(r), f);
}

using Ops = std::vector<std::string_view>;
using Colors = std::vector<std::string_view>;
const Ops kPick = {"pick"};
const Ops kPour = {"pick", "pour_to"};
// GRID's book and notebook: they offer place_to and revolute ops but have no state.
const Ops kBook = {"pick", "place_to", "revolute_open", "revolute_close"};

SmallKind small(std::string_view label, Colors colors = {}, const Ops& ops = kPick,
                unsigned flags = 0) {
  SmallKind k;
  k.label = label;
  k.operations = ops;
  k.colors = std::move(colors);
  k.in_grid = flags & kGrid;
  k.held_out = flags & kHeldOut;
  return k;
}

}  // namespace

const std::vector<std::string_view>& colors() {
  static const std::vector<std::string_view> k = {"red",    "orange", "yellow", "green", "blue",
                                                  "purple", "pink",   "brown",  "black", "white"};
  return k;
}

namespace {

// ---- The home domain (the GRID scene's) ------------------------------------

const std::vector<RoomKind>& homeRooms() {
  static const std::vector<RoomKind> k = {
      {"kitchen", true},      {"living room", true},   {"dining room", true},
      {"bathroom", true},     {"bedroom", true},       {"laundry room", true},
      {"house office", true}, {"guest room", false},   {"kids room", false},
      {"hallway", false},     {"garage", false},       {"pantry", false},
      {"study room", false},  {"playroom", false},     {"balcony", false},
      {"basement", false},    {"attic", false},        {"sunroom", false},
      {"home gym", false},    {"storage room", false},
  };
  return k;
}

const std::vector<LargeKind>& homeLarge() {
  using J = Joint;
  static const std::vector<LargeKind> k = {
      // --- the GRID scene's large objects ---
      surface("dining table", {"dining room", "kitchen"}, kGrid),
      surface("display shelves", {"dining room", "living room"}, kGrid),
      surface("vanity sink", {"bathroom"}, kGrid),
      surface("washstand", {"bathroom"}, kGrid),
      surface("sofa", {"living room", "guest room"}, kGrid),
      surface("tv stand", {"living room", "bedroom"}, kGrid),
      lng("coffee table", {"living room", "sunroom"}, kGrid),
      surface("freestanding rack", {"laundry room", "hallway", "pantry"}, kGrid),
      surface("basket", {"laundry room", "bathroom", "kids room"}, kGrid | kIn),
      surface("bar stool", {"kitchen"}, kGrid),
      surface("kitchen island", {"kitchen"}, kGrid),
      surface("bed", {"bedroom", "guest room", "kids room"}, kGrid),
      surface("dressing table", {"bedroom"}, kGrid),
      large("window", J::kNone, {}, kGrid | kNoPlace),
      rev("bookcase", {"house office", "study room", "living room"}, kGrid),
      surface("conference table", {"house office"}, kGrid),
      surface("file organizer", {"house office", "study room"}, kGrid),
      rev("briefcase", {"living room", "house office"}, kGrid),
      surface("box", {"bedroom", "storage room", "attic"}, kGrid | kIn),
      surface("windowsill", {"bedroom", "living room", "kitchen"}, kGrid),
      lng("toolbox", {"bathroom", "garage", "basement"}, kGrid),
      surface("console table", {"living room", "hallway"}, kGrid),
      lng("side table", {"house office", "bedroom", "living room"}, kGrid),
      surface("rack", {"house office", "garage", "pantry"}, kGrid),
      surface("bean bag", {"bedroom", "kids room", "playroom"}, kGrid),
      surface("bench", {"bathroom", "hallway", "garage", "balcony"}, kGrid),
      rev("medicine cabinet", {"house office", "bathroom"}, kGrid),
      lng("drawer", {"living room", "bedroom", "kitchen"}, kGrid),
      lng("dresser", {"house office", "bedroom"}, kGrid),
      surface("ottoman", {"bedroom", "living room"}, kGrid),
      surface("desk", {"dining room", "house office", "study room"}, kGrid),
      // --- more of the same kind ---
      surface("armchair", {"living room", "study room"}),
      surface("kitchen counter", {"kitchen"}),
      surface("shelf", {}),
      lng("nightstand", {"bedroom", "guest room"}),
      rev("wardrobe", {"bedroom", "guest room", "kids room"}),
      rev("cabinet", {"kitchen", "bathroom", "garage"}),
      rev("refrigerator", {"kitchen", "pantry"}),
      rev("microwave", {"kitchen"}),
      rev("oven", {"kitchen"}),
      rev("washing machine", {"laundry room"}),
      rev("dryer", {"laundry room"}),
      rev("chest", {"attic", "bedroom", "storage room"}),
      rev("cupboard", {"kitchen", "pantry", "dining room"}),
      lng("sideboard", {"dining room", "living room"}),
      lng("filing cabinet", {"house office", "study room"}),
      lng("tool chest", {"garage", "basement"}),
      rev("toy chest", {"kids room", "playroom"}),
      rev("locker", {"home gym", "garage"}),
      surface("shoe rack", {"hallway"}),
      surface("workbench", {"garage", "basement"}),
      surface("stool", {"kitchen", "garage", "laundry room"}),
      surface("chair", {"dining room", "study room", "house office"}),
      surface("recliner", {"living room"}),
      surface("loveseat", {"living room", "sunroom"}),
      surface("crib", {"kids room"}),
      surface("bathtub", {"bathroom"}, kIn),
      surface("sink", {"kitchen", "bathroom", "laundry room"}, kIn),
      surface("piano", {"living room"}),
      surface("treadmill", {"home gym"}),
      surface("weight bench", {"home gym"}),
      surface("storage bin", {"storage room", "garage", "basement"}, kIn),
      surface("laundry basket", {"laundry room", "bedroom"}, kIn),
      rev("hamper", {"laundry room", "bathroom"}),
      rev("trunk", {"attic", "storage room"}),
      surface("ironing board", {"laundry room"}),
      surface("kitchen cart", {"kitchen"}),
      surface("pantry shelf", {"pantry"}),
      surface("wine rack", {"dining room", "basement", "pantry"}),
      rev("tv cabinet", {"living room"}),
      surface("plant stand", {"sunroom", "balcony"}),
      surface("patio table", {"balcony"}),
      surface("lounge chair", {"balcony", "sunroom"}),
      surface("shelving unit", {"garage", "storage room", "basement"}),
      surface("sewing table", {"guest room"}),
      rev("vanity cabinet", {"bathroom"}),
      surface("crate", {"storage room", "garage", "basement"}, kIn),
      surface("pool table", {"basement", "playroom"}),
      surface("play table", {"playroom", "kids room"}),
      surface("study desk", {"study room", "kids room"}),
      lng("desk drawer", {"house office", "study room"}),
      rev("pantry cabinet", {"pantry"}),
      rev("shoe cabinet", {"hallway"}),
      lng("bedside drawer", {"bedroom", "guest room"}),
      surface("counter", {"kitchen", "laundry room"}),
      surface("coat rack", {"hallway"}),
      large("mirror", J::kNone, {"bathroom", "bedroom", "hallway"}, kNoPlace),
      large("door", J::kNone, {}, kNoPlace),
      // --- held out: only in scenes with an unseen vocabulary ---
      rev("hutch", {"dining room"}, kHeldOut),
      lng("credenza", {"living room", "dining room"}, kHeldOut),
      lng("chest of drawers", {"bedroom", "guest room"}, kHeldOut),
      rev("armoire", {"bedroom"}, kHeldOut),
      surface("footstool", {"living room"}, kHeldOut),
      surface("lectern", {"study room"}, kHeldOut),
      surface("folding table", {"garage", "storage room"}, kHeldOut),
      surface("end table", {"living room"}, kHeldOut),
      surface("buffet table", {"dining room"}, kHeldOut),
      surface("daybed", {"guest room", "sunroom"}, kHeldOut),
      surface("futon", {"guest room", "playroom"}, kHeldOut),
      lng("media console", {"living room"}, kHeldOut),
      rev("bread bin", {"kitchen", "pantry"}, kHeldOut),
      rev("hope chest", {"attic", "bedroom"}, kHeldOut),
      surface("utility shelf", {"laundry room", "garage"}, kHeldOut),
      rev("gun safe", {"basement"}, kHeldOut),
      lng("printer stand", {"house office"}, kHeldOut),
      surface("bar cart", {"dining room", "living room"}, kHeldOut),
      surface("magazine rack", {"living room", "bathroom"}, kHeldOut | kIn),
      large("skylight", J::kNone, {}, kHeldOut | kNoPlace),
  };
  return k;
}

const std::vector<SmallKind>& homeSmall() {
  static const std::vector<SmallKind> k = {
      // --- the GRID scene's small objects ---
      small("apple", {"red", "green", "yellow"}, kPick, kGrid),
      small("glasses", {}, kPick, kGrid),
      small("lighter", {}, kPick, kGrid),
      small("pen", {}, kPick, kGrid),
      small("watermelon", {"green"}, kPick, kGrid),
      small("orange", {"orange"}, kPick, kGrid),
      small("candle", {}, kPick, kGrid),
      small("raspberries", {"red", "pink"}, kPick, kGrid),
      small("remote control", {}, kPick, kGrid),
      small("mug", {}, kPour, kGrid),
      small("notebook", {}, kBook, kGrid),
      small("peach", {"orange", "pink", "yellow"}, kPick, kGrid),
      small("kiwi", {"brown", "green"}, kPick, kGrid),
      small("usb drive", {}, kPick, kGrid),
      small("cherries", {"red", "black"}, kPick, kGrid),
      small("flash drive", {}, kPick, kGrid),
      small("wallet", {}, kPick, kGrid),
      small("sunglasses", {}, kPick, kGrid),
      small("lemon", {"yellow", "green"}, kPick, kGrid),
      small("book", {}, kBook, kGrid),
      small("headphone", {}, kPick, kGrid),
      small("coin", {"yellow", "brown", "white", "pink"}, kPick, kGrid),
      small("grapes", {"purple", "green", "red"}, kPick, kGrid),
      small("pencil", {}, kPick, kGrid),
      small("avocado", {"green", "black"}, kPick, kGrid),
      small("earphone", {}, kPick, kGrid),
      small("cup", {}, kPour, kGrid),
      small("mobile phone", {}, kPick, kGrid),
      small("pineapple", {"yellow", "brown"}, kPick, kGrid),
      small("mango", {"orange", "yellow", "green"}, kPick, kGrid),
      small("blueberries", {"blue", "purple"}, kPick, kGrid),
      small("watch", {}, kPick, kGrid),
      small("charger", {}, kPick, kGrid),
      small("banana", {"yellow", "green"}, kPick, kGrid),
      small("hairbrush", {}, kPick, kGrid),
      small("blackberries", {"black", "purple"}, kPick, kGrid),
      small("plum", {"purple", "red"}, kPick, kGrid),
      small("strawberries", {"red"}, kPick, kGrid),
      small("pear", {"green", "yellow", "brown"}, kPick, kGrid),
      small("bottle", {}, kPour, kGrid),
      small("cantaloupe", {"orange", "green"}, kPick, kGrid),
      small("grapefruit", {"pink", "orange", "yellow"}, kPick, kGrid),
      // --- more of the same kind ---
      small("scissors"),
      small("keys"),
      small("toothbrush"),
      small("soap"),
      small("towel"),
      small("sponge"),
      small("spoon"),
      small("fork"),
      small("plate"),
      small("bowl"),
      small("teapot", {}, kPour),
      small("kettle", {}, kPour),
      small("glass", {}, kPour),
      small("jar", {}, kPour),
      small("tissue box"),
      small("comb"),
      small("lipstick", {"red", "pink", "purple"}),
      small("perfume"),
      small("marker"),
      small("eraser"),
      small("stapler"),
      small("calculator"),
      small("tablet"),
      small("laptop"),
      small("camera"),
      small("battery"),
      small("clock"),
      small("vase", {}, kPour),
      small("toy car"),
      small("teddy bear", {"brown", "white", "pink"}),
      small("ball"),
      small("dice"),
      small("magazine", {}, kBook),
      small("diary", {}, kBook),
      small("envelope", {"white", "brown", "yellow"}),
      small("tape"),
      small("screwdriver"),
      small("hammer"),
      small("wrench"),
      small("flashlight"),
      small("shampoo", {}, kPour),
      small("toothpaste"),
      small("razor"),
      small("hair dryer"),
      small("socks"),
      small("hat"),
      small("scarf"),
      small("gloves"),
      small("tomato", {"red", "yellow", "green"}),
      small("potato", {"brown", "yellow"}),
      small("onion", {"purple", "white", "yellow"}),
      small("carrot", {"orange"}),
      small("cucumber", {"green"}),
      small("lime", {"green"}),
      small("coconut", {"brown"}),
      small("papaya", {"orange", "yellow"}),
      small("apricot", {"orange"}),
      small("fig", {"purple", "brown"}),
      small("pomegranate", {"red"}),
      small("egg", {"white", "brown"}),
      small("bread", {"brown", "yellow"}),
      small("cookie", {"brown"}),
      small("water bottle", {}, kPour),
      small("thermos", {}, kPour),
      small("wine glass", {}, kPour),
      small("ladle"),
      small("spatula"),
      small("game controller"),
      small("computer mouse"),
      small("speaker"),
      small("photo frame"),
      small("piggy bank"),
      small("pillow"),
      small("blanket"),
      small("candy"),
      small("lunch box"),
      small("toy robot"),
      small("puzzle"),
      small("paint bucket"),
      small("plant pot", {}, kPour),
      small("hand towel"),
      small("dish soap", {}, kPour),
      small("cereal box"),
      small("pepper", {"red", "green", "yellow", "orange"}),
      small("melon", {"green", "yellow"}),
      small("soda can", {}, kPour),
      small("passport"),
      small("id card"),
      small("umbrella"),
      // --- held out: only in scenes with an unseen vocabulary ---
      small("nectarine", {"orange", "red"}, kPick, kHeldOut),
      small("lychee", {"red", "pink"}, kPick, kHeldOut),
      small("guava", {"green", "yellow"}, kPick, kHeldOut),
      small("passion fruit", {"purple", "yellow"}, kPick, kHeldOut),
      small("tangerine", {"orange"}, kPick, kHeldOut),
      small("kumquat", {"orange"}, kPick, kHeldOut),
      small("dragon fruit", {"pink", "red"}, kPick, kHeldOut),
      small("harmonica", {}, kPick, kHeldOut),
      small("compass", {}, kPick, kHeldOut),
      small("magnifying glass", {}, kPick, kHeldOut),
      small("paintbrush", {}, kPick, kHeldOut),
      small("thimble", {}, kPick, kHeldOut),
      small("yo-yo", {}, kPick, kHeldOut),
      small("whistle", {}, kPick, kHeldOut),
      small("padlock", {}, kPick, kHeldOut),
      small("ruler", {}, kPick, kHeldOut),
      small("sketchbook", {}, kBook, kHeldOut),
      small("notepad", {}, kBook, kHeldOut),
      small("thermometer", {}, kPick, kHeldOut),
      small("measuring tape", {}, kPick, kHeldOut),
      small("glue stick", {}, kPick, kHeldOut),
      small("hand cream", {}, kPick, kHeldOut),
      small("nail polish", {}, kPick, kHeldOut),
      small("teacup", {}, kPour, kHeldOut),
      small("flask", {}, kPour, kHeldOut),
      small("snow globe", {}, kPick, kHeldOut),
      small("rubber duck", {"yellow"}, kPick, kHeldOut),
      small("pincushion", {}, kPick, kHeldOut),
      small("binoculars", {}, kPick, kHeldOut),
      small("walkie talkie", {}, kPick, kHeldOut),
  };
  return k;
}

// ---- The workplace domain ----------------------------------------------------
// The GRID paper's real-robot demo (a campus floor: laboratory, meeting room,
// office, corridor) and more of that kind.  Nothing here is marked kGrid except
// the demo's rooms; the held-out entries avoid the home domain's labels.

const std::vector<RoomKind>& workRooms() {
  static const std::vector<RoomKind> k = {
      {"laboratory", true},     {"meeting room", true}, {"office", true},
      {"corridor", true},       {"classroom", false},   {"break room", false},
      {"lobby", false},         {"library", false},     {"workshop", false},
      {"copy room", false},     {"reception", false},   {"server room", false},
      {"lecture hall", false},  {"mail room", false},   {"computer lab", false},
      {"staff kitchen", false}, {"lounge", false},      {"conference room", false},
      {"supply room", false},   {"print room", false},
  };
  return k;
}

const std::vector<LargeKind>& workLarge() {
  using J = Joint;
  static const std::vector<LargeKind> k = {
      surface("table",
              {"laboratory", "office", "meeting room", "classroom", "break room", "library"}),
      surface("workbench", {"laboratory", "workshop"}),
      surface("shelf", {"meeting room", "library", "supply room", "laboratory"}),
      surface("desk", {"office", "reception", "classroom"}),
      rev("cabinet", {"laboratory", "office", "supply room"}),
      lng("drawer", {"office", "laboratory"}),
      surface("water dispenser", {"corridor", "break room", "lobby"}),
      surface("bench", {"corridor", "lobby", "workshop"}),
      surface("conference table", {"meeting room", "conference room"}),
      surface("reception desk", {"reception", "lobby"}),
      lng("filing cabinet", {"office", "copy room"}),
      rev("locker", {"corridor", "workshop"}),
      rev("refrigerator", {"break room", "staff kitchen"}),
      rev("microwave", {"break room", "staff kitchen"}),
      surface("counter", {"break room", "staff kitchen", "mail room"}),
      surface("sofa", {"lobby", "lounge"}),
      surface("coffee table", {"lounge", "lobby"}),
      surface("printer", {"copy room", "office", "print room"}),
      surface("copier", {"copy room", "print room"}),
      surface("bookshelf", {"library", "office"}),
      surface("lab bench", {"laboratory", "computer lab"}),
      rev("fume hood", {"laboratory"}),
      rev("tool cabinet", {"workshop"}),
      surface("cart", {"laboratory", "mail room", "corridor"}),
      surface("podium", {"lecture hall", "classroom"}),
      surface("side table", {"lounge", "office"}),
      surface("windowsill", {"office", "meeting room", "corridor"}),
      large("window", J::kNone, {}, kNoPlace),
      large("whiteboard", J::kNone, {"meeting room", "classroom", "lecture hall"}, kNoPlace),
      surface("trash bin", {"corridor", "office", "break room"}, kIn),
      surface("mail tray", {"mail room", "reception"}, kIn),
      lng("desk drawer", {"office", "reception"}),
      rev("server rack", {"server room"}),
      surface("computer desk", {"computer lab", "office"}),
      surface("chair", {"office", "meeting room", "classroom"}),
      rev("supply cabinet", {"supply room", "copy room"}),
      lng("tool chest", {"workshop"}),
      surface("notice board shelf", {"corridor", "lobby"}),
      surface("study table", {"library", "classroom"}),
      lng("lab drawer", {"laboratory", "computer lab"}),
      // --- held out: only in scenes with an unseen vocabulary ---
      surface("standing desk", {"office"}, kHeldOut),
      rev("safe", {"office", "reception"}, kHeldOut),
      lng("card catalog", {"library"}, kHeldOut),
      surface("drafting table", {"workshop"}, kHeldOut),
      surface("kiosk", {"lobby"}, kHeldOut),
      rev("display case", {"lobby", "library"}, kHeldOut),
      surface("sorting table", {"mail room"}, kHeldOut),
      lng("cash drawer", {"reception"}, kHeldOut),
  };
  return k;
}

const std::vector<SmallKind>& workSmall() {
  static const std::vector<SmallKind> k = {
      small("box"),
      small("multimeter", {"black", "yellow", "red"}),
      small("gloves"),
      small("screwdriver"),
      small("soldering iron"),
      small("laptop", {"black", "white"}),
      small("marker"),
      small("folder"),
      small("keyboard", {"black", "white"}),
      small("mug", {}, kPour),
      small("stapler"),
      small("apple", {"red", "green", "yellow"}),
      small("umbrella"),
      small("paper cup", {"white", "brown"}),
      small("computer mouse"),
      small("notebook", {}, kBook),
      small("pen"),
      small("pencil"),
      small("tape"),
      small("scissors"),
      small("calculator"),
      small("clipboard"),
      small("beaker", {}, kPour),
      small("test tube"),
      small("wrench"),
      small("pliers"),
      small("charger"),
      small("headphone"),
      small("usb drive"),
      small("mobile phone"),
      small("water bottle", {}, kPour),
      small("coffee cup", {}, kPour),
      small("badge"),
      small("keys"),
      small("eraser"),
      small("sticky notes", {"yellow", "pink", "green", "orange"}),
      small("textbook", {}, kBook),
      small("tablet"),
      small("battery"),
      small("cable"),
      small("sandwich"),
      small("banana", {"yellow", "green"}),
      small("orange", {"orange"}),
      small("hole punch"),
      small("envelope", {"white", "brown", "yellow"}),
      small("binder"),
      small("goggles"),
      small("safety helmet"),
      small("drill"),
      small("hammer"),
      small("flashlight"),
      small("tissue box"),
      small("lunch box"),
      small("cup", {}, kPour),
      small("printer paper", {"white"}),
      small("webcam"),
      // --- held out: only in scenes with an unseen vocabulary ---
      small("petri dish", {}, kPick, kHeldOut),
      small("pipette", {}, kPick, kHeldOut),
      small("lanyard", {}, kPick, kHeldOut),
      small("highlighter", {}, kPick, kHeldOut),
      small("paper clip", {}, kPick, kHeldOut),
      small("rubber stamp", {}, kPick, kHeldOut),
      small("caliper", {}, kPick, kHeldOut),
      small("spirit level", {}, kPick, kHeldOut),
      small("headset", {}, kPick, kHeldOut),
      small("logbook", {}, kBook, kHeldOut),
      small("graduated cylinder", {}, kPour, kHeldOut),
      small("hot glue gun", {}, kPick, kHeldOut),
  };
  return k;
}

}  // namespace

const std::vector<RoomKind>& rooms(Domain d) {
  return d == Domain::kWorkplace ? workRooms() : homeRooms();
}
const std::vector<LargeKind>& largeKinds(Domain d) {
  return d == Domain::kWorkplace ? workLarge() : homeLarge();
}
const std::vector<SmallKind>& smallKinds(Domain d) {
  return d == Domain::kWorkplace ? workSmall() : homeSmall();
}
const std::vector<Domain>& domains() {
  static const std::vector<Domain> k = {Domain::kHome, Domain::kWorkplace};
  return k;
}

std::string_view openOperation(Joint j) {
  return j == Joint::kRevolute       ? "revolute_open"
         : j == Joint::kLongitudinal ? "longitudinal_open"
                                     : "";
}
std::string_view closeOperation(Joint j) {
  return j == Joint::kRevolute       ? "revolute_close"
         : j == Joint::kLongitudinal ? "longitudinal_close"
                                     : "";
}
std::string_view closedState(Joint j) { return closeOperation(j); }

}  // namespace sgdb::datagen::vocab
