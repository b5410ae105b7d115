// The time integration: the body sweep of every instruction set (which advances the packed
// records) against the formulas and the reference's step (ReferenceContacts.hpp), to round-off.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstring>
#include <random>

#include "../support/TestSystems.hpp"
#include "triax/granular/detail/Integration.hpp"

using namespace triax;
using namespace triax::test;

namespace {

BodyStore randomBodies(std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BodyStore b;
  for (std::size_t k = 0; k < n; ++k) {
    SphereSpec s = sphere(static_cast<std::int64_t>(k), {1e-2 * u(rng), 1e-2 * u(rng), 1e-2 * u(rng)},
                          4e-4 + 1e-4 * u(rng), {0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)},
                          {300 * u(rng), 300 * u(rng), 300 * u(rng)});
    s.fixed = k % 7 == 3;
    s.rotates = k % 5 != 1;
    b.add(s);
    b.wrench[k].force = {1e-2 * u(rng), 1e-2 * u(rng), 1e-2 * u(rng)};
    b.wrench[k].torque = {1e-6 * u(rng), 1e-6 * u(rng), 1e-6 * u(rng)};
  }
  return b;
}

// One step of bodies [0, n) by the sweep of `kernel`, on the store (packed, swept, unpacked).
void sweepStore(KernelTarget kernel, BodyStore& b, double dt, const Vec3& g) {
  const std::size_t n = b.size();
  std::vector<std::uint16_t> near(n);
  std::vector<detail::KinematicRecord> kin(n);
  std::vector<detail::SpinRecord> spin(n);
  detail::OrientationArrays orient;
  orient.resize(n);
  for (std::size_t k = 0; k < n; ++k) detail::packRecords(b, k, 0.0, kin[k], spin[k]), orient.set(k, b.orientation[k]);
  const std::vector<Vec3> built = b.position;
  const std::vector<Wrench> wrench = b.wrench;
  detail::kernelSet(kernel).integrate(
      b, 0, n, {true, dt, g, built.data(), {}, TangentialDamping::ImplicitNetwork, near.data(), kin.data(), spin.data(), &orient});
  for (std::size_t k = 0; k < n; ++k) {
    b.position[k] = {kin[k].x, kin[k].y, kin[k].z};
    b.velocity[k] = {kin[k].vx, kin[k].vy, kin[k].vz};
    b.angular_velocity[k] = {spin[k].wx, spin[k].wy, spin[k].wz};
    b.orientation[k] = orient.get(k);
  }
  b.wrench = wrench;  // the sweep clears them; the next step's forces are the same
}

bool close(const Vec3& a, const Vec3& b, double tolerance) { return norm(a - b) <= tolerance * (norm(b) + 1e-300); }

}  // namespace

TEST_CASE("One leap-frog step is the formula", "[integration]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " loops");
  BodyStore b;
  b.add(sphere(1, {1e-3, 2e-3, 3e-3}, kRadius, {0.1, -0.2, 0.3}, {10, 20, 30}));
  b.wrench[0].force = {1e-3, 2e-3, -3e-3};
  b.wrench[0].torque = {1e-7, 0, 0};
  const Vec3 g{0, 0, -9.81};
  const double dt = 1e-6, m = b.mass[0], inertia = 0.4 * m * kRadius * kRadius;
  sweepStore(kernel, b, dt, g);
  CHECK(b.velocity[0].x == Approx(0.1 + dt * 1e-3 / m).epsilon(1e-15));
  CHECK(b.velocity[0].z == Approx(0.3 + dt * (-3e-3 / m - 9.81)).epsilon(1e-15));
  CHECK(b.angular_velocity[0].x == Approx(10 + dt * 1e-7 / inertia).epsilon(1e-15));
  CHECK(b.position[0].y == Approx(2e-3 + dt * b.velocity[0].y).epsilon(1e-15));
  const Quaternion& q = b.orientation[0];
  CHECK(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z == Approx(1.0).epsilon(1e-15));
  // Small rotation: q = (1, w dt / 2) to first order.
  CHECK(q.x == Approx(0.5 * dt * b.angular_velocity[0].x).epsilon(1e-9));
}

