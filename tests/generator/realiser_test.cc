// Tests of the instruction realiser (datagen/realiser.h): referring expressions
// are unambiguous in the scene, and the text is well formed.
#include <doctest/doctest.h>

#include <algorithm>
#include <cctype>
#include <set>

#include "datagen/generator.h"
#include "datagen/realiser.h"
#include "engine/effects.h"
#include "engine/replay.h"
#include "tests/fixtures.h"
#include "tests/test_util.h"

using namespace sgdb;
using engine::Node;
using engine::NodeId;
using engine::SceneGraph;
using engine::World;

namespace {

// An independent reading of a reference: the objects of `w` it fits.
std::string roomOf(const SceneGraph& g, NodeId id) {
  std::optional<NodeId> cur = id;
  for (int guard = 0; cur && guard < 10; ++guard) {
    const Node& n = g.getNode(*cur);
    if (n.type == "room") return n.label;
    cur = g.containerOf(*cur);
  }
  return "";
}

std::optional<NodeId> roomIdOf(const SceneGraph& g, NodeId id) {
  std::optional<NodeId> cur = id;
  for (int guard = 0; cur && guard < 10; ++guard) {
    if (g.getNode(*cur).type == "room") return cur;
    cur = g.containerOf(*cur);
  }
  return std::nullopt;
}

// "the bathroom with the bathtub": the room holds an object of that label.
bool holdsLandmark(const SceneGraph& g, NodeId room, const std::string& landmark) {
  if (landmark.empty()) return true;
  for (const auto& e : g.edges())
    if (e.source == room && g.getNode(e.target).label == landmark) return true;
  return false;
}

std::vector<NodeId> fits(const World& w, const datagen::Reference& r) {
  std::vector<NodeId> out;
  for (const auto& n : w.scene.nodes()) {
    if (r.is_room) {
      if (n.type == "room" && n.label == r.label && holdsLandmark(w.scene, n.id, r.room_landmark))
        out.push_back(n.id);
      continue;
    }
    if (n.type != "large_object" && n.type != "small_object") continue;
    if (n.label != r.label) continue;
    if (!r.color.empty() && n.color != r.color) continue;
    if (!r.room.empty() && roomOf(w.scene, n.id) != r.room) continue;
    if (!r.room_landmark.empty()) {
      auto room = roomIdOf(w.scene, n.id);
      if (!room || !holdsLandmark(w.scene, *room, r.room_landmark)) continue;
    }
    if (!r.container_label.empty()) {
      auto c = w.scene.containerOf(n.id);
      if (!c) continue;
      const Node& cn = w.scene.getNode(*c);
      if (cn.label != r.container_label || cn.color != r.container_color) continue;
      if (!r.container_room.empty() && roomOf(w.scene, cn.id) != r.container_room) continue;
    }
    out.push_back(n.id);
  }
  return out;
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void checkWellFormed(const std::string& text) {
  REQUIRE_FALSE(text.empty());
  CHECK_MESSAGE(std::isupper(static_cast<unsigned char>(text[0])), text);
  CHECK_MESSAGE((text.back() == '.' || text.back() == '?'), text);
  CHECK_MESSAGE(text.find("  ") == std::string::npos, text);
  CHECK_MESSAGE(text.find_first_of("@#{}|~%") == std::string::npos, text);
  CHECK_MESSAGE(text.find(" ,") == std::string::npos, text);
  CHECK_MESSAGE(text.find(",,") == std::string::npos, text);
  // No stutter ("and and", "the the"); "orange orange" is GRID's orange fruit.
  std::vector<std::string> w;
  for (std::size_t b = 0, e; b < text.size(); b = e + 1) {
    e = text.find(' ', b);
    if (e == std::string::npos) e = text.size();
    w.push_back(lower(text.substr(b, e - b)));
  }
  for (std::size_t i = 1; i < w.size(); ++i)
    if (w[i] == w[i - 1]) CHECK_MESSAGE(w[i] == "orange", text);
}

void checkTasks(datagen::TaskGenerator& gen, int n, int* qualified = nullptr) {
  for (int i = 0; i < n; ++i) {
    auto t = gen.next(i);
    checkWellFormed(t.task.instruction);
    for (const auto& r : t.references) {
      CHECK_MESSAGE(lower(t.task.instruction).find(lower(r.text)) != std::string::npos,
                    t.task.instruction << " / " << r.text);
      REQUIRE(r.last_stage < static_cast<int>(t.stages.size()));
      for (int s = r.first_stage; s <= r.last_stage; ++s) {
        auto f = fits(t.stages[s], r);
        CHECK_MESSAGE(f == std::vector<NodeId>{r.node},
                      "'" << r.text << "' in stage " << s << " of: " << t.task.instruction);
      }
      if (qualified && (!r.room.empty() || !r.container_label.empty())) ++*qualified;
    }
  }
}

Node mk(NodeId id, std::string type, std::string color, std::string label,
        std::vector<std::string> ops = {}) {
  Node n;
  n.id = id;
  n.type = std::move(type);
  n.color = std::move(color);
  n.label = std::move(label);
  n.operations = std::move(ops);
  return n;
}

void edge(SceneGraph& g, NodeId src, NodeId dst) {
  engine::Edge e;
  e.id = static_cast<engine::EdgeId>(g.edges().size());
  e.type = "in";
  e.source = src;
  e.target = dst;
  g.addEdge(e);
}

// floor; kitchen: white table(2) [red apple 6], red shelf(3) [red apple 7];
// living room: white table(5) [green pear 8]; 9: red apple on the white table 2 too (optional).
SceneGraph twoTables(bool twin_apples) {
  SceneGraph g;
  g.addNode(mk(0, "floor", "", ""));
  g.addNode(mk(1, "room", "", "kitchen"));
  g.addNode(mk(2, "large_object", "white", "table", {"place_to"}));
  g.addNode(mk(3, "large_object", "red", "shelf", {"place_to"}));
  g.addNode(mk(4, "room", "", "living room"));
  g.addNode(mk(5, "large_object", "white", "table", {"place_to"}));
  g.addNode(mk(6, "small_object", "red", "apple", {"pick"}));
  g.addNode(mk(7, "small_object", "red", "apple", {"pick"}));
  g.addNode(mk(8, "small_object", "green", "pear", {"pick"}));
  edge(g, 0, 1);
  edge(g, 1, 2);
  edge(g, 1, 3);
  edge(g, 0, 4);
  edge(g, 4, 5);
  edge(g, 2, 6);
  edge(g, 3, 7);
  edge(g, 5, 8);
  if (twin_apples) {
    g.addNode(mk(9, "small_object", "red", "apple", {"pick"}));
    edge(g, 2, 9);
  }
  engine::assignBlueprintUids(g);
  return g;
}

// Whether `typed` is `clean` with one typing slip (RealiserOptions::typo): in
// one word of at least kTypoMinLetters letters, a letter other than the
// word's first dropped, doubled, or swapped with the next one.
constexpr std::size_t kTypoMinLetters = 3;

bool oneSlip(const std::string& clean, const std::string& typed) {
  const std::string& a = clean;
  const std::string& b = typed;
  std::size_t p = 0;  // the first position where they differ
  while (p < a.size() && p < b.size() && a[p] == b[p]) ++p;
  std::size_t lo = 0, hi = 0;  // the letters of `clean` the slip touches
  if (b.size() + 1 == a.size() && a.substr(0, p) + a.substr(p + 1) == b) {
    lo = hi = p;  // a[p] dropped
  } else if (b.size() == a.size() + 1 && p > 0 && a.substr(0, p) + a[p - 1] + a.substr(p) == b) {
    lo = hi = p - 1;  // a[p - 1] doubled
  } else if (b.size() == a.size() && p + 1 < a.size() && b[p] == a[p + 1] && b[p + 1] == a[p] &&
             a.substr(p + 2) == b.substr(p + 2)) {
    lo = p;  // a[p] and a[p + 1] swapped
    hi = p + 1;
  } else {
    return false;
  }
  auto alpha = [&](std::size_t i) { return std::isalpha(static_cast<unsigned char>(a[i])) != 0; };
  if (!alpha(lo) || !alpha(hi)) return false;
  std::size_t begin = lo, end = hi + 1;  // the word
  while (begin > 0 && alpha(begin - 1)) --begin;
  while (end < a.size() && alpha(end)) ++end;
  return end - begin >= kTypoMinLetters && lo > begin;
}

World worldOf(const SceneGraph& g) {
  World w;
  w.scene = g;
  w.robot.slot(engine::Slot::kRoom).type = "room";
  return w;
}

}  // namespace

TEST_CASE("two white tables: the realiser says which room") {
  World w = worldOf(twoTables(false));
  datagen::Realiser r;
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    engine::Rng rng(seed);
    datagen::Clause c{"move_place_to_finish", {{'T', 5, 0}, {'H', 8, 0}}};
    auto out = r.realise({c}, {w}, rng);
    REQUIRE(out);
    REQUIRE(out->references.size() == 1);
    const auto& ref = out->references[0];
    CHECK(ref.room == "living room");
    CHECK(ref.text == "white table in the living room");
    CHECK(out->text.find("white table in the living room") != std::string::npos);
    CHECK(fits(w, ref) == std::vector<NodeId>{5});
  }
}

