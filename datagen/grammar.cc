#include "datagen/grammar.h"

#include <fmt/format.h>

#include "engine/error.h"

namespace sgdb::datagen {

using engine::Code;
using engine::Error;
using tmpl::parse;

namespace {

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
      // A go-to to a small object (TaskOptions::go_to_small): as move_finish,
      // less the bare "The jar, please.", which asks for the jar.
      {"move_small_finish",
       0.25,
       {"#goto @D", "#goto @D and {wait|stay|stop} there", "{go|come} {stand|wait} {by|next to} @D",
        "{be|wait} {at|by|next to} @D", "{drive|roll|go} over to @D",
        "{meet me|wait for me} {at|by} @D", "go {near|close to|up to} @D",
        "{go and |}stand {by|next to|near} @D"},
       {"#goto_ing @D"},
       {"I need you {at|by|next to} @D.", "{Your|The} destination is @D.",
        "{Over to|Next to} @D{|, please}.", "{Find|Locate} @D and {go|move} there."}},
      // Open a container and leave it open (not a GRID type; TaskOptions::leave_open).
      {"leave_open",
       0.25,
       {"open @C and {leave|keep} it {open|that way}", "open @C{| up}{| for me}",
        "#goto @C and {open it|open it up}{|, and leave it open| and leave it that way}",
        "{leave|get} @C open", "{go|head} over to @C and open it{| up}"},
       {"opening @C{| and leaving it open}"},
       {"@!C {should|needs to} be {left |}open.", "I want @C open{|, please}.",
        "{Please |}{leave|keep} @C open.", "Open @C and leave it open."}},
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
    {"leave_open", {"Open @C.", "@C open{|, please}."}},
    {"move_small_finish", {"{Over to|Next to} @D.", "Next to @D{|, please}."}},
    {"move_RevOpen_place_to_RevClose_finish", {"@H {in|into} @C, then {close|shut} it."}},
    {"move_LongOpen_place_to_LongClose_finish", {"@H {in|into} @C, then {close|shut} it."}},
    {"move_RevOpen_pick_RevClose_finish", {"@O out of @C, then {close|shut} it."}},
    {"move_LongOpen_pick_LongClose_finish", {"@O out of @C, then {close|shut} it."}},
    {"move_RevOpen_pick_RevClose_move_place_to_finish",
     {"@O out of @C {to|onto} @T; {close|shut} @C."}},
    {"move_LongOpen_pick_LongClose_move_place_to_finish",
     {"@O out of @C {to|onto} @T; {close|shut} @C."}},
};

// Verb phrases as people say them for the container kinds: the goal first and
// the closing after ("put the mug in the drawer and close it", "bring the
// milk from the fridge to the table; shut the fridge"), where the generator's
// own templates walk the subtasks in order ("go to the drawer, open it, ...").
// Used with RealiserOptions::people.
const char* const kPeoplePlace[] = {
    ("{put|place|stash|drop|leave|store} @H {in|into|inside} @C and {close|shut} it{| afterwards| "
     "again}"),
    "{put|place|stash} @H {in|into} @C, then {close|shut} @C",
    "{put|place} @H away in @C and {close|shut} it{| behind you}"};
const char* const kPeoplePick[] = {
    "{get|take|grab|fetch} @O {out of|from} @C and {close|shut} it{| again| afterwards}",
    "{get|grab|fetch|take} @O from @C, then {close|shut} @C{| again}",
    "{fetch|get|grab} @O from @C and {keep|hold on to} it; {close|shut} @C{| afterwards}"};
const char* const kPeoplePickPlace[] = {
    "{put|move|bring|take} @O from @C {to|onto|on} @T{,| and} {close|shut} @C{| afterwards}",
    "{take|get|grab} @O out of @C, {close|shut} it{| again}, and {put|leave|set} it ~T @T",
    "{bring|take|carry|move} @O from @C to @T; {close|shut} @C{| behind you| afterwards}",
    "{fetch|get|grab} @O from @C, {close|shut} @C, then {leave|put|set} @O ~T @T"};
const char* const kPeoplePlaceMove[] = {
    "{put|place|stash} @H {in|into} @C, {close|shut} it, and then #goto @D",
    "{put|place} @H {in|into} @C and {close|shut} it; {then |}#goto @D{| afterwards}"};

// One verb for a whole pick-and-place, as people say it: "put the book on
// the bench" (the generator's own templates say "pick up the book and put it
// on the bench").  Used with RealiserOptions::people.
const char* const kPeopleDeliver[] = {"{put|place|set|leave|pop|stick} @O ~T @T",
                                      "{move|take|bring} @O {to|over to|onto} @T",
                                      "{put|place|set} @O down ~T @T"};
const char* const kDeliverKinds[] = {"pick_place_to_finish", "move_pick_place_to_finish",
                                     "pick_move_place_to_finish"};

// Where O lies said as people say it, with one verb for the whole delivery
// ("put the book from the shelf on the bench", "carry the watering can from
// the potting table over to the plant shelf", "grab the pen off the desk and
// drop it in the basket").  Used with RealiserOptions::people_from.
const char* const kPeopleFromDeliver[] = {
    "{put|place|set|leave|stick|pop} @O from @S ~T @T",
    "{carry|take|bring|move|shift} @O from @S {over to|to|across to|onto} @T",
    "{move|shift|take} @O off @S {and |}{onto|on|to} @T",
    "{grab|take|get|pick up} @O {from|off} @S{,| and} {then |}{drop|put|set|leave|place} it ~T @T",
    "{get|grab} @O {from|off} @S and {bring|take|carry} it {over |}to @T"};
const RawFrom kPeopleFrom[] = {
    {"pick_move_place_to_finish", {std::begin(kPeopleFromDeliver), std::end(kPeopleFromDeliver)}},
    {"move_pick_place_to_finish", {std::begin(kPeopleFromDeliver), std::end(kPeopleFromDeliver)}},
    {"pick_place_to_finish", {std::begin(kPeopleFromDeliver), std::end(kPeopleFromDeliver)}},
    {"move_pick_finish",
     {"{grab|get|fetch|pick up|take} @O {from|off} @S{| for me| and hold on to it| and keep it}",
      "{get|fetch|grab} @O {from|off} @S and {hang on to|hold on to|keep} it"}},
    {"lh_deliver", {std::begin(kPeopleFromDeliver), std::end(kPeopleFromDeliver)}},
};

// A delivery, then a go-to, as people say it: one verb for the delivery and
// "then go to" ("put the book on the bench, then go to the couch").  Used
// with RealiserOptions::then_goto.
const char* const kThenGoto[] = {"{put|place|set|leave} @O ~T @T, #then_goto @D",
                                 "{take|bring|carry|move} @O {to|over to} @T{,| and} #then_goto @D",
                                 "{put|set|leave} @O ~T @T and {then |}#goto @D{| afterwards}"};
const RawFrom kPeopleThenGoto[] = {
    {"move_pick_place_to_move_finish", {std::begin(kThenGoto), std::end(kThenGoto)}},
    {"pick_move_place_to_move_finish", {std::begin(kThenGoto), std::end(kThenGoto)}},
};

// Deliveries as people list them, the verb said once or not at all ("put the
// mug on the shelf, the plate on the table", "the lamp goes on the desk, and
// the vase on the shelf").  Used with RealiserOptions::listed.
const RawFrom kListedFirst[] = {
    {"lh_deliver",
     {"{put|place|set|move|take|bring} @O ~T @T", "@O {goes|belongs|should go|needs to go} ~T @T",
      "I {need|want} @O {put|placed|moved|taken} ~T @T", "{move|take|bring} @O {to|over to} @T"}}};
const RawFrom kListedNext[] = {{"lh_deliver",
                                {"@O ~T @T", "@O ~T @T", "@O {goes|belongs} ~T @T",
                                 "{put|move|take} @O ~T @T", "@O {to|over to} @T"}}};

Grammar::Kind parseKind(const RawKind& r) {
  Grammar::Kind k;
  k.p_full = r.p_full;
  for (auto* s : r.vp) k.vp.push_back(parse(s));
  for (auto* s : r.ger) k.ger.push_back(parse(s));
  for (auto* s : r.full) k.full.push_back(parse(s));
  return k;
}

}  // namespace

