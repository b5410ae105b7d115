// The kernels write inside the arrays they are given, on every target this CPU runs, for every
// count of contacts about a batch's bounds. This binary's kernels are built with guard values
// after each of a batch's arrays (TRIAX_BATCH_GUARD_SLOTS): the pair loop checks them after every
// flush, these tests after every collection and law; the caller's arrays carry guard values on
// both sides of the range a kernel is given. The contacts are chains of bodies whose touching
// pairs number 0 to 2 x capacity + 1 (all touching, none, alternating, every third), and each
// result is the reference's (ReferenceContacts.hpp) to round-off.
#include <catch2/catch.hpp>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "triax/granular/ReferenceContacts.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/KernelSet.hpp"

using namespace triax;

static_assert(TRIAX_BATCH_GUARD_SLOTS > 0, "this test needs the guarded layout of the batch");

namespace {

constexpr std::size_t kCapacity = detail::ContactBatch::kCapacity;
constexpr std::size_t kGuard = 9;  // guard elements on each side of a caller's array

// An array of n elements with kGuard guard elements before and after, all of them `guard`.
template <class T>
struct Guarded {
  std::vector<T> all;
  T guard;
  Guarded(std::size_t n, const T& g) : all(n + 2 * kGuard, g), guard(g) {}
  T* data() { return all.data() + kGuard; }
  T& operator[](std::size_t k) { return all[kGuard + k]; }
  const T& operator[](std::size_t k) const { return all[kGuard + k]; }
  std::size_t size() const { return all.size() - 2 * kGuard; }
  // Whether the guards are as set (compared byte for byte: a guard may be a NaN).
  bool intact() const {
    for (std::size_t k = 0; k < all.size(); ++k)
      if ((k < kGuard || k >= all.size() - kGuard) && std::memcmp(&all[k], &guard, sizeof(T)) != 0) return false;
    return true;
  }
};

// The kernels and the reference round apart (fused multiply-adds, their own square roots): an
// overlap of 1e-7 m between centres 0.1 m from the origin holds about 12 digits.
constexpr double kRoundOff = 1e-10;

const double kGuardValue = std::numeric_limits<double>::quiet_NaN();

// Which entries of a chain touch.
const std::vector<std::pair<const char*, std::function<bool(std::size_t)>>> kPatterns{
    {"all touching", [](std::size_t) { return true; }},
    {"none touching", [](std::size_t) { return false; }},
    {"alternating", [](std::size_t e) { return e % 2 == 0; }},
    {"every third", [](std::size_t e) { return e % 3 == 1; }}};

bool close(const Vec3& a, const Vec3& b, double tolerance) { return norm(a - b) <= tolerance; }

reference::Side sideOf(const detail::KinematicRecord& k, const detail::SpinRecord& s) {
  return {{k.x, k.y, k.z}, {k.vx, k.vy, k.vz}, {s.wx, s.wy, s.wz}, k.radius};
}

// Bodies 0..n in a row along x, the pair (e, e + 1) touching where touches(e), moving and
// spinning at random; their records and wrenches with guard records on both sides.
struct Chain {
  Guarded<detail::KinematicRecord> kin;
  Guarded<detail::SpinRecord> spin;
  Guarded<Wrench> wrench;
  Chain(std::size_t bodies, const std::function<bool(std::size_t)>& touches, std::mt19937_64& rng)
      : kin(bodies, {kGuardValue, kGuardValue, kGuardValue, kGuardValue, kGuardValue, kGuardValue, kGuardValue,
                     kGuardValue}),
        spin(bodies, {kGuardValue, kGuardValue, kGuardValue, kGuardValue}),
        wrench(bodies, Wrench{{12345.0, 0, 0}, {}, 0}) {
    std::uniform_real_distribution<double> u(-1.0, 1.0), r(4e-4, 5e-4), overlap(1e-7, 2e-5);
    double x = 0.0;
    for (std::size_t k = 0; k < bodies; ++k) {
      const double radius = r(rng);
      if (k > 0) {
        const double reach = kin[k - 1].radius + radius;
        x += touches(k - 1) ? reach - overlap(rng) : reach + 1e-5 * (1.5 + u(rng));
      }
      kin[k] = {x, 2e-6 * u(rng), 2e-6 * u(rng), radius, 0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng), 1e4 * (1.5 + u(rng))};
      spin[k] = {80 * u(rng), 80 * u(rng), 80 * u(rng), 1e9};
      wrench[k] = {};
    }
  }
};

