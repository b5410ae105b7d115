#pragma once
// The analysis of two states of a run's grains, and its files (docs/formats.md, "Analysis"):
// the per-grain CSV, the fields added to the current snapshot (and its run's XDMF), and the
// correlation of several analyses pooled.
#include <string>
#include <vector>

#include "triax/analysis/Correlation.hpp"
#include "triax/analysis/LocalMeasures.hpp"
#include "triax/scenarios/GrainStates.hpp"

namespace triax {

struct GrainAnalysis {
  GrainSnapshot reference, current;
  analysis::LocalMeasures measures;
  std::vector<int> coordination;     // Z: grains touching each grain in the current state
  std::vector<double> spin;          // R: |angular velocity| in the current state [rad/s]
  double seconds = 0.0;              // wall time of the measures
};

// Throws InputError if the states cannot be read or hold other grains.
GrainAnalysis analyzeStates(const std::string& reference, const std::string& current);
// id,S,void_ratio,Z,R,boundary (void_ratio nan where undefined).
void writeAnalysisCsv(const std::string& path, const GrainAnalysis& a, bool overwrite);
// If the current state is a snapshot: analysis/{S,void_ratio,Z,R,boundary} in it, and the run's
// XDMF rewritten to show them.
void addAnalysisToSnapshot(const GrainAnalysis& a);

// The interior grains of analysis CSV files, pooled.
std::vector<analysis::GrainSample> readAnalysisCsv(const std::vector<std::string>& paths);
// correlation.csv (per bin: eta, count, xi and F of each quantity) and fit.txt in dir.
void writeCorrelation(const std::string& dir, const analysis::Correlation& c, bool overwrite);
std::string formatFit(const analysis::Correlation& c);

}  // namespace triax
