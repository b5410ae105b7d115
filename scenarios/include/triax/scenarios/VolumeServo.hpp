#pragma once
// Constant-volume control of a triaxial test (docs/model.md, "The tests"): the undrained test of a
// dry sample. The platen moves at the test's speed, as under strain control, and a servo on the
// membrane's confining pressure sigma_c holds the volume the membrane encloses at V0. Every
// kEvery steps (h = kEvery dt) it reads eps_v = (V0 - V) / V0 (compaction positive) and integrates
//   I <- I + h eps_v,   s <- s - G h (eps_v + w_I I),   sigma_c = max(0, s + f_k)
// (s from sigma_c at t0, f_k the feed-forward of reading k): a sample that contracts is let out,
// one that dilates is pressed in. The second integrator (I, at w_I = w_c / 10, a decade below the
// loop's gain crossover w_c = G / K_r) takes away the error a steady drift r (the sample's own
// dilatancy) would leave, G's integrator alone holding eps_v at r / w_c; at w_c it adds 6 degrees
// of lag, at w180 (above 4 w_c) under 1.5. Its state: s and I.
//
// The feed-forward: the platen starts at full speed at t0, and the sample compacts at once, faster
// than the loop can answer (it answers in 1 / w_c). A second copy at t0, the platen moving at the
// test's speed under sigma_c held, measures that compaction eps_d(t); the servo adds
// f_k = -K_r eps_d(k h + m h) to sigma_c over two answer times 2 / w_c (what lets the sample out
// by as much, quasi-statically, ahead by the plant's own lag m h = pi / (2 w180), its 90 degrees
// at w180), and holds the last one after, for the integrators to take over. On the 3000-grain
// samples it brings the start's |eps_v| from 1.4e-4 (dense) and 2.5e-4 (loose) to under 1e-4.
// The membrane cannot pull: at sigma_c = 0 a contracting sample is lost (TestRun.cpp stops it).
//
// The gain from the sample's own frequency response, measured at t0 (TriaxialTest.cpp): a step
// delta of sigma_c with both platens held gives eps_v(t), and so the plant's response
//   P(i w) = p_inf + i w int_0^T (p(t) - p_inf) exp(-i w t) dt,   p = eps_v / delta,
// p_inf the mean of the last quarter (1 / p_inf = K_r, the lateral modulus at a fixed height, the
// membrane's tension included). The loop is L(i w) = G / (i w) P(i w) exp(-i w h), h = 1.5 kEvery
// dt (the reading's age and the pressure held between readings). Its phase reaches -180 degrees
// at w180, where P's own phase lag reaches 90 degrees; G makes |L(i w180)| = 1 / kGainMargin, so
// the loop stays stable while the sample answers up to kGainMargin times more at w180 than at t0.
// Under shear it does answer more: with a margin of 2 the 3000-grain sample's loop oscillated at
// 10 mm/s, with 4 it held (docs/model.md). Bounds from the contacts alone fail here: the Voigt
// bound of K_r is 16 times the step's on the 400-grain test sample, and its wave's round trip
// 2 R / c is not the answer's time (docs/model.md).
#include <cstdint>
#include <span>
#include <vector>

namespace triax {

struct VolumeServo {
  static constexpr std::int64_t kEvery = 10;    // steps between two readings of the volume
  static constexpr double kStepFraction = 0.1;  // the step's delta over sigma_c
  static constexpr double kStepTime = 0.02;     // the step's length [s]: many crossings of a sample by its slowest wave
  static constexpr double kGainMargin = 4.0;
  double gain = 0.0;           // G [Pa/s per unit volumetric strain]
  double second_rate = 0.0;    // w_I [rad/s]
  double interval = 0.0;       // h = kEvery dt [s]
  std::vector<double> feedforward;  // f_k [Pa], reading k = 0, 1, ... since t0

  // The servo's state.
  struct State {
    double pressure = 0.0;  // s [Pa]
    double integral = 0.0;  // I [s]
  };
  // The state for the next kEvery steps, from the present one and eps_v.
  State next(const State& now, double volumetric_strain) const;
  // sigma_c [Pa] at reading k of a state.
  double pressure(const State& state, std::int64_t reading) const;
};

// What the step measured: K_r [Pa], the phase crossover w180 [rad/s] and the gain G [Pa/s].
struct PressureStepAnswer {
  double modulus = 0.0, crossover = 0.0, gain = 0.0;
};

// From eps_v at times k h' (k = 1, 2, ...; h' = times[0]) after a step of `delta` [Pa], for a
// servo reading every `interval` [s]. Throws std::runtime_error where the sample did not compact
// under the step.
PressureStepAnswer pressureStepAnswer(std::span<const double> times, std::span<const double> strains, double delta,
                                      double interval);

// The feed-forward of a start's compaction eps_d at readings 0, 1, ... (startCompactionTime of
// them), led by the plant's lag: f_k = -K_r eps_d((k + m) h), m h = pi / (2 w180).
std::vector<double> feedforwardOf(const PressureStepAnswer& answer, double interval, std::span<const double> start_compaction);

// The servo of an answer, reading every `interval` [s]: its G, w_I = G / (10 K_r), and a feed-forward.
VolumeServo volumeServoFor(const PressureStepAnswer& answer, double interval, std::vector<double> feedforward);

// How long the start's compaction is measured [s]: two of the loop's answer times 1 / w_c = K_r / G,
// and the lead pi / (2 w180).
double startCompactionTime(const PressureStepAnswer& answer);

}  // namespace triax