TEST_CASE("two red apples in one room: the realiser says what each lies on") {
  World w = worldOf(twoTables(false));
  datagen::Realiser r;
  std::set<std::string> texts;
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    engine::Rng rng(seed);
    auto out = r.realise({{"move_pick_finish", {{'O', 7, 0}}}}, {w}, rng);
    REQUIRE(out);
    const auto& ref = out->references.at(0);
    CHECK(ref.container_label == "shelf");
    CHECK(fits(w, ref) == std::vector<NodeId>{7});
    texts.insert(ref.text);
  }
  CHECK(texts.count("red apple on the red shelf") == 1);
}

TEST_CASE("the realiser can say where the picked object lies: \"from the red shelf\"") {
  // The pear (8) lies on the living room's white table (5); the target is the red
  // shelf (3).  With from_source = 1 every instruction names the pear's table
  // as its source (role S), and that reference picks out the table alone.
  World w = worldOf(twoTables(false));
  datagen::RealiserOptions opt;
  opt.from_source = 1;
  datagen::Realiser r(opt);
  std::set<std::string> texts;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    engine::Rng rng(seed);
    auto out = r.realise({{"pick_move_place_to_finish", {{'O', 8, 0}, {'T', 3, 0}}}}, {w}, rng);
    REQUIRE(out);
    checkWellFormed(out->text);
    const datagen::Reference* src = nullptr;
    for (const auto& ref : out->references)
      if (ref.role == 'S') src = &ref;
    REQUIRE_MESSAGE(src, out->text);
    CHECK(src->node == 5);
    CHECK(src->text == "white table in the living room");
    CHECK(fits(w, *src) == std::vector<NodeId>{5});
    CHECK_MESSAGE(lower(out->text).find("white table in the living room") != std::string::npos,
                  out->text);
    texts.insert(out->text);
  }
  CHECK(texts.size() > 10);
  // A share of 0.3 names it in some of the tasks; the default (0) in none,
  // and never when O is in a container the clause opens (role C names it).
  auto count = [&](double share) {
    datagen::RealiserOptions o;
    o.from_source = share;
    datagen::Realiser rs(o);
    int named = 0;
    for (std::uint64_t seed = 0; seed < 200; ++seed) {
      engine::Rng rng(seed);
      auto out = rs.realise({{"pick_move_place_to_finish", {{'O', 8, 0}, {'T', 3, 0}}}}, {w}, rng);
      REQUIRE(out);
      for (const auto& ref : out->references) named += ref.role == 'S';
    }
    return named;
  };
  const int some = count(0.3);
  CHECK(some > 20);
  CHECK(some < 120);
  CHECK(count(0) == 0);
}

