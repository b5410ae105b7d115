#pragma once
// What a study's folder says once its runs are analysed (docs/study.md): summary.csv (one line
// per run), bands.csv (one line per run and analysis strain), the correlation pooled over the runs
// at each analysis strain with the variants of its method, and the figures.
#include <functional>
#include <string>

#include "triax/scenarios/StudyPlan.hpp"

namespace triax {

// analysis/<run>/strain-<pct>, without an extension (.csv, .bands.json).
std::string analysisPath(const std::string& dir, const StudyRun& run, double strain);
// "strain-10.0" for 0.1.
std::string strainLabel(double strain);

// Writes what the runs and analyses in `dir` allow (a pooled correlation only where its inputs
// changed); with figures, draws them too (scenarios/plot/triax_study_plot.py). Thread-safe.
void writeStudyResults(const StudyPlan& plan, const std::string& dir, bool figures,
                       const std::function<void(const std::string&)>& log);

}  // namespace triax
