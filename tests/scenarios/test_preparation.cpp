// The preparation protocol on a small sample: it settles under the stabilising force, is dense
// and inside its cylinder, gives the same sample for any thread count, takes its membrane
// without losing a grain, and survives the trip through its folder bit for bit.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>

#include "../support/TempDir.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/Simulation.hpp"
#include "triax/scenarios/Preparation.hpp"
#include "triax/scenarios/SampleFiles.hpp"

using namespace triax;

namespace {

TriaxialConfig smallConfig() {
  TriaxialConfig c = withGrainCount(TriaxialConfig{}, 400);
  c.preparation.seed = 42;
  return c;
}

// One preparation per thread count, shared by the tests below.
const PreparedSample& prepared(int threads, PreparationReport* report_out = nullptr) {
  static std::map<int, std::pair<PreparedSample, PreparationReport>> cache;
  auto found = cache.find(threads);
  if (found == cache.end()) {
    PreparationReport report;
    PreparedSample sample = prepareSample(smallConfig(), threads, report);
    found = cache.emplace(threads, std::make_pair(std::move(sample), report)).first;
  }
  if (report_out) *report_out = found->second.second;
  return found->second.first;
}

}  // namespace

// One test case with sections: ctest runs each test case in its own process, and the sections of
// one share the preparations above (two: on one thread and on two).
TEST_CASE("Preparation of a small sample", "[preparation]") {
  SECTION("it settles: at rest, dense, held by the stabilising force") {
    PreparationReport r;
    const PreparedSample& s = prepared(2, &r);
    const TriaxialConfig c = smallConfig();
    INFO("steps " << r.steps << ", height " << r.height << " m, solid fraction " << r.solid_fraction << ", Z "
                  << r.mean_coordination);
    REQUIRE(s.grains.size() == 400);
    CHECK(r.stabilised_at_step > 0);
    CHECK(r.relax_from_step >= r.stabilised_at_step);
    CHECK(r.kinetic_energy_per_grain < c.preparation.kinetic_energy_per_grain);
    CHECK(r.platen_speed < c.preparation.platen_speed);
    // At rest the grains hold the platen up against F_s.
    CHECK(r.platen_force == Approx(c.stabilisingForce()).epsilon(0.02));
    // Frictionless and compressed: between random loose (0.55) and random close packing (0.64),
    // less near the walls of so thin a cylinder; about 3 h / 3 of the cylinder it started in.
    CHECK(r.solid_fraction > 0.52);
    CHECK(r.solid_fraction < 0.66);
    CHECK(r.height == Approx(c.sample.height).epsilon(0.10));
    CHECK(r.mean_coordination > 4.0);
    CHECK(r.mean_coordination < 6.2);  // frictionless: isostatic (6) at most, rattlers below
    // Inside the cylinder and between the platens (up to the small overlaps of the contacts).
    for (std::size_t i = 0; i < s.grains.size(); ++i) {
      const Vec3& x = s.grains.position[i];
      const double r_i = s.grains.radius[i];
      CHECK(std::hypot(x.x, x.y) + r_i < s.radius() + 5e-6);
      CHECK(x.z - r_i > s.bottom_z - 5e-6);
      CHECK(x.z + r_i < s.top_z + 5e-6);
    }
  }

  SECTION("the prepared sample is the same for any thread count") {
    const PreparedSample& one = prepared(1);
    const PreparedSample& two = prepared(2);
    CHECK(one.top_z == two.top_z);
    CHECK(one.grains.position == two.grains.position);
    CHECK(one.grains.velocity == two.grains.velocity);
    CHECK(one.grains.radius == two.grains.radius);
  }

  SECTION("the membrane replaces the cylinder and keeps every grain in") {
    const PreparedSample& s = prepared(2);
    MembraneSystem m = withMembrane(s);
    CHECK(!m.model.cylinder);
    CHECK(m.model.contact.mu == 0.5);  // friction on for the tests
    CHECK(m.node_radius == Approx(s.radius() + 0.5e-3).epsilon(1e-15));
    CHECK(m.bodies.size() == s.grains.size() + m.membrane.nodeCount());
    CHECK(m.membrane.nodeCount() == std::size_t(m.rings) * m.nodes_per_ring);
    int carried_bottom = 0, carried_top = 0;
    for (const int c : m.carried_by) {
      carried_bottom += c == 0;
      carried_top += c == 1;
    }
    CHECK(carried_bottom == m.nodes_per_ring);
    CHECK(carried_top == m.nodes_per_ring);

    Simulation sim(m.model, std::move(m.bodies), 2);
    sim.setMembrane(m.membrane, m.carried_by);
    std::vector<std::size_t> grains;
    auto grainIndices = [&] {
      grains.clear();
      for (std::size_t i = 0; i < sim.bodies().size(); ++i)
        if (sim.bodies().id[i] < static_cast<std::int64_t>(s.grains.size())) grains.push_back(i);
    };
    grainIndices();
    CHECK(countGrainsOutside(sim.membrane(), sim.bodies(), grains, sim.membraneNodeIndex(), 0.0, 0.0) == 0);
    // The platens hold still; the membrane takes over from the cylinder under sigma_c.
    sim.advance(3000);
    grainIndices();
    CHECK(countGrainsOutside(sim.membrane(), sim.bodies(), grains, sim.membraneNodeIndex(), 0.0, 0.0) == 0);
    // The hand-over is gentle: the membrane's 500 Pa replace a wall that held about as much.
    double ke = 0.0;
    for (const std::size_t i : grains) ke += 0.5 * sim.bodies().mass[i] * norm2(sim.bodies().velocity[i]);
    ke /= static_cast<double>(grains.size());
    INFO("kinetic energy per grain after 3000 steps " << ke << " J");
    CHECK(ke < 1e-9);
  }

  SECTION("a sample folder reads back bit for bit and is never half written") {
    PreparationReport r;
    const PreparedSample& s = prepared(2, &r);
    test::TempDir dir;
    const std::string path = dir.file("sample");
    writeSampleFolder(path, s, r, false);
    const SampleFolder back = readSampleFolder(path);
    CHECK(back.sample.top_z == s.top_z);
    CHECK(back.sample.bottom_z == s.bottom_z);
    CHECK(back.sample.grains.id == s.grains.id);
    CHECK(back.sample.grains.position == s.grains.position);
    CHECK(back.sample.grains.velocity == s.grains.velocity);
    CHECK(back.sample.grains.radius == s.grains.radius);
    CHECK(back.sample.grains.mass == s.grains.mass);
    CHECK(writeTriaxialConfigText(back.sample.config) == writeTriaxialConfigText(s.config));
    CHECK(back.report.steps == r.steps);
    CHECK(back.report.solid_fraction == r.solid_fraction);
    // The same membrane system from the folder as from memory.
    CHECK(withMembrane(back.sample).bodies.position == withMembrane(s).bodies.position);

    CHECK_THROWS_WITH(writeSampleFolder(path, s, r, false), Catch::Contains("--force"));
    writeSampleFolder(path, s, r, true);
    for (const auto& entry : std::filesystem::directory_iterator(dir.file("")))
      CHECK(entry.path().filename().string().find("partial") == std::string::npos);

    CHECK_THROWS_WITH(readSampleFolder(dir.file("nothing")), Catch::Contains("no sample folder"));
    std::filesystem::remove(std::filesystem::path(path) / "grains.csv");
    CHECK_THROWS_WITH(readSampleFolder(path), Catch::Contains("grains.csv"));
  }
}

