// Benchmark registry for `sgdb bench` (cli/cmd_bench.cc).  A file adds a
// benchmark with SGDB_BENCH(name, fn) where fn(const Context&, Reporter&)
// measures and calls Reporter::report() once.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/types.h"

namespace sgdb::storage {
class Store;
}

namespace sgdb::cli::bench {

struct Context {
  std::filesystem::path scene_dir;  // a GRID-layout directory, or empty
  std::filesystem::path tmp;        // scratch directory, removed afterwards
  std::string model;                // planner model ("" = shipped default)
  int stages = 10000;               // long-episode length
  int threads = 1;                  // torch threads of the batched planner benchmark
  bool list = false;
};

struct Reporter {
  bool json = false;
  void report(const std::string& name, nlohmann::ordered_json fields, const std::string& line);
  void skip(const std::string& name, const std::string& why);
};

struct Stats {
  std::size_t n = 0;
  double p50_us = 0, p99_us = 0, min_us = 0, mean_us = 0;
};
Stats summarize(std::vector<double> micros);
nlohmann::ordered_json toJson(const Stats& s);
double micros(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b);

// The scene used by benchmarks: the first scene of --scene-dir, else the bundled home scene.
engine::SceneGraph benchBlueprint(const Context& ctx);
// A stage 0 for a benchmark scene: the robot near its first large object.
engine::World startOf(const engine::SceneGraph& bp);
// Appends up to n random executable subtasks to an episode in one batch;
// grow = false leaves out pick and place_to (the scene keeps its node count).
void randomWalk(storage::Store& db, std::int64_t episode, int n, std::uint64_t seed, bool grow);

using BenchFn = std::function<void(const Context&, Reporter&)>;
struct BenchRegistrar {
  BenchRegistrar(const char* name, BenchFn fn);
};
std::vector<std::pair<std::string, BenchFn>>& benchRegistry();

}  // namespace sgdb::cli::bench

#define SGDB_BENCH(name, fn) static ::sgdb::cli::bench::BenchRegistrar sgdb_bench_##name(#name, fn);
