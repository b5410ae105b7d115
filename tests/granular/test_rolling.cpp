// Rolling resistance (ContactLaw.hpp, docs/model.md "Rolling resistance") against analytic
// results: a pair turned steadily against each other loads the rolling spring at k_r up to the
// cap mu_r R* F_n and stays there; a sphere rolling on a plane decelerates at 5/7 mu_r g; on an
// incline it holds below tan(alpha) = mu_r (at the spring's angle) and rolls above it at
// 5/7 g (sin alpha - mu_r cos alpha); no energy is gained, and without damping none is lost.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "../support/TestSystems.hpp"

using namespace triax;
using namespace triax::test;

namespace {

constexpr double kG = 9.81;  // [m/s^2]

// Two fixed spheres of radius kRadius pressed together by `overlap` along x, turning in opposite
// senses at `spin` [rad/s] (each), so that nothing slides at the contact: the relative spin is
// 2 spin, the tangential force zero, and all the torque is the rolling resistance's.
Simulation counterTurningPair(const Model& model, double overlap, const Vec3& spin) {
  BodyStore b;
  SphereSpec i = sphere(1, {0, 0, 0}, kRadius, {}, spin);
  SphereSpec j = sphere(2, {2 * kRadius - overlap, 0, 0}, kRadius, {}, -1.0 * spin);
  i.fixed = j.fixed = true;
  b.add(i);
  b.add(j);
  return Simulation(model, std::move(b), 1);
}

// A free sphere resting on the plane z = 0 under gravity `g` (at its Hertz overlap under the
// normal part of its weight), moving at `speed` along x and rolling without sliding.
Simulation sphereOnPlane(const Model& base, const Vec3& g, double speed) {
  Model model = base;
  model.gravity = g;
  model.planes = {PlaneWall{"floor", {0, 0, 0}, {0, 0, 1}, {}}};
  const double weight = sphereMass(kRadius) * -g.z;
  const double overlap = std::pow(weight / model.contact.kn, 2.0 / 3.0);
  BodyStore b;
  b.add(sphere(1, {0, 0, kRadius - overlap}, kRadius, {speed, 0, 0}, {0, speed / (kRadius - overlap / 2), 0}));
  return Simulation(model, std::move(b), 1);
}

Vec3 inclined(double alpha) { return {kG * std::sin(alpha), 0, -kG * std::cos(alpha)}; }

}  // namespace

TEST_CASE("A pair turned steadily against each other: the torque rises at k_r, then stays on the cap", "[rolling]") {
  Model model;
  model.contact.rolling_friction = 0.1;
  model.contact.rolling_stiffness = 1.5;
  const double overlap = 1e-5, spin = 5.0;
  Simulation sim = counterTurningPair(model, overlap, {0, spin, 0});
  const ContactParams& p = model.contact;
  const double r_star = kRadius / 2, k_r = p.rolling_stiffness * p.kt * r_star * r_star;
  const double cap = p.rolling_friction * r_star * p.kn * overlap * std::sqrt(overlap);
  // Spring: after k steps the angle is 2 spin k dt (fixed bodies have no dashpot: nothing turns them).
  sim.advance(30);
  const double angle = 2 * spin * 30 * model.dt;
  REQUIRE(k_r * angle < 0.5 * cap);
  CHECK(sim.bodies().wrench[0].torque.y == Approx(-k_r * angle).epsilon(1e-9));
  CHECK(sim.bodies().wrench[1].torque.y == Approx(k_r * angle).epsilon(1e-9));
  CHECK(std::abs(sim.bodies().wrench[0].torque.x) + std::abs(sim.bodies().wrench[0].torque.z) < 1e-12 * cap);
  CHECK(norm(sim.bodies().wrench[0].force + sim.bodies().wrench[1].force) < 1e-15);
  // Cap: the angle stops at mu_r R* F_n / k_r, the torque at the cap.
  sim.advance(500);
  REQUIRE(2 * spin * 550 * model.dt * k_r > 2 * cap);
  CHECK(sim.bodies().wrench[0].torque.y == Approx(-cap).epsilon(1e-9));
  const SimulationState s = sim.state();
  REQUIRE(s.list.rolling_y.size() == 1);
  const double held = s.list.rolling_y[0] * (s.bodies.id[s.list.owners[0]] == 1 ? 1.0 : -1.0);
  CHECK(held == Approx(cap / k_r).epsilon(1e-9));
}

