// The grain-wall contacts' collection and force sums (WallContacts.hpp): the AVX-512 collection
// against the portable one and against ContactGeometry.hpp's touchPlane and touchCylinder, bit
// for bit.
#include <catch2/catch.hpp>
#include <cstring>
#include <random>
#include <vector>

#include "triax/granular/ContactGeometry.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/PairKernels.hpp"
#include "triax/granular/detail/WallContacts.hpp"

using namespace triax;

namespace {

// One collected contact, as the batch held it (the law's outputs set to fixed test values).
struct Collected {
  std::uint32_t body, wall;
  double nx, ny, nz, overlap, vx, vy, vz, mobility, lever;
  bool operator==(const Collected& o) const { return std::memcmp(this, &o, sizeof o) == 0; }
};

struct Scene {
  std::vector<detail::KinematicRecord> kin;
  std::vector<detail::SpinRecord> spin;
  std::vector<std::uint16_t> near;
  std::vector<std::uint8_t> touches_walls;
  // A tilted, moving and turning plane, a plane no body reaches, and a tilted cylinder.
  std::vector<PlaneWall> planes{{"low", {0, 0, -4e-3}, {0.1, -0.2, 0.974679434480896}, {1e-3, -2e-3, 5e-3}, {3, -1, 2}},
                                {"far", {0, 0, 1.0}, {0, 0, -1}, {}}};
  CylinderWall cylinder{{1e-4, -2e-4, 0}, {0, 0.6, 0.8}, 4e-3};
};

// Bodies of 0.3-0.5 mm radius scattered through and beyond the walls; some that walls ignore.
Scene makeScene(std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), r(3e-4, 5e-4);
  Scene s;
  for (std::size_t i = 0; i < n; ++i) {
    const double radius = r(rng);
    s.kin.push_back({4.5e-3 * u(rng), 4.5e-3 * u(rng), 4.5e-3 * u(rng), radius, 0.1 * u(rng), 0.1 * u(rng),
                     0.1 * u(rng), 1e4 * (1.0 + u(rng))});
    s.spin.push_back({50 * u(rng), 50 * u(rng), 50 * u(rng), 0.0});
    s.touches_walls.push_back(i % 7 != 3);
    const detail::WallScreen screen{s.planes.data(), s.planes.size(), &s.cylinder};
    s.near.push_back(detail::screenWalls(screen, {s.kin[i].x, s.kin[i].y, s.kin[i].z}, radius));
  }
  return s;
}

Collected fromBatch(const detail::WallContactBatch& b, std::size_t k, std::uint32_t wall) {
  return {b.body[k], wall, b.nx[k], b.ny[k], b.nz[k], b.overlap[k], b.vx[k], b.vy[k], b.vz[k], b.mobility[k], b.lever[k]};
}

// Every contact of a block of bodies, wall by wall, through the collector; each batch's forces
// (fixed test values, not the law's) summed into the wrenches and the walls' loads.
struct Outcome {
  std::vector<Collected> contacts;
  std::vector<Wrench> wrench;
  std::vector<WallLoad> loads;
};

Outcome collectAll(const detail::WallCollector& collector, const Scene& s, std::size_t begin, std::size_t end) {
  std::vector<std::uint32_t> body(end - begin + 8), near(end - begin + 8);
  const detail::WallCandidates c{
      s.kin.data(), s.spin.data(), body.data(), near.data(),
      collector.findCandidates(s.near.data(), s.touches_walls.data(), begin, end, body.data(), near.data())};
  Outcome out{{}, std::vector<Wrench>(s.kin.size()), std::vector<WallLoad>(s.planes.size() + 1)};
  detail::WallContactBatch batch;
  const auto drain = [&](std::uint32_t wall, const Vec3& reference, const auto& collect) {
    for (std::size_t first = 0; first < c.count;) {
      first = collect(first);
      REQUIRE(batch.size <= detail::WallContactBatch::kCapacity);
      for (std::size_t k = 0; k < batch.size; ++k) {
        out.contacts.push_back(fromBatch(batch, k, wall));
        const double phase = 0.37 * static_cast<double>(out.contacts.size());
        batch.fn[k] = 1.0 + std::sin(phase), batch.ftx[k] = 0.3 * std::cos(phase);
        batch.fty[k] = -0.2 * std::sin(2 * phase), batch.ftz[k] = 0.1;
      }
      collector.applyForces(batch, s.kin.data(), out.wrench.data(), reference, out.loads[wall]);
      batch.size = 0;
    }
  };
  for (std::uint32_t w = 0; w < s.planes.size(); ++w)
    drain(w, s.planes[w].point, [&](std::size_t first) { return collector.collectPlane(c, first, s.planes[w], 1u << w, batch); });
  const auto cyl = static_cast<std::uint32_t>(s.planes.size());
  drain(cyl, s.cylinder.center, [&](std::size_t first) { return collector.collectCylinder(c, first, s.cylinder, batch); });
  return out;
}

}  // namespace

