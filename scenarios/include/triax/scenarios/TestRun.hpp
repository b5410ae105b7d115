#pragma once
// A triaxial test run into a run folder (docs/formats.md, "Run folder"):
//   run.toml        the whole configuration of the run (the sample's, with the test's [test]);
//   sample/         the sample folder it started from;
//   series.csv      one line every series_every steps, written as the run goes;
//   snapshots/      HDF5 snapshots every snapshot_every of axial strain, from strain 0;
//   snapshots.xdmf  the index ParaView opens (grains as points, the membrane as triangles);
//   checkpoint.h5   the whole state: at t0 (after the settling), every checkpoint_every steps and
//                   every checkpoint_seconds of wall-clock time, on a stop and at the end;
//   report.txt      at the end: what was reached.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "triax/scenarios/SampleFiles.hpp"
#include "triax/scenarios/TriaxialTest.hpp"

namespace triax {

// On a job of several ranks (link), every rank runs alike; rank 0 alone writes the run folder,
// and its clock and stop request decide for all.
struct RunSettings {
  std::string dir;
  int threads = 1;
  KernelTarget kernel = KernelTarget::Auto;
  RankLink* link = nullptr;               // the job's other ranks; null: one rank
  std::string version;                   // of the program, into every snapshot
  std::function<bool()> stop_requested;  // polled between steps: true writes a checkpoint and stops
  double checkpoint_seconds = 600.0;     // a checkpoint at least this often in wall-clock time too
  // After every line of series.csv: the measures, the steps/s since the last line, the last step.
  std::function<void(const TestMeasures&, double steps_per_second, std::int64_t end_step)> progress;
};

enum class RunOutcome { Finished, Stopped };

// The run's configuration: the sample's, with the test, the contact law and the time step of
// `config`. Throws InputError if `config` differs from the sample's anywhere else (a run continues
// the sample it was prepared for).
TriaxialConfig runConfig(const TriaxialConfig& sample_config, const TriaxialConfig& config);

// A new run in settings.dir, which must not exist (overwrite: it is removed first), of the sample
// under the run config (runConfig: its test, contact law and time step; the rest must be the
// sample's). The run folder keeps the sample as it was prepared.
RunOutcome startRun(const SampleFolder& sample, const TriaxialConfig& run_config, const RunSettings& settings,
                    bool overwrite);
// The same with the sample's config and this test.
RunOutcome startRun(const SampleFolder& sample, const TestParams& test, const RunSettings& settings, bool overwrite);
// Continues the run in settings.dir from its checkpoint; to_strain, if given, replaces the end.
RunOutcome resumeRun(const RunSettings& settings, std::optional<double> to_strain);

}  // namespace triax