TEST_CASE("A body spinning at a constant rate turns by the right angle", "[integration]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " loops");
  BodyStore b;
  const double omega = 500.0, dt = 1e-6;
  b.add(sphere(1, {}, kRadius, {}, {0, 0, omega}));
  for (int k = 0; k < 2000; ++k) sweepStore(kernel, b, dt, {});
  const Vec3 x_axis = rotate(b.orientation[0], {1, 0, 0});
  // Explicit Euler on the quaternion turns by atan(omega dt / 2) * 2 per step: 1 rad to 1e-7.
  CHECK(std::atan2(x_axis.y, x_axis.x) == Approx(omega * dt * 2000).epsilon(1e-7));
}

TEST_CASE("A simulation's free bodies move and turn by the integrator's steps, across rebuilds and a restart",
          "[integration]") {
  // 64 grains 4 mm apart (they never touch), added in an order the neighbour list re-sorts, fast
  // enough for several rebuilds; their orientations live apart from the body store during a run.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BodyStore start;
  for (int k = 63; k >= 0; --k)
    start.add(sphere(k + 1, {4e-3 * (k % 4), 4e-3 * (k / 4 % 4), 4e-3 * (k / 16)}, 4e-4, {u(rng), u(rng), u(rng)},
                     {300 * u(rng), 300 * u(rng), 300 * u(rng)}));
  const Model model;  // no walls, no gravity
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " loops");
  Simulation first(model, start, 1, kernel);
  first.advance(150);
  CHECK(first.bodies().id != start.id);  // re-sorted
  Simulation resumed(model, first.state(), Membrane{}, 1, kernel);
  resumed.advance(150);

  BodyStore expected = start;
  for (int step = 0; step < 300; ++step)
    for (std::size_t k = 0; k < expected.size(); ++k) reference::stepBody(expected, k, model.dt, {});
  const BodyStore& got = resumed.bodies();
  REQUIRE(got.size() == expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    const std::size_t k = static_cast<std::size_t>(std::find(expected.id.begin(), expected.id.end(), got.id[i]) - expected.id.begin());
    INFO("body " << got.id[i]);
    REQUIRE(k < expected.size());
    CHECK(norm(got.position[i] - expected.position[k]) <= 1e-15);  // [m], positions of order 1e-2 m
    CHECK(got.velocity[i] == expected.velocity[k]);
    const Quaternion &q = got.orientation[i], &e = expected.orientation[k], &q0 = start.orientation[k];
    CHECK(std::abs(q.w - e.w) + std::abs(q.x - e.x) + std::abs(q.y - e.y) + std::abs(q.z - e.z) <= 1e-13);
    // It did turn (the vector part moves by half the angle: a spin of 300 rad/s a component
    // turns by up to 0.16 rad in the 300 steps).
    CHECK(std::abs(q.x - q0.x) + std::abs(q.y - q0.y) + std::abs(q.z - q0.z) > 1e-5);
  }
}

