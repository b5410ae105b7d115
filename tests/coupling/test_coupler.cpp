// The coupler between the grains and the Simbody platen: a spring through the coupler, the
// load Simbody receives against the grains' own forces, a grain that tilts the platen, the
// membrane ring the platen carries, and steps taken in one call or one at a time.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "../support/TestSystems.hpp"
#include "triax/coupling/PlatenCoupler.hpp"

using namespace triax;
using namespace triax::test;
using triax::coupling::PlatenCoupler;
using triax::coupling::PlatenLoad;

namespace {

// A model whose plane 0 is the platen's face at height z, facing down.
Model platenModel(double z) {
  Model model;
  model.planes = {PlaneWall{"top", {0, 0, z}, {0, 0, -1}, {}}};
  return model;
}

rigid::PlatenSpec platenAt(double z, double speed, bool tilt) {
  rigid::PlatenSpec s;
  s.initial_position = {0, 0, z};
  s.axial_speed = speed;
  s.tilt = tilt;
  return s;
}

// One fixed grain far from everything: a simulation with nothing touching the platen.
BodyStore farGrain() {
  BodyStore b;
  SphereSpec s = sphere(0, {0, 0, -0.1}, kRadius);
  s.fixed = true;
  b.add(s);
  return b;
}

}  // namespace

TEST_CASE("A torsional spring through the coupler: period 2 pi sqrt(I/k), no drift", "[coupler]") {
  const double z = 0.01, theta0 = 0.01, period = 1e-3;  // [m], [rad], [s]
  rigid::PlatenSpec spec = platenAt(z, 0.0, true);
  spec.initial_tilt = {theta0, 0.0};
  const double k = spec.tilt_inertia * std::pow(2 * std::numbers::pi / period, 2);  // [N m/rad]
  Model model = platenModel(z);
  Simulation sim(model, farGrain());
  // The face's pose at t0 is the tilted platen's.
  const Quaternion q0{std::cos(theta0 / 2), std::sin(theta0 / 2), 0, 0};
  sim.setPlanePose(0, {{0, 0, z}, q0, {}, {}});
  sim.advance(1);
  spec.start_time = sim.time();
  PlatenCoupler coupler(std::move(sim), 0, rigid::PlatenSystem(spec));
  coupler.setExtraLoad([k](const rigid::PlatenState& s) { return PlatenLoad{{}, {-k * s.tilt.x(), 0, 0}}; });

  std::vector<double> crossings, peaks;
  double before = theta0, now = theta0;
  for (int n = 0; n < 10500; ++n) {
    coupler.advance(1);
    const double after = coupler.platen().state().tilt.x();
    const double t = coupler.platen().state().time;
    if ((now > 0) != (after > 0)) crossings.push_back(t - spec.step * after / (after - now));  // linear between steps
    if (std::abs(now) >= std::abs(before) && std::abs(now) > std::abs(after)) peaks.push_back(std::abs(now));
    before = now;
    now = after;
    REQUIRE(coupler.platen().state().tilt.y() == 0.0);
  }
  REQUIRE(crossings.size() >= 21);
  const double measured = (crossings[20] - crossings[0]) / 10;
  CHECK(measured == Approx(period).epsilon(1e-3));
  INFO("period " << measured << " s against " << period << " s");
  CHECK(measured == Approx(period).epsilon(1e-5));  // the leap-frog's period error is (w h)^2 / 24
  REQUIRE(peaks.size() >= 20);
  const double drift = std::abs(peaks.back() / peaks.front() - 1.0);
  INFO("amplitude drift over " << peaks.size() / 2 << " periods: " << drift);
  CHECK(drift < 1e-3);
  CHECK(peaks.front() == Approx(theta0).epsilon(1e-3));
  // The face followed: its normal is the platen's -z axis.
  const Eigen::Vector3d down = coupler.platen().state().orientation * Eigen::Vector3d(0, 0, -1);
  const Vec3 normal = coupler.granular().planes()[0].normal;
  CHECK(norm(normal - Vec3{down.x(), down.y(), down.z()}) < 1e-15);
}

