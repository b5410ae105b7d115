#pragma once
// A granular system in time: the bodies, the walls' current positions, the contact
// histories, and the step that advances them (the Model is what the run is; this is the state).
//
// One step, from forces F(t) at positions x(t):
//   1. move the planes by dt times their velocity, or put a plane at the pose setPlanePose gave;
//   2. integrate each body (detail/Integration.hpp) to v(t + dt/2), x(t + dt), then compute its wall
//      contacts there; membrane nodes carried by a plane are put where the plane's pose carries
//      them;
//   3. add the grain-grain contact forces at x(t + dt), with the velocities v(t + dt/2), from the
//      contact list;
//   4. remake the contact list if any body moved more than contact_skin/2 since it was last
//      made: a refresh from the candidates, or a rebuild of the candidates where a refresh could
//      miss a pair (NeighborList.hpp); the contacts among such bodies run on the new list;
//   5. add the membrane's spring and pressure forces at x(t + dt), and put what acts on the nodes
//      carried by a plane into that plane's load.
// Steps 2-4 are one pass (BodyContactPass.cpp): a slab's contacts run as soon as the bodies
// they reach are integrated, while those are in the core's cache. Every contact advances its
// tangential displacement by v_t dt. The constructor computes the first forces, with no
// tangential increment.
//
// Threads: they claim pairs of the neighbour list's slabs, two threads from either end of a run
// (BodyContactPass.cpp), and integrate the blocks of kBlock bodies holding them. Wall loads are
// summed per block, then in block order; a body's wrench gets its wall contacts, then those of
// even slabs, then those of odd slabs (a pair only reaches into the next slab), then the
// membrane's forces. Every sum is taken in an order fixed by the state alone: results are
// bitwise identical for any thread count (which thread takes a slab or a block changes nothing).
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Decomposition.hpp"
#include "triax/granular/Membrane.hpp"
#include "triax/granular/Model.hpp"
#include "triax/granular/NeighborList.hpp"
#include "triax/granular/RankLink.hpp"
#include "triax/granular/SimulationState.hpp"
#include "triax/granular/detail/AttachedMembrane.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/RankDomain.hpp"
#include "triax/granular/detail/KernelSet.hpp"
#include "triax/granular/detail/PairKernels.hpp"
#include "triax/granular/detail/ThreadTuner.hpp"
#include "triax/granular/KernelTarget.hpp"
#include "triax/granular/detail/WallContactList.hpp"

namespace triax::detail {
struct ContactBatch;
}

namespace triax {

// Wall-clock seconds spent in each part of the step.
struct PhaseTimes {
  double bodies = 0.0;    // integration, wall contacts, packing of the records
  double neighbor = 0.0;  // contact-list refreshes and neighbour-list rebuilds
  double pairs = 0.0;     // grain-grain contacts
  double membrane = 0.0;  // membrane springs and pressure
  double total() const { return bodies + neighbor + pairs + membrane; }
};

// What advance() leaves in the body store: the state at its end (Now), or the store behind the
// contact loop's packed records until syncBodies() (Deferred: a minimiser's loop of single steps
// that reads loads and norms alone, and saves the copy every step).
enum class BodySync { Now, Deferred };

class Simulation {
 public:
  // A fresh simulation of `bodies`, its first forces computed. On a job of several ranks (`link`,
  // Decomposition.hpp), `bodies` is this rank's share of the job's (any share; each body on one
  // rank), and the job runs as one rank would, bit for bit, for any rank and thread counts.
  // Collective: every rank constructs at once, and then calls advance() alike.
  Simulation(Model model, BodyStore bodies, int threads = 1, KernelTarget kernel = KernelTarget::Auto,
             RankLink* link = nullptr);
  // Continues exactly from a saved state(), with the same membrane lattice (or none); on a job of
  // several ranks every rank passes the whole of it, and the job goes on as one rank's restored
  // simulation, bit for bit, for any rank count (collective). Throws InputError if they do not
  // fit together.
  Simulation(Model model, SimulationState state, Membrane membrane, int threads = 1,
             KernelTarget kernel = KernelTarget::Auto, RankLink* link = nullptr);
  // The whole state now; like bodies(), throws std::logic_error while the store is behind. One
  // rank alone (a job of several: gatherState).
  SimulationState state() const;
  // The job's whole state on rank 0, as one rank's state() gives it (the others get an empty
  // one). Collective.
  SimulationState gatherState() const;
  // Every body of the job in its storage order, as one rank's bodies(), on rank 0 (the others
  // get an empty store). Collective; like bodies(), throws while the store is behind.
  BodyStore gatherBodies() const;