TEST_CASE("The body sweep of every instruction set is the step, the mobility and the walls' screen", "[integration]") {
  std::mt19937_64 rng(9);
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " loops");
  // With gravity, and without (then the sweep leaves out the mass term); body counts that leave
  // partial vectors.
  for (const auto& [n, g] : std::vector<std::pair<std::size_t, Vec3>>{
           {8, {0.1, -0.2, -9.81}}, {29, {0.1, -0.2, -9.81}}, {1000, {0.1, -0.2, -9.81}}, {29, {}}, {1000, {}}}) {
    INFO(n << " bodies");
    BodyStore a = randomBodies(n, rng);
    std::vector<Vec3> built = a.position;
    for (auto& p : built) p.x += 1e-5;
    // Walls that some bodies touch: two planes and a cylinder.
    const std::vector<PlaneWall> planes{{"low", {0, 0, -8e-3}, {0, 0, 1}, {}}, {"side", {5e-3, 0, 0}, {-0.6, 0.8, 0}, {}}};
    const CylinderWall cylinder{{1e-4, 0, 0}, {0, 0.6, 0.8}, 9e-3};
    const detail::WallScreen screen{planes.data(), planes.size(), &cylinder};
    std::vector<std::uint16_t> near(n);
    std::vector<detail::KinematicRecord> kin(n);
    std::vector<detail::SpinRecord> spin(n);
    detail::OrientationArrays orient;
    orient.resize(n);
    for (std::size_t k = 0; k < n; ++k) a.wrench[k].contacts = static_cast<double>(k % 9);
    // The records hold the state the sweep advances (packed from the store, as Simulation does).
    for (std::size_t k = 0; k < n; ++k) detail::packRecords(a, k, 0.0, kin[k], spin[k]), orient.set(k, a.orientation[k]);
    BodyStore formula = a;  // the reference's step on the store, for the expected state
    for (std::size_t k = 0; k < n; ++k) reference::stepBody(formula, k, 1e-6, g);
    const detail::SweepContext context{true, 1e-6, g, built.data(), screen, TangentialDamping::ImplicitNetwork,
                                       near.data(), kin.data(), spin.data(), &orient};
    const detail::IntegrationSweep out = detail::kernelSet(kernel).integrate(a, 0, n, context);
    std::size_t flagged = 0;
    double moved2 = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      INFO("body " << k);
      const detail::KinematicRecord& r = kin[k];
      const Vec3 x{r.x, r.y, r.z};
      REQUIRE(close(x, formula.position[k], 1e-15));
      REQUIRE(close(Vec3{r.vx, r.vy, r.vz}, formula.velocity[k], 1e-15));
      REQUIRE(close(Vec3{spin[k].wx, spin[k].wy, spin[k].wz}, formula.angular_velocity[k], 1e-15));
      const Quaternion q = orient.get(k), e = formula.orientation[k];
      // The sweep renormalises to first order, the reference exactly: (|w| dt)^4 / 40 apart, 2e-15
      // at 520 rad/s.
      REQUIRE(std::abs(q.w - e.w) + std::abs(q.x - e.x) + std::abs(q.y - e.y) + std::abs(q.z - e.z) <= 1e-14);
      REQUIRE(r.radius == a.radius[k]);
      // The mobility from this pass's contact count, the inverse inertia kept in the spin record.
      const double own = a.inv_mass[k] + a.radius[k] * a.radius[k] * a.inv_inertia[k];
      REQUIRE(r.mobility == Approx(own * std::max(1.0, static_cast<double>(k % 9))).epsilon(1e-15));
      REQUIRE(spin[k].inv_inertia == a.inv_inertia[k]);
      REQUIRE(near[k] == screenWalls(screen, x, r.radius));
      REQUIRE(a.wrench[k] == Wrench{});
      flagged += near[k] != 0;
      moved2 = std::max(moved2, norm2(x - built[k]));
    }
    CHECK(flagged > 0);
    CHECK(out.moved2 == Approx(moved2).epsilon(1e-14));
    CHECK(out.first_bad == SIZE_MAX);
  }
  // A non-finite state is reported at its body.
  BodyStore bad = randomBodies(16, rng);
  bad.wrench[11].force.y = NAN;
  std::vector<Vec3> built = bad.position;
  std::vector<std::uint16_t> near(16);
  std::vector<detail::KinematicRecord> kin(16);
  std::vector<detail::SpinRecord> spin(16);
  detail::OrientationArrays orient;
  orient.resize(16);
  for (std::size_t k = 0; k < 16; ++k) detail::packRecords(bad, k, 0.0, kin[k], spin[k]);
  const detail::SweepContext context{true,        1e-6,       {},         built.data(), {}, TangentialDamping::ImplicitNetwork,
                                     near.data(), kin.data(), spin.data(), &orient};
  CHECK(detail::kernelSet(kernel).integrate(bad, 0, 16, context).first_bad == 11);
}

