// The membrane against analytic results: the tension of a stretched lattice, the pressure on a
// closed surface, the load a membrane puts on a rigid core, and the loads on the platens.
#include <catch2/catch.hpp>
#include <map>
#include <numbers>
#include <random>

#include "../support/TestSystems.hpp"
#include "triax/granular/Membrane.hpp"

using namespace triax;
using namespace triax::test;

namespace {

// A flat equilateral patch in the xy plane: `rows` rows of `cols` nodes a apart, odd rows
// shifted right by a/2; triangles counterclockwise seen from +z.
struct FlatPatch {
  std::vector<Vec3> x;
  std::vector<Triangle> triangles;
  int rows, cols;
  std::uint32_t node(int r, int k) const { return static_cast<std::uint32_t>(r * cols + k); }
};

FlatPatch flatPatch(int rows, int cols, double a) {
  FlatPatch p{{}, {}, rows, cols};
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < cols; ++k) p.x.push_back({(k + 0.5 * (r % 2)) * a, r * a * std::sqrt(3.0) / 2.0, 0.0});
  for (int r = 0; r + 1 < rows; ++r)
    for (int k = 0; k + 1 < cols; ++k) {
      const int up = r % 2, down = 1 - r % 2;
      p.triangles.push_back({p.node(r, k), p.node(r, k + 1), p.node(r + 1, k + up)});
      p.triangles.push_back({p.node(r, k + down), p.node(r + 1, k + 1), p.node(r + 1, k)});
    }
  return p;
}

std::vector<std::int64_t> iota(std::size_t n) {
  std::vector<std::int64_t> ids(n);
  for (std::size_t k = 0; k < n; ++k) ids[k] = static_cast<std::int64_t>(k);
  return ids;
}

// A closed surface: an octahedron subdivided `levels` times, projected on the unit
// sphere and then deformed at random; counterclockwise seen from outside.
void closedSurface(int levels, std::mt19937_64& rng, std::vector<Vec3>& x, std::vector<Triangle>& tris) {
  x = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  tris = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto middle = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto [it, added] = mid.try_emplace(key, static_cast<std::uint32_t>(x.size()));
      if (added) x.push_back(0.5 * (x[a] + x[b]));
      return it->second;
    };
    std::vector<Triangle> finer;
    for (const auto& t : tris) {
      const std::uint32_t ab = middle(t[0], t[1]), bc = middle(t[1], t[2]), ca = middle(t[2], t[0]);
      finer.push_back({t[0], ab, ca});
      finer.push_back({ab, t[1], bc});
      finer.push_back({ca, bc, t[2]});
      finer.push_back({ab, bc, ca});
    }
    tris = std::move(finer);
  }
  std::uniform_real_distribution<double> bump(0.7, 1.3);
  for (auto& p : x) p = (bump(rng) / norm(p)) * p;
}

}  // namespace

TEST_CASE("A stretched flat lattice carries sqrt(3) k_s per unit length whatever the stretch", "[membrane]") {
  const double a = 5e-4;
  const double stretch = GENERATE(1.0, 1.7, 3.2);
  const double rest = GENERATE(0.0, 2e-4);
  MembraneParams params;
  params.pressure = 0.0;
  params.rest_length = rest;
  FlatPatch p = flatPatch(12, 16, a);
  for (auto& x : p.x) x = stretch * x;
  const Membrane m(params, iota(p.x.size()), p.triangles);
  std::vector<Vec3> f(p.x.size());
  m.calcForces(p.x, {}, f);
  // A spring of length L carries k_s (L - L0): the lattice's tension is sqrt(3) k_s (1 - L0 / L).
  const double expected = std::sqrt(3.0) * params.spring_stiffness * (1.0 - rest / (stretch * a));
  INFO("stretch " << stretch << ", rest length " << rest);

  // Inside, every node is in equilibrium.
  for (int r = 1; r + 1 < p.rows; ++r)
    for (int k = 1; k + 1 < p.cols; ++k) REQUIRE(norm(f[p.node(r, k)]) < 1e-12 * params.spring_stiffness * a);
  // The top row is pulled down by the tension across it: per unit length, sqrt(3) k_s.
  double fy = 0.0;
  for (int k = 2; k + 2 < p.cols; ++k) fy += f[p.node(p.rows - 1, k)].y;
  const double top_length = (p.cols - 4) * stretch * a;
  CHECK(-fy / top_length == Approx(expected).epsilon(1e-12));
  // The jagged right edge is pulled left by the same tension per unit height (an even number of rows).
  double fx = 0.0;
  for (int r = 2; r + 2 < p.rows; ++r) fx += f[p.node(r, p.cols - 1)].x;
  const double edge_height = (p.rows - 4) * stretch * a * std::sqrt(3.0) / 2.0;
  CHECK(-fx / edge_height == Approx(expected).epsilon(1e-12));
}