TEST_CASE("label_only: \"the pear\" when the label alone names one object") {
  // The pear (8) and the red shelf (3) are the only ones of their label; the
  // red apples (6, 7) are two.  With label_only = 1 (and no extra qualifiers)
  // the pear and the shelf lose their colour, the apple keeps what it needs.
  World w = worldOf(twoTables(false));
  datagen::RealiserOptions opt;
  opt.extra_room = 0;
  opt.extra_container = 0;
  opt.label_only = 1;
  datagen::Realiser r(opt);
  datagen::Realiser plain_r([] {
    datagen::RealiserOptions o;
    o.extra_room = 0;
    o.extra_container = 0;
    o.label_only = 0;
    return o;
  }());
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    for (NodeId o : {NodeId{8}, NodeId{6}}) {
      engine::Rng rng(seed), rng0(seed);
      const std::vector<datagen::Clause> task{
          {"pick_move_place_to_finish", {{'O', o, 0}, {'T', 3, 0}}}};
      auto out = r.realise(task, {w}, rng);
      auto plain = plain_r.realise(task, {w}, rng0);
      REQUIRE(out);
      REQUIRE(plain);
      checkWellFormed(out->text);
      INFO(out->text);
      for (const auto& ref : out->references) {
        CHECK(fits(w, ref) == std::vector<NodeId>{ref.node});
        if (ref.node == 8 || ref.node == 3) CHECK(ref.color.empty());
        if (ref.node == 6) CHECK(ref.color == "red");
      }
      for (const auto& ref : plain->references) CHECK_FALSE(ref.color.empty());
    }
  }
}