TEST_CASE("The sweeps leave out the displacement of bodies slower than the caller's bound, and nothing else",
          "[integration]") {
  std::mt19937_64 rng(10);
  const std::size_t n = 1000;
  const BodyStore start = randomBodies(n, rng);
  std::vector<Vec3> built = start.position;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& p : built) p += Vec3{3e-6 * u(rng), 3e-6 * u(rng), 3e-6 * u(rng)};
  // One sweep: its outcome, the records and flags it wrote.
  struct Swept {
    detail::IntegrationSweep out;
    std::vector<detail::KinematicRecord> kin;
    std::vector<detail::SpinRecord> spin;
    std::vector<std::uint16_t> near;
  };
  const auto sweep = [&](KernelTarget kernel, double unchecked_speed2) {
    BodyStore b = start;
    Swept s{{}, std::vector<detail::KinematicRecord>(n), std::vector<detail::SpinRecord>(n), std::vector<std::uint16_t>(n)};
    detail::OrientationArrays orient;
    orient.resize(n);
    for (std::size_t k = 0; k < n; ++k) detail::packRecords(b, k, 0.0, s.kin[k], s.spin[k]), orient.set(k, b.orientation[k]);
    detail::SweepContext c{true,          1e-6,          {},         built.data(), {}, TangentialDamping::ImplicitNetwork,
                           s.near.data(), s.kin.data(), s.spin.data(), &orient};
    c.unchecked_speed2 = unchecked_speed2;
    s.out = detail::kernelSet(kernel).integrate(b, 0, n, c);
    return s;
  };
  const double threshold = 0.1 * 0.1;  // about half the bodies are faster (speeds up to 0.17 m/s)
  for (const KernelTarget kernel : availableKernels()) {
    INFO(kernelName(kernel) << " loops");
    const Swept all = sweep(kernel, -1.0), some = sweep(kernel, threshold);
    CHECK(std::memcmp(all.kin.data(), some.kin.data(), n * sizeof(detail::KinematicRecord)) == 0);
    CHECK(std::memcmp(all.spin.data(), some.spin.data(), n * sizeof(detail::SpinRecord)) == 0);
    CHECK(all.near == some.near);
    CHECK(all.out.speed2 == some.out.speed2);
    // moved2 covers at least every body faster than the threshold, and no more than all of them.
    double fast_moved2 = 0.0, speed2 = 0.0;
    std::size_t fast = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const detail::KinematicRecord& r = all.kin[k];
      const double v2 = norm2(Vec3{r.vx, r.vy, r.vz});
      speed2 = std::max(speed2, v2);
      if (v2 > threshold) fast_moved2 = std::max(fast_moved2, norm2(Vec3{r.x, r.y, r.z} - built[k])), ++fast;
    }
    CHECK(fast > n / 10);
    CHECK(fast < n - n / 10);
    CHECK(all.out.speed2 == Approx(speed2).epsilon(1e-15));  // summed in the kernel's order
    CHECK(some.out.moved2 >= fast_moved2 * (1.0 - 1e-14));  // summed in the kernel's order
    CHECK(some.out.moved2 <= all.out.moved2);
    CHECK(fast_moved2 > 0.0);
  }
}

TEST_CASE("The rotation angle between two orientations is that of the turn between them, small angles included",
          "[integration]") {
  const auto turn = [](double angle, Vec3 axis) {
    axis = (1.0 / norm(axis)) * axis;
    return Quaternion{std::cos(angle / 2), std::sin(angle / 2) * axis.x, std::sin(angle / 2) * axis.y,
                      std::sin(angle / 2) * axis.z};
  };
  const auto compose = [](const Quaternion& p, const Quaternion& q) {  // the product p q: q, then p
    const Vec3 pv{p.x, p.y, p.z}, qv{q.x, q.y, q.z};
    const Vec3 v = p.w * qv + q.w * pv + cross(pv, qv);
    return Quaternion{p.w * q.w - dot(pv, qv), v.x, v.y, v.z};
  };
  const Quaternion start = turn(1.1, {0.3, -1.0, 0.5});
  for (const double angle : {1e-9, 1e-5, 0.3, 2.0, 3.1}) {
    const Quaternion end = compose(turn(angle, {1.0, 2.0, -0.7}), start);
    INFO("turned by " << angle << " rad");
    // To 1e-9 of the angle, or the round-off of the quaternions' components (1e-16 rad).
    CHECK(rotationAngle(start, end) == Approx(angle).epsilon(1e-9).margin(1e-15));
    CHECK(rotationAngle(end, start) == Approx(angle).epsilon(1e-9).margin(1e-15));
  }
  // q and -q are one orientation.
  CHECK(rotationAngle(start, Quaternion{-start.w, -start.x, -start.y, -start.z}) == Approx(0.0).margin(1e-15));
}
