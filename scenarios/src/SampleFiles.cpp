#include "triax/scenarios/SampleFiles.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "triax/formats/AtomicFile.hpp"
#include "triax/formats/ConfigTable.hpp"
#include "triax/granular/Error.hpp"
#include "triax/formats/ParticleCsv.hpp"

namespace triax {
namespace {

namespace fs = std::filesystem;
constexpr const char* kFormat = "triax-sample-1";

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void writeText(const fs::path& path, const std::string& text) {
  AtomicFile f(path.string(), false);
  f.stream() << text;
  f.commit();
}

std::string sampleToml(const PreparedSample& s, const PreparationReport& r) {
  std::ostringstream o;
  o << "# A prepared triax sample (docs/formats.md). Lengths in m, forces in N, energies in J.\n"
    << "[sample]\nformat = \"" << kFormat << "\"\ngrains = " << s.grains.size() << "\nbottom_z = " << g17(s.bottom_z)
    << "\ntop_z = " << g17(s.top_z) << "\n\n[report]\nsteps = " << r.steps
    << "\nstabilised_at_step = " << r.stabilised_at_step << "\nrelax_from_step = " << r.relax_from_step
    << "\nfree_windows = " << r.free_windows << "\ncompaction_friction = " << g17(r.compaction_friction)
    << "\ntrials = " << r.trials << "\nseconds = " << g17(r.seconds)
    << "\ninitial_height = " << g17(r.initial_height) << "\nheight = " << g17(r.height)
    << "\nsolid_fraction = " << g17(r.solid_fraction) << "\nmean_coordination = " << g17(r.mean_coordination)
    << "\nrattler_fraction = " << g17(r.rattler_fraction)
    << "\nkinetic_energy_per_grain = " << g17(r.kinetic_energy_per_grain)
    << "\nplaten_speed = " << g17(r.platen_speed) << "\nplaten_force = " << g17(r.platen_force)
    << "\nstabilising_force = " << g17(r.stabilising_force) << "\n";
  return o.str();
}

}  // namespace

std::string formatReport(const PreparedSample& s, const PreparationReport& r) {
  const double H = s.config.sample.height;
  char buf[1600];
  std::snprintf(buf, sizeof buf,
                "prepared %zu grains in a cylinder of D = %.4g mm, from h = %.4g mm (seed %llu)\n"
                "  height        %.4f mm (H = %.4g mm: %+.2f %%)\n"
                "  solid fraction %.4f\n"
                "  coordination  %.3f contacts per grain (grain-grain), %.2f %% of grains without contact\n"
                "  steps         %lld (stabilising force %.4g N on from step %lld, relaxation from step %lld, %lld "
                "free windows), %.1f s, %.0f steps/s\n"
                "  compaction    friction %.4g (%lld preparation%s)\n"
                "  at the end    kinetic energy %.3g J per grain, platen speed %.3g m/s, grains push the platen "
                "with %.4g N\n",
                s.grains.size(), 2e3 * s.radius(), 1e3 * r.initial_height, static_cast<unsigned long long>(s.config.preparation.seed),
                1e3 * r.height, 1e3 * H, 100.0 * (r.height - H) / H, r.solid_fraction, r.mean_coordination,
                100.0 * r.rattler_fraction, static_cast<long long>(r.steps), r.stabilising_force,
                static_cast<long long>(r.stabilised_at_step), static_cast<long long>(r.relax_from_step),
                static_cast<long long>(r.free_windows), r.seconds,
                r.seconds > 0 ? static_cast<double>(r.steps) / r.seconds : 0.0, r.compaction_friction,
                static_cast<long long>(r.trials), r.trials == 1 ? "" : "s", r.kinetic_energy_per_grain,
                r.platen_speed, r.platen_force);
  return buf;
}

void writeSampleFolder(const std::string& dir, const PreparedSample& sample, const PreparationReport& report,
                       bool overwrite) {
  if (!overwrite && fs::exists(dir)) throw InputError("'" + dir + "' exists; pass --force to overwrite it");
  const fs::path temp = dir + ".partial." + std::to_string(::getpid());
  fs::remove_all(temp);
  fs::create_directories(temp);
  try {
    writeText(temp / "config.toml", "# The configuration this sample was prepared with (docs/config.md).\n" +
                                        writeTriaxialConfigText(sample.config));
    writeText(temp / "sample.toml", sampleToml(sample, report));
    writeParticleCsv((temp / "grains.csv").string(), sample.grains, true, false, false);
    writeText(temp / "report.txt", formatReport(sample, report));
    if (fs::exists(dir)) fs::remove_all(dir);
    fs::rename(temp, dir);
  } catch (...) {
    fs::remove_all(temp);
    throw;
  }
}

SampleFolder readSampleFolder(const std::string& dir) {
  if (!fs::is_directory(dir)) throw InputError("no sample folder '" + dir + "'");
  SampleFolder f;
  PreparedSample& s = f.sample;
  s.config = readTriaxialConfigFile((fs::path(dir) / "config.toml").string());

  const std::string toml_path = (fs::path(dir) / "sample.toml").string();
  const toml::table root = parseTomlFile(toml_path);
  rejectUnknownKeys(root, {"sample", "report"}, toml_path);
  TableReader t(root, "sample", toml_path);
  if (t.text("format", "") != kFormat) throw t.fail("format", std::string("expected \"") + kFormat + "\"");
  const std::int64_t count = t.integer("grains", -1);
  s.bottom_z = t.number("bottom_z", 0.0);
  if (!t.has("top_z")) throw t.fail("top_z", "missing");
  s.top_z = t.number("top_z", 0.0);
  t.finish();
  if (!(s.top_z > s.bottom_z)) throw t.fail("top_z", "must lie above bottom_z");

  TableReader r(root, "report", toml_path);
  PreparationReport& p = f.report;
  p.steps = r.integer("steps", 0);
  p.stabilised_at_step = r.integer("stabilised_at_step", -1);
  p.relax_from_step = r.integer("relax_from_step", -1);
  p.free_windows = r.integer("free_windows", 0);
  p.compaction_friction = r.number("compaction_friction", 0.0);
  p.trials = r.integer("trials", 1);
  p.seconds = r.number("seconds", 0.0);
  p.initial_height = r.number("initial_height", 0.0);
  p.height = r.number("height", 0.0);
  p.solid_fraction = r.number("solid_fraction", 0.0);
  p.mean_coordination = r.number("mean_coordination", 0.0);
  p.rattler_fraction = r.number("rattler_fraction", 0.0);
  p.kinetic_energy_per_grain = r.number("kinetic_energy_per_grain", 0.0);
  p.platen_speed = r.number("platen_speed", 0.0);
  p.platen_force = r.number("platen_force", 0.0);
  p.stabilising_force = r.number("stabilising_force", 0.0);
  r.finish();

  const std::string grains_path = (fs::path(dir) / "grains.csv").string();
  ParticleFile grains = readParticleCsv(grains_path, s.config.grains.density);
  if (static_cast<std::int64_t>(grains.bodies.size()) != count || count != s.config.grains.count)
    throw InputError(grains_path + ": " + std::to_string(grains.bodies.size()) + " grains, but sample.toml says " +
                     std::to_string(count) + " and config.toml " + std::to_string(s.config.grains.count));
  for (std::size_t i = 0; i < grains.bodies.size(); ++i)
    if (grains.bodies.id[i] != static_cast<std::int64_t>(i))
      throw InputError(grains_path + ": grain ids must be 0, 1, ... in order (row " + std::to_string(i + 2) + ")");
  s.grains = std::move(grains.bodies);
  return f;
}

}  // namespace triax