TEST_CASE("The wall collection finds exactly the contacts of touchPlane and touchCylinder, portable and AVX-512 bit for bit",
          "[contact][walls]") {
  std::mt19937_64 rng(11);
  const Scene s = makeScene(1100, rng);
  // Blocks of several sizes and offsets: tails of 0-7 candidates, batches that fill up.
  for (const auto& [begin, end] : std::vector<std::pair<std::size_t, std::size_t>>{{0, 1100}, {13, 540}, {600, 607}, {5, 5}}) {
    INFO("bodies " << begin << " to " << end);
    // The expected contacts, wall by wall in body order, from ContactGeometry.hpp.
    std::vector<Collected> expected;
    for (std::uint32_t w = 0; w <= s.planes.size(); ++w)
      for (auto i = static_cast<std::uint32_t>(begin); i < end; ++i) {
        if (!s.touches_walls[i]) continue;
        const SphereKinematics k = detail::kinematicsOf(s.kin[i], s.spin[i]);
        Touch t;
        const bool touch = w < s.planes.size() ? touchPlane(k, s.planes[w], t) : touchCylinder(k, s.cylinder, t);
        if (!touch) continue;
        const ContactInput& in = t.input;
        expected.push_back({i, w, in.normal.x, in.normal.y, in.normal.z, in.overlap, in.velocity.x, in.velocity.y,
                            in.velocity.z, s.kin[i].mobility, t.lever_i});
      }
    const Outcome portable = collectAll(detail::portableWallCollector(), s, begin, end);
    CHECK(portable.contacts == expected);
    if (end - begin > 500) {
      std::size_t on[3] = {0, 0, 0};
      for (const Collected& c : expected) ++on[c.wall];
      CHECK(on[0] > 8);   // the tilted plane and the cylinder have contacts, batches fill up
      CHECK(on[1] == 0);  // no body reaches the far plane
      CHECK(on[2] > 2 * detail::WallContactBatch::kCapacity);
    }
    if (!detail::avx512Available()) continue;
    const Outcome vector = collectAll(detail::avx512WallCollector(), s, begin, end);
    CHECK(vector.contacts == expected);
    CHECK(std::memcmp(vector.wrench.data(), portable.wrench.data(), s.kin.size() * sizeof(Wrench)) == 0);
    for (std::size_t w = 0; w < portable.loads.size(); ++w) {
      INFO("wall " << w);
      CHECK(vector.loads[w].force == portable.loads[w].force);
      CHECK(vector.loads[w].torque == portable.loads[w].torque);
      CHECK(vector.loads[w].contacts == portable.loads[w].contacts);
    }
  }
}

TEST_CASE("The walls' loads balance the forces and torques they put on the bodies", "[contact][walls]") {
  // Each contact's force acts at one point on the body and, reversed, on the wall: summed over
  // bodies and walls, forces and torques about any point cancel to round-off.
  std::mt19937_64 rng(12);
  const Scene s = makeScene(700, rng);
  for (const detail::WallCollector* collector : {&detail::portableWallCollector(), &detail::avx512WallCollector()}) {
    if (collector != &detail::portableWallCollector() && !detail::avx512Available()) continue;
    const Outcome out = collectAll(*collector, s, 0, s.kin.size());
    const Vec3 origin{1e-3, 2e-3, -3e-3};
    Vec3 force, torque;
    double scale = 0.0;
    for (std::size_t i = 0; i < s.kin.size(); ++i) {
      const Wrench& w = out.wrench[i];
      force += w.force;
      torque += cross(Vec3{s.kin[i].x, s.kin[i].y, s.kin[i].z} - origin, w.force) + w.torque;
      scale += norm(w.force);
    }
    const Vec3 references[3] = {s.planes[0].point, s.planes[1].point, s.cylinder.center};
    int contacts = 0;
    for (std::size_t w = 0; w < 3; ++w) {
      force += out.loads[w].force;
      torque += out.loads[w].torque + cross(references[w] - origin, out.loads[w].force);
      contacts += out.loads[w].contacts;
    }
    CHECK(contacts == static_cast<int>(out.contacts.size()));
    CHECK(contacts > 100);
    CHECK(norm(force) <= 1e-14 * scale);
    CHECK(norm(torque) <= 1e-14 * scale * 1e-2);  // lever arms under 1 cm
  }
}