TEST_CASE("an object no expression can single out is refused") {
  // Two red apples on the same white table: nothing tells them apart.
  World w = worldOf(twoTables(true));
  datagen::Realiser r;
  engine::Rng rng(1);
  CHECK_FALSE(r.realise({{"move_pick_finish", {{'O', 6, 0}}}}, {w}, rng));
  // The one on the shelf is still fine.
  CHECK(r.realise({{"move_pick_finish", {{'O', 7, 0}}}}, {w}, rng));
}

TEST_CASE("a look-alike placed during the task makes an expression ambiguous later") {
  // Stage 0: the robot holds the kitchen's shelf apple (7); the pear is named
  // at stage 3.  Put the apple on table 2, next to apple 6: from then on "the
  // red apple on the white table" fits two objects.
  SceneGraph g = twoTables(false);
  World w = worldOf(g);
  const auto& prof = engine::profile("grid");
  w.robot.slot(engine::Slot::kHeld) = engine::slotCopy(g.getNode(7), engine::Slot::kHeld);
  Node blank;
  blank.id = 7;
  blank.attr_mask = engine::kAttrColor | engine::kAttrLabel;
  w.scene.replaceNode(blank);
  std::vector<World> stages{w};
  engine::apply(w, engine::makeSubtask(w, engine::Action::kPlaceTo, 2), prof);
  stages.push_back(w);
  datagen::Realiser r;
  engine::Rng rng(2);
  // Apple 6 is unique at stage 0 (7 is in the hand) but not at stage 1.
  CHECK(r.realise({{"move_pick_finish", {{'O', 6, 0}}}}, stages, rng));
  CHECK_FALSE(r.realise({{"move_pick_finish", {{'O', 6, 1}}}}, stages, rng));
}

TEST_CASE("generated references are unambiguous in every stage up to their use") {
  for (int objects : {40, 150, 500}) {
    auto scene = testing::generatedScene(objects, static_cast<std::uint64_t>(objects) * 7);
    datagen::TaskGenerator gen(scene, {}, 17);
    int qualified = 0;
    checkTasks(gen, objects == 500 ? 40 : 120, &qualified);
    if (objects == 500) CHECK(qualified > 0);  // big scenes need rooms and containers
    datagen::TaskOptions lh;
    lh.long_horizon = true;
    datagen::TaskGenerator lgen(scene, lh, 18);
    checkTasks(lgen, 10);
  }
}

TEST_CASE("references stay unambiguous without colours and with repeated room types") {
  datagen::SceneOptions so;
  so.objects = 90;
  so.rooms = 10;
  so.no_colors = 1;
  so.repeat_rooms = 1;
  for (std::uint64_t seed = 3; seed <= 4; ++seed) {
    engine::Rng rng(seed);
    const auto scene = datagen::generateScene(so, rng);
    std::vector<std::string> rooms;
    for (const auto& n : scene.nodes())
      if (n.type == "room") rooms.push_back(n.label);
    // Two rooms of one type: "in the bathroom" alone may not single anything out.
    REQUIRE(std::set<std::string>(rooms.begin(), rooms.end()).size() < rooms.size());
    datagen::TaskOptions to;
    to.go_to = 0.2;
    datagen::TaskGenerator gen(scene, to, 7);
    int qualified = 0;
    checkTasks(gen, 120, &qualified);
    CHECK(qualified > 0);
    datagen::TaskGenerator cgen(scene, to, 8);
    for (int i = 0; i < 40; ++i)
      for (const auto& r : cgen.next(i).references) CHECK_MESSAGE(r.color.empty(), r.text);
    datagen::TaskOptions lh;
    lh.long_horizon = true;
    datagen::TaskGenerator lgen(scene, lh, 9);
    checkTasks(lgen, 5);
  }
}

