// Closed-loop planning commands:
//   sgdb plan --db F --episode E "INSTRUCTION"            plan on a stored episode
//   sgdb plan --db F --scene NAME [--near ID] "INSTRUCTION"  new episode on a stored scene
//   sgdb plan --scene-graph SG.json --robot RG.json [--json] "INSTRUCTION"
// --goal JSON|@FILE stores the episode's goal (engine/goal.h, over the node ids
// of the stage planning starts from); the result then says whether it was met.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/loop_flags.h"
#include "cli/planner_module.h"
#include "cli/registry.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "engine/goal.h"
#include "engine/grid_json.h"
#include "planner/closed_loop.h"
#include "planner/goal_reader.h"
#include "planner/planner.h"
#include "planner/search.h"
#include "planner/sqlite_embedding_store.h"
#include "storage/store.h"

namespace sgdb::cli {
namespace {

namespace fs = std::filesystem;
using engine::Code;
using engine::Error;

void setupPlan(CLI::App& app) {
  struct O {
    std::string db, scene, scene_graph, robot, instruction, model, profile = "grid", goal;
    std::optional<std::int64_t> episode, near, holding;
    bool json = false, quiet = false, search = false, greedy = false;
    planner::LoopOptions loop;          // --max-steps, --no-mask, --allow-undo, ... (addLoopFlags)
    planner::SearchOptions search_opt;  // --search: --beam, --expand, --max-expansions
    std::string goal_reader;            // --goal-reader
  };
  auto o = std::make_shared<O>();
  auto* sub = app.add_subcommand("plan", plannerCommandHelp("plan"));
  sub->add_option("INSTRUCTION", o->instruction, "what the robot should do")->required();
  sub->add_option("--db", o->db, "database file (default: a temporary in-memory one)");
  sub->add_option("--episode", o->episode, "continue this episode");
  sub->add_option("--scene", o->scene, "start a new episode on this stored scene (name or id)");
  sub->add_option("--near", o->near, "with --scene: node the robot starts near");
  sub->add_option("--holding", o->holding, "with --scene: node the robot starts holding");
  sub->add_option("--scene-graph", o->scene_graph, "scene graph JSON (no database needed)");
  sub->add_option("--robot", o->robot, "robot graph JSON for --scene-graph");
  sub->add_option("--model", o->model, "planner checkpoint (default: the shipped model)");
  sub->add_option("--profile", o->profile, "effect profile for a new episode")
      ->capture_default_str();
  sub->add_option("--goal", o->goal,
                  "the goal as JSON, or @FILE (engine/goal.h facts over the node ids of the stage "
                  "planning starts from): stored with the episode (SQL: goal_of(episode)); the "
                  "result says whether it was met");
  auto* search_flag = sub->add_flag(
      "--search", o->search,
      "the default: plan by search over snapshots (planner/search.h: beam search on the "
      "network's probabilities, repeated states pruned, toward the episode's goal when it has "
      "one, else toward the goal read from the words (--goal-reader); the greedy loop's rules are "
      "not used)");
  sub->add_flag("--greedy", o->greedy,
                "plan with the greedy loop instead: one network step at a time, held on course by "
                "the loop rules (--allow-undo, --allow-revisit, --allow-noop, --place-anywhere "
                "switch them off; they act on this loop only)")
      ->excludes(search_flag);
  addSearchFlags(*sub, o->search_opt);
  addGoalReaderFlag(*sub, o->goal_reader);
  addLoopFlags(*sub, o->loop);
  sub->add_flag("--json", o->json, "print one JSON object");
  sub->add_flag("--quiet", o->quiet, "do not print each step");
  sub->callback([o] {
    // A plan needs a stored scene: a missing --db file is an error, not a new
    // empty database left behind.
    storage::Options so = cli::storeOptions();
    so.create_if_missing = o->db.empty();
    std::unique_ptr<storage::Store> store =
        storage::Store::open(o->db.empty() ? ":memory:" : o->db, so);
    planner::PlannerOptions po;
    po.model = o->model;
    po.threads = 1;
    // Text encodings are kept in the database (keyed by encoder id + text hash).
    if (!o->db.empty())
      po.embedding_store = std::make_shared<planner::SqliteEmbeddingStore>(*store);
    auto planner = planner::Planner::load(po);
    std::string goal_text = o->goal;
    if (!goal_text.empty() && goal_text[0] == '@')
      goal_text = engine::grid::readFile(goal_text.substr(1));
    std::optional<engine::Goal> new_goal;  // checked before anything is written
    storage::EpisodeId ep = 0;
    auto txn = store->beginWrite();  // the new episode and its goal, or neither
    if (o->episode) {
      ep = *o->episode;
      store->episode(ep);  // throws kNotFound
      const engine::World now = store->current(ep);
      if (!goal_text.empty()) new_goal = engine::Goal::fromJson(goal_text, &now);
    } else {
      storage::NewEpisode ne;
      ne.instruction = o->instruction;
      ne.origin = "plan";
      ne.profile = o->profile;
      engine::World w0;
      if (!o->scene_graph.empty()) {
        w0.scene = engine::grid::readSceneGraph(o->scene_graph);
        if (!o->robot.empty()) w0.robot = engine::grid::readRobotGraph(o->robot);
        std::string name = fs::path(o->scene_graph).stem().string();
        for (int i = 2; store->findScene(name); ++i)
          name = fmt::format("{}-{}", fs::path(o->scene_graph).stem().string(), i);
        // The given scene graph is this episode's blueprint (its stage 0).
        ne.scene = store->createScene(name, w0.scene);
        w0.scene = store->blueprint(ne.scene);
      } else if (!o->scene.empty()) {
        auto sc = store->findScene(o->scene);
        if (!sc && o->scene.find_first_not_of("0123456789") == std::string::npos &&
            store->hasScene(std::stoll(o->scene)))
          sc = std::stoll(o->scene);
        if (!sc) throw Error(Code::kNotFound, fmt::format("no scene '{}'", o->scene));
        ne.scene = *sc;
        w0 = engine::startWorld(store->blueprint(*sc), o->near, o->holding);
      } else {
        throw Error(Code::kInvalidArgument,
                    "say where to plan: --episode E, --scene NAME, or --scene-graph SG.json");
      }
      if (!goal_text.empty()) new_goal = engine::Goal::fromJson(goal_text, &w0);
      ep = store->createEpisode(ne, w0);
    }
    if (new_goal) store->setGoal(ep, *new_goal, std::nullopt, "caller");
    txn.commit();
    const auto goal = store->goal(ep);
    if (goal && !o->json) {
      const engine::World ref = store->snapshot(ep, goal->stage);
      fmt::print("goal ({}, stage {}): {}\n", goal->source, goal->stage, goal->goal.str(ref));
    }
    planner::LoopOptions lo = o->loop;
    if (!o->json && !o->quiet)
      lo.on_step = [](const planner::LoopStep& s) {
        std::string why;  // which loop rule changed the network's choice
        if (s.undo_avoided) why += "; refused an undo";
        if (s.noop_avoided) why += "; refused a subtask that changes nothing";
        if (s.revisit_avoided) why += "; refused a move back";
        if (s.moved_first) why += "; in another room: went there first";
        fmt::print("  stage {:>2}: {:<32} p={:.2f}{}{}  ({:.1f} ms)\n", s.stage, s.subtask.str(),
                   s.confidence, s.part ? fmt::format(" [part {}]", s.part + 1) : "",
                   s.masked ? fmt::format(" [network said: {} p={:.2f}{}]", s.network_choice.str(),
                                          s.top_confidence, why)
                            : "",
                   s.step_ms);
      };
    if (!o->json) {
      fmt::print("episode {}: \"{}\"\n", ep, o->instruction);
      if (lo.split_long) {
        const auto split = planner::splitInstruction(o->instruction, planner->info().max_words);
        if (split.size() > 1) {
          // As runLoop plans them: parts that name no object dropped or joined.
          const auto parts = planner::partsToPlan(split, store->current(ep).scene);
          fmt::print("  longer than the model reads ({} tokens): planned in {} part(s){}\n",
                     planner->info().max_words, parts.size(),
                     parts.size() == split.size()
                         ? ""
                         : fmt::format(" (of {}; those naming no object dropped or joined)",
                                       split.size()));
          for (std::size_t i = 0; i < parts.size(); ++i)
            fmt::print("    part {}: {}\n", i + 1, parts[i]);
        }
      }
    }
    planner::SearchOptions search = o->search_opt;
    search.max_steps = lo.max_steps;
    const bool use_search = !o->greedy;
    const auto reader = use_search ? useGoalReader(o->goal_reader, search) : nullptr;
    auto r = use_search ? planner::runSearchLoop(*store, ep, *planner, o->instruction, search, 3,
                                                 lo.on_step)
                        : planner::runLoop(*store, ep, *planner, o->instruction, lo);
    const auto stored = store->goal(ep);
    const bool read = stored && stored->source == planner::kGoalReadSource;
    if (o->json) {
      // With a goal: "goal": {"met", "unmet"}; with one read from the words, also
      // "goal_read": its facts (engine::Goal::toJson, labels beside the ids).
      auto j = nlohmann::ordered_json::parse(r.json());
      if (read) {
        const auto ref = store->snapshot(ep, stored->stage);
        j["goal_read"] = nlohmann::ordered_json::parse(stored->goal.toJson(&ref));
      }
      std::cout << j.dump() << "\n";
    } else {
      if (read)
        fmt::print("goal read from the words: {}\n",
                   stored->goal.str(store->snapshot(ep, stored->stage)));
      std::string masking;
      if (r.masked) {
        masking = fmt::format("; masking changed {} choice(s)", r.masked);
        if (r.undo_avoided) masking += fmt::format(", {} of them refusing an undo", r.undo_avoided);
        if (r.noop_avoided)
          masking += fmt::format(", {} refusing a subtask that changes nothing", r.noop_avoided);
        if (r.revisit_avoided)
          masking += fmt::format(", {} refusing a move back", r.revisit_avoided);
        if (r.moved_first)
          masking += fmt::format(", {} going to another room before placing", r.moved_first);
      }
      fmt::print("{} after {} subtask(s), {} stage(s), {:.1f} ms{}{}\n",
                 !r.finished   ? "stopped"
                 : !r.searches ? "finished (the network said finish)"
                 : r.goal_met  ? "finished (the search reached the goal)"
                               : "finished (the search's best plan ends in the network's finish)",
                 r.steps.size(), r.final_stage + 1, r.total_ms, masking,
                 r.detail.empty() ? "" : "; " + r.detail);
      if (!r.untouched.empty())
        fmt::print(
            "warning: the instruction names {}, which no step touched: the plan may have "
            "skipped part of the task\n",
            fmt::join(r.untouched, ", "));
      if (!r.doubtful.empty()) {
        std::vector<std::string> at;
        for (int i : r.doubtful) at.push_back(fmt::format("{}", r.steps[i].stage));
        fmt::print(
            "warning: the network was unsure at stage {} (its first choice below {:.0f} %)\n",
            fmt::join(at, ", "), 100 * lo.doubtful_below);
      }
    }
    if (r.goal_met && !o->json) {
      if (*r.goal_met)
        fmt::print("goal met\n");
      else
        fmt::print("goal not met: {}\n", fmt::join(r.goal_unmet, "; "));
    }
    if (!r.finished || (r.goal_met && !*r.goal_met)) cli::setExitCode(1);
  });
}

void setupAll(CLI::App& app) { setupPlan(app); }

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(plan, sgdb::cli::setupAll)