  // Advances `steps` steps. `between`, if given, runs after each step but the last, as soon as
  // the step's wall loads are complete (planeLoads), on one thread while the others add the
  // membrane's forces to its nodes: it may read the loads and call setPlanePose for the next
  // step (the coupler steps the platen there), nothing else.
  void advance(std::int64_t steps = 1, const std::function<void()>& between = {}, BodySync sync = BodySync::Now);

  const Model& model() const { return model_; }
  // Changes the time step from the next step on (a minimiser's adaptive step); time() goes on
  // from where it is.
  void setTimeStep(double dt);
  // Changes the friction coefficient of every contact from the next step on (a preparation that
  // controls its density); the tangential displacements are clipped to the new limit as usual.
  void setFriction(double mu);
  // The bodies as they stand, a plain read. During a step their positions, velocities, spins
  // and orientations live in the contact loop's packed records, which advance() copies back at
  // its end. Throws std::logic_error while the store is behind them: after
  // advance(..., BodySync::Deferred) or steerVelocities, until syncBodies().
  const BodyStore& bodies() const;
  // Copies the packed records into the store where it is behind them (else nothing).
  void syncBodies();
  double time() const { return time_; }
  std::int64_t stepCount() const { return step_; }

  int threads() const { return threads_; }
  void setThreads(int threads);
  // The instruction set the loops run with (KernelTarget.hpp: Auto is TRIAX_KERNEL or the best
  // this CPU has); throws InputError for one this build or CPU cannot run. Returns the one in use.
  KernelTarget setKernel(KernelTarget kernel);
  KernelTarget kernel() const { return kernel_; }

  // Multiplies the velocity and spin of every body that is not fixed by `factor` (a background
  // drag applied between steps, as the sample preparation uses to come to rest).
  void scaleVelocities(double factor);

  // Mass-weighted squared norms over the bodies that are not fixed, for a minimiser (FIRE):
  // velocity2 = sum m v^2 + I w^2 [J, twice the kinetic energy], force2 = sum F^2 / m + T^2 / I
  // [W/s], with the forces of the last force pass.
  struct MotionNorms {
    double velocity2 = 0.0, force2 = 0.0;
  };
  MotionNorms calcMassWeightedNorms() const;
  // Every body that is not fixed: v <- keep v + toward F / m, w <- keep w + toward T / I (FIRE's
  // turn of the velocities towards the forces; toward in s).
  void steerVelocities(double keep, double toward);

  // Current wall positions and velocities.
  const std::vector<PlaneWall>& planes() const { return planes_; }
  // Sets plane k's point and velocity now; the next steps move it by dt times the velocity.
  void setPlaneMotion(std::size_t k, const Vec3& point, const Vec3& velocity);
  // The pose plane k takes in the next step (instead of moving by its velocity), with the
  // velocities of that step (an external body drives it: the coupler to the platen).
  void setPlanePose(std::size_t k, const PlanePose& pose);

  // The membrane, whose nodes are bodies of this simulation (found by id). carried_by[k] is the
  // plane that carries node k (-1: none): the node must be a fixed body; it keeps its place in
  // the plane's frame (it moves and turns with the plane), and every force on it (contacts,
  // springs, pressure) goes to the plane's load. Adds the membrane's forces of the current state
  // at once. Set once.
  void setMembrane(Membrane membrane, std::vector<int> carried_by);
  // Whether the carried nodes slide on their planes instead: held along the plane's normal
  // alone (a frictionless face), they move in its frame under the in-plane part of what acts on
  // them, with the mass the membrane's params give a node, and only the normal part goes to the
  // plane's load (docs/model.md, "The membrane's ends"). Not state: a restart sets it again.
  void setCarriedNodesSlide(bool slide) {
    carried_slide_ = slide;
    membrane_.setSliding(slide);
  }
  const Membrane& membrane() const { return membrane_.membrane(); }
  // The membrane's confining pressure from the next step on [Pa] (a servo's). Not state: the
  // membrane a restart is given carries it.
  void setMembranePressure(double pressure) { membrane_.setPressure(pressure); }
  // Body index of each membrane node (changes when the bodies are re-sorted); on a rank of a job,
  // kAbsentNode for the nodes outside its window.
  const std::vector<std::size_t>& membraneNodeIndex() const { return membrane_.nodeIndex(); }
  static constexpr std::size_t kAbsentNode = detail::AttachedMembrane::kAbsentNode;
  // The other ranks of the job, or null on a job of one rank.
  RankLink* rankLink() const { return domain_.link(); }
  // The bodies this rank owns, and those it holds as ghosts (none on a job of one rank).
  std::size_t ownedCount() const { return domain_.ownedEnd() - domain_.ownedBegin(); }
  std::size_t ghostCount() const { return bodies_.size() - ownedCount(); }

