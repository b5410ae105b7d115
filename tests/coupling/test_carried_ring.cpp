// The membrane ring the upper platen carries: its load on the platen against the moment of its
// springs summed by hand, and a platen free to tilt on those springs alone against their analytic
// restoring stiffness. The ring's torque drives test A's tilt.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <utility>

#include "../support/TestSystems.hpp"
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

TEST_CASE("Sliding end rings: held on their planes, they contract to the springs' analytic ring and load the planes along the normal alone",
          "[coupler][membrane]") {
  // Springs alone (L0 = 0, no pressure) and their dashpots; every node fixed but the two end
  // rings, which slide. Ring 0 lies in z = 0 and ring 1 a row above, turned by half a spacing
  // delta / 2. On a node of ring 0 at radius r the in-plane pull of its two ring neighbours is
  // 2 k r (cos delta - 1) and that of its two neighbours in ring 1 (radius r1) 2 k (r1 cos(delta/2) - r),
  // both radial: the ring rests at r = r1 cos(delta/2) / (2 - cos delta).
  MembraneParams params = springsOnly();
  params.damping = MembraneParams{}.damping;
  const RingSetup r = ringSetup(params, {}, Quaternion{}, Quaternion{});
  const int per_ring = r.lattice.nodes_per_ring;
  const double delta = 2 * std::numbers::pi / per_ring;
  const Vec3 above = r.bodies.position[per_ring];  // a node of ring 1
  const double r1 = std::hypot(above.x, above.y);
  const double rest = r1 * std::cos(delta / 2) / (2 - std::cos(delta));
  INFO("ring 1 at " << r1 << " m, ring 0 rests at " << rest << " m");
  REQUIRE(r1 - rest > 1e-5);  // a contraction of more than 10 um

  Simulation sim(r.model, r.bodies);
  sim.setCarriedNodesSlide(true);
  sim.setMembrane(r.lattice.membrane, r.carried_by);
  sim.advance(20000);
  const BodyStore& b = sim.bodies();
  const std::vector<std::size_t>& index = sim.membraneNodeIndex();
  double worst_radius = 0.0, worst_turn = 0.0, speed = 0.0;
  for (int k = 0; k < per_ring; ++k) {
    const Vec3 x = b.position[index[k]], x0 = r.bodies.position[k];
    REQUIRE(x.z == 0.0);  // on its plane, exactly
    worst_radius = std::max(worst_radius, std::abs(std::hypot(x.x, x.y) - rest));
    worst_turn = std::max(worst_turn, std::abs(std::remainder(std::atan2(x.y, x.x) - std::atan2(x0.y, x0.x), 2 * std::numbers::pi)));
    speed = std::max(speed, norm(b.velocity[index[k]]));
  }
  INFO("radius off by " << worst_radius << " m, turned by " << worst_turn << " rad, fastest " << speed << " m/s");
  CHECK(worst_radius <= 1e-9);
  CHECK(worst_turn <= 1e-9);
  CHECK(speed <= 1e-9);
  // The planes take the normal part alone: nothing in-plane, however the rings pull.
  for (const WallLoad& load : sim.planeLoads()) {
    CHECK(load.force.x == 0.0);
    CHECK(load.force.y == 0.0);
    CHECK(load.force.z != 0.0);
  }
  // Fixed, the same rings stay where they are and pull their planes in-plane when one is shifted.
  const RingSetup shifted = ringSetup(springsOnly(), {3e-4, 0, 0}, Quaternion{}, Quaternion{});
  Simulation fixed(shifted.model, shifted.bodies);
  fixed.setMembrane(shifted.lattice.membrane, shifted.carried_by);
  fixed.advance(10);
  CHECK(std::abs(fixed.planeLoads()[1].force.x) > 1e-6);
  CHECK(fixed.bodies().position[fixed.membraneNodeIndex()[0]] == shifted.bodies.position[0]);
}

TEST_CASE("A sliding ring stays on its plane as the plane turns, and a restart goes on bit for bit", "[coupler][membrane][restart]") {
  const MembraneParams params = springsOnly();
  const RingSetup r = ringSetup(params, {}, Quaternion{}, Quaternion{});
  Simulation sim(r.model, r.bodies);
  sim.setCarriedNodesSlide(true);
  sim.setMembrane(r.lattice.membrane, r.carried_by);
  const Vec3 axis = (1.0 / norm(Vec3{1.0, 0.4, 0.0})) * Vec3{1.0, 0.4, 0.0};
  const double rate = 20.0;  // [rad/s] about axis through the face's centre
  const auto turnTo = [&](Simulation& s, std::int64_t step) {
    const double angle = rate * static_cast<double>(step) * r.model.dt;
    const PlanePose pose{{0, 0, kHeight}, {std::cos(angle / 2), std::sin(angle / 2) * axis.x, std::sin(angle / 2) * axis.y, 0.0},
                         {}, rate * axis};
    s.setPlanePose(1, pose);
  };
  const int top = (r.lattice.rings - 1) * r.lattice.nodes_per_ring;
  const auto worstOffPlane = [&](const Simulation& s) {
    double worst = 0.0;
    const PlaneWall& face = s.planes()[1];
    for (int k = top; k < top + r.lattice.nodes_per_ring; ++k)
      worst = std::max(worst, std::abs(dot(s.bodies().position[s.membraneNodeIndex()[k]] - face.point, face.normal)));
    return worst;
  };
  for (std::int64_t n = 1; n <= 1000; ++n) {
    turnTo(sim, sim.stepCount() + 1);
    sim.advance(1);
  }
  const PlaneWall& face = sim.planes()[1];
  REQUIRE(std::abs(face.normal.z) < std::cos(0.015));  // turned by more than 0.015 rad
  CHECK(worstOffPlane(sim) <= 1e-15);
  const WallLoad& load = sim.planeLoads()[1];
  CHECK(norm(load.force - dot(load.force, face.normal) * face.normal) <= 1e-12 * norm(load.force));

  Simulation resumed(r.model, sim.state(), r.lattice.membrane);
  resumed.setCarriedNodesSlide(true);
  for (std::int64_t n = 1; n <= 300; ++n) {
    turnTo(sim, sim.stepCount() + 1);
    sim.advance(1);
    turnTo(resumed, resumed.stepCount() + 1);
    resumed.advance(1);
  }
  const SimulationState a = sim.state(), b = resumed.state();
  CHECK(a.carried_velocities == b.carried_velocities);
  CHECK(a.carried_offsets == b.carried_offsets);
  CHECK(a.bodies.position == b.bodies.position);
  CHECK(std::any_of(a.carried_velocities.begin(), a.carried_velocities.end(), [](const Vec3& v) { return norm(v) > 0.0; }));
}
