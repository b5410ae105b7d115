#pragma once
// The loops a simulation runs, chosen once when its kernel is set (Simulation::setPairKernel):
// the portable ones, or the AVX-512 ones on a CPU that has it. Both sets are the same physics,
// tested against each other and against the reference.
#include <cstddef>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/PairKernels.hpp"
#include "triax/granular/detail/WallContacts.hpp"

namespace triax::detail {

struct KernelSet {
  void (*pair_forces)(const PairContext& c, const PairRange& r);
  IntegrationSweep (*integrate)(BodyStore& b, std::size_t begin, std::size_t end, const SweepContext& c);
  void (*wall_law)(const ContactParams& law, double dt, double dt_history, WallContactBatch& batch);
  const WallCollector* wall_collector;
};

inline KernelSet kernelSet(bool avx512) {
  if (avx512) return {pairForcesAvx512, integrateAvx512, wallLawAvx512, &avx512WallCollector()};
  return {pairForcesPortable, integratePortable, wallLawPortable, &portableWallCollector()};
}

}  // namespace triax::detail
