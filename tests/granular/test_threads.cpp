// Results do not depend on the thread count, bit for bit.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cstring>

#include "../support/TestSystems.hpp"
#include "triax/granular/detail/ThreadTuner.hpp"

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
  const double rolling = GENERATE(0.0, 0.3);
  INFO(kernelName(kernel) << " contact loop, rolling friction " << rolling);
  PackedSystem sys = lowerPacking(3.8e-3, 0.01);  // about 2000 grains, dense, confined
  sys.model.contact.rolling_friction = rolling;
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
    CHECK(one.state().list == many.state().list);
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

TEST_CASE("The thread tuner runs one thread where all are slower, and tries all again ever less often",
          "[threads]") {
  using detail::ThreadTuner;
  // `steps` steps on one thread taking `one` seconds and on all taking `all`, every tenth step
  // (a remade contact list) five times as long.
  const auto run = [](ThreadTuner& t, std::int64_t steps, double one, double all, int threads) {
    std::vector<int> used;
    for (std::int64_t k = 0; k < steps; ++k) {
      const int n = t.threadsForStep();
      used.push_back(n);
      t.stepTook((n == 1 ? one : all) * (k % 10 == 3 ? 5.0 : 1.0));
      CHECK((n == 1 || n == threads));
    }
    return used;
  };
  const auto ones = [](const std::vector<int>& used) { return std::count(used.begin(), used.end(), 1); };
  ThreadTuner tuner(2);
  // Alone on the machine: two threads are faster; one thread runs only to be timed, once.
  std::vector<int> used = run(tuner, 20000, 2e-3, 1.1e-3, 2);
  CHECK(ones(used) == ThreadTuner::kWindow);
  CHECK(used.front() == 1);
  CHECK(used[ThreadTuner::kWindow - 1] == 1);
  CHECK(used[ThreadTuner::kWindow] == 2);
  CHECK(used.back() == 2);
  // A busy process starts: within two windows one thread runs, and the tries of all threads
  // come after 4000, 8000, 16000, 32000, 64000, 64000 ... steps, two windows each.
  used = run(tuner, 200000, 2e-3, 3e-3, 2);
  CHECK(std::count(used.begin(), used.begin() + 4000, 2) <= 2 * ThreadTuner::kWindow);
  CHECK(used.back() == 1);
  CHECK(std::count(used.begin(), used.end(), 2) <= 8 * ThreadTuner::kWindow);
  CHECK(std::count(used.begin(), used.end(), 2) >= 5 * ThreadTuner::kWindow);  // it did try
  // It ends: at the next try all threads run again, and stay.
  used = run(tuner, 70000, 2e-3, 1.1e-3, 2);
  CHECK(used.front() == 1);
  CHECK(used.back() == 2);
  CHECK(ones(used) < 64000);
  // One thread: nothing to choose.
  ThreadTuner single(1);
  CHECK(ones(run(single, 5000, 1.0, 2.0, 1)) == 5000);
}

TEST_CASE("A run whose thread count the tuner changes on the way ends as a one-thread run, bit for bit", "[threads]") {
  // Beyond the first timing of one thread, so the steps run on 1 and on 2 threads.
  const PackedSystem sys = lowerPacking(3.2e-3, 0.5);
  Simulation one(sys.model, sys.bodies, 1);
  Simulation two(sys.model, sys.bodies, 2);
  const std::int64_t steps = 3 * detail::ThreadTuner::kWindow;
  one.advance(steps);
  two.advance(steps);
  CHECK(sameBits(one.bodies().position, two.bodies().position));
  CHECK(sameBits(one.bodies().velocity, two.bodies().velocity));
  CHECK(sameBits(one.bodies().wrench, two.bodies().wrench));
}