const Grammar& grammar() {
  static const Grammar g = [] {
    Grammar g;
    for (const auto& m : kMacros) g.macros.emplace(m.name, parse(m.body));
    for (const auto& r : rawKinds()) {
      std::string kind = r.kind;
      g.kind_names.push_back(kind);
      bool container = kind.find("Open") != std::string::npos;
      if (container) {
        bool pick = kind.find("_pick_") != std::string::npos;
        bool then_move = kind.find("Close_move") != std::string::npos;
        Grammar::Kind k = parseKind(containerKind(pick, then_move));
        auto add = [&k](const auto& table) {
          for (const char* t : table) k.people.push_back(parse(t));
        };
        if (pick)
          then_move ? add(kPeoplePickPlace) : add(kPeoplePick);
        else
          then_move ? add(kPeoplePlaceMove) : add(kPeoplePlace);
        g.kinds.emplace(kind, std::move(k));
      } else {
        Grammar::Kind k = parseKind(r);
        for (const char* d : kDeliverKinds)
          if (kind == d)
            for (const char* t : kPeopleDeliver) k.people.push_back(parse(t));
        g.kinds.emplace(kind, std::move(k));
      }
    }
    // Adds a table of extra templates to the kinds they name.
    auto addTemplates = [&](const auto& table, std::vector<GNode> Grammar::Kind::*member,
                            const char* what) {
      for (const auto& f : table) {
        auto it = g.kinds.find(f.kind);
        if (it == g.kinds.end())
          throw Error(Code::kInternal,
                      fmt::format("realiser: {} templates for unknown kind {}", what, f.kind));
        for (auto* s : f.vp) (it->second.*member).push_back(parse(s));
      }
    };
    addTemplates(kFromTemplates, &Grammar::Kind::from, "from");
    addTemplates(kTerseTemplates, &Grammar::Kind::terse, "terse");
    addTemplates(kPeopleFrom, &Grammar::Kind::people_from, "people from");
    addTemplates(kPeopleThenGoto, &Grammar::Kind::then_goto, "then go-to");
    addTemplates(kListedFirst, &Grammar::Kind::listed_first, "listed");
    addTemplates(kListedNext, &Grammar::Kind::listed_next, "listed");
    for (auto* s : kImperativeFrames) g.imperative.push_back(parse(s));
    g.imperative_help = g.imperative;
    for (auto* s : kHelpFrames) g.imperative_help.push_back(parse(s));
    for (auto* s : kQuestionFrames) g.question.push_back(parse(s));
    for (auto* s : kDeclarativeFrames) g.declarative.push_back(parse(s));
    for (auto* s : kGerundFrames) g.gerund.push_back(parse(s));
    for (auto* s : kLongPreambles) g.preamble.push_back(parse(s));
    g.first = parse("#first");
    g.next = parse("#next");
    g.last = parse("#last");
    return g;
  }();
  return g;
}

}  // namespace sgdb::datagen
