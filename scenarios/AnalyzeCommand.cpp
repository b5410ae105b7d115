// triax analyze: the paper's per-grain measures between two states of a run (docs/model.md,
// "The analysis"): shear intensity S, void ratio, coordination Z, spin R, boundary flag.
// triax correlate: their correlation with S, pooled over analyses (the paper's Fig. 3).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "Commands.hpp"
#include "triax/granular/Error.hpp"
#include "triax/formats/AtomicFile.hpp"
#include "triax/scenarios/BandReport.hpp"
#include "triax/scenarios/GrainAnalysis.hpp"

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
    const GrainAnalysis a = analyzeStates(o->reference, o->current);
    writeAnalysisCsv(o->out, a, o->force);
    addAnalysisToSnapshot(a);
    if (!o->quiet) {
      const analysis::LocalMeasures& m = a.measures;
      std::size_t boundary = 0;
      double s_sum = 0.0;
      for (std::size_t k = 0; k < m.boundary.size(); ++k) {
        boundary += m.boundary[k];
        if (!m.boundary[k]) s_sum += m.shear_intensity[k];
      }
      const std::size_t n = m.boundary.size();
      std::fprintf(stderr, "%zu grains, %zu on the boundary; mean S of the others %.4g; %zu tetrahedra; %.3f s\nwrote %s%s\n", n,
                   boundary, n > boundary ? s_sum / static_cast<double>(n - boundary) : 0.0, m.finite_cells, a.seconds,
                   o->out.c_str(), a.current.is_snapshot ? (" and the analysis datasets of " + a.current.source).c_str() : "");
    }
    return 0;
  };
}

Runner addBandsCommand(CLI::App& app) {
  struct Options {
    std::string reference, current, out, measure = "S";
    bool force = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("bands",
                                 "Classify and measure the shear band between two states: planar, conical, a horizontal "
                                 "zone, an hourglass, unresolved or diffuse");
  cmd->add_option("--reference", o->reference, "Reference state: RUNDIR@9%, a snapshot .h5 or a particle CSV")->required();
  cmd->add_option("--current", o->current, "Current state, the same kinds")->required();
  cmd->add_option("--out", o->out, "JSON file to write (docs/formats.md, \"Band geometry\")");
  cmd->add_option("--measure", o->measure, "The field the band is fitted to: S (the paper's) or max_shear ((e1 - e3) / 2)")
      ->check(CLI::IsMember({"S", "max_shear"}));
  cmd->add_flag("--force", o->force, "Overwrite an existing output file");
  return [o]() {
    if (!o->out.empty() && !o->force && std::filesystem::exists(o->out))
      throw InputError("'" + o->out + "' exists; pass --force to overwrite it");
    const GrainAnalysis a = analyzeStates(o->reference, o->current);
    const ShearMeasure measure = o->measure == "S" ? ShearMeasure::Intensity : ShearMeasure::MaximumShear;
    const analysis::BandGeometry g = fitBands(a, measure);
    if (!o->out.empty()) {
      AtomicFile json(o->out, o->force);
      json.stream() << formatBandJson(g, a, measure);
      json.commit();
    }
    std::fprintf(stdout, "%s\n", formatBandLine(g).c_str());
    return 0;
  };
}

Runner addCorrelateCommand(CLI::App& app) {
  struct Options {
    std::vector<std::string> inputs;
    std::string out, fit = "unweighted", void_ratio = "current", population = "interior", z = "engine", r = "spin",
                bins = "all";
    analysis::CorrelationOptions correlation;
    bool force = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("correlate", "Correlate void ratio, Z and R with S (the paper's Fig. 3), pooling analyses");
  cmd->add_option("ANALYSIS", o->inputs, "CSV files of triax analyze (several are pooled)")->required();
  cmd->add_option("--out", o->out, "Folder for correlation.csv and fit.txt")->required();
  cmd->add_option("--bins-per-decade", o->correlation.bins_per_decade, "Logarithmic bins of S per decade (default 10)");
  cmd->add_option("--min-count", o->correlation.min_count, "Bins with fewer grains are left out (default 20)");
  cmd->add_option("--fit", o->fit, "unweighted (every bin alike, default) or weighted (by the bins' grain counts)");
  cmd->add_option("--void-ratio", o->void_ratio, "State of the void ratio: current (default) or reference");
  cmd->add_option("--population", o->population,
                  "interior (one population for all quantities, default) or per-quantity (S, Z, R off the hull; nu "
                  "where its cell is inside)");
  cmd->add_option("--z", o->z, "Coordination: engine (contacts with grains, default), engine-all (with membrane and platens) or recount");
  cmd->add_option("--r", o->r, "R: spin (|angular velocity| in the current state, default) or rotation (the angle each grain turned by over the interval)");
  cmd->add_option("--bins", o->bins, "The bins the fit takes: all (default) or band (those with eta > 0)");
  cmd->add_option("--bootstrap", o->correlation.resamples, "Resamples for 95 % intervals of alpha (default 0: none)");
  cmd->add_flag("--force", o->force, "Overwrite existing files");
  return [o]() {
    auto choose = [](const std::string& value, const char* option, std::initializer_list<const char*> allowed) {
      int k = 0;
      for (const char* a : allowed) {
        if (value == a) return k;
        ++k;
      }
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      throw InputError(std::string(option) + " must be one of " + list + ", got '" + value + "'");
    };
    o->correlation.weighted = choose(o->fit, "--fit", {"unweighted", "weighted"}) == 1;
    o->correlation.band_only = choose(o->bins, "--bins", {"all", "band"}) == 1;
    if (o->correlation.resamples < 0) throw InputError("--bootstrap must be zero or positive");
    CorrelationMethod method;
    method.void_ratio_current = choose(o->void_ratio, "--void-ratio", {"current", "reference"}) == 0;
    method.one_population = choose(o->population, "--population", {"interior", "per-quantity"}) == 0;
    method.coordination =
        static_cast<CorrelationMethod::Coordination>(choose(o->z, "--z", {"engine", "engine-all", "recount"}));
    method.spin_as_rotation = choose(o->r, "--r", {"spin", "rotation"}) == 1;
    std::filesystem::create_directories(o->out);
    const analysis::Correlation c = analysis::correlate(readAnalysisCsv(o->inputs, method), o->correlation);
    writeCorrelation(o->out, c, o->force);
    std::fprintf(stdout, "%s", formatFit(c).c_str());
    return 0;
  };
}

}  // namespace triax::cli
