#include "triax/scenarios/TestRun.hpp"

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>

#include "triax/formats/AtomicFile.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/RunFiles.hpp"
#include "triax/scenarios/RunSummary.hpp"

namespace triax {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string snapshotName(std::size_t k) {
  char name[64];
  std::snprintf(name, sizeof name, "snapshots/snapshot-%04zu.h5", k);
  return name;
}

void writeText(const std::string& path, const std::string& text) {
  AtomicFile f(path, true);
  f.stream() << text;
  f.commit();
}

// A number as series.csv prints it (%.9g), read back.
double printed(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return std::strtod(text, nullptr);
}

// The dilatancy angle of each series line, from the strains of that line and of the last line
// at least kWidth of travel before it (from t0 while the run is younger than that), as series.csv
// prints them: a resumed run reads them back and gives the same angles. The travel is the axial
// strain under strain control; under cyclic control, which goes up and down, the platen's
// travel from the time (travel_rate t, travel_rate = velocity / H0 [1/s]).
class DilatancyWindow {
 public:
  static constexpr double kWidth = 0.005;
  explicit DilatancyWindow(std::optional<double> travel_rate) : travel_rate_(travel_rate) {}

  // psi [degrees] of a line (NaN for the first).
  double add(double time, double axial, double volumetric) {
    const double at = travel_rate_ ? *travel_rate_ * printed(time) : printed(axial);
    lines_.push_back({at, printed(axial), printed(volumetric)});
    while (lines_.size() > 2 && lines_[1].travel <= at - kWidth) lines_.pop_front();
    if (lines_.size() < 2) return std::numeric_limits<double>::quiet_NaN();
    return dilatancyAngleDeg(lines_.back().volumetric - lines_.front().volumetric, lines_.back().axial - lines_.front().axial);
  }

 private:
  struct Line {
    double travel, axial, volumetric;
  };
  std::optional<double> travel_rate_;
  std::deque<Line> lines_;
};

// Rank 0 of a job (or its only rank) writes the run folder.
bool writesRunFolder(const RunSettings& s) { return !s.link || s.link->rank() == 0; }

// The run loop shared by a new and a resumed run.
class Runner {
 public:
  Runner(TriaxialTest& test, const TriaxialConfig& config, RunBookkeeping& run, const RunSettings& settings)
      : test_(test),
        config_(config),
        run_(run),
        settings_(settings),
        config_text_(writeTriaxialConfigText(config)),
        dilatancy_(config.test.control == TestParams::Control::Cyclic
                       ? std::optional<double>(config.test.velocity / test.initialHeight())
                       : std::nullopt) {
    if (!writes_) return;
    // The lines written so far (a resumed run's) feed the dilatancy window.
    const Series written = readSeries(settings.dir + "/series.csv");
    if (written.size() > 0)
      for (std::size_t k = 0; k < written.size(); ++k) {
        dilatancy_.add(written["time_s"][k], written["axial_strain"][k], written["volumetric_strain"][k]);
        noteHolding(written["time_s"][k], written["sigma_Pa"][k]);
      }
    series_.open(settings.dir + "/series.csv", std::ios::app);
    if (!series_) throw InputError(settings.dir + "/series.csv: cannot write");
  }

  void writeSeriesLine(double steps_per_second) {
    TestMeasures m = test_.measure();
    if (writes_) {
      m.dilatancy_angle_deg = dilatancy_.add(m.time, m.axial_strain, m.volumetric_strain);
      const std::string line = seriesLine(m, steps_per_second);
      series_ << line << std::flush;  // one whole line at a time
      run_.series_bytes += line.size();
      if (settings_.progress) settings_.progress(m, steps_per_second, end_step_);
    }
    if (const std::optional<StressServo>& servo = test_.servo()) {
      if (m.axial_strain >= config_.test.to_strain) {
        checkpoint();
        throw std::runtime_error("the stress servo has run the platen to axial strain " + std::to_string(m.axial_strain) +
                                 " ([test] to_strain) at t = " + std::to_string(m.time) + " s with sigma = " +
                                 std::to_string(m.stress) + " Pa: the sample does not carry " +
                                 std::to_string(servo->target) + " Pa; the run is stopped, its checkpoint written");
      }
      noteHolding(m.time, m.stress);
      if (settings_.link) {  // rank 0's, which read the lines before a resume
        std::array<double, 1> holding{holding_ ? 1.0 : 0.0};
        settings_.link->broadcast(holding, 0);
        holding_ = holding[0] != 0.0;
      }
      if (holding_ && std::abs(printed(m.stress) / servo->target - 1.0) > kLostTarget) {
        checkpoint();
        throw std::runtime_error("the stress servo lost its target " + std::to_string(servo->target) + " Pa: sigma = " +
                                 std::to_string(m.stress) + " Pa at t = " + std::to_string(m.time) +
                                 " s; the run is stopped, its checkpoint written");
      }
    }
    if (test_.volumeServo() && std::abs(m.volumetric_strain) > kLostVolume) {
      checkpoint();
      throw std::runtime_error(
          "the volume servo lost the sample's volume: volumetric strain " + std::to_string(m.volumetric_strain) +
          " at axial strain " + std::to_string(m.axial_strain) + " with sigma_c = " + std::to_string(m.confining_pressure) +
          " Pa" + (m.confining_pressure == 0.0 ? " (the membrane cannot let a contracting sample out further)" : "") +
          "; the run is stopped, its checkpoint written");
    }
    if (m.grains_outside > 0) {
      checkpoint();
      throw std::runtime_error(std::to_string(m.grains_outside) + " grain(s) left the membrane by step " +
                               std::to_string(m.step) + " (strain " + std::to_string(m.axial_strain) +
                               "); the run is stopped, its checkpoint written");
    }
  }

