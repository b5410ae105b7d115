// triax: DEM triaxial shear tests. `triax <command> --help` describes each command.
#include <cstdio>
#include <exception>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "Commands.hpp"
#include "TriaxVersion.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/KernelTarget.hpp"
#include "triax/parallel/MpiRankLink.hpp"
#include "triax/parallel/Ranks.hpp"

namespace triax::cli {

std::string ranksAndThreads(int threads) {
  return parallel::describeRanks(parallel::Ranks::current().size(), threads);
}

parallel::MpiRankLink* jobLink() {
  if (parallel::Ranks::current().size() == 1) return nullptr;
  static parallel::MpiRankLink link(parallel::Ranks::current());
  return &link;
}

bool speaksForJob() { return parallel::Ranks::current().rank() == 0; }

// The version, and the kernels: the one a run takes by default and every one this CPU runs.
std::string versionText() {
  std::string text = "triax " TRIAX_VERSION "\nkernel: ";
  try {
    text += kernelTargetName(resolveKernelTarget(KernelTarget::Auto));
  } catch (const InputError& e) {
    text += e.what();
  }
  text += " (this CPU runs:";
  for (KernelTarget t : supportedKernelTargets()) text += std::string(" ") + kernelTargetName(t);
  return text + ")";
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
  app.set_version_flag("--version", triax::cli::versionText());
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
  const bool several = ranks->size() > 1, speaks = ranks->rank() == 0;
  // The commands that run on several ranks (Decomposition.hpp); the others refuse, every rank, one saying why.
  static const std::set<std::string> on_ranks{"sim", "bench", "prepare", "run", "resume"};
  for (const auto& [command, run] : runners)
    if (command->parsed() && several && !on_ranks.count(command->get_name())) {
      if (speaks)
        std::fprintf(stderr, "triax: error: started on %d MPI ranks; 'triax %s' runs on one rank (with --threads "
                             "threads); on several ranks: sim, bench, prepare, run, resume\n", ranks->size(), command->get_name().c_str());
      return 2;
    }
  try {
    for (const auto& [command, run] : runners)
      if (command->parsed()) return run();
  } catch (const triax::InputError& e) {
    // Bad input is found alike on every rank: one says so, and all stop.
    if (speaks) std::fprintf(stderr, "triax: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    if (!several) {
      std::fprintf(stderr, "triax: failed: %s\n", e.what());
      return 1;
    }
    // A rank that fails may leave the others waiting for it: it brings the job down.
    std::fprintf(stderr, "triax: failed on rank %d of %d: %s\n", ranks->rank(), ranks->size(), e.what());
    ranks->abortJob(1);
  }
  return 1;
}
