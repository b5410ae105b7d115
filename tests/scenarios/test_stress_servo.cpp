// Stress control's parts (StressServo.hpp) against hand computations: the Voigt bound of the
// axial modulus on lattices whose sum is known, the ramp and the clamp, and the gain at the
// dead-time bound.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "../support/TestSystems.hpp"
#include "triax/scenarios/StressServo.hpp"
#include "triax/scenarios/VolumeServo.hpp"

using namespace triax;

TEST_CASE("The Voigt axial modulus of a simple cubic lattice is k_n' / a, and a tilted contact adds its tangential part",
          "[servo]") {
  // n^3 spheres of radius r at spacing a = 2 r - d: each touches its six neighbours with overlap
  // d. Only the contacts along z carry an axial strain, each with the tangent stiffness
  // k_n' = 1.5 k_n d^0.5 over its length a: M = (pairs along z) a^2 k_n' / V.
  const ContactParams law;
  const double r = 0.45e-3, d = 2e-6, a = 2 * r - d;  // [m]
  const int n = 5;
  BodyStore b;
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  const auto id = [&](int i, int j, int k) { return static_cast<std::int64_t>((i * n + j) * n + k); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        b.add(test::sphere(id(i, j, k), {i * a, j * a, k * a}, r));
        if (i + 1 < n) pairs.emplace_back(id(i, j, k), id(i + 1, j, k));
        if (j + 1 < n) pairs.emplace_back(id(i, j, k), id(i, j + 1, k));
        if (k + 1 < n) pairs.emplace_back(id(i, j, k), id(i, j, k + 1));
      }
  const double volume = std::pow(n * a, 3);                 // [m^3]
  const double along_z = static_cast<double>((n - 1) * n * n);
  const double stiffness = 1.5 * law.kn * std::sqrt(d);  // [N/m]
  CHECK(voigtAxialModulus(b, pairs, law, volume) == Approx(along_z * a * a * stiffness / volume).epsilon(1e-9));

  // One contact at 45 degrees in the xz plane: n_z^2 = 1/2, so l^2 (k_n' / 4 + k_t / 4) / V.
  BodyStore two;
  const double l = 2 * r - d;
  two.add(test::sphere(0, {0, 0, 0}, r));
  two.add(test::sphere(1, {l / std::sqrt(2.0), 0, l / std::sqrt(2.0)}, r));
  const std::vector<std::pair<std::int64_t, std::int64_t>> one{{0, 1}};
  CHECK(voigtAxialModulus(two, one, law, 1e-9) == Approx(l * l * (0.25 * stiffness + 0.25 * law.kt) / 1e-9).epsilon(1e-9));
  // Pairs apart count nothing.
  two.position[1] = {0, 0, 3 * r};
  CHECK(voigtAxialModulus(two, one, law, 1e-9) == 0.0);
}

TEST_CASE("The servo's target ramps from sigma0 to the target, its speed is clamped, its gain at the dead-time bound",
          "[servo]") {
  const StressServo up{800.0, 1000.0, 1e4, 1e-6, 0.01};
  CHECK(up.reachedAt() == Approx(0.02));
  CHECK(up.targetAt(0.0) == 800.0);
  CHECK(up.targetAt(0.01) == Approx(900.0));
  CHECK(up.targetAt(0.5) == 1000.0);
  CHECK(up.speed(900.0, 0.01) == Approx(0.0).margin(1e-15));
  CHECK(up.speed(850.0, 0.01) == Approx(5e-5));   // g e, compressing
  CHECK(up.speed(-1e5, 1.0) == 0.01);             // g e = 0.101 m/s: clamped
  CHECK(up.speed(5e4, 1.0) == -0.01);
  const StressServo down{800.0, 500.0, 1e4, 1e-6, 0.01};
  CHECK(down.targetAt(0.01) == Approx(700.0));
  CHECK(down.targetAt(1.0) == 500.0);
  // g = 1 / (2 e Z), Z = sqrt(M rho): 3.3 MPa and 4300 kg/m^3 give Z = 1.19e5 Pa s/m.
  CHECK(stressServoGain(3.3e6, 4300.0) == Approx(1.0 / (2.0 * std::numbers::e * std::sqrt(3.3e6 * 4300.0))));
  CHECK(stressServoGain(3.3e6, 4300.0) == Approx(1.5441e-6).epsilon(1e-4));
}

