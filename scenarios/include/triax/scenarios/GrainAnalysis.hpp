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
  analysis::LocalMeasures measures;    // S, and the reference state's power cells
  analysis::PowerCells current_cells;  // the current state's power cells
  std::vector<int> recount;            // grains overlapping each grain in the current state, recounted
  std::vector<double> spin;            // R: |angular velocity| in the current state [rad/s]
  std::vector<double> rotation;        // the angle each grain turned by from the reference state [rad] (NaN unknown)
  double seconds = 0.0;                // wall time of the measures

  // Z of the paper, the number of contacts: the engine's contacts with other grains where the
  // current state has them, else the recount.
  int coordination(std::size_t k) const { return current.grain_contacts.empty() ? recount[k] : current.grain_contacts[k]; }
  // The one population every quantity is measured on (docs/model.md, "The analysis"): S defined
  // (not on the reference state's hull) and the power cell inside the hull in both states.
  bool interior(std::size_t k) const {
    return !measures.boundary[k] && measures.cell_inside[k] && current_cells.cell_inside[k];
  }
};

// How the correlation reads the analyses (docs/model.md, "The analysis"): each choice of the
// default is the paper's reading; the others reproduce the former method, for comparison.
struct CorrelationMethod {
  bool void_ratio_current = true;  // nu of the current state (false: of the reference state)
  bool one_population = true;      // every quantity on the interior grains (false: S, Z, R on the
                                   // grains off the hull, nu where its cell is inside the hull)
  enum class Coordination { Engine, EngineAll, Recount } coordination = Coordination::Engine;
  // Engine: contacts with grains; EngineAll: with grains, membrane and platens; Recount: overlaps
  // recounted from the positions.
  bool spin_as_rotation = false;  // R: each grain's rotation over the interval (false: |angular velocity|)
};

// Throws InputError if the states cannot be read or hold other grains.
GrainAnalysis analyzeStates(const std::string& reference, const std::string& current);
// id,S,void_ratio,Z,R,boundary,interior,void_ratio_reference,Z_all,Z_recount,max_shear,rotation
// (docs/formats.md; nan where undefined).
void writeAnalysisCsv(const std::string& path, const GrainAnalysis& a, bool overwrite);
// If the current state is a snapshot: analysis/{S,void_ratio,Z,R,boundary} in it, and the run's
// XDMF rewritten to show them.
void addAnalysisToSnapshot(const GrainAnalysis& a);

// The grains of analysis CSV files as the method reads them, pooled.
std::vector<analysis::GrainSample> readAnalysisCsv(const std::vector<std::string>& paths,
                                                   const CorrelationMethod& method = {});
// correlation.csv (per bin: eta, count, xi and F of each quantity) and fit.txt in dir.
void writeCorrelation(const std::string& dir, const analysis::Correlation& c, bool overwrite);
std::string formatFit(const analysis::Correlation& c);

}  // namespace triax
