#include "triax/scenarios/GrainAnalysis.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "triax/analysis/ContactCount.hpp"
#include "triax/granular/AtomicFile.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/Hdf5File.hpp"
#include "triax/scenarios/RunFiles.hpp"

namespace triax {

GrainAnalysis analyzeStates(const std::string& reference, const std::string& current) {
  GrainAnalysis a;
  a.reference = readGrainState(reference);
  a.current = readGrainState(current);
  if (a.reference.id != a.current.id)
    throw InputError("the two states do not hold the same grains (" + std::to_string(a.reference.id.size()) + " and " +
                     std::to_string(a.current.id.size()) + " ids, or other ids)");
  const auto t0 = std::chrono::steady_clock::now();
  a.measures = analysis::computeLocalMeasures({a.reference.position, a.reference.radius}, a.current.position);
  a.coordination = analysis::countContacts(a.current.position, a.current.radius);
  a.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const Vec3& w : a.current.angular_velocity) a.spin.push_back(norm(w));
  return a;
}

void writeAnalysisCsv(const std::string& path, const GrainAnalysis& a, bool overwrite) {
  AtomicFile csv(path, overwrite);
  csv.stream() << "id,S,void_ratio,Z,R,boundary\n";
  char line[200];
  const analysis::LocalMeasures& m = a.measures;
  for (std::size_t k = 0; k < a.reference.id.size(); ++k) {
    std::snprintf(line, sizeof line, "%lld,%.9g,%.9g,%d,%.9g,%d\n", static_cast<long long>(a.reference.id[k]),
                  m.shear_intensity[k], m.void_ratio[k], a.coordination[k], a.spin[k], static_cast<int>(m.boundary[k]));
    csv.stream() << line;
  }
  csv.commit();
}

void addAnalysisToSnapshot(const GrainAnalysis& a) {
  if (!a.current.is_snapshot) return;
  const analysis::LocalMeasures& m = a.measures;
  Hdf5Writer h5(a.current.source, Hdf5Writer::Update{});
  h5.write("analysis/S", m.shear_intensity);
  h5.write("analysis/void_ratio", m.void_ratio);
  h5.write("analysis/Z", std::vector<std::int32_t>(a.coordination.begin(), a.coordination.end()));
  h5.write("analysis/R", a.spin);
  h5.write("analysis/boundary", std::vector<std::int32_t>(m.boundary.begin(), m.boundary.end()));
  h5.attribute("/analysis", "reference", a.reference.source);
  h5.commit();
  const std::filesystem::path run = std::filesystem::path(a.current.source).parent_path().parent_path();
  if (std::filesystem::exists(run / "snapshots.xdmf")) writeXdmf((run / "snapshots.xdmf").string(), listSnapshots(run.string()));
}

std::vector<analysis::GrainSample> readAnalysisCsv(const std::vector<std::string>& paths) {
  std::vector<analysis::GrainSample> out;
  for (const std::string& path : paths) {
    std::ifstream in(path);
    if (!in) throw InputError(path + ": no such file");
    std::string line;
    std::getline(in, line);
    if (line != "id,S,void_ratio,Z,R,boundary") throw InputError(path + ": not an analysis CSV (triax analyze)");
    for (int row = 2; std::getline(in, line); ++row) {
      std::istringstream cells(line);
      std::string cell;
      double v[6];
      int k = 0;
      for (; k < 6 && std::getline(cells, cell, ','); ++k) v[k] = std::strtod(cell.c_str(), nullptr);
      if (k != 6) throw InputError(path + ":" + std::to_string(row) + ": six columns expected");
      if (v[5] != 0.0) continue;  // boundary grain
      out.push_back({v[1], v[2], v[3], v[4]});
    }
  }
  return out;
}

std::string formatFit(const analysis::Correlation& c) {
  std::string s;
  char line[200];
  std::snprintf(line, sizeof line, "%zu grains, %zu bins; S_av = %.6g\n", c.grains, c.bins.size(), c.S_av);
  s += line;
  for (int q = 0; q < 3; ++q) {
    std::snprintf(line, sizeof line, "  %-10s  X_av = %-10.5g alpha = %-9.4g xi0 = %-10.4g fluctuation = %.4g\n",
                  analysis::kQuantityName[q], c.X_av[q], c.fit[q].alpha, c.fit[q].xi0, c.fit[q].residual);
    s += line;
  }
  return s;
}

void writeCorrelation(const std::string& dir, const analysis::Correlation& c, bool overwrite) {
  AtomicFile csv(dir + "/correlation.csv", overwrite);
  csv.stream() << "eta,count,xi_void_ratio,xi_Z,xi_R,F_void_ratio,F_Z,F_R\n";
  char line[300];
  for (const analysis::CorrelationBin& b : c.bins) {
    double f[3];
    for (int q = 0; q < 3; ++q) f[q] = c.fit[q].alpha * (b.xi[q] - c.fit[q].xi0);
    std::snprintf(line, sizeof line, "%.9g,%zu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", b.eta, b.count, b.xi[0], b.xi[1], b.xi[2],
                  f[0], f[1], f[2]);
    csv.stream() << line;
  }
  csv.commit();
  AtomicFile fit(dir + "/fit.txt", overwrite);
  fit.stream() << "# F(xi) = alpha (xi - xi0) against eta = ln(S / S_av), xi = ln(X / X_av) (docs/model.md)\n"
               << formatFit(c);
  fit.commit();
}

}  // namespace triax
