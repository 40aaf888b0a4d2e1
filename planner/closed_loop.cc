#include "planner/closed_loop.h"

#include <algorithm>

#include <cctype>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/goal.h"
#include "engine/grid_json.h"
#include "engine/replay.h"
#include "planner/text_encoder.h"

namespace sgdb::planner {

using engine::Code;
using engine::Error;
using engine::World;
using Clock = std::chrono::steady_clock;

namespace {

double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

bool undoes(const World& w, const engine::Subtask& s, const engine::EffectProfile& profile,
            const std::string& before) {
  using engine::Action;
  // Opening is never refused: a long task that puts one object into a
  // container and then takes another out closes it and opens it again.
  if (before.empty() || s.action == Action::kMove || s.action == Action::kFinish ||
      s.action == Action::kRevOpen || s.action == Action::kLongOpen)
    return false;
  World after = w;
  try {
    engine::apply(after, s, profile);
  } catch (const Error&) {
    return false;  // not executable: the precondition mask handles it
  }
  return placementKey(after) == before;
}

void reportGoal(const storage::Store& store, storage::EpisodeId ep, LoopResult& r) {
  auto g = store.goal(ep);
  if (!g) return;
  const engine::GoalTest test(g->goal, store.snapshot(ep, g->stage));
  r.goal_unmet.clear();
  for (const auto& u : test.unmet(store.current(ep))) r.goal_unmet.push_back(u.text);
  r.goal_met = r.goal_unmet.empty();
}

std::string_view stopReasonName(StopReason r) {
  switch (r) {
    case StopReason::kFinished:
      return "finished";
    case StopReason::kStepLimit:
      return "step limit";
    case StopReason::kLoop:
      return "loop detected";
    case StopReason::kNoFeasible:
      return "no feasible subtask";
    case StopReason::kRefused:
      return "subtask refused";
  }
  return "?";
}

std::string LoopResult::json() const {
  nlohmann::ordered_json j;
  auto& subs = j["subtasks"] = nlohmann::ordered_json::array();
  for (const auto& s : steps) subs.push_back(s.subtask.str());
  j["finished"] = finished;
  j["stages"] = final_stage + 1;
  j["stop"] = std::string(stopReasonName(reason));
  if (!detail.empty()) j["detail"] = detail;
  j["masked"] = masked;
  j["undo_avoided"] = undo_avoided;
  j["moved_first"] = moved_first;
  j["noop_avoided"] = noop_avoided;
  j["revisit_avoided"] = revisit_avoided;
  if (parts.size() > 1) j["parts"] = parts;
  j["total_ms"] = total_ms;
  auto& conf = j["confidence"] = nlohmann::ordered_json::array();
  for (const auto& s : steps) conf.push_back(std::round(s.confidence * 1000) / 1000);
  j["untouched"] = untouched;
  j["doubtful"] = doubtful;
  if (searches) {
    j["searches"] = searches;
    j["expansions"] = expansions;
  }
  if (goal_met) j["goal"] = {{"met", *goal_met}, {"unmet", goal_unmet}};
  return j.dump();
}

StepDecoder::StepDecoder(const engine::EffectProfile& profile, const LoopOptions& opt)
    : profile_(profile), opt_(opt) {}

void StepDecoder::start(const World& w) {
  before_previous_.clear();
  placement_now_ = opt_.avoid_undo ? placementKey(w) : "";
  leg_.clear();
  if (opt_.avoid_revisit) remember(stateKey(w));
}

void StepDecoder::resume(const storage::Store& store, storage::EpisodeId ep) {
  before_previous_.clear();
  placement_now_.clear();
  leg_.clear();
  if (!opt_.avoid_undo && !opt_.avoid_revisit) return;
  // The two rules look back over the moves since the last non-move subtask (or
  // observation); read a window of recent stages and widen it only while the
  // walk runs off its start, so the cost follows that leg, not the history.
  const engine::StageIndex latest = store.latestStage(ep);
  std::vector<storage::StageInfo> stages;
  for (engine::StageIndex window = 16;; window *= 2) {
    const engine::StageIndex first = latest > window ? latest - window : 0;
    stages = store.stages(ep, first, latest);
    bool ends_inside = first == 0;
    for (std::size_t i = stages.size(); !ends_inside && i-- > 1;) {
      const auto& done = stages[i - 1].subtask;
      ends_inside = stages[i].cause != storage::StageCause::kSubtask || !done ||
                    done->action != engine::Action::kMove;
    }
    if (ends_inside) break;
  }
  const World now = store.snapshot(ep, latest);  // the latest stage, read once for both rules
  if (opt_.avoid_revisit) {
    // Back from the latest stage over the moves that led to it, to the stage
    // after the last non-move subtask (or an observation, or stage 0).
    remember(stateKey(now));
    std::vector<std::string> older;  // newest first
    for (std::size_t i = stages.size(); i-- > 1 && older.size() + 1 < kLegMemory;) {
      if (stages[i].cause != storage::StageCause::kSubtask) break;
      const auto& done = stages[i - 1].subtask;
      if (!done || done->action != engine::Action::kMove) break;
      older.push_back(stateKey(store.snapshot(ep, stages[i - 1].stage)));
    }
    for (auto& k : older) leg_.push_front(std::move(k));
  }
  if (!opt_.avoid_undo) return;
  // The subtask recorded at stage i was executed there and produced stage i+1.
  for (std::size_t i = stages.size(); i-- > 1;) {
    if (stages[i].cause != storage::StageCause::kSubtask) break;  // an observation: no memory
    const auto& done = stages[i - 1].subtask;
    if (!done) break;
    if (done->action == engine::Action::kMove) continue;
    before_previous_ = placementKey(store.snapshot(ep, stages[i - 1].stage));
    break;
  }
  placement_now_ = placementKey(now);
}

void StepDecoder::remember(std::string state) {
  leg_.push_back(std::move(state));
  if (leg_.size() > kLegMemory) leg_.pop_front();
}

void StepDecoder::executed(const engine::Subtask& s, const World& after) {
  if (opt_.avoid_revisit) {
    if (s.action != engine::Action::kMove) leg_.clear();
    remember(stateKey(after));
  }
  if (!opt_.avoid_undo || s.action == engine::Action::kMove) return;
  before_previous_ = std::move(placement_now_);
  placement_now_ = placementKey(after);
}

std::optional<engine::Subtask> StepDecoder::decode(const Prediction& p, const World& w,
                                                   bool allow_finish,
                                                   const std::vector<engine::Subtask>& veto,
                                                   Choice& c,
                                                   std::optional<engine::Subtask>& source) const {
  auto isUndo = [&](const engine::Subtask& s) {
    return opt_.avoid_undo && undoes(w, s, profile_, before_previous_);
  };
  auto vetoed = [&](const engine::Subtask& s) {
    return std::find(veto.begin(), veto.end(), s) != veto.end();
  };
  auto allowed = [&](const engine::Subtask& s) {
    return (allow_finish || s.action != engine::Action::kFinish) && !isUndo(s) && !vetoed(s);
  };
  auto best = bestFeasible(p, w, profile_, engine::kActionCount, opt_.top_objects);
  c.undo_avoided = false;
  c.moved_first = false;
  source.reset();
  if (best) {
    c.undo_avoided = isUndo(*best);
    if (!allowed(*best))
      best = bestFeasible(p, w, profile_, engine::kActionCount, opt_.top_objects, allowed);
  }
  // place_to onto an object in another room: go there first.
  if (best && opt_.place_in_room && placesInOtherRoom(w, *best)) {
    auto go = moveBeforePlace(w, *best, profile_);
    if (go && !vetoed(*go)) {
      source = best;
      best = go;
      c.moved_first = true;
    } else {
      best = bestFeasible(
          p, w, profile_, engine::kActionCount, opt_.top_objects,
          [&](const engine::Subtask& s) { return allowed(s) && !placesInOtherRoom(w, s); });
    }
  }
  return best;
}

StepDecoder::Choice StepDecoder::choose(const Prediction& p, const World& w,
                                        bool allow_finish) const {
  Choice c;
  c.network_choice = p.subtask;
  if (!opt_.mask_infeasible) {
    c.subtask = p.subtask;
    return c;
  }
  // The state after `s`, applied once per candidate for both rules below;
  // nullopt for finish and for a subtask that does not apply.
  auto stateAfter = [&](const engine::Subtask& s) -> std::optional<std::string> {
    if (s.action == engine::Action::kFinish) return std::nullopt;
    World after = w;
    try {
      engine::apply(after, s, profile_);
    } catch (const Error&) {
      return std::nullopt;
    }
    return stateKey(after);
  };
  std::string here;
  std::vector<engine::Subtask> veto;
  std::optional<engine::Subtask> source;
  auto best = decode(p, w, allow_finish, veto, c, source);
  // A few retries: each refuses the pair that changed nothing (and the
  // network's pair a room-rule move replaced).  When every retry changes
  // nothing, the last pair is kept and the loop's detect_loops stops the plan.
  const bool undo_first = c.undo_avoided;
  for (int k = 0; k < 8 && best; ++k) {
    const bool may_go_back = opt_.avoid_revisit && best->action == engine::Action::kMove;
    if (!opt_.avoid_noop && !may_go_back) break;
    const auto key = stateAfter(*best);
    if (!key) break;
    if (here.empty()) here = stateKey(w);
    // No-op: the world exactly as before (moving to where the robot stands).
    // Move back: a move to a state of this leg (avoid_revisit).
    const bool noop = opt_.avoid_noop && *key == here;
    const bool back =
        !noop && may_go_back && std::find(leg_.begin(), leg_.end(), *key) != leg_.end();
    if (!noop && !back) break;
    c.noop_avoided = c.noop_avoided || noop;
    c.revisit_avoided = c.revisit_avoided || back;
    veto.push_back(*best);
    if (source) veto.push_back(*source);
    auto next = decode(p, w, allow_finish, veto, c, source);
    if (!next) break;
    best = next;
  }
  c.undo_avoided = undo_first;  // what the network's best executable pair did
  c.subtask = best;
  return c;
}

LoopResult runLoop(storage::Store& store, storage::EpisodeId ep, const Planner& planner,
                   std::string_view instruction, const LoopOptions& opt) {
  auto t_start = Clock::now();
  LoopResult r;
  storage::EpisodeInfo info = store.episode(ep);
  if (info.finished)
    throw Error(Code::kInvalidArgument,
                fmt::format("episode {} is already finished; start a new episode", ep));
  const engine::EffectProfile& profile = engine::profile(info.profile);
  World w = store.current(ep);
  std::set<std::string> seen{stateKey(w)};
  StepDecoder decoder(profile, opt);
  decoder.resume(store, ep);  // a subtask recorded before this call counts for the undo rule
  r.final_stage = info.latest;
  r.parts = opt.split_long
                ? partsToPlan(splitInstruction(instruction, planner.info().max_words), w.scene)
                : std::vector<std::string>{std::string(instruction)};
  std::size_t part = 0;
  int part_steps = 0;  // subtasks executed for the current part
  // What the instruction names, and what the executed steps touched: the
  // subtask's object and the objects it is in or on (a "from X" source).
  UntouchedObjects untouched(instruction, w.scene);
  for (int step = 0;; ++step) {
    if (step >= opt.max_steps) {
      r.reason = StopReason::kStepLimit;
      r.detail = fmt::format("no finish after {} subtasks", opt.max_steps);
      break;
    }
    auto t0 = Clock::now();
    Prediction p = planner.predict(w, r.parts[part]);
    auto t1 = Clock::now();
    LoopStep ls;
    ls.stage = r.final_stage;
    ls.part = static_cast<int>(part);
    ls.network_choice = p.subtask;
    ls.top_confidence = probabilityOf(p, p.subtask);
    ls.predict_ms = ms(t0, t1);
    // A part of a split instruction that names an object is not done before
    // it has done something: a network answers finish right after a goal is
    // reached, before it has read the next part.
    const bool no_finish =
        r.parts.size() > 1 && part_steps == 0 && namesAnObject(r.parts[part], w.scene);
    StepDecoder::Choice c = decoder.choose(p, w, !no_finish);
    if (!c.subtask) {
      r.reason = StopReason::kNoFeasible;
      r.detail = fmt::format("no executable subtask among the network's top choices at stage {}",
                             r.final_stage);
      break;
    }
    ls.subtask = *c.subtask;
    ls.confidence = probabilityOf(p, ls.subtask);
    untouched.executed(w, ls.subtask);
    ls.undo_avoided = c.undo_avoided;
    ls.moved_first = c.moved_first;
    ls.noop_avoided = c.noop_avoided;
    ls.revisit_avoided = c.revisit_avoided;
    // Finish of a part that is not the last: plan the next part from here.
    if (ls.subtask.action == engine::Action::kFinish && part + 1 < r.parts.size()) {
      ++part;
      part_steps = 0;
      --step;  // no subtask was executed
      continue;
    }
    ls.masked = !(ls.subtask == ls.network_choice);
    try {
      auto ar = store.applySubtask(ep, ls.subtask);
      ls.step_ms = ms(t0, Clock::now());
      r.masked += ls.masked ? 1 : 0;
      ++part_steps;
      r.undo_avoided += ls.undo_avoided ? 1 : 0;
      r.moved_first += ls.moved_first ? 1 : 0;
      r.noop_avoided += ls.noop_avoided ? 1 : 0;
      r.revisit_avoided += ls.revisit_avoided ? 1 : 0;
      if (ls.top_confidence < opt.doubtful_below)
        r.doubtful.push_back(static_cast<int>(r.steps.size()));
      r.steps.push_back(ls);
      if (opt.on_step) opt.on_step(r.steps.back());
      if (ar.finished) {
        r.finished = true;
        r.reason = StopReason::kFinished;
        break;
      }
      r.final_stage = ar.stage;
    } catch (const Error& e) {
      if (e.code() != Code::kPrecondition) throw;
      r.reason = StopReason::kRefused;
      r.detail = e.what();
      break;
    }
    w = store.current(ep);
    decoder.executed(ls.subtask, w);
    if (opt.detect_loops && !seen.insert(stateKey(w)).second) {
      r.reason = StopReason::kLoop;
      r.detail = fmt::format("stage {} repeats an earlier world state", r.final_stage);
      break;
    }
  }
  r.untouched = untouched.remaining();
  reportGoal(store, ep, r);
  r.total_ms = ms(t_start, Clock::now());
  return r;
}

bool placesInOtherRoom(const World& w, const engine::Subtask& s) {
  if (s.action != engine::Action::kPlaceTo) return false;
  const engine::Node& room = w.robot.slot(engine::Slot::kRoom);
  if (room.blank()) return false;
  auto target_room = w.scene.roomOf(s.object);
  if (!target_room) return false;
  const engine::Node* tr = w.scene.findNode(*target_room);
  if (!tr) return false;
  // Uids where both carry one (the store assigns them); room labels otherwise.
  return room.uid != 0 && tr->uid != 0 ? tr->uid != room.uid : tr->label != room.label;
}

std::optional<engine::Subtask> moveBeforePlace(const World& w, const engine::Subtask& s,
                                               const engine::EffectProfile& profile) {
  if (!placesInOtherRoom(w, s)) return std::nullopt;
  engine::Subtask go = engine::makeSubtask(w, engine::Action::kMove, s.object);
  if (!profile.violations(w, go).empty()) return std::nullopt;
  return go;
}

}  // namespace sgdb::planner