  // What the grains put on each wall at the last force pass, with what acts on the membrane nodes
  // it carries (springs, pressure, their contacts): the whole load on a platen.
  const std::vector<WallLoad>& planeLoads() const { return plane_loads_; }
  // The same without the carried nodes: the grains' contacts with the plane alone.
  const std::vector<WallLoad>& planeContactLoads() const { return plane_contact_loads_; }
  const WallLoad& cylinderLoad() const { return cylinder_load_; }

  // Touching body pairs at the last force pass (of the job: collective where there are ranks).
  std::size_t pairContactCount() const;
  // Overlapping body pairs at the current positions, from the neighbour list, as
  // (lower id, higher id), sorted (of the job, on every rank: collective where there are ranks).
  std::vector<std::pair<std::int64_t, std::int64_t>> calcTouchingPairs() const;
  std::vector<PairHistory> pairHistories() const { return list_.pairHistories(bodies_.id); }
  const NeighborList& neighborList() const { return list_; }

  // The kinetic energy, the contact power and the mass-weighted norms are sums over the bodies in
  // blocks (sumByBlocks): of the job, on every rank, the same for any rank count (collective
  // where there are ranks). The elastic energy and the momenta are one rank's.
  double calcKineticEnergy() const;   // translational + rotational [J]
  double calcElasticEnergy() const;   // stored in contacts, walls included [J]
  double calcContactPower() const;    // rate of work of the contact forces and torques [W]
  Vec3 calcLinearMomentum() const;    // [kg m/s]
  Vec3 calcAngularMomentum(const Vec3& origin) const;  // orbital + spin [kg m^2/s]

  const PhaseTimes& phaseTimes() const { return times_; }
  void resetPhaseTimes() { times_ = {}; }

 private:
  static constexpr std::size_t kBlock = 512;  // bodies per block of the body pass

  void allocate();
  // Per-body values (add(i, sums) for each owned body i) summed block by block, then the job's
  // blocks in order, on every rank (collective where there are ranks).
  template <std::size_t K, class PerBody>
  std::array<double, K> sumByBlocks(const PerBody& add) const;
  void restore(SimulationState state, Membrane membrane, int threads, KernelTarget kernel);
  SimulationState localState() const;  // this rank's window's, as state() gives it alone
  void attachMembrane(Membrane membrane, std::vector<int> carried_by);
  void addWallForces(std::size_t block, double dt_history, WallLoad* plane_loads, WallLoad& cylinder_load);
  std::vector<double> pairOverlaps(std::size_t begin, std::size_t end) const;
  void applyWallContacts(detail::ContactBatch& batch, detail::RollingBatch* rolling, detail::WallContact* contacts,
                         const ContactParams& law, const Vec3& reference, WallLoad& load, double dt_history);
  // Steps 2-4 of a step in one pass (BodyContactPass.cpp); integrate false: the forces only.
  void bodyContactPass(bool integrate, double dt_history);
  void sumWallLoads(std::span<const WallLoad> block_loads);  // the job's blocks' wall loads, in block order
  // The rebuild (RankDomain::rebuild): the bodies with all they carry re-sorted into the job's
  // cell order (across ranks, each to the ranks whose windows hold it), the lists made on them.
  // `row_deferred` (per body, or empty): its row's contacts wait for the new list; returned per
  // new body with its old job storage index (for remakeContactList). Collective.
  struct RebuiltRows {
    std::vector<std::uint64_t> old_index;
    std::vector<std::uint8_t> row_deferred;
  };
  RebuiltRows rebuild(std::vector<std::uint8_t> row_deferred);
  detail::IntegrationSweep sweepBlock(std::size_t block, const detail::SweepContext& context, double dt_history);
  void remakeContactList(bool slabs_deferred, double dt_history);
  std::vector<std::size_t> teamPairs(std::size_t threads) const;
  double uncheckedSpeed2(bool integrate) const;
  // The membrane's forces into the bodies' wrenches and the carrying planes' loads; step: the
  // sliding carried nodes move on by them (not when a state is only being completed).
  void addMembraneForces(const std::function<void()>* between, bool step);
  detail::PlaneFrames frames() const { return {planes_, plane_rotation_}; }
  void resizeRecords(std::size_t bodies);  // the packed records for `bodies` bodies, and the padding one
  // kinematics_, spin_ and orientation_ from bodies_; the damping mobility from `mobility` (per body),
  // else kept as the records hold it.
  void packRecords(const std::vector<double>* mobility = nullptr);
  void syncPositions();      // bodies_'s positions alone from kinematics_

