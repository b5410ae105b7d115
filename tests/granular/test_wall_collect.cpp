// The grain-wall contacts' collection and force sums (KernelSet.hpp) on every instruction set:
// the contacts of the reference's planeContact and cylinderContact (ReferenceContacts.hpp), to round-off,
// and the same sums as the scalar target's.
#include <catch2/catch.hpp>
#include <cstring>
#include <random>
#include <vector>

#include "../support/TestSystems.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/PairKernels.hpp"
#include "triax/granular/detail/KernelSet.hpp"

using namespace triax;

namespace {

// One collected contact, as the batch held it (the law's outputs set to fixed test values).
struct Collected {
  std::uint32_t body, wall;
  double nx, ny, nz, overlap, vx, vy, vz, mobility, lever;
  // The same contact, its values to round-off.
  bool near(const Collected& o) const {
    const double scale = 1e-13;
    auto close = [&](double a, double b, double unit) { return std::abs(a - b) <= scale * unit; };
    return body == o.body && wall == o.wall && close(nx, o.nx, 1) && close(ny, o.ny, 1) && close(nz, o.nz, 1) &&
           close(overlap, o.overlap, 1e-3) && close(vx, o.vx, 1) && close(vy, o.vy, 1) && close(vz, o.vz, 1) &&
           mobility == o.mobility && close(lever, o.lever, 1e-3);
  }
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
    s.near.push_back(test::screenWalls(screen, {s.kin[i].x, s.kin[i].y, s.kin[i].z}, radius));
  }
  return s;
}

Collected fromBatch(const detail::ContactBatch& b, std::size_t k, std::uint32_t wall) {
  return {b.body[k], wall, b.nx[k], b.ny[k], b.nz[k], b.overlap[k], b.vx[k], b.vy[k], b.vz[k], b.mobility[k], b.lever_i[k]};
}

// Every contact of a block of bodies, wall by wall, through the collector; each batch's forces
// (fixed test values, not the law's) summed into the wrenches and the walls' loads.
struct Outcome {
  std::vector<Collected> contacts;
  std::vector<Wrench> wrench;
  std::vector<WallLoad> loads;
};

Outcome collectAll(const detail::KernelSet& kernels, const Scene& s, std::size_t begin, std::size_t end) {
  std::vector<std::uint32_t> body(end - begin + 1), near(end - begin + 1);
  const detail::WallCandidates c{
      s.kin.data(), s.spin.data(), body.data(), near.data(),
      detail::findWallCandidates(s.near.data(), s.touches_walls.data(), begin, end, body.data(), near.data())};
  Outcome out{{}, std::vector<Wrench>(s.kin.size()), std::vector<WallLoad>(s.planes.size() + 1)};
  detail::ContactBatch batch;
  const auto drain = [&](std::uint32_t wall, const Vec3& reference, const auto& collect) {
    for (std::size_t first = 0; first < c.count;) {
      first = collect(first);
      REQUIRE(batch.size <= detail::ContactBatch::kCapacity);
      for (std::size_t k = 0; k < batch.size; ++k) {
        out.contacts.push_back(fromBatch(batch, k, wall));
        const double phase = 0.37 * static_cast<double>(out.contacts.size());
        batch.fn[k] = 1.0 + std::sin(phase), batch.ftx[k] = 0.3 * std::cos(phase);
        batch.fty[k] = -0.2 * std::sin(2 * phase), batch.ftz[k] = 0.1;
      }
      kernels.apply_wall_forces(batch, nullptr, s.kin.data(), out.wrench.data(), reference, out.loads[wall]);
      batch.size = 0;
    }
  };
  for (std::uint32_t w = 0; w < s.planes.size(); ++w)
    drain(w, s.planes[w].point, [&](std::size_t first) { return kernels.collect_plane(c, first, s.planes[w], 1u << w, batch, nullptr); });
  const auto cyl = static_cast<std::uint32_t>(s.planes.size());
  drain(cyl, s.cylinder.center, [&](std::size_t first) { return kernels.collect_cylinder(c, first, s.cylinder, batch, nullptr); });
  return out;
}

}  // namespace

