// Results do not depend on the thread count, bit for bit.
#include <catch2/catch.hpp>
#include <cstring>

#include "TestSystems.hpp"

using namespace triax;
using namespace triax::test;

namespace {

template <class T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

}  // namespace

TEST_CASE("1, 2, 3 and 4 threads give bitwise identical states after 1000 steps", "[threads]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " contact loop");
  PackedSystem sys = lowerPacking(3.8e-3, 0.01);  // about 2000 grains, dense, confined
  REQUIRE(sys.bodies.size() > 1900);
  auto run = [&](int threads) {
    Simulation sim(sys.model, sys.bodies, threads, kernel);
    sim.advance(1000);
    return sim;
  };
  const Simulation one = run(1);
  CHECK(one.neighborList().slabCount() > 2);
  for (int threads : {2, 3, 4}) {  // one team of two, a team and a thread alone, two teams
    const Simulation many = run(threads);
    const BodyStore& a = one.bodies();
    const BodyStore& b = many.bodies();
    INFO(threads << " threads");
    CHECK(sameBits(a.id, b.id));
    CHECK(sameBits(a.position, b.position));
    CHECK(sameBits(a.velocity, b.velocity));
    CHECK(sameBits(a.angular_velocity, b.angular_velocity));
    CHECK(sameBits(a.orientation, b.orientation));
    CHECK(sameBits(a.wrench, b.wrench));
    CHECK(std::memcmp(&one.planeLoads()[1], &many.planeLoads()[1], sizeof(WallLoad)) == 0);
  }
}

TEST_CASE("On more threads than cores every contact waits for the bodies it reaches", "[threads]") {
  // Threads that lose their core leave the others to run ahead: where a wait between threads is
  // missing, some slab's contacts run before the blocks they read are integrated, and the pass
  // throws (BodyContactPass.cpp checks the order of every slab, every step).
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " contact loop");
  PackedSystem sys = lowerPacking(9.5e-3, 0.01);  // 8 slabs or more: four teams of two at work
  Simulation one(sys.model, sys.bodies, 1, kernel);
  one.advance(500);
  for (int threads : {5, 8}) {
    INFO(threads << " threads");
    Simulation many(sys.model, sys.bodies, threads, kernel);
    REQUIRE(many.neighborList().slabCount() >= 8);
    REQUIRE_NOTHROW(many.advance(500));
    CHECK(sameBits(one.bodies().position, many.bodies().position));
    CHECK(sameBits(one.bodies().wrench, many.bodies().wrench));
  }
}