// The chain's entries (e, e + 1) as a neighbour list's owners and partners (indices into the
// chain's guarded records), with guard entries on both sides: the next range's, another
// thread's, which the loops must neither take as their own nor write.
struct ChainEntries {
  Guarded<std::uint32_t> owner, partner;
  explicit ChainEntries(std::size_t entries) : owner(entries, 0), partner(entries, 1) {
    for (std::size_t e = 0; e < entries; ++e)
      owner[e] = static_cast<std::uint32_t>(kGuard + e), partner[e] = static_cast<std::uint32_t>(kGuard + e + 1);
  }
};

// The reference's contact on each entry (e, e + 1), in entry order, into wrenches and histories
// (s tangential, a rolling, where the law rolls).
void referencePairs(const ContactParams& p, double dt, const Chain& chain, std::size_t entries,
                    std::vector<Wrench>& wrench, std::vector<Vec3>& s, std::vector<Vec3>& a) {
  const auto& kin = chain.kin;
  const auto& spin = chain.spin;
  for (std::size_t e = 0; e < entries; ++e) {
    reference::PlainContact c;
    if (!reference::sphereContact(sideOf(kin[e], spin[e]), sideOf(kin[e + 1], spin[e + 1]), c)) {
      s[e] = a[e] = {};
      continue;
    }
    const reference::PlainForce f = reference::contactLaw(p, dt, c, kin[e].mobility + kin[e + 1].mobility, dt, s[e]);
    // docs/model.md: the force on i at the contact point, the torque -arm n x F_t on each side.
    wrench[e].force = wrench[e].force + f.on_i;
    wrench[e].torque = wrench[e].torque - c.arm_i * cross(c.n, f.tangential);
    wrench[e].contacts += 1;
    wrench[e + 1].force = wrench[e + 1].force - f.on_i;
    wrench[e + 1].torque = wrench[e + 1].torque - c.arm_j * cross(c.n, f.tangential);
    wrench[e + 1].contacts += 1;
    if (!p.rolls()) continue;
    const Vec3 m = reference::rollingTorque(p, c, f.normal, spin[e].inv_inertia + spin[e + 1].inv_inertia, dt, a[e]);
    wrench[e].torque = wrench[e].torque + m;
    wrench[e + 1].torque = wrench[e + 1].torque - m;
  }
}

// f(kernels, chain, list, entries, touches) for every target this CPU runs, every pattern and
// every entry count from 0 to 2 x capacity + 1: a chain of entries + 1 bodies and its entries.
template <class F>
void forEveryChain(std::mt19937_64& rng, const F& f) {
  for (const KernelTarget kernel : supportedKernelTargets()) {
    const detail::KernelSet& kernels = detail::kernelSet(kernel);
    for (const auto& [pattern, touches] : kPatterns)
      for (std::size_t entries = 0; entries <= 2 * kCapacity + 1; ++entries) {
        INFO(kernelTargetName(kernel) << " kernel, " << entries << " entries, " << pattern);
        Chain chain(entries + 1, touches, rng);
        ChainEntries list(entries);
        f(kernels, chain, list, entries, touches);
      }
  }
}

}  // namespace

