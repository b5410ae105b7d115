// triax prepare: make a sample as the paper does and save it for the tests.
#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "Commands.hpp"
#include "Progress.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/Preparation.hpp"
#include "triax/scenarios/SampleFiles.hpp"

namespace triax::cli {

Runner addPrepareCommand(CLI::App& app) {
  struct Options {
    std::string config, out;
    std::int64_t grains = 0, seed = 0;
    int threads = 0;
    bool force = false, quiet = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "prepare", "Prepare a sample: random placement in a tall cylinder, frictionless compaction, saved for the tests");
  cmd->add_option("--config", o->config, "TOML file: grains, sample, membrane, preparation (docs/config.md); paper defaults");
  CLI::Option* grains = cmd->add_option("--grains", o->grains,
                  "Number of grains; the cylinder is scaled by (N / the config's count)^(1/3) (default: the config's, 27000)");
  CLI::Option* seed = cmd->add_option("--seed", o->seed, "Random seed of the placement (default: [preparation] seed)");
  cmd->add_option("--threads", o->threads, "OpenMP threads (default: all cores)");
  cmd->add_option("--out", o->out, "Sample folder to write (docs/formats.md)")->required();
  cmd->add_flag("--force", o->force, "Overwrite an existing sample folder");
  cmd->add_flag("--quiet", o->quiet, "No progress line and no report");

  return [o, grains, seed]() {
    if (!o->force && std::filesystem::exists(o->out))
      throw InputError("'" + o->out + "' exists; pass --force to overwrite it");
    TriaxialConfig config = o->config.empty() ? TriaxialConfig{} : readTriaxialConfigFile(o->config);
    if (grains->count() > 0) config = withGrainCount(config, o->grains);
    if (seed->count() > 0) {
      if (o->seed < 0) throw InputError("--seed must be zero or positive");
      config.preparation.seed = static_cast<std::uint64_t>(o->seed);
    }
    const int threads = o->threads > 0 ? o->threads : omp_get_num_procs();

    // On several ranks every rank prepares alike; rank 0 reports and writes.
    const bool speaks = speaksForJob();
    Progress progress(0, o->quiet || !speaks);
    PreparationReport report;
    const PreparedSample sample = prepareSample(config, threads, report, [&](const PreparationProgress& p) {
      char extra[200];
      std::snprintf(extra, sizeof extra, "height %.3f mm  %.2f contacts/grain  kinetic energy %.2e J/grain  platen %.2e m/s%s",
                    1e3 * p.height, p.coordination, p.kinetic_energy_per_grain, p.platen_speed,
                    p.relaxing ? "  stabilised, relaxing" : p.stabilising ? "  stabilised" : "");
      progress.update(p.step, extra);
    }, jobLink());
    progress.finish(report.steps);
    if (!speaks) return 0;
    writeSampleFolder(o->out, sample, report, o->force);
    if (!o->quiet)
      std::fprintf(stderr, "%swrote %s (prepared on %s)\n", formatReport(sample, report).c_str(), o->out.c_str(),
                   ranksAndThreads(threads).c_str());
    return 0;
  };
}

}  // namespace triax::cli
