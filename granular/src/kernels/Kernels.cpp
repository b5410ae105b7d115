// The engine's loops compiled once per instruction set (Highway's foreach_target re-includes
// this file for each), and the choice among them (KernelTarget.hpp, KernelSet.hpp).
// SSSE3 adds nothing to SSE4 for doubles; SVE at fixed widths adds nothing to SVE.
#ifndef HWY_DISABLED_TARGETS
#define HWY_DISABLED_TARGETS (HWY_SSSE3 | HWY_SVE_256 | HWY_SVE2_128)
#endif
#define HWY_COMPILE_ALL_ATTAINABLE  // the scalar target and SSE4 too, not only the best baseline's
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "kernels/Kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include "kernels/ContactLaw-inl.hpp"
#include "kernels/Integration-inl.hpp"
#include "kernels/PairForces-inl.hpp"
#include "kernels/WallContacts-inl.hpp"
#include "triax/granular/detail/KernelSet.hpp"

HWY_BEFORE_NAMESPACE();
namespace triax::detail::HWY_NAMESPACE {

KernelSet makeKernelSet(KernelTarget target) {
  return {target, pairForces, pairOverlaps, integrate, contactLaw, collectPlane, collectCylinder, applyWallForces};
}

}  // namespace triax::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <cstdlib>
#include <string>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

struct Compiled {
  std::int64_t hwy_target;
  KernelTarget target;
  detail::KernelSet (*make)(KernelTarget);
};

// The targets built in, best first.
const std::vector<Compiled>& compiled() {
  static const std::vector<Compiled> all = [] {
    std::vector<Compiled> v;
#if HWY_TARGETS & HWY_AVX3
    v.push_back({HWY_AVX3, KernelTarget::Avx512, &detail::N_AVX3::makeKernelSet});
#endif
#if HWY_TARGETS & HWY_AVX2
    v.push_back({HWY_AVX2, KernelTarget::Avx2, &detail::N_AVX2::makeKernelSet});
#endif
#if HWY_TARGETS & HWY_SSE4
    v.push_back({HWY_SSE4, KernelTarget::Sse4, &detail::N_SSE4::makeKernelSet});
#endif
#if HWY_TARGETS & HWY_SVE2
    v.push_back({HWY_SVE2, KernelTarget::Sve2, &detail::N_SVE2::makeKernelSet});
#endif
#if HWY_TARGETS & HWY_SVE
    v.push_back({HWY_SVE, KernelTarget::Sve, &detail::N_SVE::makeKernelSet});
#endif
#if HWY_TARGETS & HWY_NEON
    v.push_back({HWY_NEON, KernelTarget::Neon, &detail::N_NEON::makeKernelSet});
#endif
#if HWY_TARGETS & HWY_EMU128
    v.push_back({HWY_EMU128, KernelTarget::Scalar, &detail::N_EMU128::makeKernelSet});
#elif HWY_TARGETS & HWY_SCALAR
    v.push_back({HWY_SCALAR, KernelTarget::Scalar, &detail::N_SCALAR::makeKernelSet});
#endif
    return v;
  }();
  return all;
}

constexpr KernelTarget kNamed[] = {KernelTarget::Auto, KernelTarget::Scalar, KernelTarget::Sse4, KernelTarget::Avx2,
                                   KernelTarget::Avx512, KernelTarget::Neon, KernelTarget::Sve, KernelTarget::Sve2};

std::string validNames() {
  std::string names;
  for (KernelTarget t : kNamed) names += std::string(names.empty() ? "" : ", ") + kernelTargetName(t);
  return names;
}

std::string supportedNames() {
  std::string names;
  for (KernelTarget t : supportedKernelTargets()) names += std::string(names.empty() ? "" : ", ") + kernelTargetName(t);
  return names;
}

}  // namespace

const char* kernelTargetName(KernelTarget target) {
  switch (target) {
    case KernelTarget::Auto: return "auto";
    case KernelTarget::Scalar: return "scalar";
    case KernelTarget::Sse4: return "sse4";
    case KernelTarget::Avx2: return "avx2";
    case KernelTarget::Avx512: return "avx512";
    case KernelTarget::Neon: return "neon";
    case KernelTarget::Sve: return "sve";
    case KernelTarget::Sve2: return "sve2";
  }
  return "?";
}

KernelTarget parseKernelTarget(const std::string& name) {
  for (KernelTarget t : kNamed)
    if (name == kernelTargetName(t)) return t;
  throw InputError("unknown kernel '" + name + "' (valid: " + validNames() + ")");
}

std::vector<KernelTarget> supportedKernelTargets() {
  const std::int64_t cpu = hwy::SupportedTargets();
  std::vector<KernelTarget> v;
  for (const Compiled& c : compiled())
    if (cpu & c.hwy_target) v.push_back(c.target);
  return v;
}

KernelTarget resolveKernelTarget(KernelTarget requested) {
  if (requested == KernelTarget::Auto) {
    const char* env = std::getenv("TRIAX_KERNEL");
    if (env == nullptr || *env == '\0') return supportedKernelTargets().front();
    try {
      requested = parseKernelTarget(env);
    } catch (const InputError& e) {
      throw InputError(std::string("TRIAX_KERNEL: ") + e.what());
    }
    if (requested == KernelTarget::Auto) return supportedKernelTargets().front();
  }
  for (KernelTarget t : supportedKernelTargets())
    if (t == requested) return t;
  throw InputError(std::string("the kernel '") + kernelTargetName(requested) +
                   "' is not built in or not supported by this CPU (supported here: " + supportedNames() + ")");
}

namespace detail {

const KernelSet& kernelSet(KernelTarget target) {
  static const std::vector<KernelSet> sets = [] {
    std::vector<KernelSet> v;
    for (const Compiled& c : compiled()) v.push_back(c.make(c.target));
    return v;
  }();
  const KernelTarget chosen = resolveKernelTarget(target);
  for (const KernelSet& s : sets)
    if (s.target == chosen) return s;
  throw InputError(std::string("no kernel set for '") + kernelTargetName(chosen) + "'");
}

}  // namespace detail
}  // namespace triax
#endif  // HWY_ONCE
