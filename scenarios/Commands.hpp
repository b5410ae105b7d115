#pragma once
// Each subcommand registers its options on the command line and returns the function that runs it.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "triax/granular/Simulation.hpp"
#include "triax/parallel/MpiRankLink.hpp"

namespace triax::cli {

using Runner = std::function<int()>;

// What a command runs on, for its report: "1 rank x 2 threads".
std::string ranksAndThreads(int threads);

// The link among the job's ranks, or null on one rank.
parallel::MpiRankLink* jobLink();
// Whether this process is the job's rank 0, which reports and writes.
bool speaksForJob();

// The help of every command's --kernel option.
inline constexpr const char* kKernelOptionHelp =
    "Instruction set of the loops: auto (TRIAX_KERNEL where set, else the best this CPU runs), scalar, sse4, avx2, "
    "avx512, neon, sve or sve2";

Runner addSimCommand(CLI::App& app);
Runner addBenchCommand(CLI::App& app);
Runner addPrepareCommand(CLI::App& app);
Runner addTileCommand(CLI::App& app);
Runner addRunCommand(CLI::App& app);
Runner addResumeCommand(CLI::App& app);
Runner addAnalyzeCommand(CLI::App& app);
Runner addCorrelateCommand(CLI::App& app);
Runner addBandsCommand(CLI::App& app);
Runner addStudyCommand(CLI::App& app);
Runner addPlotCommand(CLI::App& app);

}  // namespace triax::cli
