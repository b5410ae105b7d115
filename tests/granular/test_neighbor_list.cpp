// The cell grid + Verlet list finds exactly the contacts an all-pairs search finds, through
// many rebuilds and refreshes, refreshes carry every history, and the engine's forces equal the
// plain reference loop's.
#include <catch2/catch.hpp>
#include <numeric>
#include <random>

#include "../support/TestSystems.hpp"
#include "triax/granular/ReferenceSimulation.hpp"

using namespace triax;
using namespace triax::test;

namespace {

std::vector<std::pair<std::int64_t, std::int64_t>> bruteForcePairs(const BodyStore& b) {
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  for (std::size_t i = 0; i < b.size(); ++i)
    for (std::size_t j = i + 1; j < b.size(); ++j) {
      if (b.group[i] >= 0 && b.group[i] == b.group[j]) continue;
      const double reach = b.radius[i] + b.radius[j];
      if (norm2(b.position[i] - b.position[j]) < reach * reach)
        pairs.emplace_back(std::min(b.id[i], b.id[j]), std::max(b.id[i], b.id[j]));
    }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

// A hot polydisperse gas in a closed box of six planes, some bodies in exclusion groups.
PackedSystem hotGas(std::size_t count, double skin, double contact_skin) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0), r(0.3e-3, 0.6e-3);
  const double half = 4e-3;
  PackedSystem sys;
  sys.model.skin = skin;
  sys.model.contact_skin = contact_skin;
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {-1.0, 1.0}) {
      Vec3 n, p;
      (axis == 0 ? n.x : axis == 1 ? n.y : n.z) = -side;
      (axis == 0 ? p.x : axis == 1 ? p.y : p.z) = side * half;
      sys.model.planes.push_back({"box", p, n, {}});
    }
  for (std::size_t k = 0; k < count; ++k) {
    SphereSpec s = sphere(static_cast<std::int64_t>(7 * k + 3), {0.8 * half * u(rng), 0.8 * half * u(rng), 0.8 * half * u(rng)},
                          r(rng), {0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng)}, {300 * u(rng), 300 * u(rng), 300 * u(rng)});
    s.group = k % 5 == 0 ? 1 : -1;
    sys.bodies.add(s);
  }
  return sys;
}

}  // namespace

TEST_CASE("The Verlet list finds every contact the all-pairs search finds", "[neighbor]") {
  PackedSystem gas = hotGas(600, 2e-5, 5e-6);
  Simulation sim(gas.model, std::move(gas.bodies), 2);
  std::size_t contacts_seen = 0;
  for (int step = 0; step < 1500; ++step) {
    const auto listed = sim.calcTouchingPairs();
    const auto all = bruteForcePairs(sim.bodies());
    REQUIRE(listed == all);
    contacts_seen += all.size();
    sim.advance(1);
  }
  CHECK(sim.neighborList().builds() > 50);
  CHECK(sim.neighborList().refreshes() > 50);
  CHECK(contacts_seen > 1000);
}

