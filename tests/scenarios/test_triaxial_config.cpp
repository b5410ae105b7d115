// The triaxial config: paper defaults, strict keys, exact round trip, scaling.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "triax/granular/Error.hpp"
#include "triax/scenarios/TriaxialConfig.hpp"

using namespace triax;

TEST_CASE("Config defaults are the paper's", "[config]") {
  const TriaxialConfig c = readTriaxialConfigText("", "empty.toml");
  CHECK(c.grains.count == 27000);
  CHECK(c.grains.diameter_mean == 0.9e-3);
  CHECK(c.grains.diameter_sd == 0.025e-3);
  CHECK(c.grains.density == 7500.0);
  CHECK(c.sample.diameter == 22e-3);
  CHECK(c.sample.height == 46e-3);
  CHECK(c.preparation.height_factor == 3.0);
  CHECK(c.preparation.max_overlap == 0.01);
  CHECK(c.membrane.node_diameter == 1e-3);
  CHECK(c.membrane.node_density == 100.0);
  CHECK(c.membrane.spacing == 0.5e-3);
  CHECK(c.membrane.spring_stiffness == 0.5);
  CHECK(c.membrane.rest_length == 0.0);
  CHECK(c.membrane.pressure == 500.0);
  CHECK(c.membrane.damping == 3.2e-4);
  CHECK(c.model.contact.mu == 0.5);
  CHECK(c.model.dt == 1e-6);
  CHECK(c.test.velocity == 0.01);  // u1 of tests A and B
  CHECK(c.test.tilt);
  CHECK(c.test.tilt_inertia == 1e-7);
  CHECK(!c.test.platen_friction);  // the grains' mu on the platens too
  CHECK(c.test.membrane_ends == TestParams::MembraneEnds::Fixed);
  // The stabilising force: sigma_c on the platen's area.
  CHECK(c.stabilisingForce() == Approx(500.0 * std::numbers::pi * 0.011 * 0.011).epsilon(1e-15));
}

TEST_CASE("A written config reads back exactly", "[config]") {
  TriaxialConfig c = readTriaxialConfigText(R"(
[particles]
count = 1234
diameter_sd = 3.3e-5
[membrane]
pressure = 812.5
rest_length = 1e-4
damping = 1e-5
[preparation]
seed = 99
v0 = 0.7
relaxation = "none"
[contact]
mu = 0.3
[test]
velocity = 0.02
tilt = false
to_strain = 0.05
series_every = 7
platen_friction = 0
membrane_ends = "sliding"
)", "custom.toml");
  c.sample.diameter = 0.1 / 3.0;  // a value with no short decimal form
  const TriaxialConfig back = readTriaxialConfigText(writeTriaxialConfigText(c), "written.toml");
  CHECK(writeTriaxialConfigText(back) == writeTriaxialConfigText(c));
  CHECK(back.sample.diameter == c.sample.diameter);
  CHECK(back.grains.count == 1234);
  CHECK(back.preparation.seed == 99);
  CHECK(back.preparation.relaxation == PreparationParams::Relaxation::None);
  CHECK(back.membrane.rest_length == 1e-4);
  CHECK(back.membrane.pressure == 812.5);
  CHECK(back.membrane.damping == 1e-5);
  CHECK(back.grains.diameter_sd == 3.3e-5);
  CHECK(back.preparation.v0 == 0.7);
  CHECK(back.model.contact.mu == 0.3);
  CHECK(back.stabilisingForce() == c.stabilisingForce());
  CHECK(back.test.velocity == 0.02);
  CHECK(!back.test.tilt);
  CHECK(back.test.to_strain == 0.05);
  CHECK(back.test.series_every == 7);
  CHECK(back.test.platen_friction == 0.0);
  CHECK(back.test.membrane_ends == TestParams::MembraneEnds::Sliding);
}

TEST_CASE("Config errors name the key", "[config]") {
  auto error = [](const std::string& text) {
    try {
      readTriaxialConfigText(text, "bad.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(error("[preparation]\nvo = 1\n"), Catch::Contains("bad.toml") && Catch::Contains("preparation.vo"));
  CHECK_THAT(error("[preparation]\nv0 = -1\n"), Catch::Contains("preparation.v0"));
  CHECK_THAT(error("[particles]\ncount = 0\n"), Catch::Contains("particles.count"));
  CHECK_THAT(error("[particles]\ncount = 2.5\n"), Catch::Contains("particles.count"));
  CHECK_THAT(error("[membrane]\nspring_stiffness = -0.5\n"), Catch::Contains("spring_stiffness"));
  CHECK_THAT(error("[membrane]\ndamping = -1\n"), Catch::Contains("damping"));
  CHECK_THAT(error("[sample]\ndiameter = 1e-3\n"), Catch::Contains("sample.diameter"));
  CHECK_THAT(error("[cylinder]\nradius = 1\n"), Catch::Contains("unknown key 'cylinder'"));
  CHECK_THAT(error("[time]\nsteps = 10\n"), Catch::Contains("time.steps"));
  CHECK_THAT(error("[preparation]\nseed = -3\n"), Catch::Contains("preparation.seed"));
  CHECK_THAT(error("[test]\nvelocity = -0.01\n"), Catch::Contains("test.velocity"));
  CHECK_THAT(error("[test]\nto_strain = 1.5\n"), Catch::Contains("test.to_strain"));
  CHECK_THAT(error("[test]\ntilted = true\n"), Catch::Contains("test.tilted"));
  CHECK_THAT(error("[test]\nplaten_friction = -0.1\n"), Catch::Contains("test.platen_friction"));
  CHECK_THAT(error("[test]\nmembrane_ends = \"glued\"\n"), Catch::Contains("test.membrane_ends") && Catch::Contains("glued"));
}

TEST_CASE("Fewer grains: the same shape, scaled", "[config]") {
  const TriaxialConfig c = withGrainCount(TriaxialConfig{}, 3375);  // (3375 / 27000)^(1/3) = 1/2
  CHECK(c.grains.count == 3375);
  CHECK(c.sample.diameter == Approx(11e-3).epsilon(1e-14));
  CHECK(c.sample.height == Approx(23e-3).epsilon(1e-14));
  CHECK(c.grains.diameter_mean == 0.9e-3);  // the grains stay the paper's
  CHECK(c.stabilisingForce() == Approx(500.0 * std::numbers::pi * 5.5e-3 * 5.5e-3).epsilon(1e-14));
  CHECK_THROWS_AS(withGrainCount(TriaxialConfig{}, 0), InputError);
}
