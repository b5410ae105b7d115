// The contact law alone (the loops' law on every instruction set) and one pair in the engine:
// no force without overlap, Newton's third law, the Coulomb cap, objectivity, and agreement
// with the reference's law (ReferenceContacts.hpp).
#include <catch2/catch.hpp>
#include <algorithm>
#include <cfenv>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../support/TestSystems.hpp"
#include "triax/granular/detail/PairKernels.hpp"
#include "triax/granular/detail/WallContacts.hpp"

using namespace triax;
using namespace triax::test;
using ContactForce = reference::PlainForce;
using ContactInput = LawInput;

namespace {

Vec3 randomVec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {scale * u(rng), scale * u(rng), scale * u(rng)};
}

// Rotation by angle about a unit axis (Rodrigues).
Vec3 rotateAbout(const Vec3& v, const Vec3& axis, double angle) {
  return std::cos(angle) * v + std::sin(angle) * cross(axis, v) + (1.0 - std::cos(angle)) * dot(axis, v) * axis;
}

}  // namespace

TEST_CASE("Hertz normal force at rest is k_n d^1.5, and spheres apart feel nothing", "[contact]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " loops");
  const ContactParams p;
  Vec3 s;
  const double d = 1e-5;
  const ContactForce f = kernelLaw(kernel, p, 1e-6, 1e-6, {{0, 0, 1}, d, {}, 0.0}, s);
  CHECK(f.normal == Approx(p.kn * d * std::sqrt(d)).epsilon(1e-15));
  CHECK(f.on_i.z == Approx(f.normal).epsilon(1e-15));

  BodyStore b;
  b.add(sphere(1, {0, 0, 0}, kRadius, {1e-3, 0, 0}, {0, 5, 0}));
  b.add(sphere(2, {2 * kRadius + 1e-9, 0, 0}, kRadius, {-1e-3, 0, 0}));
  Simulation sim(Model{}, std::move(b));
  for (std::size_t i = 0; i < 2; ++i) {
    CHECK(sim.bodies().wrench[i].force == Vec3{});
    CHECK(sim.bodies().wrench[i].torque == Vec3{});
    CHECK(sim.bodies().wrench[i].contacts == 0);
  }
}

TEST_CASE("The normal force is never attractive", "[contact]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " loops");
  const ContactParams p;
  Vec3 s{1e-7, 0, 0};
  // Separating fast at a small overlap: k_n d < g_n v_n.
  const ContactForce f = kernelLaw(kernel, p, 1e-6, 1e-6, {{0, 0, 1}, 1e-8, {0.3, 0, 10.0}, 0.0}, s);
  CHECK(f.normal == 0.0);
  CHECK(f.on_i == Vec3{});
  CHECK(s == Vec3{});  // no friction without load: |s| <= mu F_n / k_t = 0
}

TEST_CASE("Coulomb: |F_t| <= mu F_n and |s| <= mu F_n / k_t for any contact", "[contact]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " loops");
  const ContactParams p;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int sliding = 0;
  for (int k = 0; k < 10000; ++k) {
    const Vec3 n = [&] { const Vec3 v = randomVec(rng, 1.0); return (1.0 / norm(v)) * v; }();
    Vec3 s = randomVec(rng, 3e-6);
    const double d = 2e-5 * u(rng);
    const double mobility = 1e6 * u(rng);
    const ContactForce f = kernelLaw(kernel, p, 1e-6, 1e-6, {n, d, randomVec(rng, 0.05), mobility}, s);
    REQUIRE(norm(f.tangential) <= p.mu * f.normal * (1 + 1e-14));
    REQUIRE(norm(s) <= p.mu * f.normal / p.kt * (1 + 1e-14));
    REQUIRE(std::abs(dot(f.tangential, n)) <= 1e-12 * (norm(f.tangential) + 1e-30));
    if (norm(f.tangential) > p.mu * f.normal * (1 - 1e-12)) ++sliding;
  }
  CHECK(sliding > 1000);  // the cap was exercised
}

