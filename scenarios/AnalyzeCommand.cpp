// triax analyze: the paper's per-grain measures between two states of a run (docs/model.md,
// "The analysis"): shear intensity S, void ratio, coordination Z, spin R, boundary flag.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "Commands.hpp"
#include "triax/analysis/ContactCount.hpp"
#include "triax/analysis/LocalMeasures.hpp"
#include "triax/granular/AtomicFile.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/GrainStates.hpp"
#include "triax/scenarios/Hdf5File.hpp"
#include "triax/scenarios/RunFiles.hpp"

namespace triax::cli {

Runner addAnalyzeCommand(CLI::App& app) {
  struct Options {
    std::string reference, current, out;
    bool force = false, quiet = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "analyze", "Per-grain shear intensity, void ratio, coordination and spin between two states of the grains");
  cmd->add_option("--reference", o->reference, "Reference state: RUNDIR@9%, a snapshot .h5 or a particle CSV")->required();
  cmd->add_option("--current", o->current, "Current state, the same kinds (its snapshot gets the results too)")->required();
  cmd->add_option("--out", o->out, "CSV to write: id,S,void_ratio,Z,R,boundary")->required();
  cmd->add_flag("--force", o->force, "Overwrite an existing output file");
  cmd->add_flag("--quiet", o->quiet, "No summary");
  return [o]() {
    if (!o->force && std::filesystem::exists(o->out)) throw InputError("'" + o->out + "' exists; pass --force to overwrite it");
    const GrainSnapshot ref = readGrainState(o->reference), cur = readGrainState(o->current);
    if (ref.id != cur.id)
      throw InputError("the two states do not hold the same grains (" + std::to_string(ref.id.size()) + " and " +
                       std::to_string(cur.id.size()) + " ids, or other ids)");
    const auto t0 = std::chrono::steady_clock::now();
    const analysis::LocalMeasures m = analysis::computeLocalMeasures({ref.position, ref.radius}, cur.position);
    const std::vector<int> z = analysis::countContacts(cur.position, cur.radius);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t n = ref.id.size();
    std::vector<double> spin(n);
    for (std::size_t k = 0; k < n; ++k) spin[k] = norm(cur.angular_velocity[k]);

    AtomicFile csv(o->out, o->force);
    csv.stream() << "id,S,void_ratio,Z,R,boundary\n";
    char line[200];
    for (std::size_t k = 0; k < n; ++k) {
      std::snprintf(line, sizeof line, "%lld,%.9g,%.9g,%d,%.9g,%d\n", static_cast<long long>(ref.id[k]),
                    m.shear_intensity[k], m.void_ratio[k], z[k], spin[k], static_cast<int>(m.boundary[k]));
      csv.stream() << line;
    }
    csv.commit();
    if (cur.is_snapshot) {  // ParaView colours the grains by them: the snapshot and its run's XDMF
      Hdf5Writer h5(cur.source, Hdf5Writer::Update{});
      h5.write("analysis/S", m.shear_intensity);
      h5.write("analysis/void_ratio", m.void_ratio);
      h5.write("analysis/Z", std::vector<std::int32_t>(z.begin(), z.end()));
      h5.write("analysis/R", spin);
      h5.write("analysis/boundary", std::vector<std::int32_t>(m.boundary.begin(), m.boundary.end()));
      h5.attribute("/analysis", "reference", ref.source);
      h5.commit();
      const std::filesystem::path run = std::filesystem::path(cur.source).parent_path().parent_path();
      if (std::filesystem::exists(run / "snapshots.xdmf")) writeXdmf((run / "snapshots.xdmf").string(), listSnapshots(run.string()));
    }
    if (!o->quiet) {
      std::size_t boundary = 0;
      double s_sum = 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        boundary += m.boundary[k];
        if (!m.boundary[k]) s_sum += m.shear_intensity[k];
      }
      std::fprintf(stderr,
                   "%zu grains, %zu on the boundary; mean S of the others %.4g; %zu tetrahedra; %.3f s\n"
                   "wrote %s%s\n",
                   n, boundary, n > boundary ? s_sum / static_cast<double>(n - boundary) : 0.0, m.finite_cells, seconds,
                   o->out.c_str(), cur.is_snapshot ? (" and the analysis datasets of " + cur.source).c_str() : "");
    }
    return 0;
  };
}

}  // namespace triax::cli
