#pragma once
// Stress control of a triaxial test (docs/model.md, "The tests"): a servo on the upper platen's
// axial speed drives the grains' axial stress sigma (series.csv's sigma_Pa) along a ramp from
// sigma0 at a given rate to a target, then holds it there. Proportional: the speed is
// gain (target(t) - sigma), within the test's velocity either way.
//
// The gain from the loop's dead time. A speed v at the platen reaches the far platen and comes
// back in T = 2 H / c (c = sqrt(M / rho_b), M the sample's axial modulus, rho_b its bulk density)
// before the sample's stress answers it in full, (M / H) v a second. A first-order loop with dead
// time, dsigma/dt = (M / H) g e(t - T), has no overshoot while (M / H) g T <= 1/e (its
// characteristic roots stay real), that is g <= 1 / (2 e Z), Z = sqrt(M rho_b) the sample's
// acoustic impedance; the same bound keeps the immediate answer of the platen's own contacts
// (Z v) below the error. The servo takes that bound with M the Voigt bound of the axial modulus
// (every contact strained as the sample is): stiffer than the sample, so the gain lies below the
// sample's own bound by the square root of the ratio, its margin. Its time constant is then
// H / (g M), about 2 e sqrt(M_Voigt / M) round trips of a wave: the servo is slow where the wave
// is (a loose sample, a tall one), by construction. Measured, the bound is conservative (the
// platen's own contacts answer at once, so the effective delay is shorter): docs/model.md.
#include "triax/scenarios/VoigtModulus.hpp"

namespace triax {

struct StressServo {
  double start_stress = 0.0;  // sigma0 [Pa]
  double target = 0.0;        // [Pa]
  double rate = 0.0;          // of the ramp [Pa/s], positive
  double gain = 0.0;          // [m/s per Pa]
  double max_speed = 0.0;     // [m/s]

  double reachedAt() const;              // the ramp's end, since t0 [s]
  double targetAt(double time) const;    // since t0 [s]
  double speed(double stress, double time) const;  // down [m/s]
};

// The servo's gain [m/s per Pa]: the dead-time bound 1 / (2 e sqrt(M rho_b)).
double stressServoGain(double axial_modulus, double bulk_density);

}  // namespace triax