TEST_CASE("Simbody receives, step by step, the sum of the contact forces on the platen", "[coupler]") {
  // A loose cluster of frictional grains in free space; the platen comes down on it at 5 cm/s
  // and may tilt. Only the platen touches the grains, so whatever it gets from them is minus
  // the sum of the grains' forces, and its torque minus the sum of theirs about its centre.
  std::mt19937_64 random(3);
  std::uniform_real_distribution<double> jitter(-0.05e-3, 0.05e-3);
  BodyStore b;
  double top = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int l = 0; l < 3; ++l) {
        const Vec3 x{(i - 1.5) * 0.95e-3 + jitter(random), (j - 1.5) * 0.95e-3 + jitter(random),
                     l * 0.95e-3 + jitter(random)};
        b.add(sphere(static_cast<std::int64_t>(b.size()), x, kRadius));
        top = std::max(top, x.z + kRadius);
      }
  const double z = top + 1e-6;
  PlatenCoupler coupler(Simulation(platenModel(z), std::move(b)), 0, rigid::PlatenSystem(platenAt(z, 0.05, true)));
  int loaded_steps = 0, pair_steps = 0;
  for (int n = 0; n < 3000; ++n) {
    const Simulation& sim = coupler.granular();
    const BodyStore& g = sim.bodies();
    const Vec3 centre = sim.planes()[0].point;
    Vec3 force, torque;
    double scale = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      force += g.wrench[i].force;
      torque += cross(g.position[i] - centre, g.wrench[i].force) + g.wrench[i].torque;
      scale += norm(g.wrench[i].force);
    }
    coupler.advance(1);
    const rigid::PlatenState& p = coupler.platen().state();
    const Vec3 got{p.applied_force.x(), p.applied_force.y(), p.applied_force.z()};
    const Vec3 got_torque{p.applied_torque.x(), p.applied_torque.y(), p.applied_torque.z()};
    REQUIRE(norm(got + force) <= 1e-12 * scale);
    REQUIRE(norm(got_torque + torque) <= 1e-12 * scale * 3e-3);
    loaded_steps += scale > 0.0;
    pair_steps += coupler.granular().pairContactCount() > 0;
  }
  CHECK(loaded_steps > 1000);
  CHECK(pair_steps > 1000);  // the grains pushed each other too
  CHECK(std::abs(coupler.platen().state().tilt.x()) + std::abs(coupler.platen().state().tilt.y()) > 1e-6);
}

TEST_CASE("A grain pressed off-centre tilts a free platen the way its torque says", "[coupler]") {
  // A fixed grain under the platen at x = a: its push (up) on the platen turns it about -y, so the
  // +x side rises and the push eases off compared with a locked platen.
  const double a = 3e-3, z = kRadius + 1e-6, speed = 0.01;
  auto run = [&](bool tilt, std::vector<double>* torques) {
    BodyStore b;
    SphereSpec s = sphere(0, {a, 0, 0}, kRadius);
    s.fixed = true;
    b.add(s);
    PlatenCoupler coupler(Simulation(platenModel(z), std::move(b)), 0, rigid::PlatenSystem(platenAt(z, speed, tilt)));
    for (int n = 0; n < 3000; ++n) {
      coupler.advance(1);
      if (torques) torques->push_back(coupler.platen().state().applied_torque.y());
    }
    return coupler;
  };
  std::vector<double> torques;
  const PlatenCoupler free_platen = run(true, &torques);
  const PlatenCoupler locked = run(false, nullptr);
  const rigid::PlatenState& p = free_platen.platen().state();
  CHECK(p.tilt.x() == 0.0);
  CHECK(p.tilt.y() < -1e-4);
  // The same angle from the torques Simbody was given, by the grains' leap-frog:
  // theta_y is the Universal's second angle, a turn about y when the first is zero.
  const double h = 1e-6, inertia = free_platen.platen().spec().tilt_inertia;
  double rate = 0.0, angle = 0.0;
  for (const double tau : torques) {
    rate += h * tau / inertia;
    angle += h * rate;
  }
  CHECK(p.tilt.y() == Approx(angle).epsilon(1e-9));
  CHECK(torques.back() < 0.0);
  // The face above the grain rose: the grain is pushed less than under the locked platen.
  const double fz_free = free_platen.granular().bodies().wrench[0].force.z;
  const double fz_locked = locked.granular().bodies().wrench[0].force.z;
  CHECK(fz_free < 0.0);
  CHECK(-fz_free < 0.9 * -fz_locked);
  CHECK(locked.platen().state().tilt.y() == 0.0);
  CHECK(locked.platen().state().applied_torque.y() < 0.0);
  CHECK(locked.platen().state().lock_load.y() == Approx(locked.platen().state().applied_torque.y()).epsilon(1e-12));
}