TEST_CASE("Refreshing the contact list from the candidates keeps every history", "[neighbor]") {
  // The bottom of the benchmark packing squeezed fast by its top plane, with one level
  // (contact_skin = skin: every update is a rebuild) and with two (mostly refreshes): the same
  // contacts, the same histories, up to the order of the force sums.
  Model one_level, two_levels;
  one_level.skin = one_level.contact_skin = two_levels.skin = 2e-5;
  two_levels.contact_skin = 4e-6;
  PackedSystem p = lowerPacking(2.5e-3, 0.5, one_level), q = lowerPacking(2.5e-3, 0.5, two_levels);
  Simulation a(p.model, std::move(p.bodies), 2), b(q.model, std::move(q.bodies), 2);
  a.advance(400);
  b.advance(400);
  INFO("builds " << a.neighborList().builds() << " and " << b.neighborList().builds() << ", refreshes "
                 << b.neighborList().refreshes() << "; entries " << a.neighborList().entryCount() << " and "
                 << b.neighborList().entryCount());
  CHECK(a.neighborList().refreshes() == 0);
  CHECK(b.neighborList().refreshes() > 2 * b.neighborList().builds());
  CHECK(b.neighborList().entryCount() < a.neighborList().entryCount());
  REQUIRE(a.calcTouchingPairs() == b.calcTouchingPairs());
  const auto ha = a.pairHistories(), hb = b.pairHistories();
  REQUIRE(ha.size() == hb.size());
  REQUIRE(ha.size() > 1000);
  double worst = 0.0, largest = 0.0;
  for (std::size_t k = 0; k < ha.size(); ++k) {
    REQUIRE(ha[k].id_a == hb[k].id_a);
    REQUIRE(ha[k].id_b == hb[k].id_b);
    worst = std::max(worst, norm(ha[k].displacement - hb[k].displacement));
    largest = std::max(largest, norm(ha[k].displacement));
  }
  INFO("largest history difference " << worst << " m of " << largest << " m");
  CHECK(worst < 1e-10 * largest);
}

namespace {

// The largest difference between the engine's wrenches and the reference loop's, relative to
// the largest force (in newtons where no body feels one); the contact counts must be equal.
double worstWrenchDifference(const BodyStore& f, const BodyStore& p) {
  std::map<std::int64_t, std::size_t> at;
  for (std::size_t i = 0; i < p.size(); ++i) at[p.id[i]] = i;
  double scale = 0, worst = 0;
  for (std::size_t i = 0; i < p.size(); ++i) scale = std::max(scale, norm(p.wrench[i].force));
  for (std::size_t i = 0; i < f.size(); ++i) {
    const std::size_t j = at.at(f.id[i]);
    const double radius = p.radius[j];
    worst = std::max({worst, norm(f.wrench[i].force - p.wrench[j].force), norm(f.wrench[i].torque - p.wrench[j].torque) / radius});
    REQUIRE(f.wrench[i].contacts == p.wrench[j].contacts);
  }
  return scale > 0 ? worst / scale : worst;
}

// The grains' loads on every plane, engine against reference: contact counts equal, force and
// torque to 1e-9; every plane must carry some contact.
void checkPlaneLoads(const Simulation& fast, const ReferenceSimulation& plain) {
  for (std::size_t w = 0; w < fast.planes().size(); ++w) {
    const WallLoad &a = fast.planeContactLoads()[w], &b = plain.planeLoad(w);
    INFO("plane " << w);
    REQUIRE(b.contacts > 0);
    CHECK(a.contacts == b.contacts);
    CHECK(norm(a.force - b.force) <= 1e-9 * norm(b.force));
    CHECK(norm(a.torque - b.torque) <= 1e-9 * norm(b.torque));
  }
}

// The engine's rolling angles of the pairs are the reference's.
void checkRollingAngles(const Simulation& fast, const ReferenceSimulation& plain) {
  std::size_t rolling = 0;
  for (const auto& h : fast.pairHistories()) {
    if (h.rolling == Vec3{}) continue;
    ++rolling;
    CHECK(norm(h.rolling - plain.pairRollingAngles().at({h.id_a, h.id_b})) <= 1e-9 * norm(h.rolling));
  }
  CHECK(rolling == plain.pairRollingAngles().size());
}

}  // namespace