TEST_CASE("Newton's third law and the torque balance of one pair", "[contact]") {
  const KernelTarget kernel = GENERATE(from_range(availableKernels()));
  INFO(kernelName(kernel) << " contact loop");
  std::mt19937_64 rng(11);
  for (int k = 0; k < 100; ++k) {
    BodyStore b;
    const Vec3 xi = randomVec(rng, 1e-3);
    const Vec3 dir = [&] { const Vec3 v = randomVec(rng, 1.0); return (1.0 / norm(v)) * v; }();
    const double ri = 0.45e-3, rj = 0.40e-3;
    const Vec3 xj = xi + (ri + rj - 1.5e-5) * dir;
    b.add(sphere(1, xi, ri, randomVec(rng, 0.05), randomVec(rng, 100.0)));
    b.add(sphere(2, xj, rj, randomVec(rng, 0.05), randomVec(rng, 100.0)));
    Simulation sim(Model{}, std::move(b), 1, kernel);
    sim.advance(3);  // builds up a tangential displacement
    const BodyStore& s = sim.bodies();
    REQUIRE(s.wrench[0].contacts == 1);
    CHECK(s.wrench[0].force == -s.wrench[1].force);
    // Total torque about the origin vanishes: both forces act at one contact point.
    const Vec3 total = cross(s.position[0], s.wrench[0].force) + cross(s.position[1], s.wrench[1].force) + s.wrench[0].torque + s.wrench[1].torque;
    const double scale = norm(s.wrench[0].force) * 1e-3 + norm(s.wrench[0].torque);
    CHECK(norm(total) <= 1e-14 * scale);
  }
}

TEST_CASE("Frame objectivity: rotating the whole pair rotates the forces", "[contact]") {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 50; ++k) {
    const Vec3 axis = [&] { const Vec3 v = randomVec(rng, 1.0); return (1.0 / norm(v)) * v; }();
    const double angle = 3.0 * std::uniform_real_distribution<double>(0, 1)(rng);
    const Vec3 xi = randomVec(rng, 1e-3), vi = randomVec(rng, 0.02), wi = randomVec(rng, 50.0);
    const Vec3 dir = [&] { const Vec3 v = randomVec(rng, 1.0); return (1.0 / norm(v)) * v; }();
    const Vec3 xj = xi + (2 * kRadius - 1e-5) * dir, vj = randomVec(rng, 0.02), wj = randomVec(rng, 50.0);
    auto run = [&](auto R) {
      BodyStore b;
      b.add(sphere(1, R(xi), kRadius, R(vi), R(wi)));
      b.add(sphere(2, R(xj), kRadius, R(vj), R(wj)));
      Simulation sim(Model{}, std::move(b));
      sim.advance(20);
      return std::make_pair(sim.bodies().wrench[0].force, sim.bodies().wrench[0].torque);
    };
    const auto [f0, t0] = run([](const Vec3& v) { return v; });
    const auto [f1, t1] = run([&](const Vec3& v) { return rotateAbout(v, axis, angle); });
    CHECK(norm(f1 - rotateAbout(f0, axis, angle)) <= 1e-9 * norm(f0));
    CHECK(norm(t1 - rotateAbout(t0, axis, angle)) <= 1e-9 * norm(t0) + 1e-20);
  }
}

