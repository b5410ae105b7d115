// The tangential dashpot (docs/model.md): with the paper's g_t = 1 N s/m and dt = 1e-6 s the
// plain explicit dashpot is unstable; the linearly implicit one is stable, agrees with the
// explicit one where that is stable, and a dense packing with the paper's parameters does not
// gain energy with it.
#include <catch2/catch.hpp>

#include <cmath>

#include "../support/TestSystems.hpp"

using namespace triax;
using namespace triax::test;

namespace {

// Two equal spheres pressed together and sheared, friction so high that the contact sticks:
// returns |v_t| after `steps` over its initial value.
double shearGrowth(TangentialDamping scheme, int steps) {
  Model model;
  model.tangential_damping = scheme;
  model.contact.mu = 1e6;
  BodyStore b;
  const double vt = 1e-3;
  b.add(sphere(1, {0, 0, 0}, kRadius, {0, vt / 2, 0}));
  b.add(sphere(2, {2 * kRadius - 1e-5, 0, 0}, kRadius, {0, -vt / 2, 0}));
  Simulation sim(model, std::move(b), 1);
  sim.advance(steps);
  const BodyStore& s = sim.bodies();
  REQUIRE(s.wrench[0].contacts == 1);
  const Vec3 n = (1.0 / norm(s.position[0] - s.position[1])) * (s.position[0] - s.position[1]);
  const double lever = kRadius;
  const Vec3 v = (s.velocity[0] - lever * cross(s.angular_velocity[0], n)) -
                 (s.velocity[1] + lever * cross(s.angular_velocity[1], n));
  return norm(v - dot(v, n) * n) / vt;
}

// An oblique sticking impact of two equal spheres: the spin of the first one afterwards [rad/s].
double obliqueRebound(TangentialDamping scheme, double dt) {
  Model model;
  model.tangential_damping = scheme;
  model.dt = dt;
  const double vn = 0.01, vt = 0.005;
  BodyStore b;
  b.add(sphere(1, {0, 0, 0}, kRadius, {vn / 2, vt / 2, 0}));
  b.add(sphere(2, {2 * kRadius + 3.5 * vn * dt, 0, 0}, kRadius, {-vn / 2, -vt / 2, 0}));
  Simulation sim(model, std::move(b), 1);
  bool touched = false;
  while (!touched || sim.bodies().wrench[0].contacts > 0) {
    sim.advance(1);
    touched = touched || sim.bodies().wrench[0].contacts > 0;
  }
  const BodyStore& s = sim.bodies();
  return s.angular_velocity[s.id[0] == 1 ? 0 : 1].z;
}

}  // namespace

TEST_CASE("The explicit dashpot is unstable at the paper's g_t and dt, the implicit ones are not", "[dashpot]") {
  CHECK(shearGrowth(TangentialDamping::Explicit, 20) > 100.0);
  CHECK(shearGrowth(TangentialDamping::ImplicitPair, 20) < 0.05);
  CHECK(shearGrowth(TangentialDamping::ImplicitNetwork, 20) < 0.05);
}

TEST_CASE("The implicit dashpot converges to the explicit one where that is stable", "[dashpot]") {
  // dt g_t M = 0.24 and 0.024: the explicit dashpot is stable, and the schemes differ by O(dt).
  const double coarse = std::abs(obliqueRebound(TangentialDamping::ImplicitNetwork, 1e-7) -
                                 obliqueRebound(TangentialDamping::Explicit, 1e-7));
  const double fine_explicit = obliqueRebound(TangentialDamping::Explicit, 1e-8);
  const double fine = std::abs(obliqueRebound(TangentialDamping::ImplicitNetwork, 1e-8) - fine_explicit);
  INFO("difference at dt = 1e-7: " << coarse << " rad/s, at 1e-8: " << fine << " rad/s, spin " << fine_explicit);
  CHECK(fine < 0.2 * coarse);
  CHECK(fine < 0.01 * std::abs(fine_explicit));
}

TEST_CASE("A dense packing with the paper's parameters does not gain energy", "[dashpot]") {
  // The benchmark packing at rest in its fixed container, all walls still.
  PackedSystem sys = lowerPacking(0.0, 0.0);
  auto run = [&](TangentialDamping scheme, auto&& check) {
    Model model = sys.model;
    model.tangential_damping = scheme;
    Simulation sim(model, sys.bodies, 2);
    const double e0 = sim.calcKineticEnergy() + sim.calcElasticEnergy();
    for (int k = 0; k < 10; ++k) {
      sim.advance(50);
      check(sim, e0);
    }
  };
  double max_gain = -1.0;
  run(TangentialDamping::Explicit, [&](const Simulation& sim, double e0) {
    max_gain = std::max(max_gain, sim.calcKineticEnergy() + sim.calcElasticEnergy() - e0);
  });
  INFO("explicit: largest energy gain " << max_gain << " J");
  CHECK(max_gain > 1e-4);  // the trap is real

  // With the network scheme the energy falls at every checkpoint and the grains' spin dies
  // out; with the per-contact scheme a collective spin mode keeps chattering (docs/model.md).
  auto rmsSpin = [](const Simulation& sim) {
    double sum = 0;
    for (const auto& w : sim.bodies().angular_velocity) sum += norm2(w);
    return std::sqrt(sum / static_cast<double>(sim.bodies().size()));
  };
  double previous = INFINITY, spin_at_100 = 0, spin_at_500 = 0;
  run(TangentialDamping::ImplicitNetwork, [&](const Simulation& sim, double e0) {
    const double e = sim.calcKineticEnergy() + sim.calcElasticEnergy();
    INFO("step " << sim.stepCount() << ": E - E0 = " << e - e0 << " J");
    CHECK(e < e0);
    CHECK(e < previous);
    previous = e;
    if (sim.stepCount() == 100) spin_at_100 = rmsSpin(sim);
    if (sim.stepCount() == 500) spin_at_500 = rmsSpin(sim);
  });
  INFO("rms spin " << spin_at_100 << " rad/s at step 100, " << spin_at_500 << " rad/s at step 500");
  CHECK(spin_at_500 < 0.6 * spin_at_100);
}
