#pragma once
// Each subcommand registers its options on the command line and returns the function that runs it.
#include <CLI/CLI.hpp>
#include <functional>

namespace triax::cli {

using Runner = std::function<int()>;

Runner addSimCommand(CLI::App& app);
Runner addBenchCommand(CLI::App& app);

}  // namespace triax::cli
