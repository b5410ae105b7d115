// The cell grid + Verlet list finds exactly the contacts an all-pairs search finds, through
// many rebuilds and refreshes, refreshes carry every history, and the engine's forces equal the
// plain reference loop's.
#include <catch2/catch.hpp>
#include <random>

#include "TestSystems.hpp"
#include "triax/granular/ContactGeometry.hpp"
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

TEST_CASE("The engine's forces equal the plain reference loop", "[neighbor]") {
  const PairKernel kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " contact loop");
  PackedSystem sys = lowerPacking(2.5e-3, 0.05);
  Simulation fast(sys.model, sys.bodies, 2, kernel);
  ReferenceSimulation plain(sys.model, sys.bodies);
  auto compare = [&](double tolerance) {
    const BodyStore& f = fast.bodies();
    const BodyStore& p = plain.bodies();
    std::map<std::int64_t, std::size_t> at;
    for (std::size_t i = 0; i < p.size(); ++i) at[p.id[i]] = i;
    double scale = 0;
    for (std::size_t i = 0; i < p.size(); ++i) scale = std::max(scale, norm(p.wrench[i].force));
    double worst = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::size_t j = at.at(f.id[i]);
      worst = std::max({worst, norm(f.wrench[i].force - p.wrench[j].force), norm(f.wrench[i].torque - p.wrench[j].torque) / kRadius});
      REQUIRE(f.wrench[i].contacts == p.wrench[j].contacts);
    }
    INFO("largest force difference " << worst << " N of " << scale << " N");
    CHECK(worst <= tolerance * scale);
  };
  compare(1e-13);
  fast.advance(200);
  plain.advance(200);
  CHECK(fast.calcTouchingPairs() == plain.touchingPairs());
  compare(1e-9);
  const auto histories = fast.pairHistories();
  CHECK(histories.size() == plain.pairHistories().size());
  for (const auto& h : histories)
    CHECK(norm(h.displacement - plain.pairHistories().at({h.id_a, h.id_b})) <= 1e-9 * norm(h.displacement));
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
