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
  return {target,     hwy::TargetName(HWY_TARGET), pairForces,      pairOverlaps,   integrate,
          contactLaw, rollingLaw,                  collectPlane,    collectCylinder, applyWallForces};
}

}  // namespace triax::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "triax/granular/Error.hpp"

namespace triax {
namespace detail {
HWY_EXPORT(makeKernelSet);  // Highway's table of makeKernelSet, one entry per target built
}  // namespace detail

namespace {

// Our name of a Highway target, or Auto for one this project does not name.
KernelTarget kernelTargetOf(std::int64_t hwy_target) {
  switch (hwy_target) {
    case HWY_AVX3: return KernelTarget::Avx512;
    case HWY_AVX2: return KernelTarget::Avx2;
    case HWY_SSE4: return KernelTarget::Sse4;
    case HWY_SVE2: return KernelTarget::Sve2;
    case HWY_SVE: return KernelTarget::Sve;
    case HWY_NEON: return KernelTarget::Neon;
    case HWY_EMU128:
    case HWY_SCALAR: return KernelTarget::Scalar;
    default: return KernelTarget::Auto;
  }
}

// The loops of every target this build holds and this CPU runs, best first. Highway's own
// dispatch picks them: its mock of the CPU's targets (SetSupportedTargetsForTest, the way its
// tests run every target) allows one target at a time while its makeKernelSet is called, then
// the CPU's own are back. Only targets the CPU runs are called.
const std::vector<detail::KernelSet>& kernelSets() {
  static const std::vector<detail::KernelSet> sets = [] {
    std::vector<detail::KernelSet> v;
    for (const std::int64_t t : hwy::SupportedAndGeneratedTargets()) {
      const KernelTarget target = kernelTargetOf(t);
      if (target == KernelTarget::Auto) continue;
      hwy::SetSupportedTargetsForTest(t);
      hwy::GetChosenTarget().Update(hwy::SupportedTargets());
      v.push_back(HWY_DYNAMIC_DISPATCH(detail::makeKernelSet)(target));
      if (std::string(v.back().compiled_for) != hwy::TargetName(t))
        throw std::logic_error(std::string("Highway's dispatch gave the loops of ") + v.back().compiled_for +
                               " for " + hwy::TargetName(t));
    }
    hwy::SetSupportedTargetsForTest(0);
    hwy::GetChosenTarget().Update(hwy::SupportedTargets());
    return v;
  }();
  return sets;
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
  std::vector<KernelTarget> v;
  for (const detail::KernelSet& s : kernelSets()) v.push_back(s.target);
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
  const KernelTarget chosen = resolveKernelTarget(target);
  for (const KernelSet& s : kernelSets())
    if (s.target == chosen) return s;
  throw InputError(std::string("no kernel set for '") + kernelTargetName(chosen) + "'");
}

}  // namespace detail
}  // namespace triax
#endif  // HWY_ONCE
