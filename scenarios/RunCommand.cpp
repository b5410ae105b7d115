// triax run and triax resume: the paper's triaxial tests A-D (or any other velocity and tilt)
// on a prepared sample, into a run folder; and the continuation of an interrupted run.
#include <omp.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <filesystem>
#include <memory>
#include <optional>

#include "Commands.hpp"
#include "TriaxVersion.hpp"
#include "Presets.hpp"
#include "Progress.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/Preparation.hpp"
#include "triax/scenarios/TestRun.hpp"

namespace triax::cli {
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void requestStop(int) { g_stop = 1; }

// "0.1" or "10%", within (0, 1).
double parseStrain(const std::string& text) {
  const std::optional<double> strain = parseAxialStrain(text);
  if (!strain) throw InputError("--to-strain must be a fraction (0.1) or a percentage (10%), got '" + text + "'");
  if (!(*strain > 0.0 && *strain < 1.0))
    throw InputError("--to-strain must lie between 0 and 1 (0 % and 100 %), got '" + text + "'");
  return *strain;
}

TriaxialConfig presetConfig(const std::string& name) {
  if (name == "paper") return readTriaxialConfigText(kPaperPreset, "preset paper");
  if (name == "small") return readTriaxialConfigText(kSmallPreset, "preset small");
  throw InputError("--preset must be paper or small, got '" + name + "'");
}

RunSettings settings(const std::string& dir, int threads, KernelTarget kernel, double checkpoint_minutes, bool quiet,
                     Progress& progress, std::int64_t& first_step) {
  if (!(checkpoint_minutes > 0.0)) throw InputError("--checkpoint-minutes must be positive");
  RunSettings s;
  s.dir = dir;
  s.link = jobLink();
  s.checkpoint_seconds = 60.0 * checkpoint_minutes;
  s.threads = threads > 0 ? threads : omp_get_num_procs();
  s.kernel = kernel;
  s.version = TRIAX_VERSION;
  s.stop_requested = [] { return g_stop != 0; };
  s.progress = [&progress, &first_step, quiet](const TestMeasures& m, double, std::int64_t end_step) {
    if (quiet || !speaksForJob()) return;
    if (first_step < 0) {
      first_step = m.step;
      progress.restart();
    }
    char extra[200];
    std::snprintf(extra, sizeof extra, "strain %.3f %%  sigma/sigma0 %.4f  tilt %.2e %.2e rad", 100 * m.axial_strain,
                  m.stress_ratio, m.tilt_x, m.tilt_y);
    progress.setTotal(end_step - first_step);
    progress.update(m.step - first_step, extra);
  };
  return s;
}

int finish(RunOutcome outcome, const std::string& dir, bool quiet) {
  if (!speaksForJob()) return outcome == RunOutcome::Stopped ? 130 : 0;
  if (outcome == RunOutcome::Stopped) {
    std::fprintf(stderr, "\ntriax: stopped; the checkpoint is written. Continue with: triax resume %s\n", dir.c_str());
    return 130;
  }
  if (!quiet) {
    std::ifstream report(dir + "/report.txt");
    std::fprintf(stderr, "%s", std::string(std::istreambuf_iterator<char>(report), {}).c_str());
    std::fprintf(stderr, "results in %s (series.csv, snapshots.xdmf for ParaView, snapshots/*.h5)\n", dir.c_str());
  }
  return 0;
}

void catchStops() {
  g_stop = 0;
  std::signal(SIGINT, requestStop);
  std::signal(SIGTERM, requestStop);
}

struct RunOptions {
  std::string test, tilt, control, sample, config, preset, to_strain, out, kernel = "auto";
  double velocity = 0.0, checkpoint_minutes = 10.0;
  std::int64_t grains = 0, seed = 0;
  int threads = 0;
  bool force = false, quiet = false;
  bool velocity_given = false, grains_given = false, seed_given = false;
};

// The test's parameters after --test, --tilt, --control, --velocity and --to-strain.
void applyTestOptions(const RunOptions& o, TestParams& test) {
  if (!o.control.empty()) {
    const std::optional<TestParams::Control> named = controlNamed(o.control);
    if (!named) throw InputError(std::string("--control must be ") + kControlNames + ", got '" + o.control + "'");
    test.control = *named;
  }
  if (test.control == TestParams::Control::Cyclic) {
    if (!(test.strain_max > test.strain_min && test.strain_min >= 0.0 && test.strain_max < 1.0) || test.cycles < 1)
      throw InputError("a cyclic test needs [test] strain_min, strain_max and cycles in its config (docs/config.md)");
    if (!o.to_strain.empty()) throw InputError("a cyclic test ends with its last cycle: --to-strain is for strain control");
  }
  if (test.control == TestParams::Control::Stress && !(test.axial_stress > 0.0 && test.stress_rate > 0.0 && test.hold_time >= 0.0))
    throw InputError("a stress-controlled test needs [test] axial_stress_Pa, stress_rate_Pa_s and hold_time_s in its config "
                     "(docs/config.md)");
  if (!o.test.empty()) {
    if (o.test.size() != 1 || std::string("ABCD").find(o.test[0]) == std::string::npos)
      throw InputError("--test must be A, B, C or D, got '" + o.test + "'");
    test.velocity = (o.test == "A" || o.test == "B") ? 0.01 : 0.02;
    test.tilt = o.test == "A" || o.test == "C";
  }
  if (!o.tilt.empty()) {
    if (o.tilt != "on" && o.tilt != "off") throw InputError("--tilt must be on or off, got '" + o.tilt + "'");
    test.tilt = o.tilt == "on";
  }
  if (o.velocity_given) {
    if (!(o.velocity > 0.0 && std::isfinite(o.velocity)))
      throw InputError("--velocity must be a positive speed in m/s (the platen comes down), got " +
                       std::to_string(o.velocity));
    test.velocity = o.velocity;
  }
  if (!o.to_strain.empty()) test.to_strain = parseStrain(o.to_strain);
}

// Without --sample: a sample of `config` (with --grains and --seed) prepared first, with its progress.
SampleFolder prepareFirst(TriaxialConfig config, const RunOptions& o, int threads) {
  if (o.grains_given) config = withGrainCount(config, o.grains);
  if (o.seed_given) {
    if (o.seed < 0) throw InputError("--seed must be zero or positive");
    config.preparation.seed = static_cast<std::uint64_t>(o.seed);
  }
  config.validate();
  SampleFolder sample;
  const bool speaks = !o.quiet && speaksForJob();
  Progress preparing(0, !speaks);
  if (speaks) std::fprintf(stderr, "preparing a sample of %lld grains first\n", static_cast<long long>(config.grains.count));
  sample.sample = prepareSample(config, threads, sample.report, [&](const PreparationProgress& p) {
    char extra[120];
    std::snprintf(extra, sizeof extra, "preparing: height %.3f mm  %.2f contacts/grain", 1e3 * p.height, p.coordination);
    preparing.update(p.step, extra);
  }, jobLink());
  preparing.finish(sample.report.steps);
  if (speaks) std::fprintf(stderr, "%s", formatReport(sample.sample, sample.report).c_str());
  return sample;
}

// Everything is checked before any long work starts.
int runTest(RunOptions o) {
  if (!o.force && std::filesystem::exists(o.out)) throw InputError("'" + o.out + "' exists; pass --force to overwrite it");
  TriaxialConfig config = !o.config.empty() ? readTriaxialConfigFile(o.config)
                          : !o.preset.empty() ? presetConfig(o.preset)
                                              : TriaxialConfig{};
  // The test: the config's [test] (a sample's own when no config is given), then the options.
  applyTestOptions(o, config.test);
  const KernelTarget kernel = parseKernelTarget(o.kernel);
  const int threads = o.threads > 0 ? o.threads : omp_get_num_procs();

  SampleFolder sample;
  TriaxialConfig run;  // the run's config: the sample's, with its test, contact law and time step
  if (!o.sample.empty()) {
    if (o.grains_given || o.seed_given) throw InputError("--grains and --seed prepare a sample: not with --sample");
    sample = readSampleFolder(o.sample);
    // A config file gives the test (and may repeat the sample's tables); a preset must match.
    TriaxialConfig wanted = !o.config.empty()   ? readTriaxialConfigOver(sample.sample.config, o.config)
                            : !o.preset.empty() ? config
                                                : sample.sample.config;
    if (!o.preset.empty()) wanted.test = config.test;
    applyTestOptions(o, wanted.test);
    run = runConfig(sample.sample.config, wanted);
  } else {
    sample = prepareFirst(config, o, threads);
    run = sample.sample.config;
  }
  Progress progress(0, o.quiet || !speaksForJob());
  std::int64_t first_step = -1;
  catchStops();
  const RunSettings s = settings(o.out, threads, kernel, o.checkpoint_minutes, o.quiet, progress, first_step);
  if (!o.quiet && speaksForJob())
    std::fprintf(stderr, "test: platen at %.4g m/s, tilt %s, to axial strain %.4g, into %s, on %s\n", run.test.velocity,
                 run.test.tilt ? "on" : "off", run.test.to_strain, o.out.c_str(), ranksAndThreads(threads).c_str());
  return finish(startRun(sample, run, s, o.force), o.out, o.quiet);
}

}  // namespace