  void snapshot() {
    run_.snapshots.push_back(
        writeSnapshot(settings_.dir, snapshotName(run_.snapshots.size()), test_, config_text_, settings_.version));
    if (writes_) writeXdmf(settings_.dir + "/snapshots.xdmf", run_.snapshots);
  }

  void checkpoint() {
    run_.axial_strain = test_.axialStrain();
    const TestState state = test_.save();
    if (writes_) writeCheckpoint(settings_.dir + "/checkpoint.h5", state, run_, config_text_);
    last_checkpoint_ = Clock::now();
  }

  // Whether a checkpoint is due by the clock, and whether a stop is asked for: rank 0's answer.
  std::pair<bool, bool> clockAndStop() const {
    const double since = std::chrono::duration<double>(Clock::now() - last_checkpoint_).count();
    std::array<double, 2> v{since >= settings_.checkpoint_seconds ? 1.0 : 0.0,
                            settings_.stop_requested && settings_.stop_requested() ? 1.0 : 0.0};
    if (settings_.link) settings_.link->broadcast(v, 0);
    return {v[0] != 0.0, v[1] != 0.0};
  }

  // Runs to the platen's travel `to_travel` (TriaxialTest::travel).
  RunOutcome run(double to_travel) {
    const TestParams& p = config_.test;
    end_step_ = test_.stepAtTravel(to_travel);
    auto step = [&] { return test_.granular().stepCount(); };
    auto nextSnapshotStep = [&] { return test_.stepAtTravel(static_cast<double>(run_.snapshots.size()) * p.snapshot_every); };
    auto last_line = Clock::now();
    std::int64_t last_line_step = step();
    while (step() < end_step_) {
      const std::int64_t s = step();
      std::int64_t next = std::min({end_step_, (s / p.series_every + 1) * p.series_every,
                                    (s / p.checkpoint_every + 1) * p.checkpoint_every});
      const std::int64_t snap = nextSnapshotStep();
      if (snap > s) next = std::min(next, snap);
      test_.advance(next - s);
      const std::int64_t now = step();
      if (now % p.series_every == 0 || now == end_step_) {
        const double seconds = std::chrono::duration<double>(Clock::now() - last_line).count();
        writeSeriesLine(seconds > 0 ? static_cast<double>(now - last_line_step) / seconds : 0.0);
        last_line = Clock::now();
        last_line_step = now;
      }
      if (now >= nextSnapshotStep()) snapshot();
      const auto [clock_due, stop] = clockAndStop();
      if (now % p.checkpoint_every == 0 || clock_due) checkpoint();
      if (stop) {
        checkpoint();
        return RunOutcome::Stopped;
      }
    }
    // The end, if the last snapshot was taken before it (the same answer on every rank of a job).
    const double now = static_cast<double>(step() - test_.firstStep()) * config_.model.dt;  // [s] since t0
    if (run_.snapshots.back().time < now - 1e-3 * config_.model.dt) snapshot();
    checkpoint();
    if (test_.servo() && !holding_)
      throw std::runtime_error("the stress servo did not reach its target " + std::to_string(test_.servo()->target) +
                               " Pa by the end of the hold (sigma = " + std::to_string(test_.axialStress()) +
                               " Pa): the hold is shorter than the servo takes on this sample (docs/model.md); "
                               "its checkpoint is written");
    const std::string text = report(to_travel);
    if (writes_) writeText(settings_.dir + "/report.txt", text);
    return RunOutcome::Finished;
  }