TEST_CASE("The batched law of every instruction set equals the reference's law of one contact", "[contact]") {
  // Random contacts: overlaps over three decades, sticking and sliding (s near or beyond its
  // cap), implicit and explicit dashpots; a batch size that leaves a partial vector.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const ContactParams p;
  const double dt = 1e-6;
  detail::ContactBatch start;
  std::vector<ContactInput> inputs;
  std::vector<Vec3> histories;
  for (std::size_t k = 0; k < detail::ContactBatch::kCapacity - 3; ++k) {
    const double overlap = 1e-8 * std::pow(1e3, u(rng));
    const double cap = p.mu * p.kn * std::pow(overlap, 1.5) / p.kt;
    const Vec3 direction = randomVec(rng, 1.0);
    const ContactInput in{(1.0 / norm(direction)) * direction, overlap, randomVec(rng, 0.05), k % 4 == 0 ? 0.0 : 1e4 * u(rng)};
    inputs.push_back(in);
    histories.push_back(randomVec(rng, 2.0 * cap));
    start.nx[k] = in.normal.x, start.ny[k] = in.normal.y, start.nz[k] = in.normal.z, start.overlap[k] = in.overlap;
    start.vx[k] = in.velocity.x, start.vy[k] = in.velocity.y, start.vz[k] = in.velocity.z, start.mobility[k] = in.mobility;
    start.sx[k] = histories.back().x, start.sy[k] = histories.back().y, start.sz[k] = histories.back().z;
    start.size = k + 1;
  }
  for (const KernelTarget kernel : availableKernels()) {
    INFO(kernelName(kernel) << " loops");
    detail::ContactBatch b = start;
    detail::kernelSet(kernel).contact_law(p, dt, dt, b);
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      Vec3 s = histories[k];
      const ContactForce f = referenceLaw(p, dt, dt, inputs[k], s);
      const double scale = norm(f.on_i);
      CHECK(std::abs(b.fn[k] - f.normal) <= 1e-13 * scale);
      CHECK(norm(Vec3{b.ftx[k], b.fty[k], b.ftz[k]} - f.tangential) <= 1e-13 * scale);
      CHECK(norm(Vec3{b.sx[k], b.sy[k], b.sz[k]} - s) <= 1e-13 * norm(s) + 1e-30);
    }
  }
}

TEST_CASE("The batched law reads zeros past the batch's contacts, whatever its slots held", "[contact]") {
  // Every slot a signalling NaN: were the law's last vector to read one past the last contact,
  // it would raise FE_INVALID (and a run with trapping enabled would die) and its clips would
  // branch on garbage. A partial vector on every target: sizes 1 to 9.
  const ContactParams p;
  const double dt = 1e-6;
  const double garbage = std::numeric_limits<double>::signaling_NaN();
  for (std::size_t size = 1; size <= 9; ++size)
    for (const KernelTarget kernel : availableKernels()) {
      INFO(kernelName(kernel) << " loops, " << size << " contacts");
      detail::ContactBatch b;
      for (detail::ContactBatch::Array<double>* a : {&b.nx, &b.ny, &b.nz, &b.overlap, &b.vx, &b.vy, &b.vz, &b.mobility,
                                                     &b.sx, &b.sy, &b.sz, &b.fn, &b.ftx, &b.fty, &b.ftz})
        std::fill(std::begin(a->slot), std::end(a->slot), garbage);
      for (std::size_t k = 0; k < size; ++k) {
        b.nx[k] = 0.0, b.ny[k] = 0.6, b.nz[k] = 0.8, b.overlap[k] = 1e-6 * static_cast<double>(k + 1);
        b.vx[k] = 0.01, b.vy[k] = -0.02, b.vz[k] = 0.0, b.mobility[k] = 1e4;
        b.sx[k] = b.sy[k] = b.sz[k] = 0.0;
      }
      b.size = size;
      std::feclearexcept(FE_ALL_EXCEPT);
      detail::kernelSet(kernel).contact_law(p, dt, dt, b);
      CHECK(std::fetestexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW) == 0);
      for (std::size_t k = 0; k < size; ++k) {
        Vec3 s{};
        const ContactForce f = referenceLaw(p, dt, dt, {{0.0, 0.6, 0.8}, b.overlap[k], {0.01, -0.02, 0.0}, 1e4}, s);
        CHECK(std::abs(b.fn[k] - f.normal) <= 1e-13 * f.normal);
      }
    }
}