TEST_CASE("Pressure on a closed triangulated surface has no net force or torque", "[membrane]") {
  std::mt19937_64 rng(11);
  std::vector<Vec3> x;
  std::vector<Triangle> tris;
  closedSurface(3, rng, x, tris);
  MembraneParams params;  // springs too: they are central, so they add nothing net either
  const Membrane m(params, iota(x.size()), tris);
  std::vector<Vec3> f(x.size());
  m.calcForces(x, {}, f, 2);
  Vec3 total, torque;
  double scale = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    total += f[k];
    torque += cross(x[k], f[k]);
    scale += norm(f[k]);
  }
  CHECK(norm(total) < 1e-13 * scale);
  CHECK(norm(torque) < 1e-13 * scale);
  // The pressure's virial: sum x . F = -3 sigma_c V (V from the divergence theorem, pressure only).
  params.spring_stiffness = 1e-300;
  const Membrane pressure_only(params, iota(x.size()), tris);
  pressure_only.calcForces(x, {}, f);
  double virial = 0.0, volume = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) virial += dot(x[k], f[k]);
  for (const auto& t : tris) volume += dot(x[t[0]], cross(x[t[1]], x[t[2]])) / 6.0;
  CHECK(volume > 0.0);  // counterclockwise from outside
  CHECK(virial == Approx(-3.0 * params.pressure * volume).epsilon(1e-12));
}

TEST_CASE("The cylindrical lattice: counts, spacing, outward triangles", "[membrane]") {
  const MembraneParams params;
  const CylindricalMembrane c = makeCylindricalMembrane(params, 11e-3, 0.0, 46e-3, 0.0, 0.0, 1000, 0);
  // round(2 pi (11 mm + 0.5 mm) / 0.5 mm) = round(144.51) = 145 nodes a ring, chord
  // 2 R sin(pi / 145) = 0.49830 mm; round(46 mm / (0.49830 mm sqrt(3) / 2)) = round(106.60) = 107 gaps.
  const std::size_t m = 145, rings = 108;
  CHECK(c.nodes_per_ring == static_cast<int>(m));
  CHECK(c.rings == static_cast<int>(rings));
  CHECK(c.membrane.nodeCount() == m * rings);
  CHECK(c.membrane.triangles().size() == 2 * m * (rings - 1));
  CHECK(c.membrane.springCount() == m * rings + 2 * m * (rings - 1));  // around, and two up per node
  CHECK(c.nodes.front().id == 1000);
  CHECK(c.nodes.back().position.z == 46e-3);
  for (std::size_t k = 0; k < c.membrane.nodeCount(); ++k) {
    CHECK(std::hypot(c.nodes[k].position.x, c.nodes[k].position.y) == Approx(11.5e-3).epsilon(1e-14));
    CHECK(c.membrane.neighbours(k).size() == (k < m || k >= m * (rings - 1) ? 4u : 6u));
    for (const std::uint32_t j : c.membrane.neighbours(k))
      CHECK(norm(c.nodes[j].position - c.nodes[k].position) == Approx(5e-4).epsilon(0.01));
  }
  for (const auto& t : c.membrane.triangles()) {
    const Vec3 &a = c.nodes[t[0]].position, &b = c.nodes[t[1]].position, &d = c.nodes[t[2]].position;
    const Vec3 centre = (1.0 / 3.0) * (a + b + d);
    CHECK(dot(cross(b - a, d - a), Vec3{centre.x, centre.y, 0.0}) > 0.0);
  }
}