TEST_CASE("the slip checker of the typo tests") {
  CHECK(oneSlip("Go to the bathroom.", "Go to the bathrom."));         // dropped
  CHECK(oneSlip("Go to the bathroom.", "Go to the batthroom."));       // doubled
  CHECK(oneSlip("Go to the bathroom.", "Go to the btahroom."));        // swapped
  CHECK(oneSlip("Go to the bathroom.", "Go to the bthroom."));         // the second letter
  CHECK(oneSlip("Go to the bathroom.", "Go to teh bathroom."));        // a 3-letter word
  CHECK_FALSE(oneSlip("Go to the bathroom.", "Go to the bathroom."));  // no slip
  CHECK_FALSE(oneSlip("Go to the bathroom.", "Go to the athroom."));   // the first letter
  CHECK_FALSE(oneSlip("Go to the bathroom.", "Go t the bathroom."));   // a 2-letter word
  CHECK_FALSE(oneSlip("Go to the bathroom.", "Go to the bahtroom!"));  // two edits
  CHECK_FALSE(oneSlip("Go to the bathroom.", "Go to thebathroom."));   // not a letter
  CHECK_FALSE(oneSlip("Go to the bathroom.", "Go to the bathrooom"));  // two edits
  CHECK_FALSE(oneSlip("Pick it up.", "Pick it upp."));                 // a 2-letter word
}

TEST_CASE("typos: one slip in one word, the task and the rest of the wording unchanged") {
  // The realiser draws the typo last, after the typo-free wording is
  // complete, from the task generator's own stream.  So the first task of two
  // generators with the same seed, one with typo = 1 and one without, is the
  // same task with the same wording, but for the slip.  After it the streams
  // are shifted by the typo's draws and later tasks may be other tasks
  // altogether, so only the first task of each generator is compared (one
  // pair of generators per seed).
  auto scene = testing::generatedScene(50, 9);
  datagen::TaskOptions clean_o, typo_o;
  typo_o.realiser.typo = 1;
  datagen::TaskOptions lh_clean, lh_typo;
  lh_clean.long_horizon = lh_typo.long_horizon = true;
  lh_typo.realiser.typo = 1;
  int differ = 0, compared = 0;
  for (std::uint64_t seed = 0; seed < 90; ++seed) {
    const bool lh = seed >= 80;  // the long-horizon realisation too
    datagen::TaskGenerator clean(scene, lh ? lh_clean : clean_o, seed);
    datagen::TaskGenerator typed(scene, lh ? lh_typo : typo_o, seed);
    const auto a = clean.next(0);
    const auto b = typed.next(0);
    ++compared;
    INFO(a.task.instruction, " / ", b.task.instruction);
    REQUIRE(a.task.type == b.task.type);
    REQUIRE(a.task.subtasks == b.task.subtasks);
    REQUIRE_FALSE(b.task.instruction.empty());
    CHECK(std::isupper(static_cast<unsigned char>(b.task.instruction[0])));
    CHECK(b.task.instruction.back() == a.task.instruction.back());
    // A swap of two equal letters ("apple") leaves the text as it was.
    if (a.task.instruction == b.task.instruction) continue;
    ++differ;
    CHECK(oneSlip(a.task.instruction, b.task.instruction));
  }
  INFO(differ, " of ", compared, " instructions with a visible slip");
  CHECK(differ >= compared * 8 / 10);

  // A share of 0.3, the same clause realised by two realisers from equal
  // streams: about 30 % get a slip; those that differ differ by one.
  World w = worldOf(twoTables(false));
  datagen::RealiserOptions some;
  some.typo = 0.3;
  datagen::Realiser plain_r, typo_r(some);
  int slipped = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    engine::Rng r0(seed), r1(seed);
    const std::vector<datagen::Clause> task{
        {"pick_move_place_to_finish", {{'O', 8, 0}, {'T', 3, 0}}}};
    auto a = plain_r.realise(task, {w}, r0);
    auto b = typo_r.realise(task, {w}, r1);
    REQUIRE(a);
    REQUIRE(b);
    if (a->text == b->text) continue;
    ++slipped;
    CHECK_MESSAGE(oneSlip(a->text, b->text), a->text << " / " << b->text);
  }
  CHECK(slipped > 30);
  CHECK(slipped < 90);
}

