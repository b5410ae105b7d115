// The run configuration file (TOML): defaults, every documented key, and the errors a user
// can make, each of which must name the source and the key.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "../support/TempDir.hpp"
#include "triax/formats/Config.hpp"
#include "triax/granular/Error.hpp"

using namespace triax;
using Catch::Contains;
using triax::test::TempDir;

namespace {

RunConfig read(const std::string& text) { return readConfigText(text, "test.toml"); }


}  // namespace

TEST_CASE("An empty config gives the paper's values", "[config]") {
  const RunConfig c = read("");
  CHECK(c.model.contact.kn == 1e6);
  CHECK(c.model.contact.gamma_n == 1.0);
  CHECK(c.model.contact.kt == 1e4);
  CHECK(c.model.contact.gamma_t == 1.0);
  CHECK(c.model.contact.mu == 0.5);
  CHECK(c.density == 7500.0);
  CHECK(c.model.dt == 1e-6);
  CHECK(c.model.gravity == Vec3{0, 0, 0});
  CHECK(c.model.tangential_damping == TangentialDamping::ImplicitNetwork);
  CHECK(c.model.planes.empty());
  CHECK_FALSE(c.model.cylinder.has_value());
  CHECK(c.steps == 1000);
  CHECK(c.model.skin == 1e-4);
  CHECK(c.model.contact_skin == 1e-5);
}

TEST_CASE("Empty tables also give the paper's values", "[config]") {
  const RunConfig c = read("[contact]\n[particles]\n[time]\n[gravity]\n[neighbor]\n");
  CHECK(c.model.contact.kn == 1e6);
  CHECK(c.model.contact.mu == 0.5);
  CHECK(c.density == 7500.0);
  CHECK(c.model.dt == 1e-6);
  CHECK(c.model.gravity == Vec3{0, 0, 0});
}

TEST_CASE("Every documented key is read", "[config]") {
  const RunConfig c = read(R"(
[contact]
kn = 2.5e6
gamma_n = 0.25
kt = 3e4
gamma_t = 0.75
mu = 0.3
tangential_damping = "explicit"

[particles]
density = 2650.0

[time]
dt = 5e-7
steps = 1234

[gravity]
g = [0.5, -1.5, -9.81]

[neighbor]
skin = 2e-4
contact_skin = 3e-5

[[plane]]
name = "bottom"
point = [0.0, 0.0, -0.001]
normal = [0.0, 0.0, 2.0]

[[plane]]
name = "top"
point = [0.0, 0.0, 0.006]
normal = [3.0, 0.0, -4.0]
velocity = [0.0, 0.0, -0.01]

[cylinder]
center = [0.001, 0.002, 0.0]
axis = [0.0, 2.0, 0.0]
radius = 0.011
)");
  const Model& m = c.model;
  CHECK(m.contact.kn == 2.5e6);
  CHECK(m.contact.gamma_n == 0.25);
  CHECK(m.contact.kt == 3e4);
  CHECK(m.contact.gamma_t == 0.75);
  CHECK(m.contact.mu == 0.3);
  CHECK(m.tangential_damping == TangentialDamping::Explicit);
  CHECK(c.density == 2650.0);
  CHECK(m.dt == 5e-7);
  CHECK(c.steps == 1234);
  CHECK(m.gravity == Vec3{0.5, -1.5, -9.81});
  CHECK(m.skin == 2e-4);
  CHECK(m.contact_skin == 3e-5);

  REQUIRE(m.planes.size() == 2);
  CHECK(m.planes[0].name == "bottom");
  CHECK(m.planes[0].point == Vec3{0, 0, -0.001});
  CHECK(m.planes[0].normal == Vec3{0, 0, 1});  // normalised
  CHECK(m.planes[0].velocity == Vec3{0, 0, 0});
  CHECK(m.planes[1].name == "top");
  CHECK(m.planes[1].point == Vec3{0, 0, 0.006});
  CHECK(m.planes[1].normal.x == Approx(0.6).epsilon(1e-15));
  CHECK(m.planes[1].normal.y == 0.0);
  CHECK(m.planes[1].normal.z == Approx(-0.8).epsilon(1e-15));
  CHECK(std::abs(norm(m.planes[1].normal) - 1.0) < 1e-15);
  CHECK(m.planes[1].velocity == Vec3{0, 0, -0.01});

  REQUIRE(m.cylinder.has_value());
  CHECK(m.cylinder->center == Vec3{0.001, 0.002, 0.0});
  CHECK(m.cylinder->axis == Vec3{0, 1, 0});  // normalised
  CHECK(m.cylinder->radius == 0.011);
}

