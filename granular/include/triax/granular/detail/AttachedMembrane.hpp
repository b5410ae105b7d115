#pragma once
// The membrane in a simulation, which steps it through this interface (Simulation.hpp): its
// lattice, where its nodes are among the bodies, the rings the planes carry (held in the plane's
// frame, or sliding on its face), and on a job of several ranks the nodes it exchanges with the
// others. It works on the step's state (the packed records, the wrenches, the planes), which the
// simulation passes in. Internal to the granular library.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Membrane.hpp"
#include "triax/granular/Quaternion.hpp"
#include "triax/granular/RankLink.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/granular/detail/PairKernels.hpp"

namespace triax::detail {

// The planes as the step has them: current poses, and each one's rotation from the model's plane.
struct PlaneFrames {
  std::span<const PlaneWall> planes;
  std::span<const Quaternion> rotations;
};

// The bodies [owned_begin, owned_end) this process owns (all of them on a job of one rank), and
// the other ranks (null: none).
struct BodyOwnership {
  std::size_t owned_begin = 0, owned_end = 0;
  RankLink* link = nullptr;
};

class AttachedMembrane {
 public:
  static constexpr std::size_t kAbsentNode = SIZE_MAX;

  AttachedMembrane() = default;  // none
  // `membrane`'s nodes among `bodies`; carried_by[k] is the plane (of `planes`) carrying node k,
  // or -1, and a carried node must be a fixed body. Throws InputError if they do not fit.
  // Collective where there are ranks. The carried nodes' places come from placeInFrames or
  // restoreCarried.
  AttachedMembrane(Membrane membrane, std::vector<int> carried_by, std::size_t planes, const BodyStore& bodies,
                   const BodyOwnership& own);

  bool present() const { return membrane_.nodeCount() > 0; }
  const Membrane& membrane() const { return membrane_; }
  void setPressure(double pressure) { membrane_.setPressure(pressure); }
  // Per node its body index; on a rank of a job, kAbsentNode for the nodes outside its window.
  const std::vector<std::size_t>& nodeIndex() const { return node_index_; }
  bool carriesNodes() const { return !carried_nodes_.empty(); }

  // The saved state: per node its carrying plane, its place and its sliding velocity in the
  // plane's frame [m, m/s].
  const std::vector<int>& carriedBy() const { return carried_by_; }
  const std::vector<Vec3>& carriedOffsets() const { return carried_offset_; }
  const std::vector<Vec3>& carriedVelocities() const { return carried_velocity_; }
  void restoreCarried(std::vector<Vec3> offsets, std::vector<Vec3> velocities);
  // Each carried node's place in its plane's frame from where it is now, the sliding at rest
  // (collective where there are ranks).
  void placeInFrames(const PlaneFrames& frames, std::span<const KinematicRecord> kinematics);
  // Whether the carried nodes slide on their planes (Simulation::setCarriedNodesSlide).
  void setSliding(bool slide) { slide_ = slide; }

  // The bodies were rebuilt (re-sorted; across ranks, redistributed): new body k of `bodies` was
  // at job storage index old_index[k], and the old window held [old_first, old_first + old_count).
  // Collective where there are ranks.
  void reindex(const BodyStore& bodies, std::span<const std::uint64_t> old_index, std::uint64_t old_first,
               std::size_t old_count, const BodyOwnership& own);

  // The step's parts, in its order. The carried nodes' velocities from their planes' motion (before
  // the body pass); whether there were any.
  bool moveCarried(const PlaneFrames& frames, std::span<KinematicRecord> kinematics) const;
  // The body pass, for each block [begin, end) it has moved: the carried nodes put at their
  // places, and every node's position and velocity gathered.
  void placeCarried(std::size_t begin, std::size_t end, const PlaneFrames& frames, std::span<KinematicRecord> kinematics);
  void gather(std::size_t begin, std::size_t end, std::span<const KinematicRecord> kinematics);
  // The springs' and the pressure's forces into the nodes' wrenches, and what acts on a carried
  // node into its plane's load; `between` (if any) runs on one thread as soon as the loads are
  // complete, while the others scatter the forces; step: the sliding nodes move on by the
  // forces (not when a state is only being completed). dt [s].
  void addForces(std::span<Wrench> wrench, std::span<const KinematicRecord> kinematics, const PlaneFrames& frames,
                 std::span<WallLoad> plane_loads, double dt, int threads, const std::function<void()>* between, bool step);

 private:
  void indexById(const BodyStore& bodies);  // node_index_ by the nodes' ids
  // What follows from node_index_: the nodes by body, and across ranks those owned and their
  // exchange (collective).
  void finishIndex(std::size_t owned_begin, std::size_t owned_end);
  void sortByBody();
  // a[k] and b[k] of each k in `owned` (this rank's) to every rank, and the others' from theirs.
  void share(std::span<const std::uint32_t> owned, std::vector<Vec3>& a, std::vector<Vec3>& b) const;
  // Which nodes' positions and velocities each rank needs of the others each step: those its own
  // nodes' springs and triangles reach (planned when the nodes change owners).
  void planExchange();
  void exchange();  // node_x_ and node_v_ of those nodes from their owners

  Membrane membrane_;
  RankLink* link_ = nullptr;
  std::vector<std::size_t> node_index_;       // per node: its body index
  std::vector<std::uint32_t> nodes_by_body_;  // nodes in the order of their body indices (present ones)
  std::vector<std::uint32_t> owned_nodes_;    // where there are ranks: the nodes this rank owns
  Membrane::Part own_part_;                   // and the part of the membrane they make
  std::vector<std::uint32_t> owned_carried_;  // likewise the carried ones, as positions in carried_nodes_
  std::vector<Vec3> carried_force_, carried_at_;  // per carried node: what acts on it [N], where it is [m]
  std::vector<std::vector<std::uint32_t>> sends_, receives_;  // per rank: the nodes exchange() moves
  std::vector<std::vector<Vec3>> out_, in_;  // per rank: their positions and velocities, interleaved
  std::vector<int> carried_by_;               // per node: the plane that carries it, or -1
  std::vector<std::uint32_t> carried_nodes_;  // the nodes that a plane carries, ascending
  std::vector<std::uint32_t> carried_by_body_;  // the same in the order of their body indices
  std::vector<Vec3> carried_offset_;    // per node: its place in the carrying plane's frame [m]
  std::vector<Vec3> carried_velocity_;  // per node: its sliding velocity in that frame [m/s]
  bool slide_ = false;
  std::vector<Vec3> node_x_, node_v_, node_f_;  // gathered positions, velocities, membrane forces, membrane order
};

}  // namespace triax::detail