TEST_CASE("Platens carry the end rings: they move with the plane and their load goes to it", "[membrane]") {
  MembraneParams params;
  params.pressure = 0.0;  // the springs' pull is exact; the pressure's axial share depends on the chords
  const double height = 8e-3;
  const CarriedMembrane setup = carriedMembrane(params, height);
  const CylindricalMembrane& c = setup.lattice;
  const std::vector<int>& carried = setup.carried_by;
  const int m = c.nodes_per_ring;
  Model model;
  model.planes = {{"bottom", {0, 0, 0}, {0, 0, 1}, {}}, {"top", {0, 0, height}, {0, 0, -1}, {0, 0, -0.5}}};
  Simulation sim(model, setup.bodies);
  sim.setMembrane(c.membrane, carried);
  // Each top node hangs on two springs to the ring below, each pulling k_s dz down.
  const double dz = height / (c.rings - 1);
  CHECK(sim.planeLoads()[1].force.z == Approx(-2.0 * m * params.spring_stiffness * dz).epsilon(1e-12));
  CHECK(sim.planeLoads()[0].force.z == Approx(2.0 * m * params.spring_stiffness * dz).epsilon(1e-12));
  CHECK(std::abs(sim.planeLoads()[1].force.x) < 1e-12);
  const std::size_t builds = sim.neighborList().builds();
  // 1.5 mm: the top ring changes cells, so the bodies are re-sorted on the way; the ring is on
  // its plane after every step, rebuilding ones included.
  double worst = 0.0;
  for (int step = 0; step < 3000; ++step) {
    sim.advance(1);
    const auto& index = sim.membraneNodeIndex();
    for (std::size_t k = 0; k < c.nodes.size(); ++k)
      if (carried[k] == 1)
        worst = std::max(worst, std::abs(sim.bodies().position[index[k]].z - sim.planes()[1].point.z));
  }
  REQUIRE(sim.neighborList().builds() > builds);
  const auto& index = sim.membraneNodeIndex();
  for (std::size_t k = 0; k < c.nodes.size(); ++k) REQUIRE(sim.bodies().id[index[k]] == c.membrane.nodeIds()[k]);
  CHECK(worst <= 1e-15);
  CHECK(sim.planes()[1].point.z == Approx(height - 3000 * 1e-6 * 0.5).epsilon(1e-12));
}