TEST_CASE("The pair loop writes inside its batch and its range for every count of touching pairs", "[bounds]") {
  ContactParams p;
  p.rolling_friction = GENERATE(0.0, 0.3);
  p.rolling_damping = 0.3;
  const double dt = 1e-6;
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  forEveryChain(rng, [&](const detail::KernelSet& kernels, Chain& chain, ChainEntries& list, std::size_t entries, const auto&) {
    INFO("rolling friction " << p.rolling_friction);
    Guarded<double> sx(entries, kGuardValue), sy(entries, kGuardValue), sz(entries, kGuardValue);
    Guarded<double> ax(entries, kGuardValue), ay(entries, kGuardValue), az(entries, kGuardValue);
    std::vector<Vec3> s(entries), a(entries);
    for (std::size_t e = 0; e < entries; ++e) {
      s[e] = {1e-8 * u(rng), 1e-8 * u(rng), 1e-8 * u(rng)};
      a[e] = {1e-4 * u(rng), 1e-4 * u(rng), 1e-4 * u(rng)};
      sx[e] = s[e].x, sy[e] = s[e].y, sz[e] = s[e].z;
      ax[e] = a[e].x, ay[e] = a[e].y, az[e] = a[e].z;
    }
    const std::vector<Vec3> a0 = a;
    std::vector<Wrench> expected(entries + 1);
    referencePairs(p, dt, chain, entries, expected, s, a);

    // The range starts kGuard entries into the arrays, as a slab's does.
    const detail::PairContext context{p, dt, dt, chain.kin.all.data(), chain.spin.all.data(), chain.wrench.all.data(), 0};
    const detail::PairRange range{list.owner.all.data(), list.partner.all.data(), sx.all.data(), sy.all.data(),
                                  sz.all.data(),         kGuard,                  kGuard + entries, ax.all.data(),
                                  ay.all.data(),         az.all.data()};
    REQUIRE_NOTHROW(kernels.pair_forces(context, range));  // the flushes check the batch's guards
    REQUIRE(sx.intact());
    REQUIRE(sy.intact());
    REQUIRE(sz.intact());
    REQUIRE(ax.intact());
    REQUIRE(ay.intact());
    REQUIRE(az.intact());
    REQUIRE(chain.wrench.intact());
    REQUIRE(chain.kin.intact());
    double scale = 1e-30;
    for (const Wrench& w : expected) scale = std::max(scale, norm(w.force));
    for (std::size_t k = 0; k <= entries; ++k) {
      INFO("body " << k);
      REQUIRE(chain.wrench[k].contacts == expected[k].contacts);
      REQUIRE(close(chain.wrench[k].force, expected[k].force, kRoundOff * scale));
      REQUIRE(close(chain.wrench[k].torque, expected[k].torque, kRoundOff * scale * 1e-3));
    }
    for (std::size_t e = 0; e < entries; ++e) {
      INFO("entry " << e);
      REQUIRE(close({sx[e], sy[e], sz[e]}, s[e], kRoundOff * norm(s[e]) + 1e-30));
      // Without rolling resistance the angles are not touched.
      const Vec3 angle = p.rolls() ? a[e] : a0[e];
      REQUIRE(close({ax[e], ay[e], az[e]}, angle, kRoundOff * norm(angle) + 1e-30));
    }
  });
}

TEST_CASE("The overlap loop writes the overlaps of its range and nothing past them", "[bounds]") {
  std::mt19937_64 rng(31);
  forEveryChain(rng, [&](const detail::KernelSet& kernels, Chain& chain, ChainEntries& list, std::size_t entries,
                         const auto& touches) {
    Guarded<double> overlap(entries, kGuardValue);
    const detail::PairContext context{{}, 1e-6, 1e-6, chain.kin.all.data(), chain.spin.all.data(), chain.wrench.all.data(), 0};
    const detail::PairRange range{list.owner.all.data(), list.partner.all.data(), nullptr, nullptr, nullptr, kGuard,
                                  kGuard + entries};
    kernels.pair_overlaps(context, range, overlap.data());
    REQUIRE(overlap.intact());
    for (std::size_t e = 0; e < entries; ++e) {
      reference::PlainContact c;
      const bool touching =
          reference::sphereContact(sideOf(chain.kin[e], chain.spin[e]), sideOf(chain.kin[e + 1], chain.spin[e + 1]), c);
      INFO("entry " << e);
      REQUIRE(touching == touches(e));
      REQUIRE(overlap[e] == Approx(touching ? c.overlap : 0.0).margin(1e-18));
    }
  });
}