TEST_CASE("Each tangential_damping scheme has its name", "[config]") {
  CHECK(read("[contact]\ntangential_damping = \"implicit-network\"\n").model.tangential_damping ==
        TangentialDamping::ImplicitNetwork);
  CHECK(read("[contact]\ntangential_damping = \"implicit-pair\"\n").model.tangential_damping ==
        TangentialDamping::ImplicitPair);
  CHECK(read("[contact]\ntangential_damping = \"explicit\"\n").model.tangential_damping ==
        TangentialDamping::Explicit);
}

TEST_CASE("Integers are accepted where numbers are expected", "[config]") {
  const RunConfig c = read(R"(
[contact]
kn = 1000000
gamma_n = 0
kt = 20000
gamma_t = 2
mu = 1
[particles]
density = 7800
[time]
dt = 1
[gravity]
g = [0, 0, -10]
[neighbor]
skin = 0
contact_skin = 0
[[plane]]
point = [0, 0, 0]
normal = [0, 0, 1]
velocity = [0, 1, 0]
[cylinder]
center = [0, 0, 0]
axis = [1, 0, 0]
radius = 1
)");
  CHECK(c.model.contact.kn == 1e6);
  CHECK(c.model.contact.gamma_n == 0.0);
  CHECK(c.model.contact.kt == 2e4);
  CHECK(c.model.contact.gamma_t == 2.0);
  CHECK(c.model.contact.mu == 1.0);
  CHECK(c.density == 7800.0);
  CHECK(c.model.dt == 1.0);
  CHECK(c.model.gravity == Vec3{0, 0, -10});
  CHECK(c.model.skin == 0.0);
  CHECK(c.model.contact_skin == 0.0);
  REQUIRE(c.model.planes.size() == 1);
  CHECK(c.model.planes[0].name == "plane0");  // the default name
  CHECK(c.model.planes[0].normal == Vec3{0, 0, 1});
  CHECK(c.model.planes[0].velocity == Vec3{0, 1, 0});
  REQUIRE(c.model.cylinder.has_value());
  CHECK(c.model.cylinder->axis == Vec3{1, 0, 0});
  CHECK(c.model.cylinder->radius == 1.0);
}

TEST_CASE("A cylinder's axis defaults to z", "[config]") {
  const RunConfig c = read("[cylinder]\nradius = 0.011\n");
  REQUIRE(c.model.cylinder.has_value());
  CHECK(c.model.cylinder->axis == Vec3{0, 0, 1});
  CHECK(c.model.cylinder->center == Vec3{0, 0, 0});
}

TEST_CASE("Unknown keys are errors naming the source and the key", "[config][errors]") {
  REQUIRE_THROWS_AS(read("bogus = 1\n"), InputError);
  REQUIRE_THROWS_WITH(read("bogus = 1\n"), Contains("test.toml") && Contains("bogus"));
  REQUIRE_THROWS_WITH(read("[contacts]\nkn = 1\n"), Contains("test.toml") && Contains("contacts"));

  REQUIRE_THROWS_AS(read("[contact]\nkn2 = 1e6\n"), InputError);
  REQUIRE_THROWS_WITH(read("[contact]\nkn2 = 1e6\n"), Contains("test.toml") && Contains("contact.kn2"));
  REQUIRE_THROWS_WITH(read("[particles]\ndensty = 1\n"), Contains("particles.densty"));
  REQUIRE_THROWS_WITH(read("[time]\nstep = 1\n"), Contains("time.step"));
  REQUIRE_THROWS_WITH(read("[gravity]\ngz = -9.81\n"), Contains("gravity.gz"));
  REQUIRE_THROWS_WITH(read("[neighbor]\nskinn = 1e-4\n"), Contains("neighbor.skinn"));
  REQUIRE_THROWS_WITH(read("[[plane]]\npoint = [0,0,0]\nnormal = [0,0,1]\nvelocty = [0,0,1]\n"),
                      Contains("plane[0].velocty"));
  REQUIRE_THROWS_WITH(read("[cylinder]\nradius = 1\nraduis = 2\n"), Contains("cylinder.raduis"));
}