  Model model_;
  // Which of the job's bodies this rank holds and owns, and what passes between the ranks (alone:
  // every body owned).
  detail::RankDomain domain_;
  // Positions, velocities, spins and orientations live in kinematics_, spin_ and orientation_ during a
  // step; bodies_ gets them at the end of advance() or from syncBodies().
  BodyStore bodies_;
  bool bodies_behind_ = false;  // kinematics_, spin_ and orientation_ are newer than bodies_
  int threads_ = 1;
  int step_threads_ = 1;         // the threads of the step running (tuner_'s choice, at most threads_)
  detail::ThreadTuner tuner_;
  double time_ = 0.0;
  std::int64_t step_ = 0;
  // time_ = time_origin_ + (step_ - step_origin_) dt: counted from the step count, never summed.
  double time_origin_ = 0.0;
  std::int64_t step_origin_ = 0;
  std::vector<PlaneWall> planes_;
  std::vector<Quaternion> plane_rotation_;  // per plane: rotation from the model's plane
  std::vector<std::uint8_t> pose_given_;         // per plane: setPlanePose gave the next step's pose
  NeighborList list_;
  detail::WallContactList wall_contacts_;  // the grain-wall contacts of the last step, per block
  std::vector<std::uint16_t> near_walls_;        // per body: the walls it may touch this step (body pass only)
  // Per-step packed copies for the contact loop, one padding record at the end (index N).
  std::vector<detail::KinematicRecord> kinematics_;
  std::vector<detail::SpinRecord> spin_;
  detail::OrientationArrays orientation_;  // likewise the orientations
  KernelTarget kernel_ = KernelTarget::Scalar;
  const detail::KernelSet* kernels_ = nullptr;  // the loops of kernel_, set by every constructor (setKernel)
  std::vector<WallLoad> block_loads_;  // per block: the planes' loads, then the cylinder's
  std::vector<double> block_moved2_;   // per block: largest squared displacement since the list was made [m^2]
  // No body has moved more than this since the contact list was made [m] (infinite: unknown).
  double displacement_bound_ = std::numeric_limits<double>::infinity();
  std::vector<std::uint8_t> slab_deferred_;  // per slab: its contacts wait for the remade list
  std::vector<WallLoad> plane_loads_;
  std::vector<WallLoad> plane_contact_loads_;
  WallLoad cylinder_load_;
  detail::AttachedMembrane membrane_;  // none until setMembrane (or a restart with one)
  bool carried_slide_ = false;         // the membrane's carried nodes slide (setCarriedNodesSlide)
  PhaseTimes times_;
};

// The job's simulation of `bodies` (every rank passes all of them): on a job of several ranks
// (link), each starts from its share of them; on one, as they are.
Simulation startJob(const Model& model, const BodyStore& bodies, RankLink* link, int threads = 1,
                    KernelTarget kernel = KernelTarget::Auto);
// Rank 0's `bodies` to every rank of the job (collective).
void broadcastBodies(RankLink& link, BodyStore& bodies);

}  // namespace triax