 private:
  std::string report(double to_travel) const {
    const TestMeasures m = test_.measure();
    const TestParams& p = config_.test;
    char target[160];
    if (p.control == TestParams::Control::Cyclic)
      std::snprintf(target, sizeof target, "after %d cycles between %.5f and %.5f, travel %.5f", p.cycles, p.strain_min,
                    p.strain_max, to_travel);
    else if (p.control == TestParams::Control::Stress)
      std::snprintf(target, sizeof target, "under stress control: sigma to %.6g Pa at %.6g Pa/s, held %.6g s",
                    p.axial_stress, p.stress_rate, p.hold_time);
    else if (p.control == TestParams::Control::ConstantVolume)
      std::snprintf(target, sizeof target, "target %.5f at constant volume, sigma_c now %.6g Pa", to_travel,
                    m.confining_pressure);
    else
      std::snprintf(target, sizeof target, "target %.5f", to_travel);
    char buf[900];
    std::snprintf(buf, sizeof buf,
                  "triaxial test: %lld grains, platen at %.4g m/s, tilt %s\n"
                  "  reached       axial strain %.5f (%s) at step %lld, t = %.6f s\n"
                  "  stress        sigma = %.6g Pa, sigma/sigma0 = %.5f (sigma0 = %.6g Pa)\n"
                  "  volume        %.6g m^3, volumetric strain %.5f\n"
                  "  platen tilt   %.4g, %.4g rad\n"
                  "  snapshots     %zu\n",
                  static_cast<long long>(test_.grainCount()), config_.test.velocity, config_.test.tilt ? "on" : "off",
                  m.axial_strain, target, static_cast<long long>(m.step), m.time, m.stress, m.stress_ratio,
                  test_.initialStress(), m.volume, m.volumetric_strain, m.tilt_x, m.tilt_y, run_.snapshots.size());
    return buf;
  }

  // Stress control: whether the servo has reached its target (sigma within kReached of it) by
  // this line, from the values as series.csv prints them (a resumed run reads them back).
  static constexpr double kReached = 0.005, kLostTarget = 0.05;
  // Constant volume: |eps_v| past which the servo has lost the volume (ten times its goal of 1e-4).
  static constexpr double kLostVolume = 1e-3;
  bool noteHolding(double time, double stress) {
    const std::optional<StressServo>& servo = test_.servo();
    if (servo && printed(time) >= servo->reachedAt() && std::abs(printed(stress) / servo->target - 1.0) <= kReached)
      holding_ = true;
    return holding_;
  }

  TriaxialTest& test_;
  const TriaxialConfig& config_;
  RunBookkeeping& run_;
  const RunSettings& settings_;
  const bool writes_ = writesRunFolder(settings_);
  std::string config_text_;
  std::ofstream series_;
  std::int64_t end_step_ = 0;
  DilatancyWindow dilatancy_;
  bool holding_ = false;  // stress control: the target reached (noteHolding)
  Clock::time_point last_checkpoint_ = Clock::now();
};

// Whether the test can run to `to_travel` (strain control: that axial strain) and then down to
// axial strain `deepest`.
void checkReachable(const TriaxialTest& test, double to_travel, double deepest, double grain_diameter) {
  const double height = test.initialHeight() * (1.0 - deepest);
  if (test.params().control == TestParams::Control::Cyclic) {
    if (!(to_travel > test.travel()))
      throw InputError("the cyclic test has ended: it has run its " + std::to_string(test.params().cycles) + " cycles");
  } else if (test.params().control == TestParams::Control::Stress) {
    if (!(to_travel > test.travel())) throw InputError("the stress-controlled test has ended: its hold is over");
    if (!(deepest > test.axialStrain()))
      throw InputError("the run is at axial strain " + std::to_string(test.axialStrain()) +
                       " already, past its stop at axial strain " + std::to_string(deepest));
  } else if (!(to_travel > test.axialStrain())) {
    throw InputError("the run is at axial strain " + std::to_string(test.axialStrain()) + " already; axial strain " +
                     std::to_string(to_travel) + " cannot be reached by compressing");
  }
  if (height < 4.0 * grain_diameter)
    throw InputError("axial strain " + std::to_string(deepest) + " would leave the sample " +
                     std::to_string(1e3 * height) + " mm high, under four grain diameters: it cannot be reached");
}

// The deepest axial strain of a test (strain control: to_strain; stress control: its stop).
double deepestStrain(const TestParams& p) { return p.control == TestParams::Control::Cyclic ? p.strain_max : p.to_strain; }

}  // namespace

TriaxialConfig runConfig(const TriaxialConfig& sample_config, const TriaxialConfig& config) {
  // What a run may choose: its test, the contact law and the time step it runs the grains with.
  auto runsWith = [](TriaxialConfig to, const TriaxialConfig& from) {
    to.test = from.test;
    to.model.contact = from.model.contact;
    to.model.tangential_damping = from.model.tangential_damping;
    to.model.dt = from.model.dt;
    return to;
  };
  if (writeTriaxialConfigText(runsWith(config, sample_config)) != writeTriaxialConfigText(sample_config))
    throw InputError(
        "the config differs from the sample's outside [test], [contact] and [time]; a run takes everything else from "
        "its sample (leave the other tables out, or prepare a sample with them)");
  return runsWith(sample_config, config);
}