TEST_CASE("The volume servo's pressure step: a first-order answer with dead time gives its modulus, crossover and gain",
          "[servo]") {
  // eps_v / delta = (1 - exp(-(t - theta) / tau)) / K after the dead time theta. Its response is
  // P = exp(-i w theta) / (K (1 + i w tau)); with the reading's age a = 1.5 h the lag reaches 90
  // degrees where w (theta + a) + atan(w tau) = pi / 2 (found here by bisection), and
  // G = w180 / (4 |P(w180)|).
  const double modulus = 6e4, theta = 1e-4, tau = 3e-4, delta = 50.0, interval = 1e-5;  // [Pa], [s], [s], [Pa], [s]
  std::vector<double> times, strains;
  for (int k = 1; k <= 2000; ++k) {
    const double t = k * 1e-5;
    times.push_back(t);
    strains.push_back(t > theta ? delta / modulus * (1.0 - std::exp(-(t - theta) / tau)) : 0.0);
  }
  const PressureStepAnswer answer = pressureStepAnswer(times, strains, delta, interval);
  const double age = 1.5 * interval;
  double low = 1.0, high = 1e6;
  for (int k = 0; k < 200; ++k) {
    const double w = 0.5 * (low + high);
    (w * (theta + age) + std::atan(w * tau) < 0.5 * std::numbers::pi ? low : high) = w;
  }
  const double w180 = low, gain = w180 * modulus * std::sqrt(1.0 + w180 * w180 * tau * tau) / 4.0;
  CHECK(answer.modulus == Approx(modulus).epsilon(1e-3));
  CHECK(answer.crossover == Approx(w180).epsilon(0.02));  // the search's grid: 1.7 % a point
  CHECK(answer.gain == Approx(gain).epsilon(0.04));
  // The feed-forward led by pi / (2 w180) (about 23 readings here), over 2 K_r / G and that lead.
  const auto lead = static_cast<std::size_t>(std::llround(0.5 * std::numbers::pi / answer.crossover / interval));
  CHECK(startCompactionTime(answer) == Approx(2.0 * answer.modulus / answer.gain + 0.5 * std::numbers::pi / answer.crossover));
  std::vector<double> start(lead + 3);
  for (std::size_t k = 0; k < start.size(); ++k) start[k] = 1e-6 * static_cast<double>(k);
  const VolumeServo servo = volumeServoFor(answer, interval, feedforwardOf(answer, interval, start));
  CHECK(servo.second_rate == Approx(0.1 * answer.gain / modulus));
  REQUIRE(servo.feedforward.size() == 3);
  CHECK(servo.feedforward[0] == Approx(-answer.modulus * 1e-6 * static_cast<double>(lead)));  // lets the sample out ahead
  CHECK(servo.feedforward[2] == Approx(-answer.modulus * 1e-6 * static_cast<double>(lead + 2)));

  // A sample that swells under the step has no servo.
  for (double& e : strains) e = -e;
  CHECK_THROWS_WITH(pressureStepAnswer(times, strains, delta, interval), Catch::Contains("did not compact"));
}

TEST_CASE("The volume servo's two integrators and its feed-forward: dilation presses in, compaction lets out, never below zero",
          "[servo]") {
  const VolumeServo servo{2e8, 400.0, 1e-5, {-5.0, -12.0}};
  const VolumeServo::State a = servo.next({500.0, 0.0}, -1e-4);  // dilated: I = -1e-9 s
  CHECK(a.integral == Approx(-1e-9));
  CHECK(a.pressure == Approx(500.0 + 2e8 * 1e-5 * (1e-4 + 400.0 * 1e-9)));
  const VolumeServo::State b = servo.next(a, 0.0);  // no error: the second integrator alone
  CHECK(b.pressure == Approx(a.pressure + 2e8 * 1e-5 * 400.0 * 1e-9));
  CHECK(servo.next({500.0, 0.0}, 1e-4).pressure < 500.0);
  CHECK(servo.pressure(servo.next({1.0, 0.0}, 1e-2), 0) == 0.0);
  // The feed-forward of reading k, the last one held after.
  CHECK(servo.pressure({500.0, 0.0}, 0) == 495.0);
  CHECK(servo.pressure({500.0, 0.0}, 1) == 488.0);
  CHECK(servo.pressure({500.0, 0.0}, 40) == 488.0);
  const VolumeServo plain{2e8, 400.0, 1e-5, {}};
  CHECK(plain.pressure({500.0, 0.0}, 3) == 500.0);
}
