#pragma once
// The instruction sets the engine's loops are compiled for (one implementation, written with
// Google Highway, compiled once per set): the scalar fallback, SSE4, AVX2 and AVX-512 on x86,
// NEON, SVE and SVE2 on ARM. A run uses one, chosen when the simulation is made.
#include <string>
#include <vector>

namespace triax {

enum class KernelTarget { Auto, Scalar, Sse4, Avx2, Avx512, Neon, Sve, Sve2 };

// "auto", "scalar", "sse4", "avx2", "avx512", "neon", "sve", "sve2".
const char* kernelTargetName(KernelTarget target);
// The target named; throws InputError on any other name, listing the valid ones.
KernelTarget parseKernelTarget(const std::string& name);
// The targets built in that this CPU runs, best first (never empty: scalar runs everywhere).
std::vector<KernelTarget> supportedKernelTargets();
// The target a run with `requested` uses: Auto is the environment variable TRIAX_KERNEL where
// set (a name as above), else the best supported. Throws InputError on a target this build or
// this CPU cannot run, or on a bad TRIAX_KERNEL.
KernelTarget resolveKernelTarget(KernelTarget requested);

}  // namespace triax