TEST_CASE("A value of the wrong type is an error naming the key", "[config][errors]") {
  REQUIRE_THROWS_AS(read("[contact]\nkn = \"x\"\n"), InputError);
  REQUIRE_THROWS_WITH(read("[contact]\nkn = \"x\"\n"), Contains("test.toml") && Contains("contact.kn"));
  REQUIRE_THROWS_WITH(read("[contact]\nmu = true\n"), Contains("contact.mu"));
  REQUIRE_THROWS_WITH(read("[contact]\ntangential_damping = 1\n"), Contains("contact.tangential_damping"));
  REQUIRE_THROWS_WITH(read("[time]\nsteps = 10.5\n"), Contains("time.steps"));
  REQUIRE_THROWS_WITH(read("[time]\ndt = [1e-6]\n"), Contains("time.dt"));
  REQUIRE_THROWS_WITH(read("[gravity]\ng = -9.81\n"), Contains("gravity.g"));
  REQUIRE_THROWS_WITH(read("[gravity]\ng = [0, 0, \"down\"]\n"), Contains("gravity.g"));
  REQUIRE_THROWS_WITH(read("[[plane]]\nname = 3\npoint = [0,0,0]\nnormal = [0,0,1]\n"), Contains("plane[0].name"));
  REQUIRE_THROWS_WITH(read("contact = 3\n"), Contains("test.toml") && Contains("contact"));
  REQUIRE_THROWS_WITH(read("[plane]\npoint = [0,0,0]\n"), Contains("test.toml") && Contains("plane"));
}

TEST_CASE("Impossible values are errors naming the key", "[config][errors]") {
  REQUIRE_THROWS_AS(read("[contact]\nkn = -1\n"), InputError);
  REQUIRE_THROWS_WITH(read("[contact]\nkn = -1\n"), Contains("test.toml") && Contains("contact.kn"));
  REQUIRE_THROWS_WITH(read("[contact]\nkn = 0.0\n"), Contains("contact.kn"));
  REQUIRE_THROWS_WITH(read("[contact]\nkt = 0\n"), Contains("contact.kt"));
  REQUIRE_THROWS_WITH(read("[contact]\ngamma_n = -1\n"), Contains("contact.gamma_n"));
  REQUIRE_THROWS_WITH(read("[contact]\ngamma_t = -1\n"), Contains("contact.gamma_t"));
  REQUIRE_THROWS_WITH(read("[contact]\nmu = -0.1\n"), Contains("test.toml") && Contains("contact.mu"));
  REQUIRE_THROWS_WITH(read("[contact]\nkn = inf\n"), Contains("contact.kn"));
  REQUIRE_THROWS_WITH(read("[contact]\nmu = nan\n"), Contains("contact.mu"));
  REQUIRE_THROWS_WITH(read("[time]\ndt = 0\n"), Contains("test.toml") && Contains("time.dt"));
  REQUIRE_THROWS_WITH(read("[time]\ndt = -1e-6\n"), Contains("time.dt"));
  REQUIRE_THROWS_WITH(read("[time]\nsteps = -5\n"), Contains("test.toml") && Contains("time.steps"));
  REQUIRE_THROWS_WITH(read("[particles]\ndensity = 0\n"), Contains("test.toml") && Contains("particles.density"));
  REQUIRE_THROWS_WITH(read("[particles]\ndensity = -7500.0\n"), Contains("particles.density"));
  REQUIRE_THROWS_WITH(read("[neighbor]\nskin = -1e-4\n"), Contains("neighbor.skin"));
  REQUIRE_THROWS_WITH(read("[neighbor]\ncontact_skin = -1e-6\n"), Contains("neighbor.contact_skin"));
  REQUIRE_THROWS_WITH(read("[neighbor]\nskin = 1e-5\ncontact_skin = 2e-5\n"),
                      Contains("neighbor.contact_skin") && Contains("must not exceed neighbor.skin"));
  REQUIRE_THROWS_WITH(read("[gravity]\ng = [0, 0]\n"), Contains("test.toml") && Contains("gravity.g"));
  REQUIRE_THROWS_WITH(read("[gravity]\ng = [0, 0, 0, 0]\n"), Contains("gravity.g"));
  REQUIRE_THROWS_WITH(read("[gravity]\ng = [0, 0, nan]\n"), Contains("gravity.g"));
  REQUIRE_THROWS_WITH(read("[contact]\ntangential_damping = \"implicit\"\n"),
                      Contains("test.toml") && Contains("contact.tangential_damping") && Contains("implicit-network"));

  // Walls.
  REQUIRE_THROWS_AS(read("[[plane]]\npoint = [0,0,0]\nnormal = [0,0,0]\n"), InputError);
  REQUIRE_THROWS_WITH(read("[[plane]]\npoint = [0,0,0]\nnormal = [0,0,0]\n"),
                      Contains("test.toml") && Contains("plane[0].normal"));
  REQUIRE_THROWS_WITH(read("[[plane]]\npoint = [0,0,0]\nnormal = [0,0,1]\n[[plane]]\npoint = [0,0,1]\nnormal = [0,0,0]\n"),
                      Contains("plane[1].normal"));
  REQUIRE_THROWS_WITH(read("[[plane]]\nnormal = [0,0,1]\n"), Contains("test.toml") && Contains("plane[0]"));
  REQUIRE_THROWS_WITH(read("[[plane]]\npoint = [0,0,0]\n"), Contains("plane[0]") && Contains("normal"));
  REQUIRE_THROWS_AS(read("[cylinder]\ncenter = [0,0,0]\naxis = [0,0,1]\n"), InputError);
  REQUIRE_THROWS_WITH(read("[cylinder]\ncenter = [0,0,0]\naxis = [0,0,1]\n"),
                      Contains("test.toml") && Contains("cylinder.radius"));
  REQUIRE_THROWS_WITH(read("[cylinder]\nradius = 0\n"), Contains("cylinder.radius"));
  REQUIRE_THROWS_WITH(read("[cylinder]\nradius = -0.011\n"), Contains("cylinder.radius"));
  REQUIRE_THROWS_WITH(read("[cylinder]\nradius = 0.011\naxis = [0,0,0]\n"), Contains("cylinder.axis"));
}

