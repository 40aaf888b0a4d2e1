#include "datagen/realiser.h"

#include <algorithm>
#include <cctype>
#include <functional>
#include <map>
#include <mutex>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "engine/error.h"
#include "datagen/vocabulary.h"

namespace sgdb::datagen {

namespace {

// ---- A tiny template language ------------------------------------------------
//
//   {a|b|c}   one alternative, uniformly (an empty alternative is allowed)
//   @X        the referring expression of role X ('H': the held object's phrase)
//   @!X       the same, always with "the" (sentence starts)
//   ~X        a preposition fitting role X ("on"/"onto"/"at", or "in"/"into"/"inside")
//   #name     a macro (a named template, below)
//   %         the hole of a frame (the verb phrase it wraps)

struct GNode {
  enum Kind { kText, kSeq, kAlt, kRole, kMacro, kPrep, kHole } kind = kSeq;
  std::string text;
  char role = 0;
  bool force_article = false;
  std::vector<GNode> kids;
};

class Parser {
 public:
  explicit Parser(std::string_view s) : s_(s) {}
  GNode parse() {
    GNode n = seq(false);
    if (pos_ != s_.size()) fail("unexpected '}' or '|'");
    return n;
  }

 private:
  [[noreturn]] void fail(std::string_view why) const {
    throw Error(Code::kInternal, fmt::format("realiser template \"{}\" at {}: {}", s_, pos_, why));
  }
  GNode seq(bool in_alt) {
    GNode n;
    n.kind = GNode::kSeq;
    std::string text;
    auto flush = [&] {
      if (!text.empty()) {
        GNode t;
        t.kind = GNode::kText;
        t.text = std::move(text);
        n.kids.push_back(std::move(t));
        text.clear();
      }
    };
    while (pos_ < s_.size()) {
      char c = s_[pos_];
      if (c == '|' || c == '}') {
        if (!in_alt) fail("stray '|' or '}'");
        break;
      }
      if (c == '{') {
        flush();
        ++pos_;
        GNode alt;
        alt.kind = GNode::kAlt;
        for (;;) {
          alt.kids.push_back(seq(true));
          if (pos_ >= s_.size()) fail("unclosed '{'");
          if (s_[pos_++] == '}') break;
        }
        n.kids.push_back(std::move(alt));
      } else if (c == '@' || c == '~') {
        flush();
        ++pos_;
        GNode r;
        r.kind = c == '@' ? GNode::kRole : GNode::kPrep;
        if (c == '@' && pos_ < s_.size() && s_[pos_] == '!') {
          r.force_article = true;
          ++pos_;
        }
        if (pos_ >= s_.size() || !std::isupper(static_cast<unsigned char>(s_[pos_])))
          fail("a role letter must follow @ or ~");
        r.role = s_[pos_++];
        n.kids.push_back(std::move(r));
      } else if (c == '#') {
        flush();
        ++pos_;
        GNode m;
        m.kind = GNode::kMacro;
        while (pos_ < s_.size() &&
               (std::islower(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
          m.text += s_[pos_++];
        if (m.text.empty()) fail("a macro name must follow #");
        n.kids.push_back(std::move(m));
      } else if (c == '%') {
        flush();
        ++pos_;
        GNode h;
        h.kind = GNode::kHole;
        n.kids.push_back(std::move(h));
      } else {
        text += c;
        ++pos_;
      }
    }
    flush();
    return n;
  }
  std::string_view s_;
  std::size_t pos_ = 0;
};

// ---- The grammar -------------------------------------------------------------

struct RawMacro {
  const char* name;
  const char* body;
};

const RawMacro kMacros[] = {
    {"goto",
     "{go to|go to|go to|move to|move to|head to|head to|proceed to|navigate to|travel to|walk "
     "to|walk over to|make your way to|make your way to|get to|head over to|move towards|head "
     "towards|go over to|approach|find your way to|reach|journey to|advance to|proceed towards}"},
    {"goto_ing",
     "{going to|moving to|heading to|walking to|travelling to|making your way to|navigating "
     "to|proceeding to}"},
    {"pickit",
     "{pick it up|pick it up|pick it up|pick it up|grab it|grab it|take it|collect it|collect "
     "it|get it|lift it|fetch it|retrieve it|pick up the item|grab the item|collect the item|get "
     "the item|take hold of it|lift it up|pick the item up}"},
    {"pickup",
     "{pick up|pick up|pick up|pick up|grab|grab|take|collect|get|lift|fetch|retrieve|grasp|take "
     "hold of|lift up|obtain|acquire|seize|hold up|procure}"},
    {"pickup_ing",
     "{picking up|picking up|grabbing|taking|collecting|getting|lifting|fetching|retrieving|"
     "acquiring}"},
    {"carry",
     "{take|take|bring|bring|carry|carry|transport|move|deliver|convey|transfer|relocate|shift|"
     "haul}"},
    {"putit",
     "{put it|put it|place it|place it|set it|leave it|deposit it|drop it|stash it|drop it "
     "off|position it|set it down|lay it|rest it}"},
    {"putdown",
     "{leave it there|leave it there|place it there|place it there|put it there|deposit it "
     "there|set it down|put it down|put it down|place it|drop it there|leave it|stash it "
     "there|drop it off|place it down|set it there|put it in place}"},
    {"putobj", "{place|place|put|put|set|leave|deposit|drop|stash|position|drop off|lay down}"},
    {"open", "{open it|open it|open it|open it up}"},
    {"close",
     "{close it|close it|close it|close it|close it|shut it|shut it|seal it|seal it|close it "
     "again|shut it again|close it up|close it back up|close it securely|close it tightly|secure "
     "it shut|make sure it is closed|ensure it is closed|remember to close it|do not forget to "
     "close it}"},
    {"close_short",
     "{close it|close it|close it|shut it|seal it|close it up|close it again|shut it tight}"},
    {"inside", "{inside|inside|inside|inside|within|within|in it|in there}"},
    {"from_inside", "{inside|from inside|from within|within|in it|out}"},
    {"next",
     "{Then|Then|After that|After that|Next|Afterwards|Following that|Once that is "
     "done|Subsequently|After this}"},
    {"last", "{Finally|Finally|Lastly|In the end|In the end|To finish|At the end|To wrap up}"},
    {"first", "{First|First|First of all|To begin|Firstly|To start}"},
    {"arrive",
     "{Once there|When there|On arrival|Upon arrival|When you get there|When you arrive|Once "
     "you arrive}"},
    {"then_goto",
     "{then #goto|then #goto|and then #goto|then continue to|then proceed to|then head to|then "
     "move on to|then go over to|and finally #goto|then direct yourself to|then journey to}"},
};

struct RawKind {
  const char* kind;
  double p_full;                  // probability of a whole-sentence template (when there are any)
  std::vector<const char*> vp;    // verb phrases in base form, wrapped in a frame
  std::vector<const char*> ger;   // gerund phrases, wrapped in a gerund frame
  std::vector<const char*> full;  // complete instructions
};

// Roles: O picked object, P second object, H held object, T place target,
// U second place target, C container opened, D final destination, R a room to
// go to, S where O lies (only in kFromTemplates, bound by the realiser itself).
const std::vector<RawKind>& rawKinds() {
  static const std::vector<RawKind> k = {
      {"move_place_to_finish",
       0.35,
       {"#goto @T and #putobj @H{| there}",
        "#goto @T and {leave|drop off|deposit|put down|set down} @H{| there}",
        "{take|bring|carry|move|transport|deliver|get} @H {to|over to} @T",
        "{place|put|set|leave|deposit|stash|drop off|position} @H ~T @T",
        "{relocate|move|shift|transfer} @H to @T", "{handle|manage} moving @H to @T"},
       {"{moving|taking|bringing|carrying} @H to @T",
        "#goto_ing @T and {placing|leaving|depositing} @H{| there}"},
       {"@!T is where you need to {move|go} and {place|leave|put} @H.",
        "@!T is {the place|the spot|the right place} for @H.",
        "@!T is your destination {to place|for} @H.",
        "The object's new {location|place} is {at |}@T. {Please |}{move|go|head} there.",
        "@H {needs to|should} be {placed|put|left} ~T @T. {Please |}{move|go|head} there.",
        "Let's {place|put} @H ~T @T.", "Let's get @H over to @T.",
        "{Our|The} next step is to {move|take|bring} @H to @T.",
        "@H belongs ~T @T; {please |}{take|bring} it there.",
        "@!T is the object's next location."}},
      {"pick_place_to_finish",
       0.15,
       {"#pickup @O and #putit ~T @T",
        "#pickup @O and {move|take|bring|carry|transfer|relocate|transport|shift|reposition} it "
        "to @T",
        "#pickup @O and {put|place|set|situate|leave|deposit} it {on|onto|at} @T",
        "{take|get} @O and {put|place} it {on|onto|at|to} @T"},
       {"#pickup_ing @O and {placing|putting|setting} it ~T @T"},
       {"@!O {needs|has} to be {moved|taken|brought|put} to @T.",
        "{Place|Put|Move|Set} @O {onto|on|to} @T.",
        "@!O should go ~T @T; {please |}#pickit and {put|place} it there."}},
      {"move_pick_finish",
       0.12,
       {"#goto @O and {then |}#pickit", "#goto @O and #pickit",
        "#goto @O and {pick up|grab|collect|get|fetch} the {item|required item|object}",
        "{go|head|walk|move} over to @O and #pickit"},
       {"#goto_ing @O and #pickup_ing it"},
       {"@!O is {what|the item} you need to {get|fetch|pick up}: #goto it and #pickit.",
        "{Head|Go|Move} to @O. Then #pickit.", "{Get|Fetch|Retrieve} @O{| for me}."}},
      {"move_pick_place_to_finish",
       0.12,
       {"#goto @O, #pickit, and {#putit ~T @T|{move|transfer|take|bring} it to @T}",
        "#goto @O, #pickit{,| and} then {#putit ~T @T|{move|transfer|take|bring|carry} it to @T}",
        "#goto @O, {pick it up|grab it} and {move|take} it to @T"},
       {"#goto_ing @O, #pickup_ing it, and {putting|placing|setting} it ~T @T"},
       {"{We would appreciate it if you could|It would be great if you could} #goto @O, #pickit, "
        "and #putit ~T @T.",
        "It's your {assignment|job} to #goto @O, #pickit, and {transfer|move|bring} it to @T."}},
      {"pick_move_place_to_finish",
       0.85,
       {"#pickup @O, #carry it to @T{,| and} #putdown", "#pickup @O and #carry it to @T"},
       {},
       {"#pickup @O. {Then|After that|Next}, {take|carry|bring|convey|transport|deliver} it to "
        "@T{| and #putdown}.",
        "#pickup @O. {Then, |}#goto @T. #arrive, #putdown.",
        "{Start by|Start by|Begin by|Start with} #pickup_ing @O. {Then, |}#goto @T. #arrive, "
        "#putdown.",
        "{Start by|Begin by} #pickup_ing @O. {Then, |}{convey|take|carry|bring} it to @T.",
        "@!O needs to be {transported|taken|moved|brought|carried} to @T. {Start|Begin} by "
        "picking it up.",
        "@!O should {be|end up} ~T @T. {Please, |}#pickit and {move|bring|carry} it there.",
        "#pickup @O. {Its|The} {new location|destination|designated place|target location} is "
        "@T.",
        "#pickup @O. It should be {relocated|moved|taken} to @T.",
        "{Would you kindly|Can you|Could you} #pickup @O? {When ready|Then|After that}, {move "
        "towards|go to|head to} @T. {Place|Put} it there{ to finish|}.",
        "#pickup @O. {Then, |}{relocate|move} it to {its intended position|its new place} at @T.",
        "#pickup @O. Position it at its designated place, @T."}},
      {"move_pick_place_to_move_finish",
       0.3,
       {"#goto @O, #pickit, #putit ~T @T, #then_goto @D",
        "#goto @O, {take|grab} it, then #goto @T to {leave|place|drop} it, and {after "
        "that|afterwards} {proceed|go|head} to @D"},
       {},
       {"{Can|Could} you #goto @O, {take|grab} it, then #goto @T to {leave|place} it? After "
        "{doing so|that}, {could|can} you {proceed|go|head} to @D?",
        "#goto @O and #pickit. {Then|Next}, #putit ~T @T. #last, #goto @D."}},
      {"pick_move_place_to_move_finish",
       0.3,
       {"#pickup @O, {transport|take|carry|bring|move} it to @T, {place it there|place it|leave "
        "it there|deposit it|put it down|set it down}, #then_goto @D",
        "#pickup @O, {move|go} to @T, {place it there|place it|deposit it|leave it}, #then_goto "
        "@D"},
       {"#pickup_ing @O, {taking|carrying|moving} it to @T, {placing|leaving} it there, and then "
        "{heading|moving|going} to @D"},
       {"@!O {needs to|should} be picked up, {taken|moved|carried|transported} to @T, "
        "{placed|left|put down} there, then {#goto @D|you should #goto @D}.",
        "#pickup @O. {Afterwards|Then|Next}, {move|go|head} to @T, {place it there|deposit it|put "
        "it down}, #then_goto @D.",
        "{Start by|Begin by} #pickup_ing @O. {Next|Then}, {you should |}{move|go} to @T, "
        "{deposit it|place it|leave it there}, #then_goto @D."}},
      {"place_to_move_pick_move_place_to_finish",
       0.85,
       {"#putobj @H ~T @T, #goto @O and #pickit, then {take|bring|carry} it to @U and #putdown"},
       {},
       {"{#first, |}#putobj @H ~T @T. #next, #goto @O and #pickit. #last, "
        "{take|bring|carry|shift|transport|move} it to @U{,| and} #putdown.",
        "#putobj @H ~T @T{| first}. #goto @O and #pickit. #last, {take|bring|carry} it to @U and "
        "#putdown.",
        "{Could|Can|Would} you #putobj @H ~T @T{| first}? #next, #goto @O and #pickit. #last, "
        "{take|bring|carry|shift} it to @U, and #putdown?",
        "{Your task is|You're tasked|You are|You need} to #putobj @H ~T @T. #next, #goto @O and "
        "#pickit. #last, {take|bring|carry|shift} it to @U, and #putdown.",
        "{Start|Begin} by {putting|placing|setting|leaving} @H ~T @T. #next, #goto @O and "
        "#pickit. #last, {take|bring|carry|transport} it to @U and #putdown."}},
      {"pick_move_place_to_move_pick_finish",
       0.25,
       {"#pickup @O, {take|transport|move|carry|bring} it to @T, {leave|place|deposit|put} it "
        "there, and then {move|proceed|head|continue|go|advance} {on |forward |over |}to "
        "@P{||| and #pickit| and pick it up}",
        "#pickup @O, {move|go} to @T, {place|deposit|leave} it there, and then {head|go|move} "
        "{towards|to} @P{|| and #pickit}"},
       {"#pickup_ing @O, {taking|moving|carrying} it to @T, {leaving|placing} it there, and then "
        "{moving|heading} to @P"},
       {"@!O should be picked up, {moved|taken|carried} to @T, {placed|left} there, and then "
        "{continue|proceed|move on} to @P.",
        "{Go and |}#pickup @O, {move|take} it to @T, {deposit|leave} it there, and then {move "
        "forward|continue|proceed} to @P."}},
      {"move_LongOpen_pick_LongClose_finish", 0.2, {}, {}, {}},
      {"move_LongOpen_place_to_LongClose_finish", 0.2, {}, {}, {}},
      {"move_LongOpen_place_to_LongClose_move_finish", 0.2, {}, {}, {}},
      {"move_LongOpen_pick_LongClose_move_place_to_finish", 0.2, {}, {}, {}},
      {"move_RevOpen_pick_RevClose_finish", 0.2, {}, {}, {}},
      {"move_RevOpen_place_to_RevClose_finish", 0.2, {}, {}, {}},
      {"move_RevOpen_place_to_RevClose_move_finish", 0.2, {}, {}, {}},
      {"move_RevOpen_pick_RevClose_move_place_to_finish", 0.2, {}, {}, {}},
      // ---- long-horizon goals (verb phrases only) ----
      {"lh_deliver",
       0,
       {"#goto @O, #pickit{,| and} {then |}#carry it to @T{| and #putdown}",
        "{take|bring|carry|move} @O to @T", "#pickup @O and #putit ~T @T",
        "{move|relocate|bring} @O over to @T"},
       {},
       {}},
      {"lh_deliver_from",
       0,
       {"#goto @C, open it, {take|get|grab} @O out, #close_short, and #carry it to @T",
        "open @C, {take|get} @O out, {close it again|shut it}, and {bring|take|carry} it to @T"},
       {},
       {}},
      {"lh_deliver_into",
       0,
       {"#goto @O, #pickit, and {put|place|stash} it {inside|in|into} @T{, closing it "
        "afterwards| and close it again|, then close it}",
        "{take|bring|carry} @O to @T, open it, {put|place} it inside, and #close_short"},
       {},
       {}},
      {"lh_deliver_from_into",
       0,
       {"#goto @C, open it, {take|get} @O out, #close_short, then {put|place} it {inside|in} @T "
        "and {close that one too|close it as well|shut it too}",
        "{take|get} @O out of @C, {closing|shutting} it again, and {put|stash} it in @T, "
        "{closing|shutting} that one as well"},
       {},
       {}},
      {"lh_putaway",
       0,
       {"{put|place|leave|set down|drop off} @H ~T @T", "{take|bring} @H to @T{| and #putdown}"},
       {},
       {}},
      {"lh_putaway_into",
       0,
       {"{put|place} @H {inside|in} @T{ and close it again| and close it afterwards}",
        "#goto @T, open it, {put|place} @H inside, and #close_short"},
       {},
       {}},
      {"lh_fetch",
       0,
       {"#goto @O and #pickit", "{fetch|grab|get|pick up} @O{| and keep it| and hold on to it}"},
       {},
       {}},
      {"lh_fetch_from",
       0,
       {"#goto @C, open it, {take|get|grab} @O out, and #close_short",
        "{take|get} @O out of @C and #close_short"},
       {},
       {}},
      {"lh_visit",
       0,
       {"#goto @D", "{wait|stop} {at|by|next to} @D", "finish {up |}{at|by|next to} @D"},
       {},
       {}},
      // Go-to tasks (not a GRID type; TaskOptions::go_to).
      {"move_finish",
       0.3,
       {"#goto @D", "#goto @D and {wait|stay|stop} there", "{go|come} {stand|wait} {by|next to} @D",
        "{be|wait} {at|by|next to} @D", "{drive|roll|go} over to @D",
        "{meet me|wait for me} {at|by} @D"},
       {"#goto_ing @D"},
       {"@!D.", "@!D, please.", "{Over to|To|Next to} @D{|, please}.",
        "I need you {at|by|next to} @D.", "{Your|The} destination is @D.",
        "{Find|Locate} @D and {go|move} there."}},
      {"move_room_finish",
       0.3,
       {"#goto @R", "{go|head|walk|come} into @R", "{go|head} {over |}to @R and {wait|stay} there",
        "{go|head} {over |}to @R"},
       {"#goto_ing @R"},
       {"@!R.", "@!R, please.", "I need you in @R.", "{Your|The} destination is @R."}},
  };
  return k;
}

// The container task types share their templates (GRID says "open it" for both joints).
const RawKind& containerKind(bool pick, bool then_move) {
  static const RawKind kPick = {
      "open_pick_close",
      0.2,
      {"#goto @C, #open, {take|grab|pick up|retrieve|get|collect} @O #from_inside, and {then "
       "|}#close",
       "#goto @C, open it to {get|find|access|reach|retrieve} @O, {pick it up, |take it, |}and "
       "{then |}#close{| when finished| afterward}",
       "#goto @C, open it, {pick up|grab|take} @O {inside|from inside}, and {remember|make sure} "
       "to close it"},
      {"#goto_ing @C, opening it, {grabbing|taking|picking up|retrieving} @O {inside|from "
       "within}, and closing it{ again| back up| afterward|}"},
      {"@!O is {inside|in} @C. {Please |}#goto it, open it, {take|grab} the item out, and #close.",
       "@!C {contains|holds} @O. #goto it, #open, {take|grab} what you need, and #close."}};
  static const RawKind kPlace = {
      "open_place_close",
      0.2,
      {"#goto @C, #open, {place|put|set|insert|situate|deposit|position|stash|leave} @H #inside, "
       "and {then |}#close",
       "#goto @C, open it to {fit|receive|accommodate|make room for|make space for} @H, {place "
       "it, |put it in, |}and #close{| when done| afterward}",
       "#goto @C, open it, {put|place|slip|tuck} @H {inside|in}, and {close|shut} it{ "
       "again| afterwards| properly| securely|}"},
      {"#goto_ing @C, opening it, {placing|putting|setting|inserting} @H inside, and closing it{ "
       "back up| again| afterward|}"},
      {"{The task starts at|Start at} @C, where you'll open it, {put|place|deposit|set} @H "
       "{inside|in}, and {then |}close it{| up| again}.",
       "If you could {reach|get to|go to} @C, open it to {receive|fit} @H, and close it, that "
       "would be great.",
       "@H {goes|belongs|should go} {in|inside} @C: #goto it, open it, {put|place} it inside, and "
       "#close."}};
  static const RawKind kPlaceMove = {
      "open_place_close_move",
      0.15,
      {"#goto @C, #open, {place|put|set|insert|house|deposit|situate} @H #inside, #close_short, "
       "#then_goto @D",
       "#goto @C, open it, {place|put|deposit} @H {inside|in|within}, #close_short, then "
       "{continue|proceed|head|move on} to @D"},
      {"#goto_ing @C, opening it, {placing|putting} @H inside, closing it, then "
       "{heading|moving|going} to @D"},
      {"{Travel|Head|Go} to @C, open it, {place|put} @H {in|inside}, close it, then direct "
       "yourself to @D.",
       "#goto @C and open it. {Put|Place} @H inside and #close_short. #last, #goto @D."}};
  static const RawKind kPickMove = {
      "open_pick_close_move_place",
      0.15,
      {"#goto @C, #open, {take|grab|pick up|retrieve|get|acquire|obtain} @O {from within|from "
       "inside|inside|out}, #close_short, then #carry it to @T and {place it|leave it there|put "
       "it down|deposit it|set it down|put it in place|leave it}",
       "#goto @C, open it, {take|grab} @O out, #close_short, and then {bring|carry|take} it to "
       "@T{| and #putdown}"},
      {},
      {"@!O is {inside|in} @C. #goto @C, open it, {take|grab} it out, #close_short, then "
       "{bring|carry|take} it to @T and #putdown."}};
  if (pick) return then_move ? kPickMove : kPick;
  return then_move ? kPlaceMove : kPlace;
}

const char* const kImperativeFrames[] = {"%.",         "%.",        "%.",        "%.",
                                         "Please %.",  "Please %.", "Please %.", "Kindly %.",
                                         "Please, %.", "Now, %."};
// With RealiserOptions::from_source > 0 (the paper's demo wording).
const char* const kHelpFrames[] = {"Please help me %.", "Help me %."};

// Verb phrases that also name where the picked object lies ("take the teacup
// from the dining table to the kitchen table"), role S: the object O rests on
// or in at stage 0.  Used for a share of the tasks of these kinds whose O lies
// on an object and where both can be named unambiguously without qualifiers
// on O.
struct RawFrom {
  const char* kind;
  std::vector<const char*> vp;
};
const RawFrom kFromTemplates[] = {
    {"pick_move_place_to_finish",
     {"{take|bring|carry|move|transfer|get} @O from @S {to|over to} @T",
      "#pickup @O from @S and #carry it to @T{| and #putdown}",
      "{take|move} @O off @S and #carry it to @T"}},
    {"move_pick_place_to_finish",
     {"{take|bring|carry|move|get} @O from @S {to|over to} @T",
      "#goto @S, #pickup @O, and #carry it to @T",
      "#goto @S, #pickup @O from it, and {put|place} it ~T @T"}},
    {"pick_place_to_finish", {"#pickup @O from @S and #putit ~T @T"}},
    {"move_pick_finish",
     {"{get|fetch|grab|collect|pick up} @O from @S", "#goto @S and #pickup @O{| from it}"}},
    {"pick_move_place_to_move_finish",
     {"{take|bring|carry} @O from @S to @T, {place it there|leave it there|put it down}, "
      "#then_goto @D"}},
    {"lh_deliver",
     {"{take|bring|carry|move} @O from @S to @T", "#goto @S, #pickup @O, and #carry it to @T"}},
    {"lh_fetch", {"{fetch|grab|get|pick up} @O from @S"}},
};
const char* const kQuestionFrames[] = {"Could you %?",        "Could you %?",
                                       "Can you %?",          "Can you %?",
                                       "Can you %?",          "Would you %?",
                                       "Could you please %?", "Can you please %?",
                                       "Would you kindly %?", "Would you be able to %?",
                                       "Can you %, please?",  "Could you kindly %?"};
const char* const kDeclarativeFrames[] = {
    "Your task is to %.",     "Your job is to %.",       "Your mission is to %.",
    "Your goal is to %.",     "Your objective is to %.", "Your assignment is to %.",
    "The task is to %.",      "I need you to %.",        "I'd like you to %.",
    "We need you to %.",      "We'd like you to %.",     "You need to %.",
    "You are to %.",          "You should %.",           "You are required to %.",
    "You are expected to %.", "It's your job to %.",     "You must %."};
const char* const kGerundFrames[] = {"Start by %.", "Start by %.",       "Start by %.",
                                     "Begin by %.", "Would you mind %?", "Your task consists of %.",
                                     "How about %?"};
const char* const kLongPreambles[] = {
    "",
    "",
    "",
    "",
    "I have {a few|some|several} {tasks|chores|errands} for you. ",
    "Here is {your plan|the plan|what to do}. ",
    "{There is some tidying up to do|Let's tidy up the house}. "};

// Terse instructions, as people type them to a robot ("Mug to the sofa.",
// "Washstand."): whole instructions, used with RealiserOptions::terse.
const RawFrom kTerseTemplates[] = {
    {"move_place_to_finish", {"@H {to|onto|on} @T.", "{Onto|On|To} @T{| with it}."}},
    {"pick_place_to_finish", {"@O {to|onto|on} @T.", "@O over to @T{|, please}."}},
    {"move_pick_place_to_finish", {"@O {to|onto|on} @T.", "@O over to @T{|, please}."}},
    {"pick_move_place_to_finish", {"@O {to|onto|on} @T.", "@O over to @T{|, please}."}},
    {"move_pick_finish", {"@O{|, please}.", "{Get|Grab|Fetch} @O."}},
    {"move_finish", {"@D.", "@D{|, please}.", "{To|Over to} @D."}},
    {"move_room_finish", {"@R.", "@R{|, please}.", "{To|Into} @R."}},
    {"move_RevOpen_place_to_RevClose_finish", {"@H {in|into} @C, then {close|shut} it."}},
    {"move_LongOpen_place_to_LongClose_finish", {"@H {in|into} @C, then {close|shut} it."}},
    {"move_RevOpen_pick_RevClose_finish", {"@O out of @C, then {close|shut} it."}},
    {"move_LongOpen_pick_LongClose_finish", {"@O out of @C, then {close|shut} it."}},
    {"move_RevOpen_pick_RevClose_move_place_to_finish",
     {"@O out of @C {to|onto} @T; {close|shut} @C."}},
    {"move_LongOpen_pick_LongClose_move_place_to_finish",
     {"@O out of @C {to|onto} @T; {close|shut} @C."}},
};

struct Grammar {
  std::unordered_map<std::string, GNode> macros;
  struct Kind {
    double p_full = 0;
    std::vector<GNode> vp, ger, full;
    std::vector<GNode> from;   // verb phrases naming role S (kFromTemplates)
    std::vector<GNode> terse;  // whole terse instructions (kTerseTemplates)
  };
  std::unordered_map<std::string, Kind> kinds;
  std::vector<GNode> imperative, imperative_help, question, declarative, gerund, preamble;
  GNode first, next, last;
};

Grammar::Kind parseKind(const RawKind& r) {
  Grammar::Kind k;
  k.p_full = r.p_full;
  for (auto* s : r.vp) k.vp.push_back(Parser(s).parse());
  for (auto* s : r.ger) k.ger.push_back(Parser(s).parse());
  for (auto* s : r.full) k.full.push_back(Parser(s).parse());
  return k;
}

const Grammar& grammar() {
  static const Grammar g = [] {
    Grammar g;
    for (const auto& m : kMacros) g.macros.emplace(m.name, Parser(m.body).parse());
    for (const auto& r : rawKinds()) {
      std::string kind = r.kind;
      bool container = kind.find("Open") != std::string::npos;
      if (container) {
        bool pick = kind.find("_pick_") != std::string::npos;
        bool then_move = kind.find("Close_move") != std::string::npos;
        g.kinds.emplace(kind, parseKind(containerKind(pick, then_move)));
      } else {
        g.kinds.emplace(kind, parseKind(r));
      }
    }
    for (const auto& f : kFromTemplates) {
      auto it = g.kinds.find(f.kind);
      if (it == g.kinds.end())
        throw Error(Code::kInternal,
                    fmt::format("realiser: from-templates for unknown kind {}", f.kind));
      for (auto* s : f.vp) it->second.from.push_back(Parser(s).parse());
    }
    for (const auto& f : kTerseTemplates) {
      auto it = g.kinds.find(f.kind);
      if (it == g.kinds.end())
        throw Error(Code::kInternal,
                    fmt::format("realiser: terse templates for unknown kind {}", f.kind));
      for (auto* s : f.vp) it->second.terse.push_back(Parser(s).parse());
    }
    for (auto* s : kImperativeFrames) g.imperative.push_back(Parser(s).parse());
    g.imperative_help = g.imperative;
    for (auto* s : kHelpFrames) g.imperative_help.push_back(Parser(s).parse());
    for (auto* s : kQuestionFrames) g.question.push_back(Parser(s).parse());
    for (auto* s : kDeclarativeFrames) g.declarative.push_back(Parser(s).parse());
    for (auto* s : kGerundFrames) g.gerund.push_back(Parser(s).parse());
    for (auto* s : kLongPreambles) g.preamble.push_back(Parser(s).parse());
    g.first = Parser("#first").parse();
    g.next = Parser("#next").parse();
    g.last = Parser("#last").parse();
    return g;
  }();
  return g;
}

// ---- Expansion ---------------------------------------------------------------

struct Expander {
  const Grammar& g;
  Rng& rng;
  std::function<std::string(char, bool)> role;  // (role, force_article) -> text
  std::function<std::string(char)> prep;
  const std::string* hole = nullptr;

  void run(const GNode& n, std::string& out) {
    switch (n.kind) {
      case GNode::kText:
        out += n.text;
        break;
      case GNode::kSeq:
        for (const auto& k : n.kids) run(k, out);
        break;
      case GNode::kAlt:
        run(n.kids[rng.below(n.kids.size())], out);
        break;
      case GNode::kRole:
        out += role(n.role, n.force_article);
        break;
      case GNode::kPrep:
        out += prep(n.role);
        break;
      case GNode::kMacro: {
        auto it = g.macros.find(n.text);
        if (it == g.macros.end())
          throw Error(Code::kInternal, fmt::format("realiser: unknown macro #{}", n.text));
        run(it->second, out);
        break;
      }
      case GNode::kHole:
        if (hole) out += *hole;
        break;
    }
  }
  std::string operator()(const GNode& n) {
    std::string s;
    run(n, s);
    return s;
  }
};

void collectRoles(const GNode& n, std::unordered_set<char>& out, const Grammar& g, int depth = 0) {
  if (depth > 16) return;
  if (n.kind == GNode::kRole || n.kind == GNode::kPrep) out.insert(n.role);
  if (n.kind == GNode::kMacro) {
    auto it = g.macros.find(n.text);
    if (it != g.macros.end()) collectRoles(it->second, out, g, depth + 1);
  }
  for (const auto& k : n.kids) collectRoles(k, out, g, depth + 1);
}

// Spaces, punctuation and capitals.
std::string tidy(std::string s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    if (c == ' ' && (o.empty() || o.back() == ' ')) continue;
    if ((c == ',' || c == '.' || c == '?' || c == ';' || c == ':') && !o.empty() && o.back() == ' ')
      o.pop_back();
    if (c == ',' && !o.empty() && (o.back() == ',' || o.back() == '.' || o.back() == '?')) continue;
    if ((c == '.' || c == '?') && !o.empty() &&
        (o.back() == '.' || o.back() == '?' || o.back() == ',')) {
      if (o.back() == ',') o.back() = c;
      continue;
    }
    o += c;
  }
  while (!o.empty() && o.back() == ' ') o.pop_back();
  bool cap = true;
  for (std::size_t i = 0; i < o.size(); ++i) {
    unsigned char c = o[i];
    if (cap && std::isalpha(c)) {
      o[i] = static_cast<char>(std::toupper(c));
      cap = false;
    } else if (c == '.' || c == '?' || c == '!') {
      cap = true;
    } else if (std::isalnum(c)) {
      cap = false;
    }
  }
  return o;
}

// ---- Referring expressions ---------------------------------------------------

bool isObject(const Node& n) {
  return !n.blank() && (n.type == node_type::kLarge || n.type == node_type::kSmall);
}

const std::unordered_set<std::string>& containsLabels() {
  static const std::unordered_set<std::string> s = [] {
    std::unordered_set<std::string> s;
    for (auto d : vocab::domains())
      for (const auto& k : vocab::largeKinds(d))
        if (k.contains) s.emplace(k.label);
    return s;
  }();
  return s;
}

// Objects lie *in* n (openable, or a basket / box ...).
bool holdsInside(const Node& n) {
  for (const auto& op : n.operations)
    if (op.find("_open") != std::string::npos) return true;
  return containsLabels().count(n.label) != 0;
}

std::string roomLabel(const SceneGraph& g, NodeId id) {
  auto r = g.roomOf(id);
  if (!r) return {};
  const Node* n = g.findNode(*r);
  return n ? n->label : std::string();
}

// Whether room `room` holds a large object labelled `landmark` directly.
bool roomHas(const SceneGraph& g, NodeId room, const std::string& landmark) {
  for (NodeId c : g.contentsOf(room)) {
    const Node* cn = g.findNode(c);
    if (cn && isObject(*cn) && cn->label == landmark) return true;
  }
  return false;
}

bool roomMatches(const SceneGraph& g, NodeId room, const std::string& label,
                 const std::string& landmark) {
  const Node* n = g.findNode(room);
  return n && n->type == node_type::kRoom && n->label == label &&
         (landmark.empty() || roomHas(g, room, landmark));
}

bool matches(const World& w, const Node& n, const Reference& r) {
  if (r.is_room) return roomMatches(w.scene, n.id, r.label, r.room_landmark);
  if (!isObject(n) || n.label != r.label) return false;
  if (!r.color.empty() && n.color != r.color) return false;
  if (!r.room.empty()) {
    auto room = w.scene.roomOf(n.id);
    if (!room || !roomMatches(w.scene, *room, r.room, r.room_landmark)) return false;
  }
  if (!r.container_label.empty()) {
    auto c = w.scene.containerOf(n.id);
    const Node* cn = c ? w.scene.findNode(*c) : nullptr;
    if (!cn || !isObject(*cn) || cn->label != r.container_label || cn->color != r.container_color)
      return false;
    if (!r.container_room.empty() && roomLabel(w.scene, cn->id) != r.container_room) return false;
  }
  return true;
}

std::string referenceText(const Reference& r, const World& w0) {
  std::string t = r.color.empty() ? r.label : r.color + " " + r.label;
  if (!r.room.empty()) t += (r.room == "balcony" ? " on the " : " in the ") + r.room;
  if (!r.room_landmark.empty()) t += " with the " + r.room_landmark;
  if (!r.container_label.empty()) {
    auto c = w0.scene.containerOf(r.node);
    const Node* cn = c ? w0.scene.findNode(*c) : nullptr;
    t += (cn && holdsInside(*cn)) ? " in the " : " on the ";
    t += (r.container_color.empty() ? "" : r.container_color + " ") + r.container_label;
    if (!r.container_room.empty()) t += " in the " + r.container_room;
  }
  return t;
}

// "cup on the desk" -> "cup that is on the desk" (or "that's", "which is",
// "sitting", "lying"): the first qualifier after position `from` as a
// relative clause.
std::string relativeClause(const std::string& text, std::size_t from, Rng& rng) {
  for (const char* prep : {" on the ", " in the "}) {
    const std::size_t at = text.find(prep, from);
    if (at == std::string::npos) continue;
    static const char* const kWho[] = {" that is", " that's", " which is", " that is",
                                       " sitting", " lying",  " that's"};
    const std::string word = std::string(kWho[rng.below(std::size(kWho))]);
    return text.substr(0, at) + word + text.substr(at);
  }
  return text;
}

class Describer {
 public:
  Describer(const std::vector<World>& stages, const RealiserOptions& opt, Rng& rng)
      : stages_(stages), opt_(opt), rng_(rng) {}

  // `plain`: add no optional qualifier (the clause names the container anyway).
  std::optional<Reference> describe(char role, NodeId id, int use_stage, bool plain = false) {
    const World& w0 = stages_.front();
    const Node* x = w0.scene.findNode(id);
    if (!x || !isObject(*x)) return std::nullopt;
    const int last = std::clamp(use_stage, 0, static_cast<int>(stages_.size()) - 1);
    auto unique = [&](const Reference& r) {
      for (int s = 0; s <= last; ++s) {
        const World& w = stages_[s];
        const Node* self = w.scene.findNode(id);
        if (!self || !matches(w, *self, r)) return false;
        for (const auto& n : w.scene.nodes())
          if (n.id != id && matches(w, n, r)) return false;
      }
      return true;
    };
    Reference base;
    base.role = role;
    base.node = id;
    base.first_stage = 0;
    base.last_stage = last;
    base.color = x->color;
    base.label = x->label;
    const std::string room = roomLabel(w0.scene, id);
    std::vector<Reference> levels;
    levels.push_back(base);
    if (!room.empty()) {
      Reference r = base;
      r.room = room;
      levels.push_back(r);
      if (auto lm = landmark(w0.scene, *w0.scene.roomOf(id))) {
        r.room_landmark = *lm;
        levels.push_back(r);
      }
    }
    auto c = w0.scene.containerOf(id);
    const Node* cn = c ? w0.scene.findNode(*c) : nullptr;
    const bool has_container = x->type == node_type::kSmall && cn && isObject(*cn);
    if (has_container) {
      Reference r = base;
      r.container_color = cn->color;
      r.container_label = cn->label;
      levels.push_back(r);
      r.container_room = roomLabel(w0.scene, cn->id);
      if (!r.container_room.empty()) levels.push_back(r);
    }
    std::optional<Reference> chosen;
    for (const auto& r : levels)
      if (unique(r)) {
        chosen = r;
        break;
      }
    if (!chosen) return std::nullopt;
    const bool minimal_is_base = chosen->room.empty() && chosen->container_label.empty();
    if (minimal_is_base && !plain) {
      if (levels.size() > 1 && !levels[1].room.empty() && rng_.chance(opt_.extra_room)) {
        chosen = levels[1];
      } else if (has_container && rng_.chance(opt_.extra_container)) {
        for (const auto& r : levels)
          if (!r.container_label.empty() && unique(r)) {
            chosen = r;
            break;
          }
      } else if (rng_.chance(opt_.label_only)) {
        Reference r = base;
        r.color.clear();
        if (unique(r)) chosen = r;
      }
    }
    chosen->text = referenceText(*chosen, w0);
    if (!chosen->room_landmark.empty() && rng_.chance(0.4)) {
      const std::size_t at = chosen->text.find(" with the ");
      chosen->text.replace(at, 10, rng_.chance(0.5) ? " that has the " : " with a ");
    }
    if (opt_.relative > 0 && (!chosen->room.empty() || !chosen->container_label.empty()) &&
        rng_.chance(opt_.relative))
      chosen->text =
          relativeClause(chosen->text, chosen->label.size() + chosen->color.size(), rng_);
    return chosen;
  }

  // A room: "kitchen", or "bathroom with the bathtub" where the label is not
  // unique; nullopt when neither picks it out.
  std::optional<Reference> describeRoom(char role, NodeId id) {
    const World& w0 = stages_.front();
    const Node* x = w0.scene.findNode(id);
    if (!x || x->type != node_type::kRoom || x->label.empty()) return std::nullopt;
    Reference r;
    r.role = role;
    r.node = id;
    r.label = x->label;
    r.is_room = true;
    if (!uniqueRoom(w0.scene, r)) {
      auto lm = landmark(w0.scene, id);
      if (!lm) return std::nullopt;
      r.room_landmark = *lm;
      if (!uniqueRoom(w0.scene, r)) return std::nullopt;
    }
    r.text = r.label;
    if (!r.room_landmark.empty())
      r.text += std::string(rng_.chance(0.5) ? " with the " : " that has the ") + r.room_landmark;
    return r;
  }

 private:
  static bool uniqueRoom(const SceneGraph& g, const Reference& r) {
    int n = 0;
    for (const auto& node : g.nodes())
      if (roomMatches(g, node.id, r.label, r.room_landmark)) ++n;
    return n == 1;
  }

  // A large object's label that room `room` holds and no other room of the
  // same label does; nullopt when the room label is unique in the scene (no
  // landmark needed) or no such label exists.  The first such label in node
  // order, so that the choice does not draw from the PRNG.
  static std::optional<std::string> landmark(const SceneGraph& g, NodeId room) {
    const Node* rn = g.findNode(room);
    if (!rn) return std::nullopt;
    std::vector<NodeId> twins;
    for (const auto& n : g.nodes())
      if (n.id != room && n.type == node_type::kRoom && n.label == rn->label) twins.push_back(n.id);
    if (twins.empty()) return std::nullopt;
    for (NodeId c : g.contentsOf(room)) {
      const Node* cn = g.findNode(c);
      if (!cn || !isObject(*cn) || cn->type != node_type::kLarge) continue;
      bool shared = false;
      for (NodeId t : twins) shared = shared || roomHas(g, t, cn->label);
      if (!shared) return cn->label;
    }
    return std::nullopt;
  }

  const std::vector<World>& stages_;
  const RealiserOptions& opt_;
  Rng& rng_;
};

std::string heldPhrase(Rng& rng) {
  static const char* const k[] = {"the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the object",
                                  "the item",
                                  "the object in your hand",
                                  "the thing you are holding",
                                  "the object you are holding"};
  return k[rng.below(std::size(k))];
}

}  // namespace

namespace {

// One typing slip in one word of 3+ letters, never its first letter: a letter
// dropped, doubled or swapped with the next ("bathrom", "teh", "hedphone").
void addTypo(std::string& text, Rng& rng) {
  std::vector<std::pair<std::size_t, std::size_t>> words;  // [begin, end) of long words
  for (std::size_t i = 0; i < text.size();) {
    if (!std::isalpha(static_cast<unsigned char>(text[i]))) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < text.size() && std::isalpha(static_cast<unsigned char>(text[j]))) ++j;
    if (j - i >= 3) words.emplace_back(i, j);
    i = j;
  }
  if (words.empty()) return;
  auto [b, e] = words[rng.below(words.size())];
  const std::size_t at = b + 1 + rng.below(e - b - 2);  // never the first letter
  switch (rng.below(3)) {
    case 0:
      text.erase(at, 1);
      break;
    case 1:
      text.insert(at, 1, text[at]);
      break;
    default:
      std::swap(text[at], text[at + 1]);
      break;
  }
}

}  // namespace

std::vector<NodeId> resolveReference(const World& w, const Reference& r) {
  std::vector<NodeId> out;
  for (const auto& n : w.scene.nodes())
    if (matches(w, n, r)) out.push_back(n.id);
  return out;
}

Realiser::Realiser(RealiserOptions opt) : opt_(opt) { (void)grammar(); }

std::vector<std::string> Realiser::gridKinds() {
  std::vector<std::string> out;
  for (const auto& r : rawKinds())
    if (std::string_view(r.kind).substr(0, 3) != "lh_") out.emplace_back(r.kind);
  return out;
}

std::vector<std::string> Realiser::longHorizonKinds() {
  std::vector<std::string> out;
  for (const auto& r : rawKinds())
    if (std::string_view(r.kind).substr(0, 3) == "lh_") out.emplace_back(r.kind);
  return out;
}

std::optional<Realisation> Realiser::realise(const std::vector<Clause>& clauses,
                                             const std::vector<World>& stages, Rng& rng) const {
  if (clauses.empty()) throw Error(Code::kInvalidArgument, "realise: no clauses");
  if (stages.empty()) throw Error(Code::kInvalidArgument, "realise: no stages");
  const Grammar& g = grammar();
  Realisation out;
  Describer describer(stages, opt_, rng);

  // Per clause: the roles' texts, described once (every mention uses the same words).
  struct Bound {
    const Grammar::Kind* kind;
    std::unordered_map<char, std::string> text;
    std::unordered_map<char, NodeId> node;
    std::string held;
    bool from = false;  // use the kind's from-templates (role S bound)
  };
  std::vector<Bound> bound;
  for (const auto& c : clauses) {
    auto it = g.kinds.find(c.kind);
    if (it == g.kinds.end())
      throw Error(Code::kInvalidArgument, fmt::format("realise: unknown clause kind '{}'", c.kind));
    Bound b;
    b.kind = &it->second;
    b.held = heldPhrase(rng);
    bool names_container = false;
    const RoleBinding* picked = nullptr;
    for (const auto& rb : c.roles) {
      names_container = names_container || rb.role == 'C' || rb.role == 'S';
      if (rb.role == 'O') picked = &rb;
    }
    // Role S ("from the table"): what O lies on at stage 0, for a share of the tasks.
    bool source = false;
    RoleBinding src{'S', 0, 0};
    if (opt_.from_source > 0 && !b.kind->from.empty() && picked && !names_container &&
        rng.chance(opt_.from_source)) {
      const World& w0 = stages.front();
      const Node* o = w0.scene.findNode(picked->node);
      auto sup = w0.scene.containerOf(picked->node);
      const Node* sn = sup ? w0.scene.findNode(*sup) : nullptr;
      if (o && o->type == node_type::kSmall && sn && isObject(*sn)) {
        source = true;
        src = RoleBinding{'S', sn->id, picked->use_stage};
      }
    }
    for (const auto& rb : c.roles) {
      b.node[rb.role] = rb.node;
      if (rb.role == 'H') continue;
      auto ref = rb.role == 'R' ? describer.describeRoom(rb.role, rb.node)
                                : describer.describe(rb.role, rb.node, rb.use_stage,
                                                     (names_container || source) && rb.role == 'O');
      if (!ref) return std::nullopt;
      // O must read well after "from @S": no qualifier of its own.
      if (source && rb.role == 'O' && (!ref->room.empty() || !ref->container_label.empty()))
        source = false;
      b.text[rb.role] = ref->text;
      out.references.push_back(std::move(*ref));
    }
    if (source) {
      auto ref = describer.describe('S', src.node, src.use_stage);
      if (ref) {
        b.node['S'] = src.node;
        b.text['S'] = ref->text;
        b.from = true;
        out.references.push_back(std::move(*ref));
      }
    }
    std::unordered_set<char> need;
    for (const auto* v : {&b.kind->vp, &b.kind->ger, &b.kind->full, &b.kind->terse})
      for (const auto& n : *v) collectRoles(n, need, g);
    if (b.from)
      for (const auto& n : b.kind->from) collectRoles(n, need, g);
    for (char r : need)
      if (r != 'H' && !b.text.count(r))
        throw Error(Code::kInvalidArgument,
                    fmt::format("realise: clause '{}' needs role {}", c.kind, r));
    bound.push_back(std::move(b));
  }

  auto expanderFor = [&](const Bound& b) {
    Expander e{g, rng, {}, {}, nullptr};
    e.role = [&b, this, &rng](char r, bool force) -> std::string {
      if (r == 'H') return b.held;
      const std::string& t = b.text.at(r);
      const bool qualified =
          t.find(" in the ") != std::string::npos || t.find(" on the ") != std::string::npos;
      const bool the = force || rng.chance(qualified ? 0.6 : opt_.article);
      return the ? "the " + t : t;
    };
    e.prep = [&b, &stages, &rng](char r) -> std::string {
      auto it = b.node.find(r);
      const Node* n = it == b.node.end() ? nullptr : stages.front().scene.findNode(it->second);
      if (n && holdsInside(*n)) {
        static const char* const k[] = {"in", "into", "inside", "in", "into", "on", "at"};
        return k[rng.below(std::size(k))];
      }
      static const char* const k[] = {"on",   "on",   "on", "on", "on",
                                      "onto", "onto", "at", "at", "at"};
      return k[rng.below(std::size(k))];
    };
    return e;
  };

  if (bound.size() == 1) {
    const Bound& b = bound.front();
    const auto& k = *b.kind;
    Expander e = expanderFor(b);
    if (opt_.terse > 0 && !b.from && !k.terse.empty() && rng.chance(opt_.terse)) {
      out.text = tidy(e(k.terse[rng.below(k.terse.size())]));
      if (opt_.typo > 0 && rng.chance(opt_.typo)) addTypo(out.text, rng);
      return out;
    }
    double u = rng.unit();
    const bool has_ger = !k.ger.empty();
    if (b.from) {
      std::string vp = e(k.from[rng.below(k.from.size())]);
      e.hole = &vp;
      double f = rng.unit();
      const auto& frames = f < 0.5 ? g.imperative_help : f < 0.75 ? g.question : g.declarative;
      out.text = e(frames[rng.below(frames.size())]);
    } else if ((!k.full.empty() && u < k.p_full) || k.vp.empty()) {
      if (k.full.empty())
        throw Error(Code::kInternal, fmt::format("realiser: kind {} has no templates", "?"));
      out.text = e(k.full[rng.below(k.full.size())]);
    } else if (has_ger && rng.chance(0.12)) {
      std::string vp = e(k.ger[rng.below(k.ger.size())]);
      e.hole = &vp;
      out.text = e(g.gerund[rng.below(g.gerund.size())]);
    } else {
      std::string vp = e(k.vp[rng.below(k.vp.size())]);
      e.hole = &vp;
      double f = rng.unit();
      const auto& imperative = opt_.from_source > 0 ? g.imperative_help : g.imperative;
      const auto& frames = f < 0.42 ? imperative : f < 0.68 ? g.question : g.declarative;
      out.text = e(frames[rng.below(frames.size())]);
    }
    out.text = tidy(out.text);
    if (opt_.typo > 0 && rng.chance(opt_.typo)) addTypo(out.text, rng);
    return out;
  }

  // Long horizon: one verb phrase per goal, joined by ordinal connectives.
  std::vector<std::string> vps;
  for (const auto& b : bound) {
    Expander e = expanderFor(b);
    const auto& pool = b.from ? b.kind->from : b.kind->vp;
    vps.push_back(e(pool[rng.below(pool.size())]));
  }
  Expander plain{g, rng, [](char, bool) { return std::string(); },
                 [](char) { return std::string(); }, nullptr};
  std::string text = plain(g.preamble[rng.below(g.preamble.size())]);
  const std::size_t n = vps.size();
  if (rng.chance(0.7)) {
    // "First, A. After that, B. In the end, C."
    for (std::size_t i = 0; i < n; ++i) {
      const GNode& conn = i == 0 ? g.first : (i + 1 == n ? g.last : g.next);
      text += plain(conn) + ", " + vps[i] + ". ";
    }
  } else {
    // "Please first A, then B, and finally C."
    static const char* const kOpen[] = {"",           "Please ",        "Could you ",
                                        "Can you ",   "I need you to ", "Your task is to ",
                                        "You should "};
    std::size_t o = rng.below(std::size(kOpen));
    const bool question = o == 2 || o == 3;
    text += std::string(kOpen[o]) + "first " + vps[0];
    for (std::size_t i = 1; i < n; ++i) {
      if (i + 1 == n) {
        static const char* const kEnd[] = {", and finally ", ", and in the end ", ", and lastly ",
                                           ", and at the end "};
        text += kEnd[rng.below(std::size(kEnd))];
      } else {
        static const char* const kMid[] = {", then ", ", after that ", ", next ", "; then "};
        text += kMid[rng.below(std::size(kMid))];
      }
      text += vps[i];
    }
    text += question ? "?" : ".";
  }
  out.text = tidy(text);
  if (opt_.typo > 0 && rng.chance(opt_.typo)) addTypo(out.text, rng);
  return out;
}

std::vector<std::string> instructionWords(std::string_view text) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : text) {
    unsigned char c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) || c == '\'') {
      cur += static_cast<char>(std::tolower(c));
    } else if (!cur.empty()) {
      out.push_back(std::move(cur));
      cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(std::move(cur));
  return out;
}

}  // namespace sgdb::datagen
