// A frictional many-body run with no walls conserves linear momentum and angular momentum
// (orbital about the centre of mass plus spins) to round-off.
#include <catch2/catch.hpp>
#include <random>

#include "../support/TestSystems.hpp"

using namespace triax;
using namespace triax::test;

TEST_CASE("Momentum and angular momentum are conserved in a frictional cluster", "[momentum]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " contact loop");
  // A dense piece of the benchmark packing, set moving and spinning at random, in free space.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> v(0.0, 0.05), w(0.0, 200.0);
  BodyStore b;
  std::int64_t id = 0;
  for (const auto& s : benchmarkPacking().spheres) {
    ++id;
    const Vec3& x = s.position;
    if (std::abs(x.x) > 2.5e-3 || std::abs(x.y) > 2.5e-3 || x.z < 20e-3 || x.z > 25e-3) continue;
    b.add(sphere(id, x, s.radius, {v(rng), v(rng), v(rng)}, {w(rng), w(rng), w(rng)}));
  }
  REQUIRE(b.size() > 200);
  Simulation sim(Model{}, std::move(b), 2, kernel);
  auto centre = [&] {
    const BodyStore& now = sim.bodies();
    Vec3 c;
    double m = 0;
    for (std::size_t i = 0; i < now.size(); ++i) { c += now.mass[i] * now.position[i]; m += now.mass[i]; }
    return (1.0 / m) * c;
  };
  const BodyStore& body = sim.bodies();
  // Scales of the quantities, for round-off.
  double p_scale = 0, l_scale = 0;
  for (std::size_t i = 0; i < body.size(); ++i) {
    p_scale += body.mass[i] * norm(body.velocity[i]);
    l_scale += body.mass[i] * 3e-3 * norm(body.velocity[i]) + 0.4 * body.mass[i] * kRadius * kRadius * norm(body.angular_velocity[i]);
  }
  const Vec3 p0 = sim.calcLinearMomentum();
  const Vec3 l0 = sim.calcAngularMomentum(centre());
  std::size_t max_contacts = 0;
  for (int k = 0; k < 20; ++k) {
    sim.advance(100);
    max_contacts = std::max(max_contacts, sim.pairContactCount());
  }
  CHECK(max_contacts > 100);  // it was a many-body run
  CHECK(norm(sim.calcLinearMomentum() - p0) <= 1e-13 * p_scale);
  CHECK(norm(sim.calcAngularMomentum(centre()) - l0) <= 1e-12 * l_scale);
}

TEST_CASE("The contact power is the sum of F.v + T.w over the bodies", "[momentum]") {
  // A confined piece of the benchmark packing whose top plane pushes down: contacts do work.
  PackedSystem sys = lowerPacking(2.5e-3, 0.05);
  Simulation sim(sys.model, sys.bodies, 2);
  sim.advance(50);
  const BodyStore& b = sim.bodies();
  double sum = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double p = dot(b.wrench[i].force, b.velocity[i]) + dot(b.wrench[i].torque, b.angular_velocity[i]);
    sum += p;
    scale += std::abs(p);
  }
  REQUIRE(scale > 0.0);
  CHECK(std::abs(sim.calcContactPower() - sum) <= 1e-12 * scale);
}
