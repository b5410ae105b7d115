// Oblique impacts of a sphere on a plane. Where the contact slides throughout
// (v_t / v_n > 3.5 mu (1 + e)), rigid-body impact theory gives the tangential impulse
// mu x the normal one and the rebound spin 2.5 mu (1 + e) v_n / r (solid sphere, I = 2/5 m r^2).
#include <catch2/catch.hpp>

#include <optional>

#include "../support/TestSystems.hpp"

using namespace triax;
using namespace triax::test;

namespace {

struct Rebound {
  Vec3 velocity_before, velocity_after, spin_after;
  double energy_before, energy_after;
};

Rebound impactOnFloor(double vt, double vn, std::optional<double> floor_friction = {}) {
  Model model;
  model.plane_friction = floor_friction;
  model.planes = {PlaneWall{"floor", {0, 0, 0}, {0, 0, 1}, {}}};
  BodyStore b;
  const Vec3 v0{vt, 0, -vn};
  b.add(sphere(1, {0, 0, kRadius + 3.5 * vn * model.dt}, kRadius, v0));
  Simulation sim(model, std::move(b), 1);
  const double e0 = sim.calcKineticEnergy();
  bool touched = false;
  while (!touched || sim.bodies().wrench[0].contacts > 0) {
    sim.advance(1);
    touched = touched || sim.bodies().wrench[0].contacts > 0;
    if (sim.stepCount() > 1000000) FAIL("the sphere never left the floor");
  }
  return {v0, sim.bodies().velocity[0], sim.bodies().angular_velocity[0], e0, sim.calcKineticEnergy()};
}

}  // namespace

TEST_CASE("A sliding oblique impact: tangential impulse mu x normal, rebound spin 2.5 mu (1+e) v_n / r",
          "[impact]") {
  const double mu = Model{}.contact.mu;
  const double vn = GENERATE(0.003, 0.01);
  const double vt = 5.0 * vn;  // > 3.5 mu (1 + e) for any e <= 1
  const Rebound r = impactOnFloor(vt, vn);
  const double e = r.velocity_after.z / vn;
  INFO("v_n " << vn << " m/s, e = " << e);
  const double normal_impulse = r.velocity_after.z - r.velocity_before.z;  // per unit mass
  const double tangential_impulse = r.velocity_before.x - r.velocity_after.x;
  CHECK(tangential_impulse == Approx(mu * normal_impulse).epsilon(0.01));
  CHECK(r.spin_after.y == Approx(2.5 * mu * (1 + e) * vn / kRadius).epsilon(0.01));
  CHECK(r.spin_after.x == 0.0);
  CHECK(r.energy_after < r.energy_before);
}

TEST_CASE("A floor of its own friction: the sliding impulse takes the floor's mu, none without friction", "[impact]") {
  const double vn = 0.01, vt = 5.0 * vn;
  REQUIRE(Model{}.contact.mu == 0.5);
  const double floor_mu = 0.2;
  const Rebound r = impactOnFloor(vt, vn, floor_mu);
  const double e = r.velocity_after.z / vn;
  const double normal_impulse = r.velocity_after.z - r.velocity_before.z;
  CHECK(r.velocity_before.x - r.velocity_after.x == Approx(floor_mu * normal_impulse).epsilon(0.01));
  CHECK(r.spin_after.y == Approx(2.5 * floor_mu * (1 + e) * vn / kRadius).epsilon(0.01));
  const Rebound lubricated = impactOnFloor(vt, vn, 0.0);
  CHECK(lubricated.velocity_after.x == lubricated.velocity_before.x);
  CHECK(lubricated.spin_after == Vec3{});
}

TEST_CASE("A near-normal impact sticks: less than the Coulomb impulse", "[impact]") {
  const double mu = Model{}.contact.mu;
  const double vn = 0.01, vt = 0.05 * vn;
  const Rebound r = impactOnFloor(vt, vn);
  const double normal_impulse = r.velocity_after.z - r.velocity_before.z;
  const double tangential_impulse = r.velocity_before.x - r.velocity_after.x;
  CHECK(tangential_impulse > 0.0);
  CHECK(tangential_impulse < 0.5 * mu * normal_impulse);
  CHECK(r.energy_after < r.energy_before);
}

TEST_CASE("No oblique impact gains energy", "[impact]") {
  const double vn = 0.01;
  for (double ratio : {0.0, 0.1, 0.3, 0.6, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 30.0}) {
    const Rebound r = impactOnFloor(ratio * vn, vn);
    INFO("v_t / v_n = " << ratio);
    CHECK(r.energy_after < r.energy_before);
  }
}