RunOutcome startRun(const SampleFolder& folder, const TriaxialConfig& run_config, const RunSettings& settings,
                    bool overwrite) {
  const TriaxialConfig config = runConfig(folder.sample.config, run_config);
  const bool writes = writesRunFolder(settings);
  if (!overwrite && fs::exists(settings.dir))
    throw InputError("'" + settings.dir + "' exists; pass --force to overwrite it");
  PreparedSample sample = folder.sample;
  sample.config = config;
  TriaxialTest test(sample, settings.threads, settings.kernel, settings.link);
  checkReachable(test, test.endTravel(), deepestStrain(config.test), config.grains.diameter_mean);
  if (writes) {  // an old folder goes once the test stands (a refusal leaves it as it was)
    fs::remove_all(settings.dir);
    fs::create_directories(settings.dir + "/snapshots");
    writeSampleFolder(settings.dir + "/sample", folder.sample, folder.report, false);
    writeText(settings.dir + "/run.toml", "# The configuration of this run (docs/config.md).\n" + writeTriaxialConfigText(config));
    std::ofstream series(settings.dir + "/series.csv");
    series << seriesHeader();
  }
  RunBookkeeping run;
  run.series_bytes = seriesHeader().size();
  Runner runner(test, config, run, settings);
  runner.writeSeriesLine(0.0);
  runner.snapshot();    // strain 0
  runner.checkpoint();  // a run killed from here on resumes, the settling not lost
  return runner.run(test.endTravel());
}

RunOutcome startRun(const SampleFolder& folder, const TestParams& test, const RunSettings& settings, bool overwrite) {
  TriaxialConfig config = folder.sample.config;
  config.test = test;
  return startRun(folder, config, settings, overwrite);
}

RunOutcome resumeRun(const RunSettings& settings, std::optional<double> to_strain) {
  const std::string dir = settings.dir;
  if (!fs::is_directory(dir)) throw InputError("'" + dir + "' is not a run folder");
  for (const char* file : {"run.toml", "checkpoint.h5", "series.csv"})
    if (!fs::exists(dir + "/" + file)) throw InputError("'" + dir + "' has no " + file + ": not a run folder, or not started");
  SampleFolder sample = readSampleFolder(dir + "/sample");
  const TriaxialConfig config = readTriaxialConfigFile(dir + "/run.toml");
  sample.sample.config = runConfig(sample.sample.config, config);
  TestState state;
  RunBookkeeping run;
  readCheckpoint(dir + "/checkpoint.h5", withMembrane(sample.sample).model, state, run);
  if (fs::file_size(dir + "/series.csv") < run.series_bytes)
    throw InputError(dir + "/series.csv is shorter than at the checkpoint");
  std::string header;
  std::getline(std::ifstream(dir + "/series.csv") >> std::ws, header);
  if (header + "\n" != seriesHeader())
    throw InputError(dir + "/series.csv has the columns of another version of triax; resume the run with the build "
                           "that started it");
  const TestParams::Control control = config.test.control;
  if (to_strain && control == TestParams::Control::Cyclic)
    throw InputError("a cyclic test ends with its last cycle: --to-strain is for strain control");
  // Every rank has read the folder once the test stands (its construction is collective).
  TriaxialTest test(sample.sample, state, settings.threads, settings.kernel, settings.link);
  // The strain to reach (strain control) or to stop at (stress control).
  const double target = to_strain.value_or(config.test.to_strain);
  const bool to_its_strain = control == TestParams::Control::Strain || control == TestParams::Control::ConstantVolume;
  const double end = to_its_strain ? target : test.endTravel();
  checkReachable(test, end, control == TestParams::Control::Cyclic ? config.test.strain_max : target,
                 sample.sample.config.grains.diameter_mean);
  const bool new_end = control != TestParams::Control::Cyclic && target != config.test.to_strain;
  if (new_end) sample.sample.config.test.to_strain = target;  // the run's end from now on
  if (writesRunFolder(settings)) {
    if (new_end)
      writeText(dir + "/run.toml",
                "# The configuration of this run (docs/config.md).\n" + writeTriaxialConfigText(sample.sample.config));
    // series.csv back to where the checkpoint was: lines after it are written again.
    fs::resize_file(dir + "/series.csv", run.series_bytes);
  }
  Runner runner(test, sample.sample.config, run, settings);
  return runner.run(end);
}

}  // namespace triax
