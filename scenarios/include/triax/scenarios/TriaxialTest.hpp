#pragma once
// A strain-controlled triaxial test (docs/model.md, "The tests"): the prepared grains in their
// membrane, the bottom platen fixed, the upper platen a Simbody body coming down at the test's
// velocity, free to tilt or not, coupled every step. First the membrane settles on the grains
// for settle_steps with both platens held; the test's time, strain and stress start there (t0).
// And what the test measures.
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "triax/coupling/PlatenCoupler.hpp"
#include "triax/scenarios/Preparation.hpp"
#include "triax/scenarios/StressServo.hpp"
#include "triax/scenarios/VolumeServo.hpp"

namespace triax {

// The whole state of a test, for checkpoints: a test resumed from it goes on bit for bit.
struct TestState {
  SimulationState granular;
  rigid::PlatenCheckpoint platen;
  std::int64_t first_step = 0;  // the step of t0
  double initial_stress = 0.0;  // sigma0 [Pa]
  double initial_volume = 0.0;  // V0 [m^3]
  // What a servo's gain is from [Pa]: the Voigt axial modulus at t0 (stress control), or the
  // lateral modulus a pressure step measured at t0 (constant volume); 0 under the others.
  double servo_modulus = 0.0;
  double servo_gain = 0.0;         // constant volume: the servo's gain from that step [Pa/s]
  double servo_crossover = 0.0;    // constant volume: that step's phase crossover w180 [rad/s]
  double servo_integral = 0.0;     // constant volume: the servo's second integrator I [s]
  double servo_pressure = 0.0;     // constant volume: the servo's integrated pressure s [Pa]
  std::vector<double> servo_feedforward;  // constant volume: its feed-forward f_k [Pa]
  double membrane_pressure = 0.0;  // sigma_c the membrane applies now [Pa] (constant volume: the servo's)
  bool operator==(const TestState&) const = default;
};

template <>
struct StateFields<rigid::PlatenCheckpoint> {
  static constexpr auto fields() {
    using P = rigid::PlatenCheckpoint;
    return std::tuple{StateField{"step", &P::step}, StateField{"q", &P::q}, StateField{"u", &P::u},
                      StateField{"drive", &P::drive}};
  }
};

template <>
struct StateFields<TestState> {
  static constexpr auto fields() {
    using T = TestState;
    return std::tuple{StateField{"simulation", &T::granular}, StateField{"platen", &T::platen},
                      StateField{"first_step", &T::first_step}, StateField{"initial_stress_Pa", &T::initial_stress},
                      StateField{"initial_volume_m3", &T::initial_volume},
                      StateField{"servo_modulus_Pa", &T::servo_modulus},
                      StateField{"servo_gain_Pa_s", &T::servo_gain},
                      StateField{"servo_crossover_rad_s", &T::servo_crossover},
                      StateField{"servo_integral_s", &T::servo_integral},
                      StateField{"servo_pressure_Pa", &T::servo_pressure},
                      StateField{"servo_feedforward_Pa", &T::servo_feedforward},
                      StateField{"membrane_pressure_Pa", &T::membrane_pressure}};
  }
};

// One line of series.csv.
struct TestMeasures {
  std::int64_t step = 0;
  double time = 0.0;                  // since t0 [s]
  double axial_strain = 0.0;          // (H0 - H) / H0
  double stress = 0.0;                // the grains' axial force on the upper platen / initial cross-section [Pa]
  double platen_load = 0.0;           // all the axial load on the upper platen, the membrane's pull included [N]
  double stress_ratio = 0.0;          // stress / sigma0
  double stress_area = 0.0;           // the same force over the current mean cross-section V / H [Pa]
  double friction_angle_deg = 0.0;    // mobilised: asin((s1 - s3) / (s1 + s3)), s1 = stress, s3 = sigma_c
  double lateral_stress = 0.0;        // the membrane's push on the grains over their lateral surface [Pa]
  double lateral_friction_angle_deg = 0.0;  // the same with s3 = lateral_stress, the confinement the grains feel
  double confining_pressure = 0.0;    // sigma_c, the membrane's applied pressure [Pa]
  // The stress invariants of the grains, p = (s1 + 2 s3) / 3 and q = s1 - s3 [Pa]: s3 =
  // lateral_stress, s1 the grains' axial force over pi R_g^2, R_g the radius at which lateral_stress
  // is taken (where the membrane touches the grains).
  double mean_stress = 0.0;
  double deviator_stress = 0.0;
  double dilatancy_angle_deg = 0.0;   // from the strain rates over the last dilatancy window (TestRun.cpp)
  double volume = 0.0;                // enclosed by the membrane's node centres and the platens [m^3]
  double volumetric_strain = 0.0;     // (V0 - V) / V0
  double tilt_x = 0.0, tilt_y = 0.0;  // the platen's Universal angles [rad]
  double kinetic_energy = 0.0;        // of the grains, translation and rotation [J]
  double coordination = 0.0;          // mean contacts per grain (grains, platens, membrane)
  std::size_t grains_outside = 0;     // grains that left the membrane (must stay 0)
};

// On a job of several ranks (link given) every rank constructs the test alike and calls each
// member alike; those that measure are collective, and give every rank the job's figures.
class TriaxialTest {
 public:
  // A fresh test on the sample (the test's parameters are sample.config.test).
  TriaxialTest(const PreparedSample& sample, int threads, KernelTarget kernel = KernelTarget::Auto,
               RankLink* link = nullptr);
  // A test resumed from a state save() gave (on any rank count).
  TriaxialTest(const PreparedSample& sample, const TestState& saved, int threads, KernelTarget kernel = KernelTarget::Auto,
               RankLink* link = nullptr);

