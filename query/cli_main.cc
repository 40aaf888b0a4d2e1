// The `sgdb` command line: a thin driver over the commands registered in
// query/cmd_*.cc (see query/cli.h).
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <exception>
#include <limits>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "engine/error.h"
#include "query/cli.h"

namespace sgdb::query::cli {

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

}  // namespace sgdb::query::cli

int main(int argc, char** argv) {
  using namespace sgdb;
  CLI::App app{"sgdb: an embedded scene-graph database with a planning query engine"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "show help for every command");
  auto& reg = query::cli::registry();
  std::sort(reg.begin(), reg.end(), [](auto& a, auto& b) { return a.first < b.first; });
  for (auto& [name, setup] : reg) setup(app);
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
           "--busy-timeout-ms", [](const int& ms) { query::cli::setBusyTimeoutMs(ms); },
           fmt::format("how long a write waits for another writer's lock, e.g. a long import "
                       "(default {})",
                       query::cli::kBusyTimeoutMs))
        ->check(CLI::Range(0, 24 * 3600 * 1000));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const engine::Error& e) {
    fmt::print(stderr, "sgdb: error ({}): {}\n", engine::codeName(e.code()), e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "sgdb: error (internal): {}\n", e.what());
    return 3;
  }
  return query::cli::exitCode();
}