Runner addRunCommand(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand("run", "Run a strain-controlled triaxial test (the paper's A, B, C, D) into a run folder");
  cmd->add_option("--test", o->test, "A (10 mm/s, tilt on), B (10 mm/s, off), C (20 mm/s, on), D (20 mm/s, off)");
  cmd->add_option("--tilt", o->tilt, "on or off: may the upper platen tilt (overrides --test)");
  cmd->add_option("--control", o->control, "strain, cyclic, stress or constant-volume: how the test is loaded (default: [test] control)");
  CLI::Option* velocity = cmd->add_option("--velocity", o->velocity, "Platen speed downwards [m/s] (overrides --test)");
  cmd->add_option("--sample", o->sample, "Prepared sample folder (triax prepare); without it one is prepared first");
  auto* config_option = cmd->add_option("--config", o->config, "TOML config (docs/config.md); its [test] table sets the test");
  auto* preset_option =
      cmd->add_option("--preset", o->preset, "paper (27000 grains, D 22 mm, H 46 mm) or small (3000 grains)");
  config_option->excludes(preset_option);
  preset_option->excludes(config_option);
  cmd->add_option("--to-strain", o->to_strain, "Axial strain to reach: 0.1 or 10% (default: [test] to_strain)");
  CLI::Option* grains = cmd->add_option("--grains", o->grains, "Without --sample: grains of the sample to prepare");
  CLI::Option* seed = cmd->add_option("--seed", o->seed, "Without --sample: seed of the placement");
  cmd->add_option("--threads", o->threads, "OpenMP threads (default: all cores)");
  cmd->add_option("--kernel", o->kernel, kKernelOptionHelp);
  cmd->add_option("--out", o->out, "Run folder to write (docs/formats.md)")->required();
  cmd->add_option("--checkpoint-minutes", o->checkpoint_minutes,
                  "A checkpoint at least this often in wall-clock time (default 10; also every [test] checkpoint_every steps)");
  cmd->add_flag("--force", o->force, "Overwrite an existing run folder");
  cmd->add_flag("--quiet", o->quiet, "No progress line and no report");
  return [o, velocity, grains, seed]() {
    RunOptions given = *o;
    given.velocity_given = velocity->count() > 0;
    given.grains_given = grains->count() > 0;
    given.seed_given = seed->count() > 0;
    return runTest(given);
  };
}