TEST_CASE("A membrane around a rigid core presses it with (sigma_c + sqrt(3) k_s / R) per area", "[membrane]") {
  // The membrane on a cylinder of radius 5 mm, its end rings held in place, resting on a core of
  // fixed grains: one ring of grains at the height of each membrane ring, so the pattern repeats
  // from ring to ring and a band of whole rings stands for exactly its length. The core grains
  // are small (0.2 mm) so that the membrane stays close to a smooth cylinder.
  const double rg = 0.2e-3, sample_radius = 4.5e-3, length = 12e-3;
  MembraneParams params;
  const CylindricalMembrane c = makeCylindricalMembrane(params, sample_radius, 0.0, length, 0.0, 0.0, 1000000, 0);
  const double ring_gap = length / (c.rings - 1);
  const double core_radius = sample_radius - rg;
  const int per_ring = static_cast<int>(std::floor(std::numbers::pi / std::asin(rg / core_radius)));
  BodyStore b;
  for (int r = 0; r < c.rings; ++r)
    for (int k = 0; k < per_ring; ++k) {
      const double angle = 2.0 * std::numbers::pi * (k + 0.5 * (r % 2)) / per_ring;
      SphereSpec s = sphere(static_cast<std::int64_t>(b.size()),
                            {core_radius * std::cos(angle), core_radius * std::sin(angle), r * ring_gap}, rg);
      s.fixed = true;
      b.add(s);
    }
  for (std::size_t k = 0; k < c.nodes.size(); ++k) {
    SphereSpec s = c.nodes[k];
    const int ring = static_cast<int>(k) / c.nodes_per_ring;
    s.fixed = ring == 0 || ring == c.rings - 1;  // the ends held in place
    b.add(s);
  }
  Simulation sim(Model{}, std::move(b), 2);
  sim.setMembrane(c.membrane, std::vector<int>(c.nodes.size(), -1));
  sim.advance(20000);
  CHECK(sim.calcKineticEnergy() < 1e-12);  // at rest: every node rests on grains

  // Away from the ends: an even number of whole rings (the pattern repeats every two rings).
  const int first_ring = 4, last_ring = c.rings - 1 - 4 - (c.rings - 9) % 2;
  const double z_low = (first_ring - 0.5) * ring_gap, z_high = (last_ring + 0.5) * ring_gap;
  const auto& body = sim.bodies();
  double radial = 0.0, node_rho = 0.0;
  int nodes_in_band = 0;
  for (std::size_t i = 0; i < body.size(); ++i) {
    const Vec3& x = body.position[i];
    const double rho = std::hypot(x.x, x.y);
    if (x.z < z_low || x.z > z_high) continue;
    if (body.id[i] < 1000000) {
      radial -= (x.x * body.wrench[i].force.x + x.y * body.wrench[i].force.y) / rho;
    } else {
      node_rho += rho;
      ++nodes_in_band;
    }
  }
  REQUIRE(nodes_in_band == (last_ring - first_ring + 1) * c.nodes_per_ring);
  const double R = node_rho / nodes_in_band;  // the membrane's radius: its node centres
  const double area = 2.0 * std::numbers::pi * R * (z_high - z_low);
  const double expected = (params.pressure + std::sqrt(3.0) * params.spring_stiffness / R) * area;
  INFO("membrane radius " << R << " m, radial force " << radial << " N, expected " << expected << " N");
  CHECK(radial == Approx(expected).epsilon(0.02));
}

TEST_CASE("Grains outside the membrane are counted", "[membrane]") {
  MembraneParams params;
  const CylindricalMembrane c = makeCylindricalMembrane(params, 5e-3, 0.0, 10e-3, 1e-3, -2e-3, 100, 0);
  BodyStore b;
  b.add(sphere(0, {1e-3 + 4.4e-3, -2e-3, 5e-3}, kRadius));              // inside, touching the nodes
  b.add(sphere(1, {1e-3, -2e-3 - 4.0e-3, 1e-3}, kRadius));              // inside
  b.add(sphere(2, {1e-3 - 5.6e-3 * std::cos(0.3), -2e-3 + 5.6e-3 * std::sin(0.3), 7e-3}, kRadius));  // out
  b.add(sphere(3, {1e-3, -2e-3, 10.5e-3}, kRadius));                   // above the top ring
  std::vector<std::size_t> node_index;
  for (const auto& s : c.nodes) {
    node_index.push_back(b.size());
    b.add(s);
  }
  const std::vector<std::size_t> first_two{0, 1}, all{0, 1, 2, 3};
  CHECK(countGrainsOutside(c.membrane, b, first_two, node_index, 1e-3, -2e-3) == 0);
  CHECK(countGrainsOutside(c.membrane, b, all, node_index, 1e-3, -2e-3) == 2);
  CHECK(countGrainsOutside(c.membrane, b, all, node_index, 1e-3, -2e-3, 2) == 2);
}