TEST_CASE("The wall collectors and the wall forces write inside the batch for every count of contacts", "[bounds]") {
  ContactParams p;
  p.rolling_friction = GENERATE(0.0, 0.3);
  p.rolling_damping = 0.3;
  INFO("rolling friction " << p.rolling_friction);
  const double dt = 1e-6;
  std::mt19937_64 rng(37);
  std::uniform_real_distribution<double> u(-1.0, 1.0), r(4e-4, 5e-4), overlap(1e-7, 2e-5);
  const PlaneWall floor{"floor", {0, 0, 0}, {0, 0, 1}, {1e-3, 0, -2e-3}, {0, 0, 3}};
  const CylinderWall cylinder{{0, 0, 0}, {0, 0, 1}, 4e-3};
  for (const KernelTarget kernel : supportedKernelTargets()) {
    const detail::KernelSet& kernels = detail::kernelSet(kernel);
    for (const bool on_cylinder : {false, true})
      for (const auto& [pattern, touches] : kPatterns)
        for (std::size_t n = 0; n <= 2 * kCapacity + 1; ++n) {
          INFO(kernelTargetName(kernel) << " kernel, " << n << " candidates, " << pattern
                                        << (on_cylinder ? ", cylinder" : ", plane"));
          // Candidate k touches the wall where touches(k), else stands just clear of it.
          Guarded<detail::KinematicRecord> kin(n, {});
          Guarded<detail::SpinRecord> spin(n, {});
          Guarded<Wrench> wrench(n, Wrench{{12345.0, 0, 0}, {}, 0});
          std::vector<std::uint32_t> body(n + 1), near(n + 1, on_cylinder ? detail::kCylinderBit : 1u);
          for (std::size_t k = 0; k < n; ++k) {
            const double radius = r(rng), gap = touches(k) ? -overlap(rng) : 1e-6 * (2 + u(rng));
            const double angle = 0.1 * static_cast<double>(k);
            const double rho = cylinder.radius - radius - gap;
            kin[k] = on_cylinder ? detail::KinematicRecord{rho * std::cos(angle), rho * std::sin(angle), 1e-3 * u(rng), radius,
                                                           0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng), 1e4 * (1.5 + u(rng))}
                                 : detail::KinematicRecord{1e-3 * u(rng), 1e-3 * u(rng), radius + gap, radius,
                                                           0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng), 1e4 * (1.5 + u(rng))};
            spin[k] = {80 * u(rng), 80 * u(rng), 80 * u(rng), 1e9};
            wrench[k] = {};
            body[k] = static_cast<std::uint32_t>(k);
          }
          const detail::WallCandidates candidates{kin.data(), spin.data(), body.data(), near.data(), n};
          detail::ContactBatch batch;
          detail::RollingBatch rolling_batch;
          detail::RollingBatch* rolling = p.rolls() ? &rolling_batch : nullptr;
          WallLoad load;
          std::size_t collected = 0, passes = 0;
          for (std::size_t first = 0; first < n; ++passes) {
            first = on_cylinder ? kernels.collect_cylinder(candidates, first, cylinder, batch, rolling)
                                : kernels.collect_plane(candidates, first, floor, 1u, batch, rolling);
            REQUIRE(batch.size <= kCapacity);
            REQUIRE_NOTHROW(batch.checkGuards());
            REQUIRE_NOTHROW(rolling_batch.checkGuards());
            for (std::size_t k = 0; k < batch.size; ++k) batch.sx[k] = batch.sy[k] = batch.sz[k] = 0.0;
            if (rolling)
              for (std::size_t k = 0; k < batch.size; ++k) rolling->ax[k] = rolling->ay[k] = rolling->az[k] = 0.0;
            kernels.contact_law(p, dt, dt, batch);
            if (rolling) kernels.rolling_law(p, dt, batch, *rolling);
            REQUIRE_NOTHROW(batch.checkGuards());
            REQUIRE_NOTHROW(rolling_batch.checkGuards());
            kernels.apply_wall_forces(batch, rolling, kin.data(), wrench.data(), {}, load);
            REQUIRE_NOTHROW(batch.checkGuards());
            collected += batch.size;
            batch.size = 0;
            REQUIRE(passes <= n);  // each pass looks at one candidate at least
          }
          REQUIRE(wrench.intact());
          std::size_t expected_contacts = 0;
          for (std::size_t k = 0; k < n; ++k) {
            INFO("candidate " << k);
            reference::PlainContact c;
            const reference::Side side = sideOf(kin[k], spin[k]);
            const bool touching = on_cylinder ? reference::cylinderContact(side, cylinder, c) : reference::planeContact(side, floor, c);
            REQUIRE(touching == touches(k));
            if (!touching) {
              REQUIRE(wrench[k] == Wrench{});
              continue;
            }
            ++expected_contacts;
            Vec3 s, a;
            const reference::PlainForce f = reference::contactLaw(p, dt, c, kin[k].mobility, dt, s);
            const Vec3 m = p.rolls() ? reference::rollingTorque(p, c, f.normal, spin[k].inv_inertia, dt, a) : Vec3{};
            REQUIRE(wrench[k].contacts == 1);
            REQUIRE(close(wrench[k].force, f.on_i, kRoundOff * norm(f.on_i)));
            REQUIRE(close(wrench[k].torque, m - c.arm_i * cross(c.n, f.tangential), kRoundOff * norm(f.on_i) * 1e-3));
          }
          REQUIRE(collected == expected_contacts);
          REQUIRE(load.contacts == static_cast<int>(expected_contacts));
        }
  }
}

