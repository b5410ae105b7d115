#pragma once
// Everything a triaxial test is made of: the grains, the sample's size, the membrane, the
// preparation protocol (docs/model.md, "Sample preparation") and the test itself (docs/model.md,
// "The tests"). Keys in docs/config.md. Defaults are the paper's; every value is checked when read.
#include <cstdint>
#include <optional>
#include <string>

#include "triax/granular/Membrane.hpp"
#include "triax/granular/Model.hpp"

namespace triax {

struct GrainParams {
  std::int64_t count = 27000;
  double diameter_mean = 0.9e-3;   // [m]
  double diameter_sd = 0.025e-3;   // [m], Gaussian
  double density = 7500.0;         // [kg/m^3]
};

struct SampleGeometry {
  double diameter = 22e-3;  // D [m]: the preparation cylinder, and the membrane's inside
  double height = 46e-3;    // H [m]: the height the paper's sample has (the preparation cylinder is 3H)
};

struct PreparationParams {
  std::uint64_t seed = 1;
  double height_factor = 3.0;     // the cylinder the grains are placed in is height_factor * H tall
  double max_overlap = 0.01;      // largest initial overlap, a fraction of r_i + r_j
  double v0 = 1.0;                // [m/s]: initial velocity -v0 z / h of grains and upper platen
  double platen_mass = 3.3e-3;    // [kg]: 4 I / R^2 of a disc with the paper's I = 1e-7 kg m^2
  std::optional<double> stabilising_force;  // [N]: default sigma_c * pi R^2 (membrane pressure)
  // How a jammed sample is brought to rest (docs/model.md, "Sample preparation"): FIRE
  // minimisation until at rest, then a window of the paper's dynamics that must stay at rest; or
  // quench windows alternating with free ones; or the paper's dynamics alone.
  enum class Relaxation { Fire, Quench, None } relaxation = Relaxation::Fire;
  double fire_dt_max = 1e-5;                // [s]: FIRE's largest time step (statics do not depend on it)
  double relax_from_coordination = 4.0;     // jammed: F_s on and this many contacts per grain
  // Density control (docs/model.md, "Sample preparation"): the grains' friction while they are
  // compacted; with a target, the friction that gives it (within target_tolerance), found by a
  // search over whole preparations starting from compaction_friction.
  double compaction_friction = 0.0;
  std::optional<double> target_height;          // [m] of the prepared sample, or ...
  std::optional<double> target_solid_fraction;  // ... its solid fraction
  double target_tolerance = 2e-4;               // [m] of height
  int max_trials = 8;                           // preparations the search may run
  double kinetic_energy_per_grain = 1e-12;  // [J]: end when the mean grain energy is below this...
  double platen_speed = 1e-4;               // [m/s]: ... and the platen is slower than this
  std::int64_t check_every = 1000;          // steps between the checks (and the window of the mean push)
  std::int64_t max_steps = 3'000'000;       // error if not settled by then
};

// A test on the prepared sample. Strain control: the upper platen comes down at `velocity`. The
// paper's tests: A (0.01 m/s, tilt on), B (0.01, off), C (0.02, on), D (0.02, off).
struct TestParams {
  // How the platen moves: down at `velocity` to to_strain (strain), or at that speed between
  // strain_max and strain_min, from 0 to strain_max and `cycles` times back and forth (cyclic),
  // or as a servo drives sigma from sigma0 to axial_stress at stress_rate and holds it for
  // hold_time, at most at `velocity` and stopped at to_strain (stress; StressServo.hpp), or as
  // under strain control while a servo on sigma_c holds the sample's volume (constant-volume;
  // VolumeServo.hpp).
  enum class Control { Strain, Cyclic, Stress, ConstantVolume } control = Control::Strain;
  double strain_min = 0.0, strain_max = 0.0;  // cyclic: the turning points' axial strains
  int cycles = 0;                             // cyclic: at least 1
  double axial_stress = 0.0;                  // stress: the target [Pa]
  double stress_rate = 0.0;                   // stress: of the ramp [Pa/s]
  double hold_time = 0.0;                     // stress: the target held [s]
  double velocity = 0.01;                  // [m/s], downwards
  bool tilt = true;                        // the upper platen may tilt about horizontal axes
  double tilt_inertia = 1e-7;              // [kg m^2]
  std::int64_t settle_steps = 5000;        // steps with the platens held, letting the membrane settle on the grains
  double to_strain = 0.2;                  // axial strain (H0 - H) / H0 at which the test ends (strain control)
  double snapshot_every = 0.01;            // axial strain between two snapshots (cyclic: strain travelled)
  std::int64_t series_every = 100;         // steps between two lines of series.csv
  std::int64_t checkpoint_every = 100000;  // steps between two checkpoints
  // The ends of the sample (docs/model.md, "The platens' friction and the membrane's ends"):
  std::optional<double> platen_friction;  // the grains' friction on both platens; none: [contact] mu
  // The membrane's end rings fixed to the platens, or free to slide on their faces.
  enum class MembraneEnds { Fixed, Sliding } membrane_ends = MembraneEnds::Fixed;
};

// A control's name in the config ("strain", "cyclic", "stress", "constant-volume"), and back
// (nullopt for a name that is none of them).
const char* controlName(TestParams::Control control);
std::optional<TestParams::Control> controlNamed(const std::string& name);
inline constexpr const char* kControlNames = "\"strain\", \"cyclic\", \"stress\" or \"constant-volume\"";

struct TriaxialConfig {
  Model model;  // contact law (mu is the test's friction; preparation runs with mu = 0), dt, skin
  GrainParams grains;
  SampleGeometry sample;
  MembraneParams membrane;
  PreparationParams preparation;
  TestParams test;

  double radius() const { return 0.5 * sample.diameter; }
  double stabilisingForce() const;  // [N]
  // Throws InputError naming the first impossible value.
  void validate() const;
};

TriaxialConfig readTriaxialConfigFile(const std::string& path);
// The tables the file gives replace those of `base`; the others stay base's.
TriaxialConfig readTriaxialConfigOver(const TriaxialConfig& base, const std::string& path);
TriaxialConfig readTriaxialConfigText(const std::string& text, const std::string& source_name);
// The keys that `tables` (TOML text) gives replace those of `base`, key by key; the rest stay base's.
TriaxialConfig applyTriaxialConfigKeys(const TriaxialConfig& base, const std::string& tables, const std::string& source_name);
// Every key, written out, so that reading it back gives this config exactly.
std::string writeTriaxialConfigText(const TriaxialConfig& config);

// An axial strain as a user writes it: a fraction ("0.1") or a percentage ("10%"); nullopt if
// it is neither.
std::optional<double> parseAxialStrain(const std::string& text);

// The same sample shape and grain size with `count` grains: D and H scaled by
// (count / grains.count)^(1/3).
TriaxialConfig withGrainCount(TriaxialConfig config, std::int64_t count);

}  // namespace triax