TEST_CASE("A grain under a tilted platen, above the ring's height on the low side, is inside", "[membrane]") {
  // The membrane sheared so its top ring follows a platen tilted by 0.3 rad about y: the ring is
  // at 10 mm + x tan(0.3), 8.45 mm on the low side. A grain near the axis just under the platen's
  // centre lies in (angle, height) above the low side's ring, where no node is near: its nearest
  // node is the ring's, 4.8 mm farther out. Found in a test run to 20 %: a search of the 3 x 3
  // bins around it found no node and counted it as escaped.
  MembraneParams params;
  const double height = 10e-3, tilt = std::tan(0.3);
  const CylindricalMembrane c = makeCylindricalMembrane(params, 5e-3, 0.0, height, 0.0, 0.0, 100, 0);
  BodyStore b;
  b.add(sphere(0, {-0.2e-3, 0.0, height - 0.2e-3 * tilt - kRadius}, kRadius));  // under the platen, inside
  b.add(sphere(1, {-6.0e-3, 0.0, 5e-3}, kRadius));                             // out, on the low side
  std::vector<std::size_t> node_index;
  for (SphereSpec s : c.nodes) {
    s.position.z += s.position.x * tilt * s.position.z / height;
    node_index.push_back(b.size());
    b.add(s);
  }
  const std::vector<std::size_t> under{0}, both{0, 1};
  CHECK(countGrainsOutside(c.membrane, b, under, node_index, 0.0, 0.0) == 0);
  CHECK(countGrainsOutside(c.membrane, b, both, node_index, 0.0, 0.0) == 1);
}

TEST_CASE("The membrane's dashpots: a damped oscillator, and no drag on a rigid motion", "[membrane]") {
  // One free node tied to two fixed ones by zero-rest-length springs: the force on it is
  // -2 k_s (x - mid) - 2 c v, a damped oscillator of omega0^2 = 2 k_s / m and decay rate c / m.
  MembraneParams params;
  params.pressure = 0.0;
  params.damping = 2e-5;  // well under critical, so that it swings (the default is overdamped)
  const double a = 5e-4;
  BodyStore b;
  for (int k = 0; k < 3; ++k) {
    SphereSpec s;
    s.id = k;
    s.position = k == 0 ? Vec3{0, 0, 0} : k == 1 ? Vec3{a, 0, 0} : Vec3{0.5 * a, 0.2 * a, 0};
    s.radius = 0.5 * params.node_diameter;
    s.density = params.node_density;
    s.rotates = false;
    s.group = 0;
    s.fixed = k < 2;
    b.add(s);
  }
  const double m = b.mass[2];
  Simulation sim(Model{}, std::move(b), 1);
  sim.setMembrane(Membrane(params, {0, 1, 2}, {Triangle{0, 1, 2}}), {-1, -1, -1});
  const double omega0 = std::sqrt(2 * params.spring_stiffness / m), rate = params.damping / m;
  const double omega = std::sqrt(omega0 * omega0 - rate * rate);
  // Peaks of y(t) = A exp(-rate t) cos(omega t): every 2 pi / omega, each exp(-rate 2 pi / omega) of the last.
  std::vector<std::pair<double, double>> peaks;
  double before = 0.2 * a, now = 0.2 * a;
  for (int n = 0; n < 6000; ++n) {
    sim.advance(1);
    const double after = sim.bodies().position[sim.membraneNodeIndex()[2]].y;
    if (now > before && now > after) peaks.emplace_back(sim.time() - 1e-6, now);
    before = now;
    now = after;
  }
  REQUIRE(peaks.size() >= 3);
  const double period = (peaks.back().first - peaks.front().first) / static_cast<double>(peaks.size() - 1);
  CHECK(period == Approx(2 * std::numbers::pi / omega).epsilon(5e-3));
  const double decay = std::log(peaks.front().second / peaks.back().second) / (peaks.back().first - peaks.front().first);
  CHECK(decay == Approx(rate).epsilon(2e-2));

  // A uniformly moving membrane feels no dashpot: its three nodes keep their speed
  MembraneParams stiff;
  stiff.pressure = 0.0;
  stiff.damping = 1e-2;
  const std::vector<Vec3> x{{0, 0, 0}, {a, 0, 0}, {0.5 * a, 0.8 * a, 0}};
  const std::vector<Vec3> v(3, Vec3{0.3, -0.2, 0.1});
  std::vector<Vec3> with(3), without(3);
  const Membrane tri(stiff, {0, 1, 2}, {Triangle{0, 1, 2}});
  tri.calcForces(x, v, with);
  tri.calcForces(x, {}, without);
  // (to round-off: the springs and dashpots are summed as k_s x + c v per node)
  for (int k = 0; k < 3; ++k) CHECK(norm(with[k] - without[k]) <= 1e-13 * norm(without[k]));
}