// The first task of `seeds` equal streams under two option sets, as f(a, b):
// the wording is drawn after the task, so both give the same task (checked),
// and b's instruction is well formed (checked; INFO names it).
template <typename F>
void forTaskPairs(const engine::SceneGraph& scene, const datagen::TaskOptions& a_o,
                  const datagen::TaskOptions& b_o, std::uint64_t seeds, F&& f) {
  for (std::uint64_t seed = 0; seed < seeds; ++seed) {
    datagen::TaskGenerator ga(scene, a_o, seed), gb(scene, b_o, seed);
    const auto a = ga.next(0);
    const auto b = gb.next(0);
    REQUIRE(a.task.type == b.task.type);
    REQUIRE(a.task.subtasks == b.task.subtasks);
    INFO(b.task.instruction);
    checkWellFormed(b.task.instruction);
    f(a, b);
  }
}

TEST_CASE("people's frames: the container goal first, the closing after; one verb to deliver") {
  // With people = 1 every one-goal container task is said goal first ("put the
  // mug in the drawer and close it"): no "open", a close word after the
  // container's label.  The tasks are those of the default wording.
  auto scene = testing::generatedScene(50, 9);
  datagen::TaskOptions plain_o, people_o;
  people_o.realiser.people = 1;
  int container = 0, delivered = 0;
  std::set<std::string> texts;
  forTaskPairs(scene, plain_o, people_o, 120, [&](const auto& a, const auto& b) {
    const std::string text = lower(b.task.instruction);
    const bool deliver = b.task.type == "pick_place_to_finish" ||
                         b.task.type == "move_pick_place_to_finish" ||
                         b.task.type == "pick_move_place_to_finish";
    if (deliver) {
      // One verb: the object is named before the target, and no "pick up".
      ++delivered;
      CHECK(text.find("pick") == std::string::npos);
      return;
    }
    if (b.task.type.find("Open") == std::string::npos) {
      CHECK(a.task.instruction == b.task.instruction);  // other kinds: worded as before
      return;
    }
    ++container;
    CHECK(text.find(" open ") == std::string::npos);  // no "open it" ("can opener" may be a label)
    CHECK(text.rfind("open ", 0) != 0);
    const auto close = std::min(text.find("close"), text.find("shut"));
    REQUIRE(close != std::string::npos);
    // The container (the subtask after move) is named before the closing.
    const auto& c = b.task.subtasks[1];
    CHECK(text.find(lower(c.label)) < close);
    texts.insert(b.task.instruction);
  });
  CHECK(container >= 20);
  CHECK(delivered >= 10);
  CHECK(texts.size() > static_cast<std::size_t>(container) * 8 / 10);
}

TEST_CASE("nearness: a small object's support said as what it stands by, the task unchanged") {
  // With nearness = 1 (and the support always named) a small object's "on the
  // desk" reads "by the desk", "next to the desk", ...; the tasks are those
  // of the plain wording.
  auto scene = testing::generatedScene(50, 9);
  datagen::TaskOptions plain_o, near_o;
  plain_o.realiser.extra_container = 1;
  near_o.realiser.extra_container = 1;
  near_o.realiser.nearness = 1;
  int said_near = 0;
  forTaskPairs(scene, plain_o, near_o, 80, [&](const auto&, const auto& b) {
    const std::string text = lower(b.task.instruction);
    for (const char* w : {" by the ", " next to the ", " beside the ", " near the "})
      if (text.find(w) != std::string::npos) {
        ++said_near;
        break;
      }
  });
  CHECK(said_near >= 10);
}

