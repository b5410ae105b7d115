// triax plot: the paper's figures for a set of runs. For each run it analyses the last strain
// interval (the last two snapshots: the shear band active now), pools the analyses for the
// correlation, and has a small Python program (scenarios/plot/triax_plot.py, Debian's
// matplotlib and h5py) draw the stress-strain curves, the stress paths, the cross sections and the
// correlation.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <sys/wait.h>

#include "Commands.hpp"
#include "triax/formats/AtomicFile.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/BandReport.hpp"
#include "triax/scenarios/GrainAnalysis.hpp"
#include "triax/scenarios/RunFiles.hpp"

namespace triax::cli {
namespace {

std::string shellQuoted(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

Runner addPlotCommand(CLI::App& app) {
  struct Options {
    std::vector<std::string> runs;
    std::string out, quantity = "S";
    bool force = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("plot", "Draw the paper's figures for runs: stress-strain, cross sections, correlation");
  cmd->add_option("RUNDIR", o->runs, "Run folders of triax run")->required();
  cmd->add_option("--out", o->out, "Folder for the PNG files and the analyses")->required();
  cmd->add_option("--quantity", o->quantity, "Colour of the cross sections: S, void_ratio, Z or R (default S)");
  cmd->add_flag("--force", o->force, "Overwrite an existing folder's files");
  return [o]() {
    if (o->quantity != "S" && o->quantity != "void_ratio" && o->quantity != "Z" && o->quantity != "R")
      throw InputError("--quantity must be S, void_ratio, Z or R, got '" + o->quantity + "'");
    if (!o->force && std::filesystem::exists(o->out)) throw InputError("'" + o->out + "' exists; pass --force to overwrite it");
    std::vector<std::pair<std::string, std::string>> checked;  // run, its last snapshot
    for (const std::string& run : o->runs) {
      if (!std::filesystem::exists(run + "/series.csv")) throw InputError("'" + run + "' is not a run folder");
      const std::vector<SnapshotEntry> snapshots = listSnapshots(run);
      if (snapshots.size() < 2) throw InputError("'" + run + "' has fewer than two snapshots: nothing to analyse");
      checked.emplace_back(run, run + "/" + snapshots.back().file);
    }
    std::filesystem::create_directories(o->out);
    std::vector<std::string> analyses, band_files;
    for (const auto& [run, last] : checked) {
      const std::vector<SnapshotEntry> snapshots = listSnapshots(run);
      const GrainAnalysis a = analyzeStates(run + "/" + snapshots[snapshots.size() - 2].file, last);
      const std::string stem = o->out + "/" + std::filesystem::path(run).lexically_normal().filename().string();
      writeAnalysisCsv(stem + "-analysis.csv", a, true);
      addAnalysisToSnapshot(a);
      analyses.push_back(stem + "-analysis.csv");
      // The band, whose plane's azimuth the vertical slice follows (none: too few grains with an S).
      band_files.push_back(stem + "-bands.json");
      try {
        AtomicFile json(band_files.back(), true);
        json.stream() << formatBandJson(fitBands(a), a);
        json.commit();
      } catch (const InputError&) {
        std::filesystem::remove(band_files.back());
      }
    }
    const analysis::Correlation c = analysis::correlate(readAnalysisCsv(analyses));
    writeCorrelation(o->out, c, true);
    std::fprintf(stderr, "%s", formatFit(c).c_str());

    const char* python = std::getenv("TRIAX_PYTHON");
    std::string command = std::string(python ? python : "/usr/bin/python3") + " " + shellQuoted(TRIAX_PLOT_SCRIPT) +
                          " --out " + shellQuoted(o->out) + " --quantity " + o->quantity;
    for (std::size_t k = 0; k < checked.size(); ++k)
      command += " --run " + shellQuoted(checked[k].first) + " " + shellQuoted(checked[k].second) + " " +
                 shellQuoted(band_files[k]);
    const int status = std::system(command.c_str());
    if (status != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
      throw std::runtime_error("drawing the figures failed (" + command +
                               "); it needs Debian's python3-matplotlib and python3-h5py (scripts/common.sh installs them)");
    std::fprintf(stderr, "figures in %s: stress_strain.png, stress_path.png, cross_sections_<run>.png, correlation.png\n", o->out.c_str());
    return 0;
  };
}

}  // namespace triax::cli
