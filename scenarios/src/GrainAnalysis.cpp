#include "triax/scenarios/GrainAnalysis.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "triax/analysis/ContactCount.hpp"
#include "triax/formats/AtomicFile.hpp"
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
  a.current_cells = analysis::computePowerCells({a.current.position, a.current.radius});
  a.recount = analysis::countContacts(a.current.position, a.current.radius);
  a.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const Vec3& w : a.current.angular_velocity) a.spin.push_back(norm(w));
  const bool turned = !a.reference.orientation.empty() && !a.current.orientation.empty();
  for (std::size_t k = 0; k < a.current.id.size(); ++k)
    a.rotation.push_back(turned ? rotationAngle(a.reference.orientation[k], a.current.orientation[k]) : std::nan(""));
  return a;
}

namespace {

constexpr const char* kAnalysisHeader =
    "id,S,void_ratio,Z,R,boundary,interior,void_ratio_reference,Z_all,Z_recount,max_shear,rotation";

}  // namespace

void writeAnalysisCsv(const std::string& path, const GrainAnalysis& a, bool overwrite) {
  AtomicFile csv(path, overwrite);
  csv.stream() << kAnalysisHeader << "\n";
  char line[300];
  const analysis::LocalMeasures& m = a.measures;
  for (std::size_t k = 0; k < a.reference.id.size(); ++k) {
    const double all = a.current.all_contacts.empty() ? std::nan("") : a.current.all_contacts[k];
    std::snprintf(line, sizeof line, "%lld,%.9g,%.9g,%d,%.9g,%d,%d,%.9g,%.9g,%d,%.9g,%.9g\n",
                  static_cast<long long>(a.reference.id[k]), m.shear_intensity[k], a.current_cells.void_ratio[k],
                  a.coordination(k), a.spin[k], static_cast<int>(m.boundary[k]), static_cast<int>(a.interior(k)),
                  m.void_ratio[k], all, a.recount[k], m.maximum_shear[k], a.rotation[k]);
    csv.stream() << line;
  }
  csv.commit();
}

void addAnalysisToSnapshot(const GrainAnalysis& a) {
  if (!a.current.is_snapshot) return;
  const analysis::LocalMeasures& m = a.measures;
  Hdf5Writer h5(a.current.source, Hdf5Writer::Update{});
  std::vector<std::int32_t> z(m.boundary.size());
  for (std::size_t k = 0; k < z.size(); ++k) z[k] = a.coordination(k);
  h5.write("analysis/S", m.shear_intensity);
  h5.write("analysis/max_shear", m.maximum_shear);
  h5.write("analysis/void_ratio", a.current_cells.void_ratio);
  h5.write("analysis/Z", z);
  h5.write("analysis/R", a.spin);
  h5.write("analysis/boundary", std::vector<std::int32_t>(m.boundary.begin(), m.boundary.end()));
  h5.attribute("/analysis", "reference", a.reference.source);
  h5.commit();
  const std::filesystem::path run = std::filesystem::path(a.current.source).parent_path().parent_path();
  if (std::filesystem::exists(run / "snapshots.xdmf")) writeXdmf((run / "snapshots.xdmf").string(), listSnapshots(run.string()));
}

std::vector<analysis::GrainSample> readAnalysisCsv(const std::vector<std::string>& paths, const CorrelationMethod& method) {
  std::vector<analysis::GrainSample> out;
  for (const std::string& path : paths) {
    std::ifstream in(path);
    if (!in) throw InputError(path + ": no such file");
    std::string line;
    std::getline(in, line);
    if (line != kAnalysisHeader)
      throw InputError(path + ": not an analysis CSV of this triax (header '" + std::string(kAnalysisHeader) +
                       "'; analyses of older versions: run triax analyze again)");
    enum { kId, kS, kNu, kZ, kR, kBoundary, kInterior, kNuReference, kZAll, kZRecount, kMaxShear, kRotation, kColumns };
    for (int row = 2; std::getline(in, line); ++row) {
      std::istringstream cells(line);
      std::string cell;
      double v[kColumns];
      int k = 0;
      for (; k < kColumns && std::getline(cells, cell, ','); ++k) v[k] = std::strtod(cell.c_str(), nullptr);
      if (k != kColumns) throw InputError(path + ":" + std::to_string(row) + ": " + std::to_string(kColumns) + " columns expected");
      if (method.one_population ? v[kInterior] == 0.0 : v[kBoundary] != 0.0) continue;
      const double z = method.coordination == CorrelationMethod::Coordination::Engine      ? v[kZ]
                       : method.coordination == CorrelationMethod::Coordination::EngineAll ? v[kZAll]
                                                                                          : v[kZRecount];
      out.push_back({v[kS], method.void_ratio_current ? v[kNu] : v[kNuReference], z,
                     method.spin_as_rotation ? v[kRotation] : v[kR]});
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
    std::snprintf(line, sizeof line, "  %-10s  X_av = %-10.5g alpha = %-9.4g xi0 = %-10.4g fluctuation = %-9.4g",
                  analysis::kQuantityName[q], c.X_av[q], c.fit[q].alpha, c.fit[q].xi0, c.fit[q].residual);
    s += line;
    const analysis::CollapseInterval& i = c.interval[q];
    if (std::isfinite(i.alpha_low)) {
      std::snprintf(line, sizeof line, " alpha 95 %% [%.4g, %.4g] fluctuation 95 %% [%.4g, %.4g]", i.alpha_low,
                    i.alpha_high, i.residual_low, i.residual_high);
      s += line;
    }
    std::snprintf(line, sizeof line, " fluctuation/sqrt|alpha| = %.4g\n", c.fit[q].residual / std::sqrt(std::abs(c.fit[q].alpha)));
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
