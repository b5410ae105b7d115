// A simulation restarted from a saved state goes on bit for bit as the one it was saved from
// (the checkpoints of triax run rest on this).
#include <catch2/catch.hpp>

#include <limits>

#include "../support/TestSystems.hpp"

using namespace triax;
using namespace triax::test;

TEST_CASE("A restarted simulation continues bit for bit", "[restart]") {
  PackedSystem sys = lowerPacking(3e-3, 0.05);  // the lowest grains, the top plane coming down fast
  sys.model.contact.rolling_friction = GENERATE(0.0, 0.3);
  for (const int threads : {1, 2}) {
    DYNAMIC_SECTION(threads << " threads, rolling friction " << sys.model.contact.rolling_friction) {
      Simulation straight(sys.model, sys.bodies, threads);
      straight.advance(300);
      const SimulationState saved = straight.state();
      REQUIRE(saved.list.partners.size() > 0);
      straight.advance(700);

      Simulation resumed(sys.model, saved, Membrane{}, threads);
      CHECK(resumed.time() == saved.time);
      CHECK(resumed.stepCount() == 300);
      resumed.advance(700);
      const BodyStore &a = straight.bodies(), &b = resumed.bodies();
      REQUIRE(a.id == b.id);
      CHECK(a.position == b.position);
      CHECK(a.velocity == b.velocity);
      CHECK(a.angular_velocity == b.angular_velocity);
      CHECK(a.orientation == b.orientation);
      CHECK(straight.planeLoads()[1].force == resumed.planeLoads()[1].force);
      CHECK(straight.pairHistories().size() == resumed.pairHistories().size());
      CHECK(straight.time() == resumed.time());
      CHECK(straight.state() == resumed.state());
    }
  }
}

TEST_CASE("A restart state that does not fit is refused", "[restart]") {
  PackedSystem sys = lowerPacking(3e-3, 0.05);
  Simulation sim(sys.model, sys.bodies, 1);
  SimulationState r = sim.state();
  r.walls.cylinder_history.pop_back();
  CHECK_THROWS_WITH(Simulation(sys.model, r, Membrane{}, 1), Catch::Contains("does not fit"));
  r = sim.state();
  r.bodies.inv_mass.pop_back();
  CHECK_THROWS_WITH(Simulation(sys.model, r, Membrane{}, 1), Catch::Contains("does not fit"));
  r = sim.state();
  r.bodies.velocity[3].y = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(Simulation(sys.model, r, Membrane{}, 1), Catch::Contains("not finite"));
  r = sim.state();
  r.list.partners.push_back(static_cast<std::uint32_t>(sys.bodies.size()));
  CHECK_THROWS_WITH(Simulation(sys.model, r, Membrane{}, 1), Catch::Contains("not consistent"));
}
