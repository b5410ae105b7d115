#pragma once
// The paper's sample preparation (docs/model.md, "Sample preparation"):
//   1. grains with Gaussian diameters placed at random in a solid cylinder of diameter D and
//      height h = height_factor * H, between the fixed bottom platen (z = 0) and the upper
//      platen (z = h), which cannot tilt;
//   2. grains and upper platen given v = -v0 z / h, so that they all meet at once; no gravity;
//      friction off;
//   3. the upper platen is a free body of mass platen_mass (vertical motion only, leap-frog);
//      the stabilising force F_s pushes it down from the first check (every check_every steps)
//      at which the grains' mean push on it over the last check_every steps reaches F_s (the
//      sample's inner pressure can carry it);
//   4. once jammed (a check with F_s on at which the grains have relax_from_coordination
//      contacts each on average), the sample is brought to rest (relaxation, beyond the paper,
//      whose contact damping leaves a dense frictionless sample ringing and creeping for a million
//      steps; docs/model.md): FIRE minimisation of grains and platen, its time step growing up to
//      fire_dt_max while the motion goes downhill, until at rest; then a free window of
//      check_every steps of the paper's dynamics at the model's time step, and FIRE again if it
//      does not stay at rest. "quench": quench windows (every body stopped at each step its power
//      is negative) alternating with free windows; "none": the paper's dynamics alone;
//   5. the run ends at the end of a free window with F_s on, the mean kinetic energy per grain
//      below kinetic_energy_per_grain and the platen slower than platen_speed.
// Then the membrane replaces the cylinder and friction is switched on (withMembrane).
#include <cstdint>
#include <functional>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Membrane.hpp"
#include "triax/granular/Model.hpp"
#include "triax/granular/RankLink.hpp"
#include "triax/scenarios/TriaxialConfig.hpp"

namespace triax {

struct PreparedSample {
  TriaxialConfig config;
  BodyStore grains;          // ids 0 .. count-1, in id order; velocities are the final ones
  double bottom_z = 0.0;     // the bottom platen's plane [m]
  double top_z = 0.0;        // the upper platen's plane [m]
  double radius() const { return config.radius(); }
};

// What the preparation did, for the report.
struct PreparationReport {
  std::int64_t steps = 0;
  std::int64_t stabilised_at_step = -1;  // the step at which F_s was switched on
  std::int64_t relax_from_step = -1;     // the step from which the relaxation ran
  std::int64_t free_windows = 0;         // windows of the paper's dynamics after the relaxation began
  double compaction_friction = 0.0;      // the grains' friction while they were compacted
  std::int64_t trials = 1;               // preparations the density control ran (steps and seconds are all of theirs)
  double seconds = 0.0;                  // wall time of the dynamics
  double initial_height = 0.0;           // h [m]
  double height = 0.0;                   // prepared height (top_z - bottom_z) [m]
  double solid_fraction = 0.0;           // grain volume / (pi R^2 height)
  double mean_coordination = 0.0;        // 2 * grain-grain contacts / grains
  double rattler_fraction = 0.0;         // grains with no contact at all
  double kinetic_energy_per_grain = 0.0; // [J] at the end
  double platen_speed = 0.0;             // [m/s] at the end
  double platen_force = 0.0;             // [N]: the grains' push on the upper platen at the end
  double stabilising_force = 0.0;        // [N]
};

struct PreparationProgress {
  std::int64_t step;
  double height;                    // [m]
  double kinetic_energy_per_grain;  // [J]
  double platen_speed;              // [m/s]
  double coordination;              // grain-grain contacts per grain
  bool stabilising, relaxing;
};

// Throws InputError if the grains do not fit or the sample does not settle in max_steps.
// On a job of several ranks (link) every rank calls it alike and gets the same sample.
PreparedSample prepareSample(const TriaxialConfig& config, int threads, PreparationReport& report,
                             const std::function<void(const PreparationProgress&)>& progress = {},
                             RankLink* link = nullptr);

// The test system: the prepared grains inside the membrane (node centres at R + d_m/2, first
// ring on the bottom platen's plane, last ring on the upper platen's), friction of the config,
// no cylinder. Planes: 0 bottom (fixed), 1 top (still; whoever runs the test moves it). Node ids
// follow the grains' (count, count + 1, ...), ring-major.
// The platens' planes in every model of a sample, prepared or under test.
inline constexpr std::size_t kBottomPlaten = 0, kTopPlaten = 1;

struct MembraneSystem {
  Model model;
  BodyStore bodies;
  Membrane membrane;
  std::vector<int> carried_by;  // per node: kBottomPlaten (bottom ring), kTopPlaten (top ring), -1 free
  int rings = 0, nodes_per_ring = 0;
  double node_radius = 0.0;     // [m]
};
MembraneSystem withMembrane(const PreparedSample& sample);

}  // namespace triax