TEST_CASE("The engine's forces equal the plain reference loop", "[neighbor]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  const double rolling = GENERATE(0.0, 0.3);
  INFO(kernelName(kernel) << " contact loop, rolling friction " << rolling);
  PackedSystem sys = lowerPacking(2.5e-3, 0.05);
  sys.model.contact.rolling_friction = rolling;
  sys.model.contact.rolling_damping = 0.3;  // the dashpot too
  Simulation fast(sys.model, sys.bodies, 2, kernel);
  ReferenceSimulation plain(sys.model, sys.bodies);
  CHECK(worstWrenchDifference(fast.bodies(), plain.bodies()) <= 1e-13);
  fast.advance(200);
  plain.advance(200);
  CHECK(fast.calcTouchingPairs() == plain.touchingPairs());
  CHECK(worstWrenchDifference(fast.bodies(), plain.bodies()) <= 1e-9);
  const auto histories = fast.pairHistories();
  CHECK(histories.size() == plain.pairHistories().size());
  for (const auto& h : histories)
    CHECK(norm(h.displacement - plain.pairHistories().at({h.id_a, h.id_b})) <= 1e-9 * norm(h.displacement));
  checkRollingAngles(fast, plain);
  if (rolling > 0.0) CHECK(plain.pairRollingAngles().size() > histories.size() / 2);
  checkPlaneLoads(fast, plain);
}

TEST_CASE("Gravity, fixed and non-rotating bodies, a tilted and a turning plane: the engine as the reference", "[neighbor]") {
  // Everything the packing test above leaves out: gravity off the axis, every seventh grain fixed
  // (moving on with its velocity), every fifth without rotation (keeping its spin), some spinning
  // grains, the bottom plane tilted and its surface turning about its point (a moving belt), the
  // top plane coming down, and the planes' friction other than the grains' (a lubricated belt);
  // with rolling resistance and without.
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  const double rolling = GENERATE(0.0, 0.3);
  INFO(kernelName(kernel) << " contact loop, rolling friction " << rolling);
  PackedSystem sys = lowerPacking(2.5e-3, 0.05);
  sys.model.contact.rolling_friction = rolling;
  sys.model.contact.rolling_damping = 0.3;  // the dashpot too
  sys.model.gravity = {0.8, -0.5, -9.81};
  PlaneWall& bottom = sys.model.planes[0];
  REQUIRE(bottom.normal == Vec3{0, 0, 1});
  bottom.normal = (1.0 / norm(Vec3{0.02, -0.01, 1})) * Vec3{0.02, -0.01, 1};
  bottom.angular_velocity = {0, 0, 30};
  sys.model.plane_friction = 0.2;
  REQUIRE(sys.model.contact.mu == 0.5);
  BodyStore bodies;
  for (std::size_t i = 0; i < sys.bodies.size(); ++i) {
    SphereSpec s;
    s.id = sys.bodies.id[i];
    s.position = sys.bodies.position[i];
    s.radius = sys.bodies.radius[i];
    s.density = sys.bodies.density[i];
    s.velocity = sys.bodies.velocity[i] + Vec3{0, 0, i % 3 == 0 ? -0.02 : 0.0};
    s.angular_velocity = i % 4 == 0 ? Vec3{40, -20, 10} : Vec3{};
    s.fixed = i % 7 == 0;
    s.rotates = i % 5 != 0;
    bodies.add(s);
  }
  Simulation fast(sys.model, bodies, 2, kernel);
  ReferenceSimulation plain(sys.model, bodies);
  fast.advance(200);
  plain.advance(200);
  CHECK(fast.calcTouchingPairs() == plain.touchingPairs());
  const double worst = worstWrenchDifference(fast.bodies(), plain.bodies());
  INFO("largest force difference " << worst << " of the largest force");
  CHECK(worst <= 1e-9);
  std::map<std::int64_t, std::size_t> at;
  for (std::size_t i = 0; i < plain.bodies().size(); ++i) at[plain.bodies().id[i]] = i;
  double position_error = 0.0;
  for (std::size_t i = 0; i < fast.bodies().size(); ++i)
    position_error = std::max(position_error, norm(fast.bodies().position[i] - plain.bodies().position[at.at(fast.bodies().id[i])]));
  CHECK(position_error <= 1e-15);
  checkRollingAngles(fast, plain);
  checkPlaneLoads(fast, plain);
}

