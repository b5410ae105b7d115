// The membrane ring the upper platen carries: its load on the platen against the moment of its
// springs summed by hand, and a platen free to tilt on those springs alone against their analytic
// restoring stiffness. The ring's torque drives test A's tilt.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <utility>

#include "../granular/TestSystems.hpp"
#include "triax/coupling/PlatenCoupler.hpp"

using namespace triax;
using namespace triax::test;
using triax::coupling::PlatenCoupler;
using triax::coupling::PlatenLoad;

namespace {

constexpr double kHeight = 8e-3;  // [m]

// The springs of a lattice, from its triangles (not from the membrane's own neighbour lists).
std::set<std::pair<std::uint32_t, std::uint32_t>> edgesOf(const Membrane& m) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (const Triangle& t : m.triangles())
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = t[e], b = t[(e + 1) % 3];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  return edges;
}

// Springs and no pressure or dashpot: every force on a node at rest is a spring's.
MembraneParams springsOnly() {
  MembraneParams p;
  p.pressure = 0.0;
  p.damping = 0.0;
  return p;
}

// A lattice whose every node is a fixed body, the top ring carried by plane 1 (the platen's
// face at kHeight, facing down), the bottom ring by plane 0; the top ring moved rigidly by
// `shift` and turned about the face's centre by `twist` and then by `tilt`, the face with it.
struct RingSetup {
  CylindricalMembrane lattice;
  BodyStore bodies;
  std::vector<int> carried_by;
  Model model;
};
RingSetup ringSetup(const MembraneParams& params, const Vec3& shift, const Quaternion& twist, const Quaternion& tilt) {
  const auto turn = [&](const Vec3& v) { return rotate(tilt, rotate(twist, v)); };
  RingSetup r{makeCylindricalMembrane(params, 4e-3, 0.0, kHeight, 0.0, 0.0, 0, 0), {}, {}, {}};
  const Vec3 centre{0, 0, kHeight};
  const CylindricalMembrane& c = r.lattice;
  r.carried_by.assign(c.nodes.size(), -1);
  for (std::size_t k = 0; k < c.nodes.size(); ++k) {
    SphereSpec s = c.nodes[k];
    s.fixed = true;
    const int ring = static_cast<int>(k) / c.nodes_per_ring;
    if (ring == 0) r.carried_by[k] = 0;
    if (ring == c.rings - 1) {
      r.carried_by[k] = 1;
      s.position = centre + shift + turn(s.position - centre);
    }
    r.bodies.add(s);
  }
  r.model.planes = {PlaneWall{"bottom", {0, 0, 0}, {0, 0, 1}, {}},
                    PlaneWall{"top", centre + shift, turn(Vec3{0, 0, -1}), {}}};
  return r;
}

}  // namespace

TEST_CASE("The carried ring loads the platen with the force and moment of its springs, summed by hand", "[coupler][membrane]") {
  // Shifted, twisted about the axis and tilted about a horizontal axis: the moment has all three
  // components.
  const MembraneParams params = springsOnly();
  const double angle = 0.12;
  const Vec3 axis = (1.0 / norm(Vec3{1.0, 0.4, 0.0})) * Vec3{1.0, 0.4, 0.0};
  const Quaternion tilt{std::cos(angle / 2), std::sin(angle / 2) * axis.x, std::sin(angle / 2) * axis.y, 0.0};
  const Quaternion twist{std::cos(0.03), 0.0, 0.0, std::sin(0.03)};
  const RingSetup r = ringSetup(params, {3e-4, -1e-4, 2e-4}, twist, tilt);
  Simulation sim(r.model, r.bodies);
  sim.setMembrane(r.lattice.membrane, r.carried_by);

  // By hand: on each node of the top ring, k_s (x_j - x_i) from each spring (L0 = 0); the moment
  // about the face's centre.
  const auto& x = r.lattice.nodes;
  std::vector<Vec3> position(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) position[k] = r.bodies.position[k];
  Vec3 force, torque;
  for (const auto& [a, b] : edgesOf(r.lattice.membrane)) {
    const Vec3 pull = params.spring_stiffness * (position[b] - position[a]);  // on a
    if (r.carried_by[a] == 1) {
      force += pull;
      torque += cross(position[a] - r.model.planes[1].point, pull);
    }
    if (r.carried_by[b] == 1) {
      force -= pull;
      torque -= cross(position[b] - r.model.planes[1].point, pull);
    }
  }
  const WallLoad& load = sim.planeLoads()[1];
  INFO("hand-summed force " << force.x << " " << force.y << " " << force.z << " N, torque " << torque.x << " "
                            << torque.y << " " << torque.z << " N m");
  REQUIRE(std::min({std::abs(torque.x), std::abs(torque.y), std::abs(torque.z)}) > 1e-3 * norm(torque));
  CHECK(norm(load.force - force) <= 1e-12 * norm(force));
  CHECK(norm(load.torque - torque) <= 1e-12 * norm(torque));
  // The grains' share alone is nothing: no grain touches the platen.
  CHECK(norm(sim.planeContactLoads()[1].force) == 0.0);
}

