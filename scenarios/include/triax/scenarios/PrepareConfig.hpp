#pragma once
// What a sample is made of and how it is prepared: the grains, the sample's size, the membrane
// and the preparation protocol (docs/model.md, "Sample preparation"; keys in docs/config.md).
// Defaults are the paper's; every value is checked when read.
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
  bool quench = true;                       // once jammed, stop every body going uphill (false: the paper's dynamics only)
  double quench_from_coordination = 4.0;    // jammed: F_s on and this many contacts per grain
  double kinetic_energy_per_grain = 1e-12;  // [J]: end when the mean grain energy is below this...
  double platen_speed = 1e-4;               // [m/s]: ... and the platen is slower than this
  std::int64_t check_every = 1000;          // steps between the checks (and the window of the mean push)
  std::int64_t max_steps = 3'000'000;       // error if not settled by then
};

struct PrepareConfig {
  Model model;  // contact law (mu is the test's friction; preparation runs with mu = 0), dt, skin
  GrainParams grains;
  SampleGeometry sample;
  MembraneParams membrane;
  PreparationParams preparation;

  double radius() const { return 0.5 * sample.diameter; }
  double stabilisingForce() const;  // [N]
  // Throws InputError naming the first impossible value.
  void validate() const;
};

PrepareConfig readPrepareConfigFile(const std::string& path);
PrepareConfig readPrepareConfigText(const std::string& text, const std::string& source_name);
// Every key, written out, so that reading it back gives this config exactly.
std::string writePrepareConfigText(const PrepareConfig& config);

// The same sample shape and grain size with `count` grains: D and H scaled by
// (count / grains.count)^(1/3).
PrepareConfig withGrainCount(PrepareConfig config, std::int64_t count);

}  // namespace triax
