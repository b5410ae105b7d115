#pragma once
// The loops a simulation runs, one implementation written with Google Highway and compiled for
// each instruction set (KernelTarget): the contact loop, the integration sweep, the wall
// contacts' collection and their law. A simulation picks one set when its kernel is set
// (Simulation::setKernel). Internal to the granular library.
#include <cstddef>
#include <cstdint>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/KernelTarget.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/PairKernels.hpp"
#include "triax/granular/detail/WallContacts.hpp"

namespace triax::detail {

struct KernelSet {
  KernelTarget target;
  // Highway's name of the instruction set the loops below were compiled for ("AVX2", "SSE4",
  // "EMU128", ...): what the dispatch gave for `target`.
  const char* compiled_for;
  // The pairs of entries [begin, end) of a range: each touching pair's force into both bodies'
  // wrenches, in entry order; the entries' tangential displacements advanced (zeroed where the
  // pair does not touch).
  void (*pair_forces)(const PairContext& c, const PairRange& r);
  // The overlap [m] of each pair of entries [begin, end) into overlap[e - begin]; 0 where the
  // pair does not touch (the tangential displacements are not read).
  void (*pair_overlaps)(const PairContext& c, const PairRange& r, double* overlap);
  // One step of bodies [begin, end) (Integration.hpp).
  IntegrationSweep (*integrate)(BodyStore& b, std::size_t begin, std::size_t end, const SweepContext& c);
  // The law over every contact of the batch.
  void (*contact_law)(const ContactParams& law, double dt, double dt_history, ContactBatch& batch);
  // After the law: the rolling resistance over every contact of the batch (ContactLaw.hpp).
  void (*rolling_law)(const ContactParams& law, double dt_history, const ContactBatch& batch, RollingBatch& rolling);
  // Appends to the batch the contacts of the plane (screen bit `bit`) or the cylinder with the
  // candidates from `first` on, in order, while the batch has room for a vector more; returns
  // the first candidate not looked at; where `rolling` is given, their spins, rolling radii and
  // inertias to it. The tangential displacements and rolling angles are left to the caller.
  std::size_t (*collect_plane)(const WallCandidates& c, std::size_t first, const PlaneWall& wall, std::uint32_t bit,
                               ContactBatch& batch, RollingBatch* rolling);
  std::size_t (*collect_cylinder)(const WallCandidates& c, std::size_t first, const CylinderWall& wall,
                                  ContactBatch& batch, RollingBatch* rolling);
  // After the law: each contact's force, torque (with its rolling torque, where `rolling` is
  // given) and count into its body's wrench, and its force and torque about `reference` out of
  // the wall's load, in batch order.
  void (*apply_wall_forces)(const ContactBatch& batch, const RollingBatch* rolling, const KinematicRecord* kin,
                            Wrench* wrench, const Vec3& reference, WallLoad& load);
};

// The set compiled for `target`, which must be one of supportedKernelTargets() (Auto: the best).
const KernelSet& kernelSet(KernelTarget target);

}  // namespace triax::detail
