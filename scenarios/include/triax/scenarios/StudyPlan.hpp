#pragma once
// What a study is (docs/study.md): samples, each prepared once, times the tests run on each, each
// run to its target strain, analysed at given strains and pooled. Read from a study file (TOML);
// every value is checked when read, and an error names the file and the key.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "triax/scenarios/TriaxialConfig.hpp"

namespace triax {

struct StudySample {
  std::string name;
  TriaxialConfig config;      // what it is prepared with (its [test] the runs' defaults)
  std::string folder;         // a sample prepared already (triax prepare) instead; empty: prepare
  std::vector<std::string> tests;  // names of the tests run on it
  std::optional<double> to_strain;  // its runs' end, unless their test gives one (none: the study's)
};

struct StudyTest {
  std::string name;
  // The test's tables over the sample's: [test] keys, and [contact] and [time], which a run may
  // change (docs/config.md). Kept as TOML text, applied to each sample's config.
  std::string tables;
};

struct StudyRun {
  std::string name;      // "<sample>-<test>", the run folder's name
  std::size_t sample = 0, test = 0;
  TriaxialConfig config;  // the sample's with the test's tables applied
};

struct StudyPlan {
  std::string source;                // the study file
  double to_strain = 0.1;            // every run's end, unless its test says
  std::vector<double> stages;        // every run reaches each before any goes on (ascending)
  std::vector<double> analyse_at;    // strains at which each run is analysed (ascending)
  double analysis_interval = 0.01;   // S between analyse_at - interval and analyse_at
  double band_at = 0.0;              // the analysis whose band geometry summary.csv gives
  std::vector<std::string> pool;     // samples (all their runs) and runs pooled for the correlation (all if empty)
  std::vector<StudySample> samples;
  std::vector<StudyTest> tests;      // A-D first, then the file's
  std::vector<StudyRun> runs;        // samples x their tests, in file order

  // Whether the correlation pools this run: the pool is empty, or names it or its sample.
  bool pools(const StudyRun& run) const;
};

// Throws InputError naming the file and the key.
StudyPlan readStudyFile(const std::string& path);
StudyPlan readStudyText(const std::string& text, const std::string& source_name, const std::string& base_dir);

// The strains at which a run stops on its way (the stages below its end, then its end).
std::vector<double> runStops(const StudyPlan& plan, const StudyRun& run);

}  // namespace triax