TEST_CASE("Density control: the compaction friction that gives a target solid fraction", "[preparation]") {
  // Friction while compacting loosens the sample; the search finds the friction that gives the
  // target within the tolerance, the solid fraction then as asked.
  TriaxialConfig c = smallConfig();
  c.preparation.relax_from_coordination = 3.0;
  PreparationReport frictionless, loose;
  const PreparedSample dense = prepareSample(c, 2, frictionless);
  c.preparation.compaction_friction = 0.1;
  c.preparation.target_solid_fraction = frictionless.solid_fraction - 0.02;
  c.preparation.target_tolerance = 5e-5;
  const PreparedSample s = prepareSample(c, 2, loose);
  INFO("frictionless " << frictionless.solid_fraction << ", target " << *c.preparation.target_solid_fraction
                       << ", reached " << loose.solid_fraction << " with friction " << loose.compaction_friction
                       << " in " << loose.trials << " preparations");
  const double target_height = frictionless.height * frictionless.solid_fraction / *c.preparation.target_solid_fraction;
  CHECK(loose.height == Approx(target_height).margin(5e-5 + 1e-9));
  CHECK(loose.solid_fraction == Approx(*c.preparation.target_solid_fraction).epsilon(0.01));
  CHECK(loose.compaction_friction > 0.0);
  CHECK(loose.trials >= 2);
  CHECK(loose.kinetic_energy_per_grain < c.preparation.kinetic_energy_per_grain);
  CHECK(s.grains.radius == dense.grains.radius);  // the same grains, placed alike

  // A target the search cannot reach in its preparations is an error that lists them.
  c.preparation.target_solid_fraction = 0.30;
  c.preparation.max_trials = 1;
  CHECK_THROWS_WITH(prepareSample(c, 2, loose), Catch::Contains("no compaction friction gave the target") &&
                                                    Catch::Contains("friction 0.100000"));
}
