// The planner module's services (cli/planner_module.h): the plan ops of
// `sgdb serve` and plan_step in SQL.  Built into libsgdb_cli_planner.so with
// the planner commands, or into the program itself in a static build.
#include <memory>
#include <mutex>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/planner_module.h"
#include "engine/effects.h"
#include "engine/error.h"
#include "planner/closed_loop.h"
#include "planner/goal_reader.h"
#include "planner/planner.h"
#include "planner/search.h"
#include "storage/store.h"

namespace sgdb::cli {
namespace {

using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;

// A planner loaded on first use and shared by all of serve's sessions.
class SharedPlanner {
 public:
  SharedPlanner(std::string model, std::size_t max_nodes)
      : model_(std::move(model)), max_nodes_(max_nodes) {}
  const planner::Planner& get() {
    std::lock_guard<std::mutex> lock(mu_);
    if (!p_) {
      planner::PlannerOptions po;
      po.model = model_;
      po.threads = 1;
      po.max_nodes = max_nodes_;
      p_ = planner::Planner::load(po);
    }
    return *p_;
  }
  // The shipped goal reader (planner/goal_reader.h), loaded on first use;
  // null where none is installed (the search then plans without a goal).
  const planner::GoalReader* reader() {
    std::lock_guard<std::mutex> lock(mu_);
    if (!reader_loaded_) {
      reader_loaded_ = true;
      reader_ = planner::GoalReader::choose("");
    }
    return reader_.get();
  }

 private:
  std::string model_;
  std::size_t max_nodes_;
  std::mutex mu_;
  std::unique_ptr<planner::Planner> p_;
  bool reader_loaded_ = false;
  std::unique_ptr<planner::GoalReader> reader_;
};

// serve's plan ops: the search loop or the greedy loop (plan), or one step of the loop's safe
// decoding (plan_step), its undo memory taken from the episode's recorded history.
query::PlanHandler serveHandler(const std::string& model, std::size_t max_nodes) {
  auto shared = std::make_shared<SharedPlanner>(model, max_nodes);
  return [shared](storage::Store& store, const query::PlanCall& call) -> std::string {
    const auto& info = call.info;
    const std::string& text = call.instruction;
    const auto& p = shared->get();
    if (call.loop && call.search) {
      planner::SearchOptions so;
      so.max_steps = call.max_steps;
      so.goal_reader = shared->reader();
      auto out = json::parse(planner::runSearchLoop(store, call.episode, p, text, so).json());
      // The goal read from the words, when the search read one (labels beside the ids).
      if (const auto g = store.goal(call.episode); g && g->source == planner::kGoalReadSource) {
        const engine::World ref = store.snapshot(call.episode, g->stage);
        out["goal_read"] = json::parse(g->goal.toJson(&ref));
      }
      return out.dump();
    }
    if (call.loop) {
      planner::LoopOptions lo;
      lo.max_steps = call.max_steps;
      return planner::runLoop(store, call.episode, p, text, lo).json();
    }
    if (info.finished)
      throw Error(Code::kInvalidArgument, fmt::format("episode {} is finished", call.episode));
    auto w = store.current(call.episode);
    planner::StepDecoder decoder(engine::profile(info.profile));
    decoder.resume(store, call.episode);
    auto c = decoder.choose(p.predict(w, text), w);
    if (!c.subtask)
      throw Error(Code::kPrecondition, "no executable subtask among the network's choices");
    return json{{"stage", info.latest},
                {"subtask", c.subtask->str()},
                {"network_choice", c.network_choice.str()},
                {"masked", c.masked()},
                {"undo_avoided", c.undo_avoided},
                {"noop_avoided", c.noop_avoided},
                {"revisit_avoided", c.revisit_avoided},
                {"moved_first", c.moved_first}}
        .dump();
  };
}

// plan_step in SQL: the shipped default model, loaded on the first call; the
// step is the most probable executable subtask (planner::bestFeasible), else
// the argmax.
std::string planStep(const query::PlanRequest& r) {
  static std::mutex m;
  static std::unique_ptr<planner::Planner> p;
  static std::string load_error;
  {
    std::lock_guard<std::mutex> lock(m);
    if (!p && load_error.empty()) {
      try {
        p = planner::Planner::load(planner::PlannerOptions{});
      } catch (const engine::Error& e) {
        load_error = e.what();
      }
    }
  }
  if (!p) throw Error(Code::kModel, "cannot load the planner: " + load_error);
  planner::Prediction pred = p->predict(*r.world, r.instruction);
  auto s = planner::bestFeasible(pred, *r.world, engine::profile(r.profile));
  return (s ? *s : pred.subtask).str();
}

const PlannerServices kServices{&serveHandler, &planStep};

}  // namespace
}  // namespace sgdb::cli

extern "C" const sgdb::cli::PlannerServices* sgdb_cli_planner_services() {
  return &sgdb::cli::kServices;
}
