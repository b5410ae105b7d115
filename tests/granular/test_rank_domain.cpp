// The rank domain (detail/RankDomain.hpp) on a link of one rank, in-process: its code for a job
// of several ranks (the planned parts, the rows' exchange, the ghosts, the job's loads, the
// membrane's owned nodes) gives what the one-rank code gives, bit for bit; and a membrane finds
// its nodes again after a rebuild, those new to a rank's window by their ids. Several ranks
// under MPI: tests/cli/test_ranks.sh.
#include <catch2/catch.hpp>
#include <algorithm>
#include <numeric>
#include <random>

#include "../support/TestSystems.hpp"
#include "triax/granular/detail/AttachedMembrane.hpp"

using namespace triax;
using namespace triax::test;

namespace {

// The link of a job of one rank: every collective returns this rank's values, as MPI's do on one.
class SelfLink final : public RankLink {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void maxOver(std::span<double>) override {}
  void sumCounts(std::span<double>) override {}
  void broadcast(std::span<double>, int) override {}
  std::vector<double> gatherAll(std::span<const double> mine) override { return {mine.begin(), mine.end()}; }
  std::vector<double> gatherAll(std::span<const double> mine, std::span<const int>) override {
    return {mine.begin(), mine.end()};
  }
  std::vector<std::vector<std::byte>> exchange(const std::vector<std::vector<std::byte>>& to_rank) override {
    return to_rank;
  }
  void transfer(std::span<const Outgoing> sends, std::span<const Incoming> receives,
                const std::function<void()>& meanwhile) override {
    REQUIRE(sends.empty());  // one rank has no ghosts
    REQUIRE(receives.empty());
    if (meanwhile) meanwhile();
  }
  double secondsInside() const override { return 0.0; }
  void awaitSends() override {}
};

// A membrane (R = 4 mm, 8 mm high) round a loose column of grains moving at random, its top ring
// on a plane that moves down at 0.5 m/s: the top ring changes cells, and the bodies are re-sorted
// on the way.
struct MembraneColumn {
  Model model;
  CarriedMembrane setup;
};
MembraneColumn membraneColumn() {
  MembraneColumn out{Model{}, carriedMembrane(MembraneParams{}, 8e-3)};
  out.model.planes = {{"bottom", {0, 0, 0}, {0, 0, 1}, {}}, {"top", {0, 0, 8e-3}, {0, 0, -1}, {0, 0, -0.5}}};
  std::mt19937 random(3);
  std::uniform_real_distribution<double> speed(-0.05, 0.05);
  std::int64_t id = 100000;
  for (double z = 0.6e-3; z < 7.4e-3; z += 0.9e-3)
    for (double x = -3e-3; x <= 3e-3; x += 0.9e-3)
      for (double y = -3e-3; y <= 3e-3; y += 0.9e-3)
        if (x * x + y * y < 3.2e-3 * 3.2e-3)
          out.setup.bodies.add(sphere(id++, {x, y, z}, 0.4e-3, {speed(random), speed(random), speed(random)}));
  return out;
}

// Whether membrane node k is at the body of its id, for every node.
bool nodesAtTheirBodies(const detail::AttachedMembrane& m, const BodyStore& bodies) {
  for (std::size_t k = 0; k < m.nodeIndex().size(); ++k)
    if (m.nodeIndex()[k] >= bodies.size() || bodies.id[m.nodeIndex()[k]] != m.membrane().nodeIds()[k]) return false;
  return true;
}

}  // namespace

TEST_CASE("A membrane finds its nodes after a rebuild, by their old index or, new to the window, by their id",
          "[ranks][membrane]") {
  const CarriedMembrane setup = carriedMembrane(MembraneParams{}, 8e-3);
  const std::size_t n = setup.bodies.size();
  // The rebuild's new order: new body k was old body order[k].
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(5));
  BodyStore sorted = setup.bodies;
  sorted.permute(order);
  const std::uint64_t old_first = 700;  // the old window's first job index
  std::vector<std::uint64_t> old_index(n);
  for (std::size_t k = 0; k < n; ++k) old_index[k] = old_first + order[k];

  SECTION("one rank") {
    detail::AttachedMembrane m(setup.lattice.membrane, setup.carried_by, 2, setup.bodies, {0, n, nullptr});
    m.reindex(sorted, old_index, old_first, n, {0, n, nullptr});
    CHECK(nodesAtTheirBodies(m, sorted));
  }
  SECTION("a rank to which every third body comes from another rank") {
    SelfLink link;
    detail::AttachedMembrane m(setup.lattice.membrane, setup.carried_by, 2, setup.bodies, {0, n, &link});
    for (std::size_t k = 0; k < n; k += 3) old_index[k] = 5;  // outside the old window
    m.reindex(sorted, old_index, old_first, n, {0, n, &link});
    CHECK(nodesAtTheirBodies(m, sorted));
  }
}

TEST_CASE("The rank domain's code for several ranks, on a link of one, runs a membrane's sample as one rank does, bit for bit",
          "[ranks][membrane]") {
  const MembraneColumn column = membraneColumn();
  REQUIRE(column.setup.bodies.size() > 1000);
  SelfLink link;
  const auto run = [&](RankLink* with) {
    Simulation sim(column.model, column.setup.bodies, 2, KernelTarget::Auto, with);
    sim.setMembrane(column.setup.lattice.membrane, column.setup.carried_by);
    sim.advance(3000);
    REQUIRE(sim.neighborList().builds() > 2);
    return sim.gatherState();
  };
  const SimulationState alone = run(nullptr), self = run(&link);
  CHECK(alone.bodies == self.bodies);
  CHECK(alone.walls == self.walls);
  CHECK(alone.list == self.list);
  CHECK(alone.plane_loads == self.plane_loads);
  CHECK(alone == self);
}