Runner addResumeCommand(CLI::App& app) {
  struct Options {
    std::string dir, to_strain, kernel = "auto";
    int threads = 0;
    double checkpoint_minutes = 10.0;
    bool quiet = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("resume", "Continue a run from its checkpoint (bit for bit as if never stopped)");
  cmd->add_option("RUNDIR", o->dir, "Run folder of triax run")->required();
  cmd->add_option("--to-strain", o->to_strain, "A new end: axial strain 0.1 or 10% (default: the run's)");
  cmd->add_option("--threads", o->threads, "OpenMP threads (default: all cores)");
  cmd->add_option("--kernel", o->kernel, kKernelOptionHelp);
  cmd->add_option("--checkpoint-minutes", o->checkpoint_minutes, "A checkpoint at least this often in wall-clock time (default 10)");
  cmd->add_flag("--quiet", o->quiet, "No progress line and no report");
  return [o]() {
    std::optional<double> to_strain;
    if (!o->to_strain.empty()) to_strain = parseStrain(o->to_strain);
    Progress progress(0, o->quiet || !speaksForJob());
    std::int64_t first_step = -1;
    catchStops();
    const RunSettings s =
        settings(o->dir, o->threads, parseKernelTarget(o->kernel), o->checkpoint_minutes, o->quiet, progress, first_step);
    if (!o->quiet && speaksForJob()) std::fprintf(stderr, "resuming %s on %s\n", o->dir.c_str(), ranksAndThreads(s.threads).c_str());
    return finish(resumeRun(s, to_strain), o->dir, o->quiet);
  };
}

}  // namespace triax::cli