TEST_CASE("The engine's forces equal the reference loop's at every step while a few grains plough through", "[neighbor]") {
  // A dense packing in which a few grains move at 6 m/s (more than contact_skin a step) up and down across the slabs: the list
  // is remade every few steps, by refreshes and by rebuilds that re-sort the bodies, and the
  // contacts of the slabs around the fast grains wait for the remade list (BodyContactPass.cpp);
  // those, and only those, must run on it.
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  const double rolling = GENERATE(0.0, 0.3);
  INFO(kernelName(kernel) << " contact loop, rolling friction " << rolling);
  Model model;
  model.skin = 2e-5;
  model.contact_skin = 5e-6;
  model.contact.rolling_friction = rolling;
  PackedSystem sys = lowerPacking(4.5e-3, 0.05, model);
  std::vector<std::size_t> by_height(sys.bodies.size());
  std::iota(by_height.begin(), by_height.end(), 0);
  const auto off_middle = [&](std::size_t i) { return std::abs(sys.bodies.position[i].z - 2.2e-3); };
  std::sort(by_height.begin(), by_height.end(), [&](std::size_t i, std::size_t j) { return off_middle(i) < off_middle(j); });
  for (std::size_t k = 0; k < 8; ++k) sys.bodies.velocity[by_height[k]] = {0, 0, k % 2 ? 6.0 : -6.0};
  Simulation fast(sys.model, sys.bodies, 2, kernel);
  ReferenceSimulation plain(sys.model, sys.bodies);
  double worst = 0;
  for (int step = 0; step < 60; ++step) {
    fast.advance(1);
    plain.advance(1);
    worst = std::max(worst, worstWrenchDifference(fast.bodies(), plain.bodies()));
  }
  INFO("builds " << fast.neighborList().builds() << ", refreshes " << fast.neighborList().refreshes() << ", slabs "
                 << fast.neighborList().slabCount() << "; largest force difference " << worst << " of the largest force");
  CHECK(fast.neighborList().builds() > 5);
  CHECK(fast.neighborList().refreshes() > 5);
  CHECK(worst <= 1e-10);
}

TEST_CASE("An empty system and a single body step without contacts", "[neighbor]") {
  Model model;
  model.planes = {PlaneWall{"floor", {0, 0, 0}, {0, 0, 1}, {}}};
  Simulation empty(model, BodyStore{}, 2);
  empty.advance(10);
  CHECK(empty.pairContactCount() == 0);
  BodyStore one;
  one.add(sphere(1, {0, 0, 1e-3}, kRadius, {0, 0, -0.1}));
  Simulation single(model, std::move(one), 2);
  single.advance(10);
  CHECK(single.bodies().position[0].z == Approx(1e-3 - 10 * 1e-6 * 0.1).epsilon(1e-12));
}

TEST_CASE("Grains approaching head-on from just beyond the skin are in the contact list when they touch", "[neighbor]") {
  // Built with the pair just out of reach (gap skin + 0.1 um): the list must be remade before
  // the grains close the rest of the gap, that is before each has moved half of
  // skin - contact_skin. Checked against all pairs every step, through the touch and beyond.
  Model model;
  model.skin = 2e-5;
  model.contact_skin = 5e-6;
  const double r = 5e-4, gap = model.skin + 1e-7, speed = 0.4;  // [m], [m/s]: 0.4 um a step each
  BodyStore b;
  b.add(sphere(1, {-(r + gap / 2), 0, 0}, r, {speed, 0, 0}));
  b.add(sphere(2, {r + gap / 2, 0, 0}, r, {-speed, 0, 0}));
  Simulation sim(model, std::move(b));
  int touching_steps = 0;
  for (int step = 0; step < 40; ++step) {
    sim.advance(1);
    const auto all = bruteForcePairs(sim.bodies());
    REQUIRE(sim.calcTouchingPairs() == all);
    touching_steps += all.empty() ? 0 : 1;
  }
  CHECK(touching_steps > 5);
}
