#include "planner/search.h"

#include <optional>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "engine/error.h"
#include "planner/goal_reader.h"
#include "planner/instruction.h"

namespace sgdb::planner {
namespace {

struct Node {
  engine::World world;
  std::vector<engine::Subtask> plan;
  std::vector<double> step_cost;
  double cost = 0;
  double rank = 0;  // cost, plus the unmet goal parts' (or untouched objects') cost
  std::optional<UntouchedObjects> untouched;  // without a goal, with coverage_cost > 0
  std::string key;                            // stateKey(world), with dedup
  int untouchedCount() const { return untouched ? untouched->remainingCount() : 0; }
};

const std::vector<engine::ObjectUid> kNone;

struct Candidate {
  engine::Subtask s;
  double cost = 0;  // -log p
};

// The executable subtasks of prediction `p` in `w`, most probable first, at
// most `n` (finish excluded; the caller scores it).
std::vector<Candidate> candidates(const Prediction& p, const engine::World& w,
                                  const engine::EffectProfile& profile, int n, int top_objects,
                                  double far_place_cost,
                                  const std::vector<engine::ObjectUid>& goal_uids) {
  std::vector<std::pair<engine::NodeId, float>> objs = p.object_scores;
  std::sort(objs.begin(), objs.end(),
            [](const auto& a, const auto& b) { return a.second > b.second; });
  if (static_cast<int>(objs.size()) > top_objects)
    objs.resize(static_cast<std::size_t>(top_objects));
  std::vector<Candidate> all;
  for (int a = 0; a < engine::kActionCount; ++a) {
    if (static_cast<engine::Action>(a) == engine::Action::kFinish) continue;
    for (const auto& [id, lp] : objs) {
      if (!w.scene.hasNode(id)) continue;
      Candidate c{engine::makeSubtask(w, static_cast<engine::Action>(a), id),
                  -(p.action_scores[static_cast<std::size_t>(a)] + lp)};
      if (placesInOtherRoom(w, c.s)) c.cost += far_place_cost;
      all.push_back(std::move(c));
    }
  }
  std::sort(all.begin(), all.end(),
            [](const Candidate& x, const Candidate& y) { return x.cost < y.cost; });
  std::vector<Candidate> out;
  for (auto& c : all) {
    if (static_cast<int>(out.size()) >= n) break;
    if (profile.violations(w, c.s).empty()) out.push_back(std::move(c));
  }
  if (goal_uids.empty()) return out;
  // Every executable subtask on a node the goal names, at the network's cost.
  std::unordered_map<engine::NodeId, float> obj_lp(p.object_scores.begin(), p.object_scores.end());
  for (const auto& node : w.scene.nodes()) {
    if (node.blank() || !node.uid ||
        std::find(goal_uids.begin(), goal_uids.end(), node.uid) == goal_uids.end())
      continue;
    const auto lp = obj_lp.find(node.id);
    const double olp = lp == obj_lp.end() ? -30.0 : lp->second;
    for (int a = 0; a < engine::kActionCount; ++a) {
      if (static_cast<engine::Action>(a) == engine::Action::kFinish) continue;
      Candidate c{engine::makeSubtask(w, static_cast<engine::Action>(a), node.id),
                  -(p.action_scores[static_cast<std::size_t>(a)] + olp)};
      if (std::any_of(out.begin(), out.end(), [&](const Candidate& o) { return o.s == c.s; }))
        continue;
      if (!profile.violations(w, c.s).empty()) continue;
      if (placesInOtherRoom(w, c.s)) c.cost += far_place_cost;
      out.push_back(std::move(c));
    }
  }
  return out;
}

}  // namespace

SearchResult search(const Planner& planner, const engine::World& start,
                    std::string_view instruction, const engine::EffectProfile& profile,
                    const engine::GoalTest* goal, const SearchOptions& opt,
                    const std::vector<engine::ObjectUid>& goal_uids) {
  const auto t0 = std::chrono::steady_clock::now();
  SearchResult res;
  const bool use_goal = goal && opt.goal_test;
  const engine::Subtask finish{engine::Action::kFinish, "floor", engine::kFloorId};
  auto done = [&](SearchResult& r) {
    r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };
  if (use_goal && goal->satisfied(start)) {
    res.found = true;
    res.plan = {finish};
    res.step_cost = {0};
    return done(res);
  }
  std::unordered_set<std::string> seen{stateKey(start)};
  std::vector<Node> beam{{start, {}, {}, 0, 0, std::nullopt, {}}};
  // Without a goal: the objects the instruction names (planner::namedObjects)
  // are what the plan must act on.  A plan that leaves one untouched costs
  // coverage_cost more, and their subtasks are candidates like a goal's.
  const bool coverage = !use_goal && opt.coverage_cost > 0;
  std::vector<engine::ObjectUid> named_uids;
  if (coverage) {
    const auto& named = beam.front().untouched.emplace(instruction, start.scene).named();
    for (const auto& n : start.scene.nodes())
      if (!n.blank() && n.uid != 0 && std::find(named.begin(), named.end(), n.label) != named.end())
        named_uids.push_back(n.uid);
  }
  const std::vector<engine::ObjectUid>& extra_uids = use_goal   ? goal_uids
                                                     : coverage ? named_uids
                                                                : kNone;
  std::optional<Node> best_finished;  // without a goal: the best plan ended by finish
  const std::string text(instruction);
  // With a goal, an instruction longer than the network reads is read a part
  // at a time: each state is scored with the first part that names an object
  // of a goal fact it does not meet yet (the whole text when none does).
  std::vector<std::string> parts;
  std::vector<std::vector<std::string>> part_named;
  if (use_goal) {
    parts = partsToPlan(splitInstruction(instruction, planner.info().max_words), start.scene);
    if (parts.size() > 1)
      for (const auto& pt : parts) part_named.push_back(namedObjects(pt, start.scene));
  }
  auto textFor = [&](const engine::World& w) -> const std::string& {
    if (part_named.empty()) return text;
    std::vector<const std::string*> open;
    for (const auto& u : goal->unmet(w))
      if (u.fact >= 0) {
        open.push_back(&goal->subjectLabel(static_cast<std::size_t>(u.fact)));
        open.push_back(&goal->targetLabel(static_cast<std::size_t>(u.fact)));
      }
    for (std::size_t i = 0; i < parts.size(); ++i)
      for (const auto* l : open)
        if (!l->empty() &&
            std::find(part_named[i].begin(), part_named[i].end(), *l) != part_named[i].end())
          return parts[i];
    return text;
  };
  for (int depth = 0; depth < opt.max_depth && !beam.empty(); ++depth) {
    res.depth = depth + 1;
    std::vector<std::pair<const engine::World*, std::string>> q;
    for (const auto& n : beam) q.emplace_back(&n.world, textFor(n.world));
    const auto preds = planner.predictBatch(q);
    std::vector<Node> next;
    for (std::size_t i = 0; i < beam.size(); ++i) {
      if (res.expansions >= opt.max_expansions) break;
      ++res.expansions;
      const Node& n = beam[i];
      const Prediction& p = preds[i];
      if (!use_goal) {
        const double step = -p.action_scores[static_cast<int>(engine::Action::kFinish)] +
                            opt.coverage_cost * n.untouchedCount();
        if (!best_finished || n.cost + step < best_finished->cost) {
          best_finished = Node{n.world, n.plan, n.step_cost, n.cost + step, n.cost + step, {}, {}};
          best_finished->plan.push_back(finish);
          best_finished->step_cost.push_back(step);
        }
      }
      for (auto& c : candidates(p, n.world, profile, opt.expand, opt.top_objects,
                                opt.far_place_cost, extra_uids)) {
        Node s{n.world, n.plan, n.step_cost, n.cost + c.cost, 0, n.untouched, {}};
        if (s.untouched) s.untouched->executed(n.world, c.s);
        profile.applyUnchecked(s.world, c.s);
        s.plan.push_back(c.s);
        s.step_cost.push_back(c.cost);
        // A state an earlier level kept is not searched again (the earlier path
        // is cheaper, costs only grow); one reached twice in this level keeps
        // its best-ranked path, below.
        if (opt.dedup) {
          s.key = stateKey(s.world);
          if (seen.count(s.key)) continue;
        }
        if (use_goal && goal->satisfied(s.world)) {
          // The cheapest plan to the goal wins: deeper ones are searched while
          // an open state is cheaper than it (costs only grow).
          if (!best_finished || s.cost < best_finished->cost) {
            best_finished = s;
            best_finished->plan.push_back(finish);
            best_finished->step_cost.push_back(0);  // the goal holds: finish is certain
          }
          continue;
        }
        if (use_goal)
          s.rank = s.cost + opt.unmet_cost * goal->unmetCount(s.world);
        else
          s.rank = s.cost + opt.coverage_cost * s.untouchedCount();
        next.push_back(std::move(s));
      }
    }
    std::stable_sort(next.begin(), next.end(),
                     [](const Node& a, const Node& b) { return a.rank < b.rank; });
    if (opt.rank_margin > 0 && !next.empty()) {
      const double cut = next.front().rank + opt.rank_margin;
      next.erase(
          std::find_if(next.begin(), next.end(), [&](const Node& n) { return n.rank > cut; }),
          next.end());
    }
    if (opt.dedup) {
      // Only the states the beam keeps count as seen: a state cut here may be
      // reached again by another path later.
      std::vector<Node> kept;
      std::unordered_set<std::string> level;
      for (auto& n : next) {
        if (static_cast<int>(kept.size()) >= opt.beam) break;
        if (level.insert(n.key).second) kept.push_back(std::move(n));
      }
      for (const auto& k : level) seen.insert(k);
      next = std::move(kept);
    }
    if (static_cast<int>(next.size()) > opt.beam) next.resize(static_cast<std::size_t>(opt.beam));
    // Stop when no open plan can beat the best finished one.
    double open_min = std::numeric_limits<double>::infinity();
    for (const auto& n : next) open_min = std::min(open_min, n.cost);
    if (best_finished && open_min >= best_finished->cost) break;
    beam = std::move(next);
    if (res.expansions >= opt.max_expansions) break;
  }
  if (best_finished) {
    res.found = true;
    res.plan = best_finished->plan;
    res.step_cost = best_finished->step_cost;
    res.cost = best_finished->cost;
  } else if (use_goal && !beam.empty()) {
    for (const auto& u : goal->unmet(beam.front().world)) res.unmet.push_back(u.text);
  }
  return done(res);
}

LoopResult runSearchLoop(storage::Store& store, storage::EpisodeId ep, const Planner& planner,
                         std::string_view instruction, const SearchOptions& opt, int max_replans,
                         const std::function<void(const LoopStep&)>& on_step) {
  using engine::Code;
  using engine::Error;
  const auto t0 = std::chrono::steady_clock::now();
  LoopResult r;
  const storage::EpisodeInfo info = store.episode(ep);
  if (info.finished)
    throw Error(Code::kInvalidArgument,
                fmt::format("episode {} is already finished; start a new episode", ep));
  const engine::EffectProfile& profile = engine::profile(info.profile);
  std::optional<engine::GoalTest> test;
  std::vector<engine::ObjectUid> goal_uids;
  bool read_goal = false;  // the goal was read from the words (a fallback exists)
  if (!store.goal(ep) && opt.goal_reader) {
    const engine::Goal g = opt.goal_reader->read(instruction, store.current(ep));
    if (!g.empty()) {
      store.setGoal(ep, g, info.latest, kGoalReadSource);
      read_goal = true;
    }
  }
  if (auto g = store.goal(ep)) {
    const engine::World ref = store.snapshot(ep, g->stage);
    test.emplace(g->goal, ref);
    auto uid = [&](engine::NodeId id) {
      if (id == engine::kHeldNode) return ref.robot.slot(engine::Slot::kHeld).uid;
      const engine::Node* n = ref.scene.findNode(id);
      return n ? n->uid : engine::ObjectUid{0};
    };
    for (const auto& f : g->goal.facts) {
      if (f.kind == engine::FactKind::kHandEmpty) continue;
      if (f.kind == engine::FactKind::kRoom) {
        // A room is reached by a move to what is in it: its large objects are candidates.
        for (const auto& n : ref.scene.nodes())
          if (!n.blank() && n.uid && n.type == engine::node_type::kLarge &&
              ref.scene.roomOf(n.id) == f.object)
            goal_uids.push_back(n.uid);
        continue;
      }
      if (auto u = uid(f.object)) goal_uids.push_back(u);
      if (f.kind == engine::FactKind::kIn)
        if (auto u = uid(f.target)) goal_uids.push_back(u);
    }
  }
  engine::World w = store.current(ep);
  UntouchedObjects untouched(instruction, w.scene);
  r.final_stage = info.latest;
  // Without a goal, an instruction longer than the network reads is planned a
  // part at a time, as the greedy loop does: each part's plan is executed up to
  // its finish, and only the last part's finish ends the episode.  With a goal
  // the goal test covers the whole instruction.
  r.parts = test ? std::vector<std::string>{std::string(instruction)}
                 : partsToPlan(splitInstruction(instruction, planner.info().max_words), w.scene);
  std::size_t part = 0;
  r.reason = StopReason::kNoFeasible;
  for (int attempt = 0; attempt <= max_replans && !r.finished; ++attempt) {
    SearchResult s =
        search(planner, w, r.parts[part], profile, test ? &*test : nullptr, opt, goal_uids);
    ++r.searches;
    r.expansions += s.expansions;
    if (!s.found && read_goal) {
      // The goal read from the words may be wrong: plan from the words alone.
      read_goal = false;
      test.reset();
      goal_uids.clear();
      r.parts = partsToPlan(splitInstruction(instruction, planner.info().max_words), w.scene);
      part = 0;
      --attempt;
      continue;
    }
    if (!s.found) {
      r.reason = StopReason::kNoFeasible;
      r.detail = s.unmet.empty()
                     ? fmt::format("no plan within the search budget ({} states)", s.expansions)
                     : fmt::format("no plan within the search budget ({} states); still unmet: {}",
                                   s.expansions, fmt::join(s.unmet, "; "));
      break;
    }
    bool refused = false, next_part = false, limited = false;
    for (std::size_t i = 0; i < s.plan.size(); ++i) {
      const engine::Subtask& st = s.plan[i];
      if (st.action == engine::Action::kFinish && part + 1 < r.parts.size()) {
        ++part;  // this part is done: plan the next one from here (not a re-plan)
        next_part = true;
        break;
      }
      if (static_cast<int>(r.steps.size()) >= opt.max_steps) {
        r.reason = StopReason::kStepLimit;
        r.detail = fmt::format("no finish after {} subtasks", opt.max_steps);
        limited = true;
        break;
      }
      LoopStep ls;
      ls.part = static_cast<int>(part);
      ls.stage = r.final_stage;
      ls.subtask = st;
      ls.network_choice = st;
      ls.confidence = ls.top_confidence = std::exp(-s.step_cost[i]);
      try {
        auto ar = store.applySubtask(ep, st);
        untouched.executed(w, st);
        if (ls.confidence < opt.doubtful_below)
          r.doubtful.push_back(static_cast<int>(r.steps.size()));
        r.steps.push_back(ls);
        if (on_step) on_step(r.steps.back());
        if (ar.finished) {
          r.finished = true;
          r.reason = StopReason::kFinished;
          break;
        }
        r.final_stage = ar.stage;
        w = store.current(ep);
      } catch (const Error& e) {
        if (e.code() != Code::kPrecondition) throw;
        r.reason = StopReason::kRefused;
        r.detail = e.what();
        refused = true;
        break;
      }
    }
    if (limited) break;
    if (next_part) {
      --attempt;
      continue;
    }
    if (!refused) break;
  }
  r.untouched = untouched.remaining();
  reportGoal(store, ep, r);
  r.total_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sgdb::planner
