// A fixed sphere pressed into a plane that is dragged past it: the tangential force grows as
// k_t v t + g_t v until it reaches the Coulomb limit, then stays at mu F_n with |s| = mu F_n / k_t.
#include <catch2/catch.hpp>

#include "../support/TestSystems.hpp"

using namespace triax;
using namespace triax::test;

TEST_CASE("A sphere pressed on a dragged wall: stick, then slide at mu F_n", "[drag]") {
  Model model;
  const double overlap = 1e-5, speed = 1e-3;
  model.planes = {PlaneWall{"wall", {0, 0, 0}, {0, 0, 1}, {speed, 0, 0}}};
  Simulation sim(model, sphereOnFloor(overlap), 1);
  const ContactParams& p = model.contact;
  const double fn = p.kn * overlap * std::sqrt(overlap);
  const double coulomb = p.mu * fn;

  // Sticking: s = -v k dt after k steps; the fixed sphere has no mobility, so g_t acts unchanged.
  std::int64_t k = 0;
  for (; k < 100; ++k) sim.advance(1);
  CHECK(sim.bodies().wrench[0].force.z == Approx(fn).epsilon(1e-12));
  CHECK(sim.bodies().wrench[0].force.x == Approx(p.kt * speed * 100 * model.dt + p.gamma_t * speed).epsilon(1e-9));
  CHECK(sim.planeLoads()[0].force.x == -sim.bodies().wrench[0].force.x);

  // Sliding: the force stays on the Coulomb limit.
  sim.advance(3000);
  CHECK(sim.bodies().wrench[0].force.x == Approx(coulomb).epsilon(1e-12));
  CHECK(sim.bodies().wrench[0].force.y == 0.0);

  // Stop the wall: the dashpot falls away and the spring alone is left, k_t |s| = mu F_n.
  sim.setPlaneMotion(0, sim.planes()[0].point, {});
  sim.advance(1);
  CHECK(sim.bodies().wrench[0].force.x == Approx(coulomb).epsilon(1e-12));
  CHECK(sim.bodies().wrench[0].contacts == 1);
}

TEST_CASE("A plane turning about its normal drags a sphere with its surface's velocity there", "[drag]") {
  // The plane turns about the z axis through (0, arm, 0): at the sphere (on the origin) its
  // surface moves at w arm along +x, so the sticking force is the dragged wall's above.
  Model model;
  const double overlap = 1e-5, speed = 1e-3, arm = 4e-3;
  PlaneWall wall{"turntable", {0, arm, 0}, {0, 0, 1}, {}};
  wall.angular_velocity = {0, 0, speed / arm};
  model.planes = {wall};
  Simulation sim(model, sphereOnFloor(overlap), 1);
  const ContactParams& p = model.contact;
  sim.advance(100);
  const Vec3 f = sim.bodies().wrench[0].force;
  CHECK(f.x == Approx(p.kt * speed * 100 * model.dt + p.gamma_t * speed).epsilon(1e-9));
  CHECK(std::abs(f.y) < 1e-12 * std::abs(f.x));
  CHECK(sim.planes()[0].point == Vec3{0, arm, 0});  // a turn about the normal moves no point of the plane
  // The wall's torque about its axis point: the grain holds it back (-x) at `arm` in -y.
  CHECK(sim.planeLoads()[0].torque.z == Approx(-arm * f.x).epsilon(1e-12));
}