TEST_CASE("The integration sweep writes the bodies of its range and no other", "[bounds]") {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::size_t total = 2 * kGuard + 80;
  for (const KernelTarget kernel : supportedKernelTargets())
    for (std::size_t n = 0; n <= 70; ++n) {
      INFO(kernelTargetName(kernel) << " kernel, " << n << " bodies");
      BodyStore b;
      for (std::size_t k = 0; k < total; ++k) {
        SphereSpec s;
        s.id = static_cast<std::int64_t>(k);
        s.position = {1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng)};
        s.radius = 4.5e-4;
        s.density = 7500;
        s.velocity = {0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng)};
        s.angular_velocity = {80 * u(rng), 80 * u(rng), 80 * u(rng)};
        b.add(s);
        b.wrench[k] = {{1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng)}, {1e-7 * u(rng), 0, 0}, 2};
      }
      std::vector<detail::KinematicRecord> kin(total);
      std::vector<detail::SpinRecord> spin(total);
      std::vector<std::uint16_t> near(total, 0xabcd);
      detail::OrientationArrays orient;
      orient.resize(total);
      for (std::size_t k = 0; k < total; ++k) detail::packRecords(b, k, 0.0, kin[k], spin[k]), orient.set(k, b.orientation[k]);
      const BodyStore before = b;
      const auto kin_before = kin;
      const auto spin_before = spin;
      const detail::SweepContext context{true, 1e-6, {}, b.position.data(), {}, TangentialDamping::ImplicitNetwork,
                                         near.data(), kin.data(), spin.data(), &orient};
      detail::kernelSet(kernel).integrate(b, kGuard, kGuard + n, context);
      for (std::size_t k = 0; k < total; ++k) {
        const bool inside = k >= kGuard && k < kGuard + n;
        INFO("body " << k << (inside ? " (in the range)" : " (outside)"));
        REQUIRE((b.wrench[k] == Wrench{}) == inside);
        if (inside) continue;
        REQUIRE(b.wrench[k] == before.wrench[k]);
        REQUIRE(std::memcmp(&kin[k], &kin_before[k], sizeof(kin[k])) == 0);
        REQUIRE(std::memcmp(&spin[k], &spin_before[k], sizeof(spin[k])) == 0);
        REQUIRE(near[k] == 0xabcd);
        const Quaternion q = orient.get(k), e = before.orientation[k];
        REQUIRE((q.w == e.w && q.x == e.x && q.y == e.y && q.z == e.z));
      }
    }
}
