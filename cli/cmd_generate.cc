// sgdb generate --out DIR [--objects N] [--scenes K] [--tasks-per-scene T] [--seed S]
//               [--rooms R] [--unseen-from DIR[,DIR...] [--unseen-vocabulary]] [--long-horizon]
//               [--task-types a,b,...] [--respect-closure] [--from-source P] [--label-only P]
//               [--force]
//               [--quiet]
//               [--db FILE]
// sgdb dataset-stats DIR... [--json | --markdown]
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/progress.h"
#include "cli/registry.h"
#include "datagen/dataset_stats.h"
#include "datagen/generator.h"
#include "engine/error.h"
#include "storage/grid_io.h"
#include "storage/store.h"

namespace sgdb::cli {
namespace {

struct GenerateArgs {
  datagen::GeneratorOptions o;
  std::string out;
  std::string unseen_from;
  std::string task_types;
  std::string db;
  bool quiet = false;
};

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    auto b = item.find_first_not_of(" \t");
    auto e = item.find_last_not_of(" \t");
    if (b == std::string::npos) continue;
    out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

void runGenerate(GenerateArgs& a) {
  a.o.out = a.out;
  for (const auto& dir : splitList(a.unseen_from)) a.o.unseen_from.emplace_back(dir);
  a.o.tasks.task_types = splitList(a.task_types);
  Progress bar("generate", "tasks", a.quiet);
  auto rep = datagen::generateDataset(a.o, [&](std::int64_t d, std::int64_t t) { bar(d, t); });
  fmt::print(
      "generated {} scene{} ({} objects each), {} tasks, {} subtasks, {} files in {} "
      "({:.1f} s, {:.0f} tasks/s)\n",
      rep.scenes, rep.scenes == 1 ? "" : "s", a.o.scene.objects, rep.tasks, rep.subtasks, rep.files,
      a.out, rep.seconds, rep.seconds > 0 ? rep.tasks / rep.seconds : 0.0);
  if (!a.unseen_from.empty())
    fmt::print("unseen layouts: {} scene draws rejected for a layout of {}\n",
               rep.layout_rejections, a.unseen_from);
  if (!a.db.empty()) {
    // Straight into a database: the store's GRID import (one transaction).
    auto store = storage::Store::open(a.db, cli::storeOptions());
    storage::ImportOptions io;
    Progress ibar("import", "files", a.quiet);
    io.progress = [&](std::size_t d, std::size_t t) {
      ibar(static_cast<std::int64_t>(d), static_cast<std::int64_t>(t));
    };
    auto ir = storage::importGrid(*store, a.out, io);
    fmt::print("imported {} scene{}, {} tasks, {} stages into {}\n", ir.scenes,
               ir.scenes == 1 ? "" : "s", ir.tasks, ir.stages, a.db);
  }
}

void setupGenerate(CLI::App& app) {
  auto a = std::make_shared<GenerateArgs>();
  auto* sub = app.add_subcommand(
      "generate",
      "generate random GRID-style scenes, tasks with ground truth and instructions in the GRID "
      "layout");
  sub->add_option("--out", a->out, "output directory (required)");
  sub->add_option("--objects", a->o.scene.objects,
                  "large + small objects per scene (30-70 as in the paper; up to 5000)")
      ->capture_default_str();
  sub->add_option("--rooms", a->o.scene.rooms, "rooms per scene (0 = from --objects)")
      ->capture_default_str();
  sub->add_option("--scenes", a->o.scenes, "number of scenes")->capture_default_str();
  sub->add_option("--tasks-per-scene", a->o.tasks_per_scene, "tasks per scene")
      ->capture_default_str();
  sub->add_option("--seed", a->o.seed, "seed (same seed, same bytes)")->capture_default_str();
  sub->add_option("--first-scene", a->o.first_scene, "number of the first scene")
      ->capture_default_str();
  sub->add_option("--unseen-from", a->unseen_from,
                  "training set(s), comma-separated, whose scene and room layouts must not occur");
  sub->add_flag("--unseen-vocabulary", a->o.scene.unseen_vocabulary,
                "use only object labels that do not occur in --unseen-from (or, without it, the "
                "held-out vocabulary)");
  // A share of the data, in [0, 1], its default shown.
  auto share = [sub](const char* name, double& field, const char* help) {
    sub->add_option(name, field, help)->check(CLI::Range(0.0, 1.0))->capture_default_str();
  };
  share("--from-source", a->o.tasks.realiser.from_source,
        "share of the pick tasks whose instruction names where the object lies "
        "(\"take the teacup from the dining table to ...\"); > 0 also adds \"Please "
        "help me ...\" wordings");
  share("--label-only", a->o.tasks.realiser.label_only,
        "share of the object references that drop the colour when the label alone "
        "names one object (\"the umbrella\" rather than \"the yellow umbrella\"); "
        "the same seed gives the same tasks whatever this share");
  share("--start-near", a->o.tasks.start_near,
        "share of the tasks GRID starts near nothing that start near a random large "
        "object instead (GRID never does, and a network can learn \"near a large "
        "object, hand empty\" = done)");
  share("--start-away", a->o.tasks.start_away,
        "share of the tasks GRID starts near the object to pick (hand empty) that "
        "start near an unrelated large object instead, with a leading move (GRID's "
        "deliveries never start that way)");
  share("--look-alikes", a->o.scene.look_alikes,
        "share of the large objects that copy the label and colour of one in another "
        "room, so that only the room tells them apart");
  share("--workplace", a->o.scene.workplace,
        "share of the scenes drawn from the workplace vocabulary (laboratory, "
        "office, meeting room ...; tables, workbenches, paper cups) instead of the "
        "home one");
  share("--no-colors", a->o.scene.no_colors,
        "share of the scenes with no colours at all (as perception output and house "
        "annotations often are): objects told apart by label, room and container");
  share("--repeat-rooms", a->o.scene.repeat_rooms,
        "chance that a room type may occur again in the same scene (two bathrooms, "
        "three bedrooms)");
  share("--go-to", a->o.tasks.go_to,
        "share of the tasks that are go-to tasks (\"go to the couch\": one move, then "
        "finish; GRID has none)");
  share("--go-to-small", a->o.tasks.go_to_small,
        "share of the go-to tasks whose target is a small object (\"walk over to the "
        "candlestick\")");
  share("--leave-open", a->o.tasks.leave_open,
        "share of the tasks that open a closed container and leave it open (\"open the "
        "wardrobe and leave it open\"; not with --long-horizon)");
  share("--same-label-target", a->o.tasks.same_label_target,
        "share of the deliveries whose target has the label of what the object lies on "
        "(\"take the lamp by the table in the study to the table in the hall\")");
  share("--size-words", a->o.tasks.realiser.size_words,
        "share of the object expressions with a size word (\"the big table\"; it "
        "tells nothing apart)");
  share("--listed", a->o.tasks.realiser.listed,
        "share of the long tasks of deliveries only said as a list, the verb once or "
        "not at all (\"put the mug on the shelf, the plate on the table\")");
  share("--typos", a->o.tasks.realiser.typo,
        "share of the instructions with a one-letter typing slip in one word");
  share("--relative-clauses", a->o.tasks.realiser.relative,
        "share of the room or container qualifiers written as a relative clause "
        "(\"the cup that is on the desk\")");
  share("--nearness", a->o.tasks.realiser.nearness,
        "share of the small objects' support qualifiers said as nearness (\"the lamp "
        "by the desk\" for \"the lamp on the desk\")");
  share("--terse", a->o.tasks.realiser.terse,
        "share of the one-goal instructions written tersely (\"Mug to the sofa.\", "
        "\"Washstand.\")");
  share("--people-frames", a->o.tasks.realiser.people,
        "share of the one-goal container instructions said goal first, the closing "
        "after (\"put the mug in the drawer and close it\"), and of the "
        "pick-and-place ones said with one verb (\"put the book on the bench\")");
  share("--people-from", a->o.tasks.realiser.people_from,
        "share of the instructions naming where the object lies said with one verb "
        "(\"put the book from the shelf on the bench\")");
  share("--then-go-to", a->o.tasks.realiser.then_goto,
        "share of the deliveries ending with a go-to said with one verb and \"then go "
        "to\" (\"put the book on the bench, then go to the couch\")");
  share("--extra-room", a->o.tasks.realiser.extra_room,
        "chance of naming an object's room although its label (and colour) is unique");
  share("--extra-container", a->o.tasks.realiser.extra_container,
        "chance of naming what a small object lies on or in although it is unique");
  sub->add_flag("--long-horizon", a->o.tasks.long_horizon,
                "long-horizon tasks: 2-4 goals across >= 3 rooms, >= 12 subtasks");
  sub->add_option("--min-goals", a->o.tasks.min_goals, "long-horizon: fewest goals")
      ->capture_default_str();
  sub->add_option("--max-goals", a->o.tasks.max_goals, "long-horizon: most goals")
      ->capture_default_str();
  sub->add_option("--min-rooms", a->o.tasks.min_rooms, "long-horizon: fewest rooms the goals span")
      ->capture_default_str();
  sub->add_option("--min-subtasks", a->o.tasks.min_subtasks, "long-horizon: fewest subtasks")
      ->capture_default_str();
  sub->add_option("--task-types", a->task_types,
                  "comma-separated GRID task types (default: all 17 in GRID's proportions)");
  sub->add_flag("--respect-closure", a->o.tasks.respect_closure,
                "never pick from or place into a closed container without opening it (GRID "
                "does; tasks then pass the strict profile)");
  sub->add_flag("--force", a->o.force, "replace a GRID dataset already in --out");
  sub->add_option("--db", a->db, "also import the generated dataset into this database");
  sub->add_flag("--quiet", a->quiet, "no progress bar");
  sub->callback([a] { runGenerate(*a); });
}

// ---- dataset-stats -------------------------------------------------------------

struct StatsArgs {
  std::vector<std::string> dirs;
  bool json = false;
  bool markdown = false;
};

nlohmann::ordered_json statsJson(const datagen::DatasetStats& s) {
  nlohmann::ordered_json j;
  j["scenes"] = s.scenes;
  j["tasks"] = s.tasks;
  j["subtasks"] = s.subtasks;
  j["stages"] = s.subtasks;
  j["mean_subtasks"] = s.mean_subtasks;
  j["per_action"] = s.per_action;
  j["per_type"] = s.per_type;
  nlohmann::ordered_json len = nlohmann::ordered_json::object();
  for (auto [k, v] : s.per_length) len[std::to_string(k)] = v;
  j["per_length"] = len;
  j["distinct_instructions"] = s.distinct_instructions;
  j["word_types"] = s.word_types;
  j["words"] = s.words;
  j["mean_words"] = s.mean_words;
  j["objects"] = {{"min", s.min_objects}, {"max", s.max_objects}, {"mean", s.mean_objects}};
  j["mean_rooms"] = s.mean_rooms;
  j["object_labels"] = s.object_labels;
  return j;
}

std::string shortName(const std::string& dir) {
  std::filesystem::path p(dir);
  while (!p.empty() && p.filename().empty()) p = p.parent_path();
  std::string n = p.filename().string();
  return n.empty() ? dir : n;
}

void runStats(const StatsArgs& a) {
  std::vector<std::pair<std::string, datagen::DatasetStats>> sets;
  for (const auto& d : a.dirs) sets.emplace_back(d, datagen::datasetStats(d));
  if (a.json) {
    nlohmann::ordered_json j;
    for (auto& [name, s] : sets) j[name] = statsJson(s);
    std::cout << j.dump(2) << "\n";
    return;
  }
  // Rows: label + one cell per dataset.
  std::vector<std::pair<std::string, std::vector<std::string>>> rows;
  auto row = [&](const std::string& label, auto get) {
    std::vector<std::string> cells;
    for (auto& [n, s] : sets) cells.push_back(get(s));
    rows.emplace_back(label, std::move(cells));
  };
  auto num = [](auto v) { return fmt::format("{}", v); };
  auto fix = [](double v) { return fmt::format("{:.2f}", v); };
  row("dataset", [&](const datagen::DatasetStats& s) {
    for (auto& [n, t] : sets)
      if (&t == &s) return shortName(n);
    return std::string();
  });
  row("scenes", [&](const auto& s) { return num(s.scenes); });
  row("objects per scene", [&](const auto& s) {
    return s.min_objects == s.max_objects ? num(s.min_objects)
                                          : fmt::format("{}-{}", s.min_objects, s.max_objects);
  });
  row("rooms per scene (mean)", [&](const auto& s) { return fix(s.mean_rooms); });
  row("distinct object labels", [&](const auto& s) { return num(s.object_labels); });
  row("tasks", [&](const auto& s) { return num(s.tasks); });
  row("subtasks (= stages)", [&](const auto& s) { return num(s.subtasks); });
  row("subtasks per task (mean)", [&](const auto& s) { return fix(s.mean_subtasks); });
  std::set<std::string> types;
  std::set<int> lengths;
  for (auto& [n, s] : sets) {
    for (auto& [k, v] : s.per_type) types.insert(k);
    for (auto& [k, v] : s.per_length) lengths.insert(k);
  }
  for (const char* act :
       {"move", "pick", "place_to", "RevOpen", "RevClose", "LongOpen", "LongClose", "finish"})
    row(std::string("  ") + act, [&](const auto& s) {
      auto it = s.per_action.find(act);
      return num(it == s.per_action.end() ? 0 : it->second);
    });
  row("distinct instructions", [&](const auto& s) { return num(s.distinct_instructions); });
  row("word types", [&](const auto& s) { return num(s.word_types); });
  row("words per instruction (mean)", [&](const auto& s) { return fix(s.mean_words); });
  rows.emplace_back("tasks per length (subtasks incl. finish)", std::vector<std::string>());
  for (int len : lengths)
    row("  " + std::to_string(len), [&](const auto& s) {
      auto it = s.per_length.find(len);
      return num(it == s.per_length.end() ? 0 : it->second);
    });
  // Long-horizon types are action sequences of their own: list GRID-length ones.
  rows.emplace_back("tasks per type", std::vector<std::string>());
  std::int64_t other = 0;
  for (const auto& t : types) {
    bool grid_type = false;
    for (const auto& k : datagen::gridTaskTypes()) grid_type = grid_type || k.name == t;
    if (!grid_type) {
      ++other;
      continue;
    }
    row("  " + t, [&](const auto& s) {
      auto it = s.per_type.find(t);
      return num(it == s.per_type.end() ? 0 : it->second);
    });
  }
  if (other)
    row("  other types (long-horizon action sequences)", [&](const auto& s) {
      std::int64_t c = 0;
      for (auto& [k, v] : s.per_type) {
        bool grid_type = false;
        for (const auto& g : datagen::gridTaskTypes()) grid_type = grid_type || g.name == k;
        if (!grid_type) c += v;
      }
      return num(c);
    });
  if (a.markdown) {
    auto line = [&](const std::string& label, const std::vector<std::string>& cells) {
      std::string l = "| " + label;
      for (std::size_t i = 0; i < sets.size(); ++i)
        l += " | " + (i < cells.size() ? cells[i] : std::string());
      return l + " |";
    };
    fmt::print("{}\n", line(rows[0].first, rows[0].second));
    std::string sep = "|---";
    for (std::size_t i = 0; i < sets.size(); ++i) sep += "|---:";
    fmt::print("{}|\n", sep);
    for (std::size_t r = 1; r < rows.size(); ++r) {
      std::string label = rows[r].first;
      if (rows[r].second.empty())
        label = "**" + label + "**";
      else if (label.rfind("  ", 0) == 0)
        label = "&nbsp;&nbsp;" + label.substr(2);
      fmt::print("{}\n", line(label, rows[r].second));
    }
    return;
  }
  std::size_t lw = 0, cw = 8;
  for (auto& [l, cells] : rows) {
    if (!cells.empty()) lw = std::max(lw, l.size());
    for (auto& c : cells) cw = std::max(cw, c.size());
  }
  for (auto& [l, cells] : rows) {
    fmt::print("{:<{}}", l, lw);
    for (auto& c : cells) fmt::print("  {:>{}}", c, cw);
    fmt::print("\n");
  }
}

void setupStats(CLI::App& app) {
  auto a = std::make_shared<StatsArgs>();
  auto* sub = app.add_subcommand(
      "dataset-stats",
      "statistics of GRID-layout datasets side by side: subtasks per action, tasks per type, "
      "stages, distinct instructions, word types, mean instruction length");
  sub->add_option("DIRS", a->dirs, "GRID-layout directories")->required();
  sub->add_flag("--json", a->json, "print JSON");
  sub->add_flag("--markdown", a->markdown, "print a Markdown table");
  sub->callback([a] { runStats(*a); });
}

}  // namespace
}  // namespace sgdb::cli

SGDB_COMMAND(generate, sgdb::cli::setupGenerate)
SGDB_COMMAND(dataset_stats, sgdb::cli::setupStats)
