// sgdb._planner: the GRID planner (LibTorch) for Python.  Loaded by
// sgdb.Planner on first use, so that `import sgdb` does not load LibTorch.
// Worlds, stores and episodes are the classes of sgdb._core (pybind11 shares
// registered types between modules).  Every call releases the GIL.
#include <fmt/format.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>

#include <cmath>
#include <map>
#include <mutex>

#include "engine/effects.h"
#include "planner/closed_loop.h"
#include "planner/goal_reader.h"
#include "planner/planner.h"
#include "planner/search.h"
#include "python/bindings.h"

namespace sgdb::python {
namespace {

using engine::Code;
using engine::Error;
using planner::LoopOptions;
using planner::Planner;
using planner::Prediction;

template <class T>
py::array_t<T> array(const std::vector<T>& v, std::vector<py::ssize_t> shape) {
  py::array_t<T> a(shape);
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// Loop options from keyword arguments (the names of LoopOptions' fields).
LoopOptions loopOptions(const py::dict& kw) {
  LoopOptions o;
  for (auto [k, v] : kw) {
    const auto key = py::str(k).cast<std::string>();
    if (key == "max_steps")
      o.max_steps = v.cast<int>();
    else if (key == "mask_infeasible")
      o.mask_infeasible = v.cast<bool>();
    else if (key == "top_objects")
      o.top_objects = v.cast<int>();
    else if (key == "detect_loops")
      o.detect_loops = v.cast<bool>();
    else if (key == "avoid_undo")
      o.avoid_undo = v.cast<bool>();
    else if (key == "place_in_room")
      o.place_in_room = v.cast<bool>();
    else if (key == "avoid_noop")
      o.avoid_noop = v.cast<bool>();
    else if (key == "avoid_revisit")
      o.avoid_revisit = v.cast<bool>();
    else if (key == "split_long")
      o.split_long = v.cast<bool>();
    else if (key == "doubtful_below")
      o.doubtful_below = v.cast<double>();
    else
      throw Error(Code::kInvalidArgument,
                  fmt::format("plan: unknown loop option '{}' (max_steps, mask_infeasible, "
                              "top_objects, detect_loops, avoid_undo, place_in_room, avoid_noop, "
                              "avoid_revisit, split_long, doubtful_below)",
                              key));
  }
  if (o.max_steps < 1) throw Error(Code::kInvalidArgument, "plan: max_steps must be at least 1");
  return o;
}

// Search options from keyword arguments (the names of SearchOptions'
// fields; goal_reader: a reader's path, "none", or absent for the shipped one).
struct SearchCall {
  planner::SearchOptions opt;
  std::string goal_reader;
};
SearchCall searchOptions(const py::dict& kw) {
  SearchCall c;
  planner::SearchOptions& o = c.opt;
  for (auto [k, v] : kw) {
    const auto key = py::str(k).cast<std::string>();
    if (key == "max_steps")
      o.max_steps = v.cast<int>();
    else if (key == "beam")
      o.beam = v.cast<int>();
    else if (key == "expand")
      o.expand = v.cast<int>();
    else if (key == "top_objects")
      o.top_objects = v.cast<int>();
    else if (key == "max_depth")
      o.max_depth = v.cast<int>();
    else if (key == "max_expansions")
      o.max_expansions = v.cast<int>();
    else if (key == "dedup")
      o.dedup = v.cast<bool>();
    else if (key == "unmet_cost")
      o.unmet_cost = v.cast<double>();
    else if (key == "coverage_cost")
      o.coverage_cost = v.cast<double>();
    else if (key == "goal_reader")
      c.goal_reader = v.cast<std::string>();
    else
      throw Error(Code::kInvalidArgument,
                  fmt::format("plan: unknown search option '{}' (max_steps, beam, expand, "
                              "top_objects, max_depth, max_expansions, dedup, unmet_cost, "
                              "coverage_cost, goal_reader; the loop rules need greedy=True)",
                              key));
  }
  for (auto [name, value] : {std::pair{"max_steps", o.max_steps},
                             {"beam", o.beam},
                             {"expand", o.expand},
                             {"top_objects", o.top_objects},
                             {"max_depth", o.max_depth},
                             {"max_expansions", o.max_expansions}})
    if (value < 1)
      throw Error(Code::kInvalidArgument, fmt::format("plan: {} must be at least 1", name));
  return c;
}

// Goal readers by the caller's choice (GoalReader::choose: "" the shipped one,
// "none", or a path), loaded once (a reader is read-only, safe to share).
const planner::GoalReader* goalReader(const std::string& choice) {
  static std::mutex mu;
  static std::map<std::string, std::unique_ptr<planner::GoalReader>> readers;
  std::lock_guard<std::mutex> lock(mu);
  auto it = readers.find(choice);
  if (it == readers.end()) it = readers.emplace(choice, planner::GoalReader::choose(choice)).first;
  return it->second.get();
}

struct StepResult {
  std::optional<engine::Subtask> subtask;  // None: nothing executable
  engine::Subtask network_choice;
  double confidence = 0;  // probability of `subtask` under the network
  bool masked = false;
  engine::StageIndex stage = 0;
};

}  // namespace
}  // namespace sgdb::python

PYBIND11_MODULE(_planner, m) {
  using namespace sgdb;
  using namespace sgdb::python;
  m.doc() = "sgdb's GRID planner (LibTorch); use sgdb.Planner.";
  py::module_::import("sgdb._core");  // the World / Store / Episode classes

  py::class_<Prediction>(m, "Prediction",
                         "One planning step: the decoded subtask and the network's "
                         "distributions (NumPy arrays of log-probabilities).")
      .def_readonly("subtask", &Prediction::subtask,
                    "argmax action with argmax object (floor 0 for finish)")
      .def_property_readonly(
          "action_log_probs",
          [](const Prediction& p) {
            return array(std::vector<float>(p.action_scores.begin(), p.action_scores.end()),
                         {engine::kActionCount});
          },
          "float32[8], indexed like sgdb.ACTIONS")
      .def_property_readonly(
          "object_ids",
          [](const Prediction& p) {
            std::vector<std::int64_t> ids;
            for (auto& [id, lp] : p.object_scores) ids.push_back(id);
            return array(ids, {static_cast<py::ssize_t>(ids.size())});
          },
          "int64[N]: the scene node ids the network scored")
      .def_property_readonly(
          "object_log_probs",
          [](const Prediction& p) {
            std::vector<float> v;
            for (auto& [id, lp] : p.object_scores) v.push_back(lp);
            return array(v, {static_cast<py::ssize_t>(v.size())});
          },
          "float32[N], aligned with object_ids")
      .def("probability", &planner::probabilityOf, py::arg("subtask"),
           "The probability the network gives a subtask (action x object).")
      .def(
          "best_feasible",
          [](const Prediction& p, const engine::World& w, const std::string& profile,
             int top_objects) {
            return planner::bestFeasible(p, w, engine::profile(profile), engine::kActionCount,
                                         top_objects);
          },
          py::arg("world"), py::arg("profile") = "grid", py::arg("top_objects") = 16,
          "The most probable executable subtask in `world` (None when none of the top pairs is).")
      .def("__repr__", [](const Prediction& p) {
        return fmt::format("Prediction('{}', p={:.3f})", p.subtask.str(),
                           planner::probabilityOf(p, p.subtask));
      });

  py::class_<planner::LoopStep>(m, "LoopStep")
      .def_readonly("stage", &planner::LoopStep::stage)
      .def_readonly("subtask", &planner::LoopStep::subtask)
      .def_readonly("network_choice", &planner::LoopStep::network_choice)
      .def_readonly("masked", &planner::LoopStep::masked)
      .def_readonly("undo_avoided", &planner::LoopStep::undo_avoided)
      .def_readonly("moved_first", &planner::LoopStep::moved_first)
      .def_readonly("noop_avoided", &planner::LoopStep::noop_avoided)
      .def_readonly("revisit_avoided", &planner::LoopStep::revisit_avoided)
      .def_readonly("part", &planner::LoopStep::part)
      .def_readonly("confidence", &planner::LoopStep::confidence,
                    "the network's probability of the executed subtask")
      .def_readonly("top_confidence", &planner::LoopStep::top_confidence,
                    "the network's probability of its own first choice")
      .def_readonly("predict_ms", &planner::LoopStep::predict_ms)
      .def_readonly("step_ms", &planner::LoopStep::step_ms)
      .def("__repr__", [](const planner::LoopStep& s) {
        return fmt::format("LoopStep({}, '{}')", s.stage, s.subtask.str());
      });
  py::class_<planner::LoopResult>(m, "LoopResult",
                                  "The closed loop's result: the executed steps, whether the "
                                  "network said finish, why the loop stopped.")
      .def_readonly("steps", &planner::LoopResult::steps)
      .def_property_readonly("subtasks",
                             [](const planner::LoopResult& r) {
                               std::vector<engine::Subtask> s;
                               for (auto& st : r.steps) s.push_back(st.subtask);
                               return s;
                             })
      .def_readonly("finished", &planner::LoopResult::finished)
      .def_property_readonly("stop",
                             [](const planner::LoopResult& r) {
                               return std::string(planner::stopReasonName(r.reason));
                             })
      .def_readonly("detail", &planner::LoopResult::detail)
      .def_readonly("final_stage", &planner::LoopResult::final_stage)
      .def_readonly("masked", &planner::LoopResult::masked,
                    "steps where safe decoding changed the network's first choice")
      .def_readonly("undo_avoided", &planner::LoopResult::undo_avoided)
      .def_readonly("moved_first", &planner::LoopResult::moved_first)
      .def_readonly("noop_avoided", &planner::LoopResult::noop_avoided)
      .def_readonly("revisit_avoided", &planner::LoopResult::revisit_avoided)
      .def_readonly("parts", &planner::LoopResult::parts)
      .def_readonly("untouched", &planner::LoopResult::untouched,
                    "objects the instruction names that no step touched")
      .def_readonly("doubtful", &planner::LoopResult::doubtful,
                    "indices of the steps whose network's first choice had a low probability")
      .def_readonly("total_ms", &planner::LoopResult::total_ms)
      .def_readonly("searches", &planner::LoopResult::searches,
                    "searches run (1 + re-plans); 0 for the greedy loop")
      .def_readonly("expansions", &planner::LoopResult::expansions, "states the searches expanded")
      .def_readonly("goal_met", &planner::LoopResult::goal_met,
                    "whether the episode's goal holds at the end (None: no goal)")
      .def_readonly("goal_unmet", &planner::LoopResult::goal_unmet,
                    "the goal's parts that do not hold at the end")
      .def("to_json", &planner::LoopResult::json, "The same JSON as `sgdb plan --json`.")
      .def("__repr__", [](const planner::LoopResult& r) {
        return fmt::format("LoopResult({} steps, stop={})", r.steps.size(),
                           planner::stopReasonName(r.reason));
      });

  py::class_<StepResult>(m, "StepResult",
                         "The next subtask for a robot that executes steps itself.")
      .def_readonly("subtask", &StepResult::subtask,
                    "The subtask to execute (None: nothing executable)")
      .def_readonly("network_choice", &StepResult::network_choice)
      .def_readonly("confidence", &StepResult::confidence,
                    "The network's probability of `subtask` (action x object)")
      .def_readonly("masked", &StepResult::masked,
                    "True when safe decoding changed the network's first choice")
      .def_readonly("stage", &StepResult::stage, "The stage it was planned at")
      .def_property_readonly("finish",
                             [](const StepResult& s) {
                               return s.subtask && s.subtask->action == engine::Action::kFinish;
                             })
      .def("__repr__", [](const StepResult& s) {
        return fmt::format("StepResult('{}', confidence={:.3f})",
                           s.subtask ? s.subtask->str() : "-", s.confidence);
      });

  py::class_<Planner, std::shared_ptr<Planner>>(m, "Planner")
      .def_static(
          "_load",
          [](const std::string& path, const std::string& encoder_path, int threads,
             std::size_t max_nodes) {
            planner::PlannerOptions o;
            o.model = path;
            o.encoder_path = encoder_path;
            o.threads = threads;
            o.max_nodes = max_nodes;
            py::gil_scoped_release nogil;
            return std::shared_ptr<Planner>(Planner::load(o));
          },
          py::arg("path") = "", py::arg("encoder_path") = "", py::arg("threads") = 0,
          py::arg("max_nodes") = 1000)
      .def_property_readonly("info",
                             [](const Planner& p) {
                               const auto& i = p.info();
                               py::dict d;
                               d["path"] = i.path;
                               d["variant"] = i.variant;
                               d["encoder_id"] = i.encoder_id;
                               d["config"] =
                                   py::module_::import("json").attr("loads")(i.config_json);
                               d["epochs"] = i.epochs;
                               d["val_subtask_acc"] = i.val_subtask_acc;
                               d["max_words"] = i.max_words;
                               return d;
                             })
      .def(
          "predict",
          [](const Planner& p, const engine::World& w, const std::string& instruction) {
            py::gil_scoped_release nogil;
            return p.predict(w, instruction);
          },
          py::arg("world"), py::arg("instruction"),
          "One network step on `world`: a Prediction (the subtask and the action and object "
          "log-probabilities as NumPy arrays).")
      .def(
          "predict_batch",
          [](const Planner& p, const std::vector<std::pair<engine::World, std::string>>& q) {
            std::vector<std::pair<const engine::World*, std::string>> refs;
            for (auto& [w, t] : q) refs.emplace_back(&w, t);
            py::gil_scoped_release nogil;
            return p.predictBatch(refs);
          },
          py::arg("queries"), "predict for a list of (world, instruction), in one batch.")
      .def(
          "featurize",
          [](const Planner& p, const engine::World& w, const std::string& instruction) {
            planner::Features f;
            {
              py::gil_scoped_release nogil;
              f = p.featurize(w, instruction);
            }
            const auto n = static_cast<py::ssize_t>(f.node_ids.size());
            py::dict d;
            d["words"] = array(f.word_tokens, {f.words, f.dim});
            d["instruction"] = array(f.instruction, {f.dim});
            d["robot"] = array(f.robot, {4, f.token_dim});
            d["scene"] = array(f.scene, {n, f.token_dim});
            d["scene_adj"] = array(f.scene_adj, {n, n}).attr("astype")("bool");
            d["node_ids"] = array(f.node_ids, {n});
            return d;
          },
          py::arg("world"), py::arg("instruction"),
          "The network's input as NumPy arrays: words [L, D], instruction [D], robot [4, T], "
          "scene [N, T], scene_adj [N, N] bool, node_ids [N].")
      .def(
          "_plan",
          [](const Planner& p, PyEpisode& e, const std::optional<std::string>& instruction,
             const std::function<void(const planner::LoopStep&)>& on_step, const py::dict& kw) {
            LoopOptions o = loopOptions(kw);
            if (on_step)
              o.on_step = [&on_step](const planner::LoopStep& s) {
                py::gil_scoped_acquire gil;
                on_step(s);
              };
            return withStore(*e.store, [&](storage::Store& st) {
              const std::string text = instruction ? *instruction : st.episode(e.id).instruction;
              return planner::runLoop(st, e.id, p, text, o);
            });
          },
          py::arg("episode"), py::arg("instruction") = py::none(), py::arg("on_step") = nullptr,
          py::arg("options") = py::dict())
      .def(
          "_plan_search",
          [](const Planner& p, PyEpisode& e, const std::optional<std::string>& instruction,
             const std::function<void(const planner::LoopStep&)>& on_step, const py::dict& kw) {
            SearchCall c = searchOptions(kw);
            c.opt.goal_reader = goalReader(c.goal_reader);
            std::function<void(const planner::LoopStep&)> cb;
            if (on_step)
              cb = [&on_step](const planner::LoopStep& s) {
                py::gil_scoped_acquire gil;
                on_step(s);
              };
            return withStore(*e.store, [&](storage::Store& st) {
              const std::string text = instruction ? *instruction : st.episode(e.id).instruction;
              return planner::runSearchLoop(st, e.id, p, text, c.opt, 3, cb);
            });
          },
          py::arg("episode"), py::arg("instruction") = py::none(), py::arg("on_step") = nullptr,
          py::arg("options") = py::dict())
      .def(
          "_plan_step",
          [](const Planner& p, PyEpisode& e, const std::optional<std::string>& instruction,
             bool apply, const py::dict& kw) {
            LoopOptions o = loopOptions(kw);
            return withStore(*e.store, [&](storage::Store& st) {
              const auto info = st.episode(e.id);
              if (info.finished)
                throw Error(
                    Code::kInvalidArgument,
                    fmt::format("episode {} is already finished; start a new episode", e.id));
              const std::string text = instruction ? *instruction : info.instruction;
              const auto& profile = engine::profile(info.profile);
              planner::StepDecoder dec(profile, o);
              dec.resume(st, e.id);
              engine::World w = st.current(e.id);
              Prediction pred = p.predict(w, text);
              auto c = dec.choose(pred, w);
              StepResult r;
              r.subtask = c.subtask;
              r.network_choice = c.network_choice;
              r.masked = c.masked();
              r.stage = info.latest;
              if (c.subtask) r.confidence = planner::probabilityOf(pred, *c.subtask);
              if (apply && c.subtask) st.applySubtask(e.id, *c.subtask);
              return r;
            });
          },
          py::arg("episode"), py::arg("instruction") = py::none(), py::arg("apply") = false,
          py::arg("options") = py::dict())
      .def("_sql_step", [](const Planner& p, const engine::World& w, const std::string& instruction,
                           const std::string& profile) {
        py::gil_scoped_release nogil;
        auto pred = p.predict(w, instruction);
        auto s = planner::bestFeasible(pred, w, engine::profile(profile));
        return (s ? *s : pred.subtask).str();
      });
}
