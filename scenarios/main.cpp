// triax: DEM triaxial shear tests. `triax <command> --help` describes each command.
#include <cstdio>
#include <exception>
#include <map>
#include <optional>

#include "Commands.hpp"
#include "TriaxVersion.hpp"
#include "triax/granular/Error.hpp"
#include "triax/parallel/Ranks.hpp"

namespace triax::cli {

std::string ranksAndThreads(int threads) {
  return parallel::describeRanks(parallel::Ranks::current().size(), threads);
}

PairKernel parsePairKernel(const std::string& name) {
  if (name == "auto") return PairKernel::Auto;
  if (name == "portable") return PairKernel::Portable;
  if (name == "avx512") return PairKernel::Avx512;
  throw InputError("--kernel must be auto, portable or avx512, got '" + name + "'");
}

}  // namespace triax::cli

int main(int argc, char** argv) {
  std::optional<triax::parallel::Ranks> ranks;
  try {
    ranks.emplace(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "triax: failed: %s\n", e.what());
    return 1;
  }
  CLI::App app{"triax " TRIAX_VERSION ": DEM simulation of triaxial shear tests on granular media"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "triax " TRIAX_VERSION);
  std::map<const CLI::App*, triax::cli::Runner> runners;
  auto add = [&](triax::cli::Runner (*make)(CLI::App&)) {
    const auto before = app.get_subcommands({}).size();
    auto runner = make(app);
    runners[app.get_subcommands({}).at(before)] = std::move(runner);
  };
  add(triax::cli::addSimCommand);
  add(triax::cli::addBenchCommand);
  add(triax::cli::addPrepareCommand);
  add(triax::cli::addTileCommand);
  add(triax::cli::addRunCommand);
  add(triax::cli::addResumeCommand);
  add(triax::cli::addAnalyzeCommand);
  add(triax::cli::addCorrelateCommand);
  add(triax::cli::addBandsCommand);
  add(triax::cli::addStudyCommand);
  add(triax::cli::addPlotCommand);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (ranks->size() > 1) {  // every rank refuses; one says why
    if (ranks->rank() == 0)
      std::fprintf(stderr,
                   "triax: error: started on %d MPI ranks; a triax job runs on one rank (with --threads threads): "
                   "the domain decomposition over ranks is not built\n",
                   ranks->size());
    return 2;
  }
  try {
    for (const auto& [command, run] : runners)
      if (command->parsed()) return run();
  } catch (const triax::InputError& e) {
    std::fprintf(stderr, "triax: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "triax: failed: %s\n", e.what());
    return 1;
  }
  return 1;
}
