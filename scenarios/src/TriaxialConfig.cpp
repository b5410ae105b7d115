#include "triax/scenarios/TriaxialConfig.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <sstream>

#include "triax/formats/ConfigTable.hpp"

namespace triax {
namespace {

void readGrains(const toml::table& root, const std::string& source, GrainParams& g) {
  TableReader r(root, "particles", source);
  g.count = r.integer("count", g.count);
  g.diameter_mean = r.positive("diameter_mean", g.diameter_mean);
  g.diameter_sd = r.number("diameter_sd", g.diameter_sd);
  g.density = r.positive("density", g.density);
  r.finish();
  if (g.count < 1) throw r.fail("count", "must be at least 1");
  if (!(g.diameter_sd >= 0.0 && g.diameter_sd < 0.2 * g.diameter_mean))
    throw r.fail("diameter_sd", "must lie in [0, diameter_mean / 5)");
}

void readSample(const toml::table& root, const std::string& source, SampleGeometry& s) {
  TableReader r(root, "sample", source);
  s.diameter = r.positive("diameter", s.diameter);
  s.height = r.positive("height", s.height);
  r.finish();
}

void readMembrane(const toml::table& root, const std::string& source, MembraneParams& m) {
  TableReader r(root, "membrane", source);
  m.node_diameter = r.number("node_diameter", m.node_diameter);
  m.node_density = r.number("node_density", m.node_density);
  m.spacing = r.number("spacing", m.spacing);
  m.spring_stiffness = r.number("spring_stiffness", m.spring_stiffness);
  m.rest_length = r.number("rest_length", m.rest_length);
  m.pressure = r.number("pressure", m.pressure);
  m.damping = r.number("damping", m.damping);
  r.finish();
  try {
    m.validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
}

const char* membraneEndsName(TestParams::MembraneEnds e) {
  return e == TestParams::MembraneEnds::Sliding ? "sliding" : "fixed";
}

const char* relaxationName(PreparationParams::Relaxation r) {
  return r == PreparationParams::Relaxation::Fire ? "fire" : r == PreparationParams::Relaxation::Quench ? "quench" : "none";
}

void readPreparation(const toml::table& root, const std::string& source, PreparationParams& p) {
  TableReader r(root, "preparation", source);
  const std::int64_t seed = r.integer("seed", static_cast<std::int64_t>(p.seed));
  if (seed < 0) throw r.fail("seed", "must be zero or positive");
  p.seed = static_cast<std::uint64_t>(seed);
  p.height_factor = r.number("height_factor", p.height_factor);
  p.max_overlap = r.number("max_overlap", p.max_overlap);
  p.v0 = r.positive("v0", p.v0);
  p.platen_mass = r.positive("platen_mass", p.platen_mass);
  if (r.has("stabilising_force")) {
    p.stabilising_force = r.number("stabilising_force", 0.0);
    if (!(*p.stabilising_force >= 0.0)) throw r.fail("stabilising_force", "must be zero or positive");
  }
  const std::string relaxation = r.text("relaxation", relaxationName(p.relaxation));
  if (relaxation == "fire") p.relaxation = PreparationParams::Relaxation::Fire;
  else if (relaxation == "quench") p.relaxation = PreparationParams::Relaxation::Quench;
  else if (relaxation == "none") p.relaxation = PreparationParams::Relaxation::None;
  else throw r.fail("relaxation", "must be \"fire\", \"quench\" or \"none\", got \"" + relaxation + "\"");
  p.relax_from_coordination = r.number("relax_from_coordination", p.relax_from_coordination);
  p.fire_dt_max = r.positive("fire_dt_max", p.fire_dt_max);
  p.compaction_friction = r.number("compaction_friction", p.compaction_friction);
  if (r.has("target_height")) p.target_height = r.positive("target_height", 0.0);
  if (r.has("target_solid_fraction")) p.target_solid_fraction = r.positive("target_solid_fraction", 0.0);
  p.target_tolerance = r.positive("target_tolerance", p.target_tolerance);
  p.max_trials = static_cast<int>(r.integer("max_trials", p.max_trials));
  p.kinetic_energy_per_grain = r.positive("kinetic_energy_per_grain", p.kinetic_energy_per_grain);
  p.platen_speed = r.positive("platen_speed", p.platen_speed);
  p.check_every = r.integer("check_every", p.check_every);
  p.max_steps = r.integer("max_steps", p.max_steps);
  r.finish();
  if (!(p.height_factor > 1.0)) throw r.fail("height_factor", "must be greater than 1");
  if (!(p.max_overlap >= 0.0 && p.max_overlap < 0.5)) throw r.fail("max_overlap", "must lie in [0, 0.5)");
  if (p.check_every < 1) throw r.fail("check_every", "must be at least 1");
  if (!(p.compaction_friction >= 0.0)) throw r.fail("compaction_friction", "must be zero or positive");
  if (p.target_height && p.target_solid_fraction)
    throw r.fail("target_solid_fraction", "cannot be given with target_height: one target at a time");
  if (p.target_solid_fraction && !(*p.target_solid_fraction < 0.74))
    throw r.fail("target_solid_fraction", "must lie below 0.74 (the densest packing of spheres)");
  if ((p.target_height || p.target_solid_fraction) && !(p.compaction_friction > 0.0))
    throw r.fail("compaction_friction", "must be positive when a target is given (the search starts there)");
  if (p.max_trials < 1) throw r.fail("max_trials", "must be at least 1");
  if (!(p.relax_from_coordination >= 0.0)) throw r.fail("relax_from_coordination", "must be zero or positive");
  if (p.max_steps < 1) throw r.fail("max_steps", "must be at least 1");
}

void readTest(const toml::table& root, const std::string& source, TestParams& t) {
  TableReader r(root, "test", source);
  const std::string control = r.text("control", controlName(t.control));
  const std::optional<TestParams::Control> named = controlNamed(control);
  if (!named) throw r.fail("control", std::string("must be ") + kControlNames + ", got \"" + control + "\"");
  t.control = *named;
  if (t.control == TestParams::Control::Stress) {
    for (const char* key : {"axial_stress_Pa", "stress_rate_Pa_s", "hold_time_s"})
      if (!r.has(key)) throw r.fail(key, "is needed for control = \"stress\"");
    t.axial_stress = r.positive("axial_stress_Pa", t.axial_stress);
    t.stress_rate = r.positive("stress_rate_Pa_s", t.stress_rate);
    t.hold_time = r.number("hold_time_s", t.hold_time);
    if (!(t.hold_time >= 0.0)) throw r.fail("hold_time_s", "must be zero or positive");
  } else {
    for (const char* key : {"axial_stress_Pa", "stress_rate_Pa_s", "hold_time_s"})
      if (r.has(key)) throw r.fail(key, "is for control = \"stress\"");
  }
  if (t.control == TestParams::Control::Cyclic) {
    for (const char* key : {"strain_max", "cycles"})
      if (!r.has(key)) throw r.fail(key, "is needed for control = \"cyclic\"");
    t.strain_min = r.number("strain_min", t.strain_min);
    t.strain_max = r.positive("strain_max", t.strain_max);
    t.cycles = static_cast<int>(r.integer("cycles", t.cycles));
    if (!(t.strain_min >= 0.0)) throw r.fail("strain_min", "must be zero or positive");
    if (!(t.strain_max > t.strain_min)) throw r.fail("strain_max", "must exceed strain_min");
    if (!(t.strain_max < 1.0)) throw r.fail("strain_max", "must be below 1 (the platens would meet)");
    if (t.cycles < 1) throw r.fail("cycles", "must be at least 1");
  } else {
    for (const char* key : {"strain_min", "strain_max", "cycles"})
      if (r.has(key)) throw r.fail(key, "is for control = \"cyclic\"");
  }
  t.velocity = r.positive("velocity", t.velocity);
  t.tilt = r.boolean("tilt", t.tilt);
  t.tilt_inertia = r.positive("tilt_inertia", t.tilt_inertia);
  t.settle_steps = r.integer("settle_steps", t.settle_steps);
  t.to_strain = r.positive("to_strain", t.to_strain);
  t.snapshot_every = r.positive("snapshot_every", t.snapshot_every);
  t.series_every = r.integer("series_every", t.series_every);
  t.checkpoint_every = r.integer("checkpoint_every", t.checkpoint_every);
  if (r.has("platen_friction")) {
    t.platen_friction = r.number("platen_friction", 0.0);
    if (!(*t.platen_friction >= 0.0)) throw r.fail("platen_friction", "must be zero or positive");
  }
  const std::string ends = r.text("membrane_ends", membraneEndsName(t.membrane_ends));
  if (ends == "fixed") t.membrane_ends = TestParams::MembraneEnds::Fixed;
  else if (ends == "sliding") t.membrane_ends = TestParams::MembraneEnds::Sliding;
  else throw r.fail("membrane_ends", "must be \"fixed\" or \"sliding\", got \"" + ends + "\"");
  r.finish();
  if (!(t.to_strain < 1.0)) throw r.fail("to_strain", "must be below 1 (the platens would meet)");
  if (t.settle_steps < 0) throw r.fail("settle_steps", "must be zero or positive");
  if (t.series_every < 1) throw r.fail("series_every", "must be at least 1");
  if (t.checkpoint_every < 1) throw r.fail("checkpoint_every", "must be at least 1");
}

TriaxialConfig parse(const toml::table& root, const std::string& source) {
  rejectUnknownKeys(root, {"contact", "particles", "time", "neighbor", "sample", "membrane", "preparation", "test"},
                    source);
  TriaxialConfig c;
  readContactTable(root, source, c.model);
  readNeighborTable(root, source, c.model);
  TableReader time(root, "time", source);
  c.model.dt = time.positive("dt", c.model.dt);
  time.finish();
  readGrains(root, source, c.grains);
  readSample(root, source, c.sample);
  readMembrane(root, source, c.membrane);
  readPreparation(root, source, c.preparation);
  readTest(root, source, c.test);
  try {
    c.validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  return c;
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;  // "%.17g" reads back exactly; TOML takes "3" (an integer) where a number is read
}

}  // namespace

double TriaxialConfig::stabilisingForce() const {
  return preparation.stabilising_force.value_or(membrane.pressure * std::numbers::pi * radius() * radius());
}

void TriaxialConfig::validate() const {
  model.validate();
  membrane.validate();
  const double r_max = 0.5 * grains.diameter_mean + 5.0 * 0.5 * grains.diameter_sd;
  if (!(radius() > 2.0 * r_max)) throw InputError("sample.diameter must exceed four grain diameters");
  if (!(preparation.fire_dt_max >= model.dt))
    throw InputError("preparation.fire_dt_max must be at least the time step (time.dt)");
  if (!(preparation.height_factor * sample.height > 4.0 * r_max))
    throw InputError("the preparation cylinder (height_factor * sample.height) must be taller than two grains");
}

TriaxialConfig readTriaxialConfigText(const std::string& text, const std::string& source_name) {
  return parse(parseTomlText(text, source_name), source_name);
}

TriaxialConfig readTriaxialConfigFile(const std::string& path) { return parse(parseTomlFile(path), path); }

TriaxialConfig readTriaxialConfigOver(const TriaxialConfig& base, const std::string& path) {
  toml::table merged = parseTomlText(writeTriaxialConfigText(base), "base config");
  for (auto&& [key, value] : parseTomlFile(path)) merged.insert_or_assign(key, value);
  return parse(merged, path);
}

TriaxialConfig applyTriaxialConfigKeys(const TriaxialConfig& base, const std::string& tables, const std::string& source_name) {
  toml::table merged = parseTomlText(writeTriaxialConfigText(base), "base config");
  // A stabilising force the base did not set follows the pressure the keys may give.
  if (!base.preparation.stabilising_force) merged["preparation"].as_table()->erase("stabilising_force");
  for (auto&& [name, value] : parseTomlText(tables, source_name)) {
    const toml::table* given = value.as_table();
    toml::table* into = merged[name].as_table();
    if (!given || !into) {
      merged.insert_or_assign(name, value);  // not a table, or a new one: the parser names the problem
      continue;
    }
    for (auto&& [key, v] : *given) into->insert_or_assign(key, v);
  }
  return parse(merged, source_name);
}

std::string writeTriaxialConfigText(const TriaxialConfig& c) {
  std::ostringstream o;
  const ContactParams& k = c.model.contact;
  const char* damping = c.model.tangential_damping == TangentialDamping::ImplicitNetwork ? "implicit-network"
                        : c.model.tangential_damping == TangentialDamping::ImplicitPair  ? "implicit-pair"
                                                                                          : "explicit";
  o << "[contact]\nkn = " << number(k.kn) << "\ngamma_n = " << number(k.gamma_n) << "\nkt = " << number(k.kt)
    << "\ngamma_t = " << number(k.gamma_t) << "\nmu = " << number(k.mu)
    << "\nrolling_friction = " << number(k.rolling_friction) << "\nrolling_stiffness = " << number(k.rolling_stiffness)
    << "\nrolling_damping = " << number(k.rolling_damping) << "\ntangential_damping = \"" << damping
    << "\"\n\n[time]\ndt = " << number(c.model.dt) << "\n\n[neighbor]\nskin = " << number(c.model.skin)
    << "\ncontact_skin = " << number(c.model.contact_skin)
    << "\n\n[particles]\ncount = " << c.grains.count << "\ndiameter_mean = " << number(c.grains.diameter_mean)
    << "\ndiameter_sd = " << number(c.grains.diameter_sd) << "\ndensity = " << number(c.grains.density)
    << "\n\n[sample]\ndiameter = " << number(c.sample.diameter) << "\nheight = " << number(c.sample.height)
    << "\n\n[membrane]\nnode_diameter = " << number(c.membrane.node_diameter)
    << "\nnode_density = " << number(c.membrane.node_density) << "\nspacing = " << number(c.membrane.spacing)
    << "\nspring_stiffness = " << number(c.membrane.spring_stiffness)
    << "\nrest_length = " << number(c.membrane.rest_length) << "\npressure = " << number(c.membrane.pressure)
    << "\ndamping = " << number(c.membrane.damping);
  const PreparationParams& p = c.preparation;
  o << "\n\n[preparation]\nseed = " << p.seed << "\nheight_factor = " << number(p.height_factor)
    << "\nmax_overlap = " << number(p.max_overlap) << "\nv0 = " << number(p.v0)
    << "\nplaten_mass = " << number(p.platen_mass) << "\nstabilising_force = " << number(c.stabilisingForce())
    << "\nrelaxation = \"" << relaxationName(p.relaxation) << "\""
    << "\nrelax_from_coordination = " << number(p.relax_from_coordination)
    << "\nfire_dt_max = " << number(p.fire_dt_max)
    << "\ncompaction_friction = " << number(p.compaction_friction)
    << (p.target_height ? "\ntarget_height = " + number(*p.target_height) : std::string())
    << (p.target_solid_fraction ? "\ntarget_solid_fraction = " + number(*p.target_solid_fraction) : std::string())
    << "\ntarget_tolerance = " << number(p.target_tolerance) << "\nmax_trials = " << p.max_trials << "\nkinetic_energy_per_grain = " << number(p.kinetic_energy_per_grain)
    << "\nplaten_speed = " << number(p.platen_speed) << "\ncheck_every = " << p.check_every
    << "\nmax_steps = " << p.max_steps << "\n";
  const TestParams& t = c.test;
  o << "\n[test]\ncontrol = \"" << controlName(t.control) << "\""
    << (t.control == TestParams::Control::Cyclic ? "\nstrain_min = " + number(t.strain_min) + "\nstrain_max = " +
                                                       number(t.strain_max) + "\ncycles = " + std::to_string(t.cycles)
                                                 : std::string())
    << (t.control == TestParams::Control::Stress
            ? "\naxial_stress_Pa = " + number(t.axial_stress) + "\nstress_rate_Pa_s = " + number(t.stress_rate) +
                  "\nhold_time_s = " + number(t.hold_time)
            : std::string())
    << "\nvelocity = " << number(t.velocity) << "\ntilt = " << (t.tilt ? "true" : "false")
    << "\ntilt_inertia = " << number(t.tilt_inertia) << "\nsettle_steps = " << t.settle_steps
    << "\nto_strain = " << number(t.to_strain)
    << "\nsnapshot_every = " << number(t.snapshot_every) << "\nseries_every = " << t.series_every
    << "\ncheckpoint_every = " << t.checkpoint_every
    << (t.platen_friction ? "\nplaten_friction = " + number(*t.platen_friction) : std::string())
    << "\nmembrane_ends = \"" << membraneEndsName(t.membrane_ends) << "\"\n";
  return o.str();
}

const char* controlName(TestParams::Control c) {
  switch (c) {
    case TestParams::Control::Cyclic: return "cyclic";
    case TestParams::Control::Stress: return "stress";
    case TestParams::Control::ConstantVolume: return "constant-volume";
    case TestParams::Control::Strain: break;
  }
  return "strain";
}

std::optional<TestParams::Control> controlNamed(const std::string& name) {
  for (const auto c : {TestParams::Control::Strain, TestParams::Control::Cyclic, TestParams::Control::Stress,
                       TestParams::Control::ConstantVolume})
    if (name == controlName(c)) return c;
  return std::nullopt;
}

std::optional<double> parseAxialStrain(const std::string& text) {
  std::string number = text;
  double scale = 1.0;
  if (!number.empty() && number.back() == '%') {
    number.pop_back();
    scale = 0.01;
  }
  char* end = nullptr;
  const double value = std::strtod(number.c_str(), &end);
  if (number.empty() || end != number.c_str() + number.size() || !std::isfinite(value)) return std::nullopt;
  return value * scale;
}

TriaxialConfig withGrainCount(TriaxialConfig config, std::int64_t count) {
  if (count < 1) throw InputError("--grains must be at least 1, got " + std::to_string(count));
  const double scale = std::cbrt(static_cast<double>(count) / static_cast<double>(config.grains.count));
  config.grains.count = count;
  config.sample.diameter *= scale;
  config.sample.height *= scale;
  config.validate();
  return config;
}

}  // namespace triax
