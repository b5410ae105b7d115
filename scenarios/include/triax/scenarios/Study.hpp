#pragma once
// A study carried out in one folder (docs/study.md):
//   study.toml        the study file as it was given (a rerun must describe the same samples and runs)
//   samples/<name>/   the prepared samples (sample folders)
//   runs/<run>/       the run folders, <run> = <sample>-<test>
//   analysis/<run>/strain-<pct>.csv, .bands.json   the analysis of each run at each analysis strain
//   correlation/strain-<pct>/   the pooled correlation: correlation.csv, fit.txt, variants.csv
//   summary.csv, bands.csv      one line per run; one line per run and analysis strain
//   figures/                    Fig. 4 of every run, Fig. 3 pooled, Fig. 2 per run
// Running it again continues: what is done is kept, a run that was stopped or killed resumes from
// its checkpoint, and the results are those of a study that never stopped.
#include <functional>
#include <string>

#include "triax/granular/Simulation.hpp"
#include "triax/scenarios/StudyPlan.hpp"

namespace triax {

struct StudySettings {
  int threads = 1;                     // in all
  int parallel = 1;                    // runs at once, threads / parallel threads each
  KernelTarget kernel = KernelTarget::Auto;
  std::string version;                 // of the program, into every snapshot
  double checkpoint_seconds = 600.0;   // a run's checkpoint at least this often in wall-clock time
  bool figures = true;                 // draw the figures (Python with matplotlib)
  std::function<bool()> stop_requested;
  std::function<void(const std::string&)> progress;  // one status line, often
  std::function<void(const std::string&)> log;       // what is started and finished
};

enum class StudyOutcome { Finished, Stopped };

// Throws InputError if the folder holds another study's samples or runs.
StudyOutcome runStudy(const StudyPlan& plan, const std::string& study_text, const std::string& dir,
                      const StudySettings& settings);

}  // namespace triax