TEST_CASE("The membrane's top ring keeps its place on a tilting platen and loads it", "[coupler]") {
  MembraneParams params;
  params.pressure = 0.0;  // the springs' axial pull is exact
  const double height = 8e-3;
  const CarriedMembrane setup = carriedMembrane(params, height);
  const CylindricalMembrane& c = setup.lattice;
  const std::vector<int>& carried = setup.carried_by;
  const int m = c.nodes_per_ring;
  Model model = platenModel(height);
  model.planes.insert(model.planes.begin(), PlaneWall{"bottom", {0, 0, 0}, {0, 0, 1}, {}});
  Simulation sim(model, setup.bodies);
  sim.setMembrane(c.membrane, carried);
  const double dz = height / (c.rings - 1);
  const double pull = -2.0 * m * params.spring_stiffness * dz;
  REQUIRE(sim.planeLoads()[1].force.z == Approx(pull).epsilon(1e-12));
  PlatenCoupler coupler(std::move(sim), 1, rigid::PlatenSystem(platenAt(height, 0.05, true)));
  coupler.setExtraLoad([](const rigid::PlatenState&) { return PlatenLoad{{}, {2e-4, -1e-4, 0}}; });
  coupler.advance(1);
  CHECK(coupler.lastLoad().force.z == Approx(pull).epsilon(1e-12));  // the ring's pull went to Simbody
  coupler.advance(2999);
  const rigid::PlatenState& p = coupler.platen().state();
  REQUIRE(std::abs(p.tilt.x()) > 1e-3);
  const Simulation& s = coupler.granular();
  const auto& index = s.membraneNodeIndex();
  const Eigen::Quaterniond back = p.orientation.conjugate();
  for (std::size_t k = 0; k < c.nodes.size(); ++k) {
    if (carried[k] != 1) continue;
    const Vec3 x = s.bodies().position[index[k]];
    const Eigen::Vector3d local = back * Eigen::Vector3d(x.x - p.position.x(), x.y - p.position.y(), x.z - p.position.z());
    const Vec3 start = c.nodes[k].position - Vec3{0, 0, height};
    REQUIRE(norm(Vec3{local.x(), local.y(), local.z()} - start) < 1e-15);
  }
}

TEST_CASE("Steps taken in one call equal the same steps taken one at a time, bit for bit", "[coupler]") {
  // Within one advance(n) the platen's step overlaps the end of the grains' step
  // (Simulation::advance's `between`); it must see the same complete load as a step of its own.
  MembraneParams params;
  const double height = 8e-3;
  const CarriedMembrane setup = carriedMembrane(params, height);
  Model model = platenModel(height);
  model.planes.insert(model.planes.begin(), PlaneWall{"bottom", {0, 0, 0}, {0, 0, 1}, {}});
  auto makeCoupler = [&] {
    Simulation sim(model, setup.bodies, 2);
    sim.setMembrane(setup.lattice.membrane, setup.carried_by);
    PlatenCoupler coupler(std::move(sim), 1, rigid::PlatenSystem(platenAt(height, 0.05, true)));
    coupler.setExtraLoad([](const rigid::PlatenState&) { return PlatenLoad{{}, {2e-4, -1e-4, 0}}; });
    return coupler;
  };
  PlatenCoupler together = makeCoupler(), apart = makeCoupler();
  together.advance(300);
  for (int k = 0; k < 300; ++k) apart.advance(1);
  const rigid::PlatenCheckpoint a = together.platen().checkpoint(), b = apart.platen().checkpoint();
  REQUIRE(std::abs(together.platen().state().tilt.x()) > 1e-6);
  CHECK(a.q == b.q);
  CHECK(a.u == b.u);
  const BodyStore &x = together.granular().bodies(), &y = apart.granular().bodies();
  for (std::size_t i = 0; i < x.size(); ++i) {
    REQUIRE(x.position[i] == y.position[i]);
    REQUIRE(x.velocity[i] == y.velocity[i]);
  }
}

TEST_CASE("The coupler refuses a platen that is not where the plane is", "[coupler]") {
  CHECK_THROWS_WITH(PlatenCoupler(Simulation(platenModel(0.01), farGrain()), 0, rigid::PlatenSystem(platenAt(0.02, 0, true))),
                    Catch::Contains("not the platen's contact face"));
  rigid::PlatenSpec spec = platenAt(0.01, 0, true);
  spec.step = 2e-6;
  CHECK_THROWS_WITH(PlatenCoupler(Simulation(platenModel(0.01), farGrain()), 0, rigid::PlatenSystem(spec)),
                    Catch::Contains("differs from the granular time step"));
  CHECK_THROWS_WITH(PlatenCoupler(Simulation(platenModel(0.01), farGrain()), 3, rigid::PlatenSystem(platenAt(0.01, 0, true))),
                    Catch::Contains("no plane 3"));
}