TEST_CASE("A platen free to tilt on the ring's springs alone swings at their analytic stiffness", "[coupler][membrane]") {
  // Every node but the top ring's is fixed where it is, so the springs from the top ring to the
  // ring below hold the platen alone. For zero rest length the spring energy is
  // k_s/2 sum |c + Rot(theta) a_i - x_j|^2 over those springs (a_i from the face's centre c), whose
  // second derivative in a turn theta about x is kappa = k_s sum y_i y_j (the springs within the
  // ring turn with it and do not count). A constant torque tau from rest then swings the platen
  // between 0 and 2 tau / kappa with the period 2 pi sqrt(I / kappa).
  const MembraneParams params = springsOnly();
  const RingSetup r = ringSetup(params, {}, Quaternion{}, Quaternion{});
  const int top = r.lattice.rings - 1;
  double kappa = 0.0;  // [N m/rad]
  for (const auto& [a, b] : edgesOf(r.lattice.membrane)) {
    const int ring_a = static_cast<int>(a) / r.lattice.nodes_per_ring, ring_b = static_cast<int>(b) / r.lattice.nodes_per_ring;
    if ((ring_a == top) != (ring_b == top))
      kappa += params.spring_stiffness * r.bodies.position[a].y * r.bodies.position[b].y;
  }
  REQUIRE(kappa > 0.0);
  rigid::PlatenSpec spec;
  spec.initial_position = {0, 0, kHeight};
  spec.tilt = true;
  spec.tilt_inertia = 1e-9;  // [kg m^2]: a period of a few thousand steps
  spec.spin_inertia = 2e-9;
  const double tau = 0.01 * kappa;  // [N m]: swings to 0.02 rad
  Simulation sim(r.model, r.bodies);
  sim.setMembrane(r.lattice.membrane, r.carried_by);
  PlatenCoupler coupler(std::move(sim), 1, rigid::PlatenSystem(spec));
  coupler.setExtraLoad([tau](const rigid::PlatenState&) { return PlatenLoad{{}, {tau, 0, 0}}; });

  const double period = 2 * std::numbers::pi * std::sqrt(spec.tilt_inertia / kappa);  // [s]
  const auto steps = static_cast<int>(1.5 * period / spec.step);
  double highest = 0.0, time_of_highest = 0.0, lowest_after = 1.0;
  for (int n = 0; n < steps; ++n) {
    coupler.advance(1);
    const rigid::PlatenState& p = coupler.platen().state();
    if (p.tilt.x() > highest) highest = p.tilt.x(), time_of_highest = p.time;
    if (p.time > 0.75 * period) lowest_after = std::min(lowest_after, p.tilt.x());
    REQUIRE(std::abs(p.tilt.y()) < 1e-12);
  }
  INFO("kappa " << kappa << " N m/rad, period " << period << " s");
  CHECK(highest == Approx(2 * tau / kappa).epsilon(3e-3));
  CHECK(time_of_highest == Approx(period / 2).epsilon(3e-3));
  CHECK(std::abs(lowest_after) < 2e-3 * highest);  // back at rest after a whole period
}