TEST_CASE("A pair twisted about its normal feels no rolling torque", "[rolling]") {
  Model model;
  model.contact.rolling_friction = 0.3;
  Simulation sim = counterTurningPair(model, 1e-5, {5.0, 0, 0});
  sim.advance(200);
  CHECK(norm(sim.bodies().wrench[0].torque) == 0.0);
  CHECK(norm(sim.bodies().wrench[1].torque) == 0.0);
}

TEST_CASE("A sphere rolling on a plane stops at 5/7 mu_r g, and rolls on without rolling resistance", "[rolling]") {
  const double mu_r = GENERATE(0.05, 0.2);
  const double damping = GENERATE(0.0, 0.3);  // the dashpot capped with the spring: the same rate
  INFO("rolling friction " << mu_r << ", rolling damping " << damping);
  Model model;
  model.contact.rolling_friction = mu_r;
  model.contact.rolling_damping = damping;
  const double v0 = 5e-3;
  Simulation sim = sphereOnPlane(model, {0, 0, -kG}, v0);
  // On a point of contact a lever R below the centre: m a R = -mu_r R F_n - I a / R.
  const double deceleration = mu_r * kG / 1.4, stop = v0 / deceleration;
  const auto steps = [&](double t) { return static_cast<std::int64_t>(std::llround(t / model.dt)); };
  sim.advance(steps(stop / 2));
  CHECK(sim.bodies().velocity[0].x == Approx(v0 / 2).epsilon(0.005));
  sim.advance(steps(0.7 * stop));
  CHECK(std::abs(sim.bodies().velocity[0].x) < 0.01 * v0);
  CHECK(sim.bodies().position[0].x == Approx(v0 * v0 / (2 * deceleration)).epsilon(0.005));

  model.contact.rolling_friction = 0.0;
  Simulation free = sphereOnPlane(model, {0, 0, -kG}, v0);
  free.advance(steps(stop));
  CHECK(free.bodies().velocity[0].x == Approx(v0).epsilon(0.005));
}

TEST_CASE("On an incline a sphere holds below tan(alpha) = mu_r, at the spring's angle, and rolls above", "[rolling]") {
  Model model;
  const double mu_r = 0.2;
  model.contact.rolling_friction = mu_r;
  const ContactParams& p = model.contact;
  const double m = sphereMass(kRadius);

  // Held: the rolling spring carries the weight's moment about the contact point.
  const double holds = std::atan(0.8 * mu_r);
  Simulation held = sphereOnPlane(model, inclined(holds), 0.0);
  held.advance(20000);  // 20 ms: it would have rolled 2e-4 m
  const BodyStore& b = held.bodies();
  CHECK(std::abs(b.position[0].x) < 1e-8);
  CHECK(norm(b.velocity[0]) < 1e-6);
  const double lever = kRadius;  // to 1e-4
  const double k_r = p.rolling_stiffness * p.kt * kRadius * kRadius;
  const double angle = m * kG * std::sin(holds) * lever / k_r;
  const Vec3 theta = held.state().walls.plane_rolling[0][0];
  CHECK(theta.y == Approx(angle).epsilon(0.002));

  // Rolling: a = 5/7 g (sin alpha - mu_r cos alpha), from rest.
  const double rolls = std::atan(1.5 * mu_r);
  Simulation rolling = sphereOnPlane(model, inclined(rolls), 0.0);
  const double t = 0.01, a = kG * (std::sin(rolls) - mu_r * std::cos(rolls)) / 1.4;
  rolling.advance(static_cast<std::int64_t>(t / model.dt));
  CHECK(rolling.bodies().position[0].x == Approx(0.5 * a * t * t).epsilon(0.015));
  CHECK(rolling.bodies().velocity[0].x == Approx(a * t).epsilon(0.01));
}