TEST_CASE(
    "people-from and then-go-to: one verb, the source or the go-to named, the task unchanged") {
  // people_from = 1: every instruction that names where O lies says it as
  // people do ("carry the pear from the table over to the shelf").
  // then_goto = 1: a delivery that ends with a go-to says the delivery with one
  // verb, then the go-to, the target before the destination.  The tasks are
  // those of the plain wording.
  auto scene = testing::generatedScene(50, 9);
  datagen::TaskOptions plain_o, said_o;
  plain_o.realiser.from_source = 1;
  said_o.realiser.from_source = 1;
  said_o.realiser.people_from = 1;
  said_o.realiser.then_goto = 1;
  int from = 0, then = 0;
  forTaskPairs(scene, plain_o, said_o, 160, [&](const auto& a, const auto& b) {
    const std::string text = lower(b.task.instruction);
    if (b.task.type == "pick_move_place_to_move_finish") {
      ++then;
      const std::string target = lower(b.task.subtasks[2].label);
      const std::string dest = lower(b.task.subtasks[3].label);
      CHECK(text.find("pick") == std::string::npos);
      REQUIRE(text.find(target) != std::string::npos);
      CHECK(text.rfind(dest) > text.find(target));
      return;
    }
    const bool named_source = lower(a.task.instruction).find(" from ") != std::string::npos;
    if (!named_source || b.task.type.find("Open") != std::string::npos) return;
    ++from;
    CHECK(text != lower(a.task.instruction));
    CHECK((text.find(" from ") != std::string::npos || text.find(" off ") != std::string::npos));
  });
  CHECK(from >= 10);
  CHECK(then >= 5);
}

TEST_CASE("listed: a long task of deliveries said as a list, no step words, the task unchanged") {
  // listed = 1: every long task whose goals are all deliveries is said as
  // people list them ("put the mug on the shelf, the plate on the table"):
  // no "first" or "finally", each object's label before its target's.  The
  // tasks are those of the plain wording.
  auto scene = testing::generatedScene(50, 9);
  datagen::TaskOptions plain_o;
  plain_o.long_horizon = true;
  plain_o.min_goals = 2;
  plain_o.max_goals = 3;
  plain_o.min_rooms = 1;
  plain_o.min_subtasks = 6;
  datagen::TaskOptions listed_o = plain_o;
  listed_o.realiser.listed = 1;
  int listed = 0;
  forTaskPairs(scene, plain_o, listed_o, 160, [&](const auto& a, const auto& b) {
    const std::string text = lower(b.task.instruction);
    if (text == lower(a.task.instruction)) return;  // a task with more than deliveries
    ++listed;
    for (const char* w : {"first", "finally", "lastly", "in the end", "after that"})
      CHECK(text.find(w) == std::string::npos);
    // Each delivery: the object (the subtask before the move) named before its target.
    std::size_t at = 0;
    for (std::size_t i = 0; i < b.task.subtasks.size(); ++i) {
      const auto& st = b.task.subtasks[i];
      if (st.action != engine::Action::kPlaceTo) continue;
      const auto target = text.find(lower(st.label), at);
      CHECK(target != std::string::npos);
      if (target != std::string::npos) at = target;
    }
  });
  CHECK(listed >= 10);
}

TEST_CASE("many phrasings per task type") {
  auto scene = testing::generatedScene(60, 5);
  datagen::TaskOptions to;
  to.task_types = {"move_pick_finish"};
  datagen::TaskGenerator gen(scene, to, 3);
  std::set<std::string> texts, frames;
  for (int i = 0; i < 200; ++i) {
    auto t = gen.next(i);
    texts.insert(t.task.instruction);
    auto words = datagen::instructionWords(t.task.instruction);
    frames.insert(words.at(0));
  }
  CHECK(texts.size() > 150);
  CHECK(frames.size() > 12);  // imperative verbs, please, could, your, i ...
  CHECK(frames.count("could") + frames.count("can") + frames.count("would") >= 2);
  CHECK(frames.count("please") == 1);
}

TEST_CASE("instruction words") {
  CHECK(datagen::instructionWords("Can't you go to the Red apple, please?") ==
        std::vector<std::string>{"can't", "you", "go", "to", "the", "red", "apple", "please"});
}