TEST_CASE("A TOML syntax error names the source and the line", "[config][errors]") {
  REQUIRE_THROWS_AS(read("[contact]\nkn = 1e6\nmu = = 0.5\n"), InputError);
  REQUIRE_THROWS_WITH(read("[contact]\nkn = 1e6\nmu = = 0.5\n"), Contains("test.toml:3"));
  REQUIRE_THROWS_WITH(read("[time]\n\n\n\n\ndt = 1e-6\nsteps = 10\n[time\n"), Contains("test.toml:8"));
  REQUIRE_THROWS_WITH(read("[contact]\nkn = 1e6\nkn = 2e6\n"), Contains("test.toml:3"));  // redefinition
}

TEST_CASE("readConfigFile reads a file and names it in errors", "[config]") {
  TempDir dir;
  const std::string good = dir.file("good.toml");
  {
    std::ofstream out(good);
    out << "[time]\nsteps = 10\ndt = 2e-6\n[contact]\nmu = 0.25\n";
  }
  const RunConfig c = readConfigFile(good);
  CHECK(c.steps == 10);
  CHECK(c.model.dt == 2e-6);
  CHECK(c.model.contact.mu == 0.25);
  CHECK(c.model.contact.kn == 1e6);

  const std::string bad = dir.file("bad.toml");
  {
    std::ofstream out(bad);
    out << "[contact]\nkn2 = 1\n";
  }
  REQUIRE_THROWS_AS(readConfigFile(bad), InputError);
  REQUIRE_THROWS_WITH(readConfigFile(bad), Contains(bad) && Contains("contact.kn2"));

  const std::string syntax = dir.file("syntax.toml");
  {
    std::ofstream out(syntax);
    out << "[time]\nsteps = \n";
  }
  REQUIRE_THROWS_WITH(readConfigFile(syntax), Contains(syntax + ":2"));

  const std::string missing = dir.file("missing.toml");
  REQUIRE_THROWS_AS(readConfigFile(missing), InputError);
  REQUIRE_THROWS_WITH(readConfigFile(missing), Contains(missing));
}