TEST_CASE("An undamped sphere rocking on its rolling spring keeps its energy, and the rolling dashpot takes it", "[rolling]") {
  // No damping anywhere and no sliding or capping: the sphere rocks about where it was put, and
  // kinetic + gravitational + elastic energy is conserved. With the rolling dashpot it dies out.
  Model model;
  model.contact.gamma_n = model.contact.gamma_t = 0.0;
  model.contact.mu = 1e6;
  model.contact.rolling_friction = 1e6;
  model.contact.rolling_damping = 0.0;
  const double v0 = 1e-4, m = sphereMass(kRadius);
  const auto energy = [&](const Simulation& s) {
    return s.calcKineticEnergy() + s.calcElasticEnergy() + m * kG * s.bodies().position[0].z;
  };
  // The leap-frog's kinetic energy is of the half-step velocities: it wobbles by about Omega dt
  // (0.05 here) of itself over a period; the mean over many periods must not drift.
  Simulation undamped = sphereOnPlane(model, {0, 0, -kG}, v0);
  const double kinetic0 = undamped.calcKineticEnergy();
  double first = 0.0, last = 0.0, farthest = 0.0;
  constexpr int kSamples = 2000;
  for (int k = 0; k < kSamples; ++k) {
    undamped.advance(1);
    (k < kSamples / 2 ? first : last) += energy(undamped) / (kSamples / 2);
    farthest = std::max(farthest, undamped.bodies().position[0].x);
  }
  INFO("mean energy " << first << " J, then " << last << " J; kinetic energy " << kinetic0 << " J; farthest "
                      << farthest << " m");
  CHECK(std::abs(last - first) < 1e-3 * kinetic0);
  CHECK(farthest < 1e-8);  // it rocks in place: free rolling would carry it 2e-7 m

  model.contact.rolling_damping = 0.3;
  Simulation damped = sphereOnPlane(model, {0, 0, -kG}, v0);
  damped.advance(2000);
  CHECK(damped.calcKineticEnergy() < 1e-3 * kinetic0);
}

TEST_CASE("A dense packing with rolling resistance does not gain energy", "[rolling]") {
  const double damping = GENERATE(0.0, 0.3);
  INFO("rolling damping " << damping);
  PackedSystem sys = lowerPacking(0.0, 0.0);
  sys.model.contact.rolling_friction = 0.3;
  sys.model.contact.rolling_damping = damping;
  Simulation sim(sys.model, sys.bodies, 2);
  double previous = sim.calcKineticEnergy() + sim.calcElasticEnergy();
  for (int k = 0; k < 10; ++k) {
    sim.advance(50);
    const double e = sim.calcKineticEnergy() + sim.calcElasticEnergy();
    INFO("step " << sim.stepCount() << ": E = " << e << " J, before " << previous << " J");
    CHECK(e < previous);
    previous = e;
  }
  const SimulationState s = sim.state();
  double rolling_spring = 0.0;
  for (double a : s.list.rolling_x) rolling_spring = std::max(rolling_spring, std::abs(a));
  CHECK(rolling_spring > 0.0);  // the springs are loaded
}

TEST_CASE("Without rolling friction the rolling angles stay zero, whatever the other rolling keys", "[rolling]") {
  PackedSystem sys = lowerPacking(2.5e-3, 0.05);
  Model other = sys.model;
  other.contact.rolling_stiffness = 3.0;
  other.contact.rolling_damping = 1.0;
  Simulation a(sys.model, sys.bodies, 1), b(other, sys.bodies, 1);
  a.advance(300);
  b.advance(300);
  CHECK(a.bodies() == b.bodies());
  const SimulationState s = a.state();
  for (const auto* column : {&s.list.rolling_x, &s.list.rolling_y, &s.list.rolling_z})
    for (double v : *column) REQUIRE(v == 0.0);
}