// Each contact of `got` is the one of `expected` at its place.
bool sameContacts(const std::vector<Collected>& got, const std::vector<Collected>& expected) {
  if (got.size() != expected.size()) return false;
  for (std::size_t k = 0; k < got.size(); ++k)
    if (!got[k].near(expected[k])) return false;
  return true;
}

TEST_CASE("The wall collection of every instruction set finds exactly the reference's plane and cylinder contacts",
          "[contact][walls]") {
  std::mt19937_64 rng(11);
  const Scene s = makeScene(1100, rng);
  // Blocks of several sizes and offsets: tails of 0-7 candidates, batches that fill up.
  for (const auto& [begin, end] : std::vector<std::pair<std::size_t, std::size_t>>{{0, 1100}, {13, 540}, {600, 607}, {5, 5}}) {
    INFO("bodies " << begin << " to " << end);
    // The expected contacts, wall by wall in body order, from the reference's geometry.
    std::vector<Collected> expected;
    for (std::uint32_t w = 0; w <= s.planes.size(); ++w)
      for (auto i = static_cast<std::uint32_t>(begin); i < end; ++i) {
        if (!s.touches_walls[i]) continue;
        const reference::Side side = test::sideOf(s.kin[i], s.spin[i]);
        reference::PlainContact c;
        const bool touch = w < s.planes.size() ? reference::planeContact(side, s.planes[w], c)
                                               : reference::cylinderContact(side, s.cylinder, c);
        if (!touch) continue;
        expected.push_back({i, w, c.n.x, c.n.y, c.n.z, c.overlap, c.velocity.x, c.velocity.y, c.velocity.z,
                            s.kin[i].mobility, c.arm_i});
      }
    if (end - begin > 500) {
      std::size_t on[3] = {0, 0, 0};
      for (const Collected& c : expected) ++on[c.wall];
      CHECK(on[0] > 8);   // the tilted plane and the cylinder have contacts, batches fill up
      CHECK(on[1] == 0);  // no body reaches the far plane
      CHECK(on[2] > 2 * detail::ContactBatch::kCapacity);
    }
    const Outcome scalar = collectAll(detail::kernelSet(KernelTarget::Scalar), s, begin, end);
    for (const KernelTarget kernel : supportedKernelTargets()) {
      INFO(kernelTargetName(kernel) << " loops");
      const Outcome got = collectAll(detail::kernelSet(kernel), s, begin, end);
      CHECK(sameContacts(got.contacts, expected));
      double scale = 1e-300;
      for (const Wrench& w : scalar.wrench) scale = std::max(scale, norm(w.force));
      for (std::size_t i = 0; i < s.kin.size(); ++i) {
        CHECK(norm(got.wrench[i].force - scalar.wrench[i].force) <= 1e-13 * scale);
        CHECK(norm(got.wrench[i].torque - scalar.wrench[i].torque) <= 1e-13 * scale * 1e-3);
        CHECK(got.wrench[i].contacts == scalar.wrench[i].contacts);
      }
      for (std::size_t w = 0; w < scalar.loads.size(); ++w) {
        INFO("wall " << w);
        CHECK(norm(got.loads[w].force - scalar.loads[w].force) <= 1e-13 * (norm(scalar.loads[w].force) + 1.0));
        CHECK(norm(got.loads[w].torque - scalar.loads[w].torque) <= 1e-13 * (norm(scalar.loads[w].torque) + 1e-2));
        CHECK(got.loads[w].contacts == scalar.loads[w].contacts);
      }
    }
  }
}

TEST_CASE("The walls' loads balance the forces and torques they put on the bodies", "[contact][walls]") {
  // Each contact's force acts at one point on the body and, reversed, on the wall: summed over
  // bodies and walls, forces and torques about any point cancel to round-off.
  std::mt19937_64 rng(12);
  const Scene s = makeScene(700, rng);
  for (const KernelTarget kernel : supportedKernelTargets()) {
    INFO(kernelTargetName(kernel) << " loops");
    const Outcome out = collectAll(detail::kernelSet(kernel), s, 0, s.kin.size());    const Vec3 origin{1e-3, 2e-3, -3e-3};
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