  void advance(std::int64_t steps);

  // The whole state: a test resumed from it goes on bit for bit as this one (on a job of several
  // ranks, on rank 0; the others get an empty one).
  TestState save() const;
  // Calls f with the job's bodies in storage order and the membrane nodes' indices among them:
  // on one rank the simulation's own; on several, gathered on rank 0, which alone calls f.
  void visitJobBodies(const std::function<void(const BodyStore&, std::span<const std::size_t>)>& f) const;

  const TestParams& params() const { return params_; }
  const Simulation& granular() const { return coupler_.granular(); }
  const rigid::PlatenState& platen() const { return coupler_.platen().state(); }
  const coupling::PlatenCoupler& coupler() const { return coupler_; }
  std::int64_t grainCount() const { return grain_count_; }
  double couplingSeconds() const { return coupler_.couplingSeconds(); }

  double initialHeight() const { return initial_height_; }  // H0 [m]
  double height() const;                                      // platen centre above the bottom plane [m]
  double axialStrain() const;
  double crossSection() const { return cross_section_; }  // pi R^2 of the prepared sample [m^2]
  double confiningPressure() const { return confining_pressure_; }  // sigma_c now [Pa]
  double axialStress() const;                              // the grains' [Pa]
  double initialStress() const { return initial_stress_; }
  double initialVolume() const { return initial_volume_; }
  double enclosedVolume() const;
  // The platen's travel since t0 over H0 (its axial strain under strain control; under cyclic
  // control the strain it has travelled, up and down), the step at which it reaches `travel` (the
  // platen's path is prescribed), and the travel at which the test ends.
  double travel() const;
  std::int64_t stepAtTravel(double travel) const;
  double endTravel() const;
  std::int64_t firstStep() const { return first_step_; }
  TestMeasures measure() const;
  // Stress control's servo (its gain from the sample at t0); under other controls, none.
  const std::optional<StressServo>& servo() const { return servo_; }
  // Constant-volume control's servo (its gain from the sample at t0); under other controls, none.
  const std::optional<VolumeServo>& volumeServo() const { return volume_servo_; }

 private:
  static coupling::PlatenCoupler makeCoupler(const MembraneSystem& system, const TestParams& params,
                                             const TestState* saved, int threads, KernelTarget kernel, RankLink* link);
  // The grains' lateral stress [Pa] and the radius where the membrane touches them [m].
  struct Confinement {
    double lateral_stress = 0.0, grain_radius = 0.0;
  };
  Confinement confinement(const BodyStore& b, std::span<const std::size_t> node_index) const;
  double axialModulusBound() const;  // voigtAxialModulus of the grains now (collective)
  std::vector<std::pair<std::int64_t, std::int64_t>> touchingGrainPairs() const;
  void attachServo(double modulus);
  // eps_v at readings 0 .. `readings` (kEvery steps apart) of a copy of the simulation now under
  // `pressure` [Pa], its upper platen level and coming down at `platen_speed` [m/s] (collective:
  // rank 0 runs the copy alone and sends the readings).
  std::vector<double> compactionOnCopy(double pressure, double platen_speed, std::size_t readings) const;
  // The sample's answer to a step of sigma_c, both platens held (VolumeServo.hpp).
  PressureStepAnswer measurePressureStep() const;
  // eps_v at readings 0, 1, ... over `duration` [s] of the platen at the test's speed, sigma_c held.
  std::vector<double> measureStartCompaction(double duration) const;
  void attachVolumeServo(const PressureStepAnswer& answer, std::vector<double> feedforward);
  void holdVolume();  // the volume servo's update (collective)
  TestMeasures measureBodies(const BodyStore& bodies, std::span<const std::size_t> node_index) const;
  double volumeOf(const BodyStore& bodies, std::span<const std::size_t> node_index) const;
  double grainsMass() const;  // [kg]

  TestParams params_;
  MembraneSystem layout_;  // the model, membrane and rings (its bodies are the initial ones)
  coupling::PlatenCoupler coupler_;
  std::int64_t grain_count_ = 0;
  double bottom_z_ = 0.0, initial_height_ = 0.0, cross_section_ = 0.0, confining_pressure_ = 0.0;
  std::int64_t first_step_ = 0;
  double initial_stress_ = 0.0, initial_volume_ = 0.0, servo_modulus_ = 0.0, servo_gain_ = 0.0,
         servo_crossover_ = 0.0, servo_integral_ = 0.0, servo_pressure_ = 0.0;
  std::optional<StressServo> servo_;
  std::optional<VolumeServo> volume_servo_;
};

// Volume enclosed by a membrane of `rings` rings of `per_ring` nodes (ring-major, triangles
// facing outwards) and the two planes of its end rings, from the node positions in membrane order.
double enclosedVolume(const Membrane& membrane, std::span<const Vec3> nodes, int rings, int per_ring);

}  // namespace triax
