#include "triax/scenarios/StudyResults.hpp"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "triax/formats/AtomicFile.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/BandReport.hpp"
#include "triax/scenarios/GrainAnalysis.hpp"
#include "triax/scenarios/RunSummary.hpp"
#include "triax/scenarios/SampleFiles.hpp"

namespace triax {
namespace {

namespace fs = std::filesystem;

std::mutex g_results;  // one writer of a study's results at a time

// A number as the CSV files give it: %.6g, "nan" where undefined.
std::string cell(double v) {
  if (!std::isfinite(v)) return "nan";
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

std::string join(const std::vector<std::string>& cells) {
  std::string line;
  for (const std::string& c : cells) line += (line.empty() ? "" : ",") + c;
  return line + "\n";
}

void writeCsv(const std::string& path, const std::string& text) {
  AtomicFile f(path, true);
  f.stream() << text;
  f.commit();
}

std::string percent(double strain) {
  char text[16];
  std::snprintf(text, sizeof text, "%g", 100.0 * strain);
  return text;
}

// The band columns of a geometry (summary.csv and bands.csv share them).
std::vector<std::string> bandCells(const analysis::BandGeometry& g) {
  const double d = g.mean_diameter;
  return {analysis::kBandTypeName[static_cast<int>(g.type)],
          cell(g.plane.dip_deg), cell(g.plane.azimuth_deg), cell(g.plane.thickness / d), cell(g.plane.explained),
          cell(g.plane.chance), cell(g.cone.apex_deg()), cell(g.cone.dip_deg()), cell(g.cone.axis_x),
          cell(g.cone.axis_y), cell(g.cone.apex_z), analysis::kConeNappesName[static_cast<int>(g.cone.nappes)],
          cell(g.cone.thickness / d), cell(g.cone.explained), cell(g.cone.chance),
          cell(g.generator_dip_deg), cell(g.margin), analysis::kBandTypeName[static_cast<int>(g.rival)],
          cell(g.horizontal.z), cell(g.horizontal.thickness / d), cell(g.horizontal.explained), cell(g.horizontal.chance),
          cell(g.hourglass.upper_dip_deg), cell(g.hourglass.lower_dip_deg), cell(g.hourglass.thickness / d),
          cell(g.hourglass.explained), cell(g.hourglass.chance)};
}
const char* kBandHeader =
    "band_type,plane_dip_deg,plane_azimuth_deg,plane_thickness_d,plane_explained,plane_chance,cone_apex_deg,"
    "cone_dip_deg,cone_axis_x_m,cone_axis_y_m,cone_apex_z_m,cone_nappes,cone_thickness_d,cone_explained,cone_chance,"
    "band_generator_dip_deg,band_margin,band_rival,horizontal_z_m,horizontal_thickness_d,horizontal_explained,"
    "horizontal_chance,hourglass_upper_dip_deg,hourglass_lower_dip_deg,hourglass_thickness_d,hourglass_explained,"
    "hourglass_chance";

void writeSummary(const StudyPlan& plan, const std::string& dir) {
  std::string text = "run,sample,test,grains,seed,velocity_m_s,tilt,prepared_height_m,solid_fraction,sigma0_Pa,"
                     "reached_strain,peak_ratio,peak_strain";
  for (const char* what : {"ratio", "ev", "area_ratio"})
    for (const double s : kSummaryStrains) text += std::string(",") + what + "_" + percent(s);
  text += ",slope_15_25,tilt_rad,peak_friction_deg,dilatancy_at_peak_deg";
  for (const char* at : {"peak", "band", "residual"})
    for (const char* what : {"sigma3_Pa", "phi_deg", "psi_deg", "mohr_coulomb_deg", "arthur_deg", "roscoe_deg"})
      text += std::string(",") + at + "_" + what;
  text += ",band_strain,";
  text += kBandHeader;
  text += "\n";
  for (const StudyRun& r : plan.runs) {
    const std::string run = dir + "/runs/" + r.name;
    if (!fs::exists(run + "/series.csv")) continue;
    const Series series = readSeries(run + "/series.csv");
    if (series.size() < 2) continue;
    const StudySample& sample = plan.samples[r.sample];
    const SampleFolder folder = readSampleFolder(dir + "/samples/" + sample.name);
    const RunSummary m =
        summariseSeries(series, r.config.membrane.pressure, plan.band_at - plan.analysis_interval, plan.band_at);
    std::vector<std::string> cells = {r.name,
                                      sample.name,
                                      plan.tests[r.test].name,
                                      std::to_string(r.config.grains.count),
                                      std::to_string(r.config.preparation.seed),
                                      cell(r.config.test.velocity),
                                      r.config.test.tilt ? "on" : "off",
                                      cell(folder.report.height),
                                      cell(folder.report.solid_fraction),
                                      cell(series["sigma_Pa"][0]),
                                      cell(m.reached_strain),
                                      cell(m.peak_ratio),
                                      cell(m.peak_strain)};
    for (const auto* values : {&m.ratio, &m.volumetric, &m.area_ratio})
      for (const double v : *values) cells.push_back(cell(v));
    for (const double v : {m.slope_15_25, m.tilt_rad, m.peak_friction_deg, m.dilatancy_at_peak_deg})
      cells.push_back(cell(v));
    for (const WindowAngles* w : {&m.peak, &m.band, &m.residual})
      for (const double v : {w->sigma3, w->friction_deg, w->dilatancy_deg, mohrCoulombDipDeg(w->friction_deg),
                             arthurDipDeg(w->friction_deg, w->dilatancy_deg), roscoeDipDeg(w->dilatancy_deg)})
        cells.push_back(cell(v));
    const std::string bands = analysisPath(dir, r, plan.band_at) + bandSuffix(ShearMeasure::Intensity);
    cells.push_back(cell(plan.band_at));
    if (plan.band_at > 0.0 && fs::exists(bands)) {
      const std::vector<std::string> b = bandCells(readBandJson(bands));
      cells.insert(cells.end(), b.begin(), b.end());
    } else {
      cells.insert(cells.end(), bandCells(analysis::BandGeometry{}).size(), "nan");
    }
    text += join(cells);
  }
  writeCsv(dir + "/summary.csv", text);

  // bands.csv: the bands fitted to S; bands-max_shear.csv: to the maximum shear.
  for (const ShearMeasure measure : {ShearMeasure::Intensity, ShearMeasure::MaximumShear}) {
    std::string bands = std::string("run,strain,") + kBandHeader + "\n";
    for (const StudyRun& r : plan.runs)
      for (const double a : plan.analyse_at) {
        const std::string path = analysisPath(dir, r, a) + bandSuffix(measure);
        if (!fs::exists(path)) continue;
        std::vector<std::string> cells = {r.name, cell(a)};
        const std::vector<std::string> b = bandCells(readBandJson(path));
        cells.insert(cells.end(), b.begin(), b.end());
        bands += join(cells);
      }
    writeCsv(dir + (measure == ShearMeasure::Intensity ? "/bands.csv" : "/bands-max_shear.csv"), bands);
  }
}

// The variants of the correlation's method (docs/model.md, "The analysis"): the former reading,
// each of the paper's choices alone, all of them (the default), and the default read where the
// band is: the bins with eta > 0, the bins of many grains weighted by their counts, R as the
// rotation over the interval.
struct Variant {
  const char* name;
  CorrelationMethod method;
  bool weighted;
  bool band_only = false;
  std::size_t min_count = 20;
};

std::vector<Variant> variants() {
  using Z = CorrelationMethod::Coordination;
  const CorrelationMethod former{false, false, Z::Recount}, paper{};
  std::vector<Variant> v = {{"former method", former, true}};
  CorrelationMethod m = former;
  m.void_ratio_current = true;
  v.push_back({"nu of the current state", m, true});
  m = former;
  m.one_population = true;
  v.push_back({"one population", m, true});
  m = former;
  m.coordination = Z::Engine;
  v.push_back({"Z of the engine (grains)", m, true});
  v.push_back({"unweighted fit", former, false});
  v.push_back({"all (the default)", paper, false});
  m = paper;
  m.coordination = Z::EngineAll;
  v.push_back({"all; Z with membrane and platens", m, false});
  v.push_back({"all; the bins of the band (eta > 0)", paper, false, true});
  v.push_back({"all; weighted, bins of at least 200 grains", paper, true, false, 200});
  m = paper;
  m.spin_as_rotation = true;
  v.push_back({"all; R the rotation over the interval", m, false});
  v.push_back({"all; R the rotation, the bins of the band", m, false, true});
  return v;
}

constexpr int kResamples = 400;  // bootstrap resamples of the pooled correlations

// The pooled correlation at `strain`, redone only when its inputs changed.
void writePooledCorrelation(const StudyPlan& plan, const std::string& dir, double strain,
                      const std::function<void(const std::string&)>& log) {
  std::vector<std::string> inputs;
  std::string signature;
  for (const StudyRun& r : plan.runs) {
    if (!plan.pools(r)) continue;
    const std::string path = analysisPath(dir, r, strain) + ".csv";
    if (!fs::exists(path)) continue;
    inputs.push_back(path);
    signature += fs::path(path).lexically_relative(dir).string() + " " + std::to_string(fs::file_size(path)) + "\n";
  }
  if (inputs.empty()) return;
  const std::string out = dir + "/correlation/" + strainLabel(strain);
  fs::create_directories(out);
  {
    std::ifstream old(out + "/inputs.txt");
    std::stringstream text;
    text << old.rdbuf();
    if (old && text.str() == signature) return;
  }
  std::string table = "variant,grains";
  for (const char* q : analysis::kQuantityName)
    for (const char* what : {"alpha", "alpha_low", "alpha_high", "fluctuation", "fluctuation_low", "fluctuation_high", "xi0"})
      table += std::string(",") + what + "_" + q;
  table += "\n";
  try {
    for (const Variant& v : variants()) {
      const bool is_default = std::string(v.name) == "all (the default)";
      std::vector<std::string> cells = {v.name};
      try {
        const analysis::Correlation c = analysis::correlate(
            readAnalysisCsv(inputs, v.method),
            {.min_count = v.min_count, .weighted = v.weighted, .band_only = v.band_only, .resamples = kResamples, .seed = 1});
        cells.push_back(std::to_string(c.grains));
        for (int q = 0; q < 3; ++q)
          for (const double x : {c.fit[q].alpha, c.interval[q].alpha_low, c.interval[q].alpha_high, c.fit[q].residual,
                                 c.interval[q].residual_low, c.interval[q].residual_high, c.fit[q].xi0})
            cells.push_back(cell(x));
        if (is_default) triax::writeCorrelation(out, c, true);
      } catch (const InputError&) {
        if (is_default) throw;
        cells.push_back("0");  // too few bins for this reading (bins of 200 grains on a small study): nan
        cells.insert(cells.end(), 21, "nan");
      }
      table += join(cells);
    }
    writeCsv(out + "/variants.csv", table);
    fs::remove(out + "/error.txt");
  } catch (const InputError& e) {
    writeCsv(out + "/error.txt", std::string("no correlation: ") + e.what() + "\n");
    if (log) log("correlation at " + strainLabel(strain) + ": " + e.what());
  }
  writeCsv(out + "/inputs.txt", signature);
}

std::string shellQuoted(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string strainLabel(double strain) {
  char text[32];
  std::snprintf(text, sizeof text, "strain-%.1f", 100.0 * strain);
  return text;
}

std::string analysisPath(const std::string& dir, const StudyRun& run, double strain) {
  return dir + "/analysis/" + run.name + "/" + strainLabel(strain);
}

void writeStudyResults(const StudyPlan& plan, const std::string& dir, bool figures,
                       const std::function<void(const std::string&)>& log) {
  std::lock_guard lock(g_results);
  writeSummary(plan, dir);
  for (const double a : plan.analyse_at) writePooledCorrelation(plan, dir, a, log);
  if (!figures) return;
  const char* python = std::getenv("TRIAX_PYTHON");
  const std::string command = std::string(python ? python : "/usr/bin/python3") + " " +
                              shellQuoted(TRIAX_STUDY_PLOT_SCRIPT) + " " + shellQuoted(dir);
  const int status = std::system(command.c_str());
  if (status != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("drawing the study's figures failed (" + command +
                             "); it needs Debian's python3-matplotlib and python3-h5py (scripts/common.sh installs them)");
  if (log) log("figures in " + dir + "/figures");
}

}  // namespace triax
