// The `sgdb` command line: a thin driver over the commands registered in
// cli/cmd_*.cc (see cli/registry.h).
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <exception>
#include <limits>
#include <string_view>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cli/planner_module.h"
#include "cli/registry.h"
#include "engine/error.h"

namespace sgdb::cli {

std::vector<std::pair<std::string, Setup>>& registry() {
  static std::vector<std::pair<std::string, Setup>> r;
  return r;
}

Registrar::Registrar(const char* name, Setup setup) {
  registry().emplace_back(name, std::move(setup));
}

namespace {
int g_exit = 0;
}
void setExitCode(int code) { g_exit = code; }
int exitCode() { return g_exit; }

namespace {
int g_busy_ms = kBusyTimeoutMs;
}
void setBusyTimeoutMs(int ms) { g_busy_ms = ms; }
storage::Options storeOptions() {
  storage::Options o;
  o.busy_timeout_ms = g_busy_ms;
  return o;
}

namespace {

// The help's groups, in order; a command not listed goes to "other".
struct Group {
  const char* title;
  std::vector<std::string_view> commands;
};
const std::vector<Group>& groups() {
  static const std::vector<Group> g = {
      {"Store",
       {"add-scene", "new-episode", "apply", "observe", "show", "info", "import", "export",
        "import-dsg", "export-dsg", "render"}},
      {"Query", {"sql", "shell"}},
      {"Planner", {"plan", "train", "eval", "baseline", "bench"}},
      {"Robot", {"serve"}},
      {"Datasets",
       {"generate", "dataset-stats", "dataset-split", "check-effects", "glove-convert",
        "glove-info"}},
  };
  return g;
}

std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// "unknown command 'imprt', did you mean 'import'?": the closest command
// within a third of the word's length (at least 2 edits).
std::string unknownCommand(std::string_view word, const std::vector<std::string>& names) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const auto& name : names) {
    const std::size_t d = editDistance(word, name);
    if (d < best_d || (name.rfind(word, 0) == 0 && word.size() >= 3 && best.empty())) {
      best_d = d;
      best = name;
    }
  }
  std::string msg = fmt::format("unknown command '{}'", word);
  if (!best.empty()) msg += fmt::format(", did you mean '{}'?", best);
  return msg + " (sgdb help lists them)";
}

}  // namespace

}  // namespace sgdb::cli

// Exit status (docs/cli.md): 0 ok; 1 a result that is not an error (a plan that
// did not reach its goal, a check that found mismatches); 2 bad input or a
// refused request, argument errors included; 3 an internal error.
int main(int argc, char** argv) {
  using namespace sgdb;
  CLI::App app{"sgdb: an embedded scene-graph database with a planning query engine"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "show help for every command");
  app.set_version_flag("--version", std::string("sgdb ") + SGDB_VERSION);
  // The planner module (LibTorch) is loaded only for a command that needs it.
  {
    const std::string_view first = argc > 1 ? argv[1] : "";
    const std::string_view second = argc > 2 ? argv[2] : "";
    bool wants = cli::isPlannerCommand(first) || first == "bench" ||
                 (first == "help" && cli::isPlannerCommand(second));
    for (int i = 1; i < argc; ++i) wants = wants || std::string_view(argv[i]) == "--help-all";
    if (wants) cli::loadPlannerModule();
  }
  auto& reg = cli::registry();
  std::sort(reg.begin(), reg.end(), [](auto& a, auto& b) { return a.first < b.first; });
  for (auto& [name, setup] : reg) setup(app);
  // Planner commands whose module is not loaded: listed in the help; run,
  // they load it (or say why it cannot be).
  for (const auto& pc : cli::plannerCommands()) {
    const auto same = [&](CLI::App* sub) { return sub->get_name() == pc.name; };
    if (!app.get_subcommands(same).empty()) continue;
    CLI::App* sub = app.add_subcommand(std::string(pc.name), std::string(pc.help));
    sub->allow_extras();
    sub->callback([] { cli::plannerServices(); });
  }
  std::vector<std::string> names;
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    names.push_back(sub->get_name());
    std::string group = "Other";
    for (const auto& g : cli::groups())
      if (std::find(g.commands.begin(), g.commands.end(), sub->get_name()) != g.commands.end())
        group = g.title;
    sub->group(group);
  }
  // sgdb help [command]
  std::string help_topic;
  CLI::App* help = app.add_subcommand("help", "show this help, or a command's: sgdb help COMMAND");
  help->group("Help");
  help->add_option("COMMAND", help_topic, "the command");
  // A first word that is neither an option nor a command.
  if (argc > 1 && argv[1][0] != '-') {
    const std::string_view word = argv[1];
    if (word != "help" && std::find(names.begin(), names.end(), word) == names.end()) {
      fmt::print(stderr, "sgdb: {}\n", cli::unknownCommand(word, names));
      return 2;
    }
  }
  // Integer options say when a value is past int64, instead of taking the
  // nearest int64 in its place (9223372036854775808 read as ...807).
  const CLI::Validator in_int64(
      [](std::string& text) -> std::string {
        long long v = 0;
        const char* b = text.data() + (text.size() > 1 && text[0] == '+' ? 1 : 0);
        auto [p, ec] = std::from_chars(b, text.data() + text.size(), v);
        (void)p;
        if (ec == std::errc::result_out_of_range)
          return fmt::format("{} is out of range (an integer from {} to {})", text,
                             std::numeric_limits<long long>::min(),
                             std::numeric_limits<long long>::max());
        return {};
      },
      "", "int64");
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    for (CLI::Option* opt : sub->get_options())
      if (opt->get_type_name().rfind("INT", 0) == 0) opt->check(in_int64);
  // An option of every command.
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    sub->add_option_function<int>(
           "--busy-timeout-ms", [](const int& ms) { cli::setBusyTimeoutMs(ms); },
           fmt::format("how long a write waits for another writer's lock, e.g. a long import "
                       "(default {})",
                       cli::kBusyTimeoutMs))
        ->check(CLI::Range(0, 24 * 3600 * 1000));
  try {
    app.parse(argc, argv);
    if (help->parsed()) {
      if (help_topic.empty()) {
        fmt::print("{}", app.get_formatter()->make_help(&app, "sgdb", CLI::AppFormatMode::Normal));
        return 0;
      }
      for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
        if (sub->get_name() == help_topic) {
          fmt::print("{}", sub->help());
          return 0;
        }
      fmt::print(stderr, "sgdb: {}\n", cli::unknownCommand(help_topic, names));
      return 2;
    }
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every argument error exits 2.
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const engine::Error& e) {
    fmt::print(stderr, "sgdb: error ({}): {}\n", engine::codeName(e.code()), e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "sgdb: error (internal): {}\n", e.what());
    return 3;
  }
  return cli::exitCode();
}
