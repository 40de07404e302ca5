#pragma once
// `umbrella-fab bench <study>`: benchmark studies that write reports (not Google Benchmark
// programs; those live in bench/). Each study is a sub-subcommand in its own cli/bench_*.cpp or
// in bench.cpp, registered with UMBRELLA_BENCH_COMMAND(order, fn) the way subcommands register
// with UMBRELLA_CLI_COMMAND; `fn(bench, action)` adds it to the `bench` subcommand.
#include "commands.hpp"

namespace umbrella::cli {

using BenchRegistrar = void (*)(CLI::App& bench, Action& action);
bool register_bench_command(int order, BenchRegistrar r);

}  // namespace umbrella::cli

#define UMBRELLA_BENCH_COMMAND(order, fn) \
  static const bool fn##_bench_registered_ = ::umbrella::cli::register_bench_command(order, fn)