TEST_CASE("The batched rolling law reads zeros past the batch's contacts, and is the reference's", "[contact][rolling]") {
  // As above for the rolling law and its cap (the walls' path): every slot a signalling NaN, 1 to
  // 9 contacts, some at the cap, some below it with the dashpot over it, one that does not turn.
  ContactParams p;
  p.rolling_friction = 0.2;
  p.rolling_damping = 0.3;
  const double dt = 1e-6, radius = 4.5e-4, inv_inertia = 4.3e12;
  const double garbage = std::numeric_limits<double>::signaling_NaN();
  for (std::size_t size = 1; size <= 9; ++size)
    for (const KernelTarget kernel : availableKernels()) {
      INFO(kernelName(kernel) << " loops, " << size << " contacts");
      detail::ContactBatch b;
      detail::RollingBatch r;
      for (detail::ContactBatch::Array<double>* a : {&b.nx, &b.ny, &b.nz, &b.overlap, &b.vx, &b.vy, &b.vz, &b.mobility,
                                                     &b.sx, &b.sy, &b.sz, &b.fn, &b.ftx, &b.fty, &b.ftz})
        std::fill(std::begin(a->slot), std::end(a->slot), garbage);
      for (detail::RollingBatch::Array<double>* a : {&r.wx, &r.wy, &r.wz, &r.radius, &r.inv_inertia, &r.ax, &r.ay, &r.az,
                                                     &r.mx, &r.my, &r.mz, &r.limit})
        std::fill(std::begin(a->slot), std::end(a->slot), garbage);
      std::vector<Vec3> angles;
      for (std::size_t k = 0; k < size; ++k) {
        b.nx[k] = 0.0, b.ny[k] = 0.6, b.nz[k] = 0.8, b.overlap[k] = 1e-6 * static_cast<double>(k + 1);
        b.vx[k] = 0.01, b.vy[k] = -0.02, b.vz[k] = 0.0, b.mobility[k] = 1e4;
        b.sx[k] = b.sy[k] = b.sz[k] = 0.0;
        r.wx[k] = 100.0 * static_cast<double>(k), r.wy[k] = 0.4, r.wz[k] = -0.3;  // rad/s: over the cap from k = 1
        r.radius[k] = radius, r.inv_inertia[k] = k == 4 ? 0.0 : inv_inertia;
        angles.push_back(k % 3 == 0 ? Vec3{1e-3, 0.0, 0.0} : Vec3{});  // beyond the cap
        r.ax[k] = angles.back().x, r.ay[k] = angles.back().y, r.az[k] = angles.back().z;
      }
      b.size = size;
      std::feclearexcept(FE_ALL_EXCEPT);
      detail::kernelSet(kernel).contact_law(p, dt, dt, b);
      detail::kernelSet(kernel).rolling_law(p, dt, b, r);
      CHECK(std::fetestexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW) == 0);
      for (std::size_t k = 0; k < size; ++k) {
        reference::PlainContact c;
        c.n = {0.0, 0.6, 0.8}, c.overlap = b.overlap[k], c.velocity = {0.01, -0.02, 0.0};
        c.spin = {r.wx[k], r.wy[k], r.wz[k]}, c.rolling_radius = radius;
        Vec3 s{}, theta = angles[k];
        const ContactForce f = reference::contactLaw(p, dt, c, 1e4, dt, s);
        const Vec3 m = reference::rollingTorque(p, c, f.normal, r.inv_inertia[k], dt, theta);
        const double limit = p.rolling_friction * radius * f.normal;
        INFO("contact " << k);
        CHECK(norm(Vec3{r.mx[k], r.my[k], r.mz[k]} - m) <= 1e-12 * limit);
        CHECK(norm(Vec3{r.ax[k], r.ay[k], r.az[k]} - theta) <= 1e-12 * norm(theta) + 1e-30);
        CHECK(norm(m) <= limit * (1.0 + 1e-12));
      }
    }
}

TEST_CASE("Each kernel runs the loops compiled for its own instruction set", "[contact][kernels]") {
  // Highway's names of the targets behind each of ours (the scalar one is EMU128 or SCALAR).
  const auto expected = [](KernelTarget k) -> std::vector<std::string> {
    switch (k) {
      case KernelTarget::Avx512: return {"AVX3"};
      case KernelTarget::Avx2: return {"AVX2"};
      case KernelTarget::Sse4: return {"SSE4"};
      case KernelTarget::Neon: return {"NEON"};
      case KernelTarget::Sve: return {"SVE"};
      case KernelTarget::Sve2: return {"SVE2"};
      case KernelTarget::Scalar: return {"EMU128", "SCALAR"};
      case KernelTarget::Auto: break;
    }
    return {};
  };
  for (const KernelTarget k : availableKernels()) {
    INFO(kernelName(k));
    const detail::KernelSet& set = detail::kernelSet(k);
    CHECK(set.target == k);
    const std::vector<std::string> names = expected(k);
    CHECK(std::find(names.begin(), names.end(), std::string(set.compiled_for)) != names.end());
  }
}
