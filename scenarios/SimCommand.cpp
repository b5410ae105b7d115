// triax sim: run any granular system given as a particle CSV file and a TOML config.
#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "Commands.hpp"
#include "Progress.hpp"
#include "triax/formats/Config.hpp"
#include "triax/granular/Error.hpp"
#include "triax/formats/ParticleCsv.hpp"
#include "triax/granular/Simulation.hpp"

namespace triax::cli {

Runner addSimCommand(CLI::App& app) {
  struct Options {
    std::string particles, config, out;
    std::int64_t steps = -1;
    int threads = 0;
    std::string kernel = "auto";
    bool force = false, quiet = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("sim", "Run a granular system from a particle CSV file and write its final state");
  cmd->add_option("--particles", o->particles, "Input CSV: id,x,y,z,r,vx,vy,vz,wx,wy,wz[,density][,fixed] (SI units)")
      ->required();
  cmd->add_option("--config", o->config, "TOML file: contact law, time step, walls (docs/config.md); paper defaults");
  cmd->add_option("--steps", o->steps, "Number of time steps (default: [time] steps of the config)");
  cmd->add_option("--threads", o->threads, "OpenMP threads (default: all cores)");
  cmd->add_option("--kernel", o->kernel, kKernelOptionHelp);
  cmd->add_option("--out", o->out, "Output CSV: the input columns plus fx,fy,fz,tx,ty,tz,contacts")->required();
  cmd->add_flag("--force", o->force, "Overwrite an existing output file");
  cmd->add_flag("--quiet", o->quiet, "No progress line");

  return [o]() {
    if (!o->force && std::filesystem::exists(o->out))
      throw InputError("'" + o->out + "' exists; pass --force to overwrite it");
    const RunConfig config = o->config.empty() ? RunConfig{} : readConfigFile(o->config);
    const std::int64_t steps = o->steps >= 0 ? o->steps : config.steps;
    if (o->steps < -1) throw InputError("--steps must be zero or positive");
    const KernelTarget kernel = parseKernelTarget(o->kernel);
    ParticleFile input = readParticleCsv(o->particles, config.density);
    const int threads = o->threads > 0 ? o->threads : omp_get_num_procs();
    const bool speaks = speaksForJob();
    Simulation sim = startJob(config.model, input.bodies, jobLink(), threads, kernel);
    Progress progress(steps, o->quiet || !speaks);
    const std::int64_t chunk = 100;
    for (std::int64_t done = 0; done < steps;) {
      const std::int64_t n = std::min(chunk, steps - done);
      sim.advance(n);
      done += n;
      progress.update(done);
    }
    progress.finish(steps);
    const BodyStore bodies = sim.gatherBodies();
    const std::size_t touching = sim.pairContactCount();
    if (!speaks) return 0;
    writeParticleCsv(o->out, bodies, input.has_density, input.has_fixed, o->force);
    if (!o->quiet) {
      std::fprintf(stderr, "wrote %s: %zu bodies at t = %.9g s, %zu touching pairs (%s)\n", o->out.c_str(),
                   bodies.size(), sim.time(), touching, ranksAndThreads(threads).c_str());
      for (std::size_t k = 0; k < sim.planes().size(); ++k) {
        const Vec3 f = sim.planeLoads()[k].force;
        std::fprintf(stderr, "plane '%s': force on it (%.6g, %.6g, %.6g) N from %d contacts\n",
                     sim.planes()[k].name.c_str(), f.x, f.y, f.z, sim.planeLoads()[k].contacts);
      }
      std::fprintf(stderr, "neighbour list: %zu builds, %zu refreshes of the contact list\n", sim.neighborList().builds(),
                   sim.neighborList().refreshes());
    }
    return 0;
  };
}

}  // namespace triax::cli
