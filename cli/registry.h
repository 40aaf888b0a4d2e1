// Registry of `sgdb` subcommands.  Each cli/cmd_*.cc file registers its
// commands with a static SGDB_COMMAND(...) so that commands live beside the
// code they drive and cli_main.cc stays small.
//
//   static void setupFoo(CLI::App& app) {
//     auto* sub = app.add_subcommand("foo", "does foo");
//     auto opts = std::make_shared<FooOptions>();
//     sub->add_option("--db", opts->db, "database file")->required();
//     sub->callback([opts] { runFoo(*opts); });   // throw engine::Error on failure
//   }
//   SGDB_COMMAND(foo, setupFoo)
//
// A callback reports failure by throwing sgdb::engine::Error (printed as
// "sgdb: error (<code>): <message>", exit status 2) or by calling
// sgdb::cli::setExitCode(n) for a result that is not an error
// (e.g. check-effects found mismatches: exit 1).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "storage/store.h"

namespace CLI {
class App;
}

namespace sgdb::cli {

using Setup = std::function<void(CLI::App&)>;

struct Registrar {
  Registrar(const char* name, Setup setup);
};

std::vector<std::pair<std::string, Setup>>& registry();
void setExitCode(int code);
int exitCode();

// How long a command that writes waits for another writer's lock (a long
// import holds it for its whole, all-or-nothing run): --busy-timeout-ms, an
// option of every command, default kBusyTimeoutMs.  SQLite retries the lock
// until then; past it the command fails with "busy".
inline constexpr int kBusyTimeoutMs = 60000;
void setBusyTimeoutMs(int ms);
// storage::Options with that busy timeout, for every store a command opens.
storage::Options storeOptions();

}  // namespace sgdb::cli

#define SGDB_COMMAND(name, fn) static ::sgdb::cli::Registrar sgdb_registrar_##name(#name, fn);
