// Head-on collisions of two spheres against an independent high-accuracy integration of the
// one-dimensional contact equation  m* d'' = -max(0, k_n d^1.5 + g_n d^0.5 d').
#include <catch2/catch.hpp>

#include "../support/TestSystems.hpp"

using namespace triax;
using namespace triax::test;

namespace {

struct Impact {
  double restitution;  // -v_rel,after / v_rel,before
  double duration;     // time with overlap > 0 [s]
};

// Classical RK4 on (d, d'), step h, the end of contact found by linear interpolation.
Impact integrateImpact(const ContactParams& p, double reduced_mass, double speed) {
  auto accel = [&](double d, double rate) {
    if (d <= 0) return 0.0;
    return -std::fmax(0.0, std::sqrt(d) * (p.kn * d + p.gamma_n * rate)) / reduced_mass;
  };
  const double h = 1e-10;
  double d = 0.0, rate = speed, t = 0.0;
  for (;;) {
    const double k1d = rate, k1v = accel(d, rate);
    const double k2d = rate + 0.5 * h * k1v, k2v = accel(d + 0.5 * h * k1d, k2d);
    const double k3d = rate + 0.5 * h * k2v, k3v = accel(d + 0.5 * h * k2d, k3d);
    const double k4d = rate + h * k3v, k4v = accel(d + h * k3d, k4d);
    const double d_next = d + h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
    const double rate_next = rate + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (d_next <= 0 && t > 0) return {-rate_next / speed, t + h * d / (d - d_next)};
    d = d_next;
    rate = rate_next;
    t += h;
  }
}

// The engine: spheres on the x axis approaching at `speed`, first touching after a few steps.
Impact simulateImpact(const Model& model, double r1, double r2, double speed, KernelTarget kernel = KernelTarget::Auto) {
  BodyStore b;
  const double gap = 3.5 * speed * model.dt;
  b.add(sphere(1, {0, 0, 0}, r1, {0.5 * speed, 0, 0}));
  b.add(sphere(2, {r1 + r2 + gap, 0, 0}, r2, {-0.5 * speed, 0, 0}));
  Simulation sim(model, std::move(b), 1, kernel);
  auto overlap = [&] {
    const auto& s = sim.bodies();
    return s.radius[0] + s.radius[1] - norm(s.position[0] - s.position[1]);
  };
  auto relativeVelocity = [&] {
    const auto& s = sim.bodies();
    const double sign = s.id[0] == 1 ? 1.0 : -1.0;
    return sign * (s.velocity[0].x - s.velocity[1].x);
  };
  // Positions are linear in time within a leap-frog step: interpolate the crossings exactly.
  double start = -1, end = -1, previous = overlap();
  while (end < 0) {
    sim.advance(1);
    const double now = overlap();
    const double t_cross = sim.time() - model.dt * now / (now - previous);
    if (previous <= 0 && now > 0) start = t_cross;
    if (previous > 0 && now <= 0) end = t_cross;
    previous = now;
    if (sim.stepCount() > 10000000) FAIL("the spheres never separated");
  }
  return {-relativeVelocity() / speed, end - start};
}

}  // namespace

TEST_CASE("Head-on collision: restitution and contact duration match the 1D equation", "[collision]") {
  Model model;
  const auto radii = GENERATE(std::make_pair(0.45e-3, 0.45e-3), std::make_pair(0.45e-3, 0.38e-3));
  const double speed = GENERATE(0.001, 0.01, 0.1, 1.0);
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " contact loop");
  const double m1 = sphereMass(radii.first), m2 = sphereMass(radii.second);
  const Impact ref = integrateImpact(model.contact, m1 * m2 / (m1 + m2), speed);
  const Impact dem = simulateImpact(model, radii.first, radii.second, speed, kernel);
  INFO("speed " << speed << " m/s, radii " << radii.first << ", " << radii.second);
  INFO("reference e = " << ref.restitution << ", t_c = " << ref.duration);
  INFO("engine    e = " << dem.restitution << ", t_c = " << dem.duration);
  CHECK(dem.restitution == Approx(ref.restitution).epsilon(0.005));
  CHECK(dem.duration == Approx(ref.duration).epsilon(0.005));
  CHECK(ref.restitution < 1.0);
}

// Leap-frog's energy error over one Hertz impact falls as about dt^4 (the force's third
// derivative is singular at first touch): 1.3e-6 at 0.01 m/s and 7e-5 at 1 m/s with the
// paper's dt = 1e-6 s (docs/validation.md). A tenth of it meets 1e-6 at every speed.
TEST_CASE("An undamped frictionless collision conserves energy", "[collision]") {
  Model model;
  model.dt = 1e-7;
  model.contact.gamma_n = 0.0;
  model.contact.gamma_t = 0.0;
  model.contact.mu = 0.0;
  const double speed = GENERATE(0.01, 0.1, 1.0);
  const Impact dem = simulateImpact(model, 0.45e-3, 0.40e-3, speed);
  INFO("speed " << speed << " m/s");
  // Equal momenta, so kinetic energy after / before = e^2.
  CHECK(std::abs(dem.restitution * dem.restitution - 1.0) < 1e-6);
}
