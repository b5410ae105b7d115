// triax tile: a larger sample of the same shape from a prepared one, for timing large samples.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "Commands.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/SampleFiles.hpp"
#include "triax/scenarios/SampleTiling.hpp"

namespace triax::cli {

Runner addTileCommand(CLI::App& app) {
  struct Options {
    std::string sample, out;
    double scale = 2.0;
    bool force = false, quiet = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "tile", "Make a sample k times as wide and tall from copies of a prepared one's core (for timing, not physics)");
  cmd->add_option("--sample", o->sample, "Prepared sample folder (triax prepare)")->required();
  cmd->add_option("--scale", o->scale, "k: D and H of the new sample over the old (about k^3 times the grains; default 2)");
  cmd->add_option("--out", o->out, "Sample folder to write (docs/formats.md)")->required();
  cmd->add_flag("--force", o->force, "Overwrite an existing sample folder");
  cmd->add_flag("--quiet", o->quiet, "No report");
  return [o]() {
    if (!o->force && std::filesystem::exists(o->out))
      throw InputError("'" + o->out + "' exists; pass --force to overwrite it");
    const SampleFolder source = readSampleFolder(o->sample);
    TilingReport tiling;
    const PreparedSample sample = tileSample(source.sample, o->scale, tiling);
    PreparationReport report;  // no preparation ran: no steps, no trials
    report.trials = 0;
    report.height = sample.top_z - sample.bottom_z;
    report.solid_fraction = tiling.solid_fraction;
    writeSampleFolder(o->out, sample, report, o->force);
    if (!o->quiet)
      std::fprintf(stderr,
                   "tiled %lld copies of a %lld-grain prism into %zu grains (%lld left out at the seams), D = %.4g mm, "
                   "H = %.4g mm, solid fraction %.4f; wrote %s\n",
                   static_cast<long long>(tiling.copies), static_cast<long long>(tiling.prism_grains),
                   sample.grains.size(), static_cast<long long>(tiling.seam_dropped), 2e3 * sample.radius(),
                   1e3 * report.height, tiling.solid_fraction, o->out.c_str());
    return 0;
  };
}

}  // namespace triax::cli
