#include "triax/granular/Simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <exception>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "Stopwatch.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/WallContacts.hpp"

namespace triax {
namespace {

using detail::Clock;
using detail::secondsSince;


Vec3 positionOf(const detail::KinematicRecord& k) { return {k.x, k.y, k.z}; }

using detail::kCylinderBit;

// Whether a saved state fits a model with `planes` planes and a membrane of `nodes` nodes, with
// a finite state of every body.
bool restartFits(const SimulationState& r, std::size_t planes, std::size_t nodes) {
  const BodyStore& b = r.bodies;
  const std::size_t n = b.size();
  const auto finite = [](const Vec3& v) { return isFinite(v); };
  return hasRows(b, n) && hasRows(r.walls, n) && r.planes.size() == planes && r.plane_rotations.size() == planes &&
         r.plane_loads.size() == planes && r.plane_contact_loads.size() == planes &&
         r.walls.plane_histories.size() == planes && r.walls.plane_rolling.size() == planes && r.carried_by.size() == nodes &&
         r.carried_offsets.size() == nodes && r.carried_velocities.size() == nodes &&
         std::all_of(b.position.begin(), b.position.end(), finite) &&
         std::all_of(b.velocity.begin(), b.velocity.end(), finite) &&
         std::all_of(b.angular_velocity.begin(), b.angular_velocity.end(), finite) &&
         std::all_of(b.wrench.begin(), b.wrench.end(), [](const Wrench& w) { return isFinite(w.force) && isFinite(w.torque); });
}

}  // namespace

Simulation::Simulation(Model model, BodyStore bodies, int threads, KernelTarget kernel, RankLink* link)
    : model_(std::move(model)), domain_(link), bodies_(std::move(bodies)) {
  setThreads(threads);
  setKernel(kernel);
  allocate();
  domain_.ownAll(bodies_.size());  // this rank's share, until the rebuild gives it its window
  rebuild({});
  bodyContactPass(false, 0.0);
}

Simulation::Simulation(Model model, SimulationState r, Membrane membrane, int threads, KernelTarget kernel,
                       RankLink* link)
    : model_(std::move(model)), domain_(link) {
  restore(std::move(r), std::move(membrane), threads, kernel);
}

void Simulation::restore(SimulationState r, Membrane membrane, int threads, KernelTarget kernel) {
  if (!restartFits(r, model_.planes.size(), membrane.nodeCount()))
    throw InputError("restart state does not fit the model, bodies and membrane (plane, body or node count), "
                     "or is not finite");
  NeighborList::checkSaved(r.list, r.bodies.size(), model_.skin, model_.contact_skin);
  // Where there are ranks, the job's state cut to this rank's window, as the rebuild that made
  // the saved list left it.
  domain_.cut(r, kBlock);
  bodies_ = std::move(r.bodies);
  setThreads(threads);
  setKernel(kernel);
  allocate();
  const std::size_t n = bodies_.size();
  list_.restore(std::move(r.list), n, model_.skin, model_.contact_skin);
  time_ = r.time;
  step_ = r.step;
  planes_ = std::move(r.planes);
  plane_rotation_ = std::move(r.plane_rotations);
  plane_loads_ = std::move(r.plane_loads);
  plane_contact_loads_ = std::move(r.plane_contact_loads);
  cylinder_load_ = r.cylinder_load;
  wall_contacts_.fromPerBody(r.walls, kCylinderBit);
  // The forces of the saved state are in the bodies' wrenches and the plane loads already.
  packRecords();
  if (membrane.nodeCount() > 0) {
    attachMembrane(std::move(membrane), std::move(r.carried_by));
    membrane_.restoreCarried(std::move(r.carried_offsets), std::move(r.carried_velocities));
  }
}

void Simulation::allocate() {
  model_.validate();
  bodies_.checkUniqueIds();
  const std::size_t n = bodies_.size();
  planes_ = model_.planes;
  plane_rotation_.assign(planes_.size(), Quaternion{});
  pose_given_.assign(planes_.size(), 0);
  wall_contacts_.reset(n, kBlock);
  resizeRecords(n);
  plane_loads_.assign(planes_.size(), WallLoad{});
  plane_contact_loads_.assign(planes_.size(), WallLoad{});
}

void Simulation::resizeRecords(std::size_t n) {
  kinematics_.resize(n + 1);
  spin_.resize(n + 1);
  orientation_.resize(n);
  // The padding record: far from everything, so a padded vector lane never touches.
  kinematics_[n] = {1e30, 1e30, 1e30, 0.0, 0.0, 0.0, 0.0, 0.0};
}

SimulationState Simulation::state() const {
  if (!domain_.alone()) throw std::logic_error("Simulation::state: on a job of several ranks, gatherState() gives the state");
  return localState();
}

SimulationState Simulation::localState() const {
  return {bodies(),        time_,         step_,         planes_, plane_rotation_, plane_loads_, plane_contact_loads_,
          cylinder_load_, wall_contacts_.toPerBody(planes_.size(), kCylinderBit), list_.state(),
          membrane_.carriedBy(), membrane_.carriedOffsets(), membrane_.carriedVelocities()};
}

void Simulation::setThreads(int threads) {
  if (threads < 1) throw InputError("thread count must be at least 1, got " + std::to_string(threads));
  threads_ = step_threads_ = threads;
  tuner_ = detail::ThreadTuner(threads);
}

KernelTarget Simulation::setKernel(KernelTarget kernel) {
  kernels_ = &detail::kernelSet(kernel);
  kernel_ = kernels_->target;
  return kernel_;
}

void Simulation::setPlaneMotion(std::size_t k, const Vec3& point, const Vec3& velocity) {
  planes_.at(k).point = point;
  planes_.at(k).velocity = velocity;
}

void Simulation::setPlanePose(std::size_t k, const PlanePose& pose) {
  PlaneWall& p = planes_.at(k);
  const double n2 = pose.rotation.w * pose.rotation.w + pose.rotation.x * pose.rotation.x +
                    pose.rotation.y * pose.rotation.y + pose.rotation.z * pose.rotation.z;
  if (!isFinite(pose.point) || !isFinite(pose.velocity) || !isFinite(pose.angular_velocity) || !(std::abs(n2 - 1.0) < 1e-9))
    throw InputError("plane '" + p.name + "': the pose must be finite with a unit rotation");
  p.point = pose.point;
  p.normal = rotate(pose.rotation, model_.planes[k].normal);
  p.velocity = pose.velocity;
  p.angular_velocity = pose.angular_velocity;
  plane_rotation_[k] = pose.rotation;
  pose_given_[k] = 1;
}

void Simulation::setTimeStep(double dt) {
  if (!(dt > 0.0 && std::isfinite(dt))) throw InputError("the time step must be positive and finite");
  time_origin_ = time_;
  step_origin_ = step_;
  model_.dt = dt;
}

void Simulation::setFriction(double mu) {
  if (!(mu >= 0.0 && std::isfinite(mu))) throw InputError("the friction coefficient must be zero or positive");
  model_.contact.mu = mu;
}

void Simulation::advance(std::int64_t steps, const std::function<void()>& between, BodySync sync) {
  for (std::int64_t s = 0; s < steps; ++s) {
    step_threads_ = tuner_.threadsForStep();
    const auto t0 = detail::Clock::now();
    const double inside0 = domain_.secondsInside();
    for (std::size_t k = 0; k < planes_.size(); ++k) {
      if (!pose_given_[k]) planes_[k].point += model_.dt * planes_[k].velocity;
      pose_given_[k] = 0;
    }
    if (membrane_.moveCarried(frames(), kinematics_)) bodies_behind_ = true;
    bodyContactPass(true, model_.dt);
    time_ = time_origin_ + static_cast<double>(step_ + 1 - step_origin_) * model_.dt;
    ++step_;
    addMembraneForces(s + 1 < steps && between ? &between : nullptr, true);
    const double took = detail::secondsSince(t0);
    tuner_.stepTook(took);
    domain_.countWork(took, inside0);
  }
  step_threads_ = threads_;
  if (sync == BodySync::Now) syncBodies();
}

void Simulation::setMembrane(Membrane membrane, std::vector<int> carried_by) {
  if (membrane_.present()) throw InputError("the simulation already has a membrane");
  attachMembrane(std::move(membrane), std::move(carried_by));
  membrane_.placeInFrames(frames(), kinematics_);
  membrane_.gather(0, bodies_.size(), kinematics_);
  addMembraneForces(nullptr, false);
}

void Simulation::attachMembrane(Membrane membrane, std::vector<int> carried_by) {
  membrane_ = detail::AttachedMembrane(std::move(membrane), std::move(carried_by), planes_.size(), bodies_,
                                       {domain_.ownedBegin(), domain_.ownedEnd(), domain_.link()});
  membrane_.setSliding(carried_slide_);
}

void Simulation::addMembraneForces(const std::function<void()>* between, bool step) {
  if (!membrane_.present()) {
    if (between) (*between)();
    return;
  }
  const auto t0 = Clock::now();
  membrane_.addForces(bodies_.wrench, kinematics_, frames(), plane_loads_, model_.dt, step_threads_, between, step);
  times_.membrane += secondsSince(t0);
}

void Simulation::packRecords(const std::vector<double>* mobility) {
  const std::int64_t n = static_cast<std::int64_t>(bodies_.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const double m = mobility ? (*mobility)[i] : kinematics_[i].mobility;
    detail::packRecords(bodies_, static_cast<std::size_t>(i), m, kinematics_[i], spin_[i]);
    orientation_.set(static_cast<std::size_t>(i), bodies_.orientation[i]);
  }
  bodies_behind_ = false;
}

void Simulation::syncBodies() {
  if (!bodies_behind_) return;
  const std::int64_t n = static_cast<std::int64_t>(bodies_.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const detail::KinematicRecord& k = kinematics_[i];
    const detail::SpinRecord& s = spin_[i];
    bodies_.position[i] = {k.x, k.y, k.z};
    bodies_.velocity[i] = {k.vx, k.vy, k.vz};
    bodies_.angular_velocity[i] = {s.wx, s.wy, s.wz};
    bodies_.orientation[i] = orientation_.get(static_cast<std::size_t>(i));
  }
  bodies_behind_ = false;
}

void Simulation::syncPositions() {
  if (!bodies_behind_) return;
  const std::int64_t n = static_cast<std::int64_t>(bodies_.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) bodies_.position[i] = {kinematics_[i].x, kinematics_[i].y, kinematics_[i].z};
}

const BodyStore& Simulation::bodies() const {
  if (bodies_behind_)
    throw std::logic_error("Simulation::bodies: the store is behind the packed records; call syncBodies() first");
  return bodies_;
}


void Simulation::addWallForces(std::size_t block, double dt_history, WallLoad* plane_loads, WallLoad& cylinder_load) {
  const std::size_t begin = block * kBlock, end = std::min(bodies_.size(), begin + kBlock);
  const detail::KernelSet& kernels = *kernels_;
  // The bodies the sweep found on some wall (near_walls_); the rest are passed over.
  std::array<std::uint32_t, kBlock + 1> body, near;
  const detail::WallCandidates candidates{
      kinematics_.data(), spin_.data(), body.data(), near.data(),
      detail::findWallCandidates(near_walls_.data(), bodies_.touches_walls.data(), begin, end, body.data(), near.data())};
  // The block's contacts of the last step, in wall and body order, read alongside the new ones;
  // a contact not found again is dropped, and with it its history.
  const std::vector<detail::WallContact>& last = wall_contacts_.last(block);
  std::vector<detail::WallContact>& next = wall_contacts_.next(block);
  next.clear();
  std::size_t old = 0;
  detail::ContactBatch batch;
  // Rolling resistance's part of the batch: only where the law has it (the law is the same on
  // every wall but for the planes' friction).
  std::optional<detail::RollingBatch> rolling_batch;
  if (model_.contact.rolls()) rolling_batch.emplace();
  detail::RollingBatch* rolling = rolling_batch ? &*rolling_batch : nullptr;
  // One wall at a time, in wall order: a body's wrench gets its walls' forces in wall order and
  // a wall's load its bodies' in body order, whatever the batches.
  const ContactParams plane_law = model_.planeContact();
  const auto contactsWith = [&](std::uint32_t w, const auto& collect, const ContactParams& law, const Vec3& reference,
                                WallLoad& load) {
    for (std::size_t first = 0; first < candidates.count;) {
      first = collect(first);
      const std::size_t slot = next.size();
      for (std::size_t k = 0; k < batch.size; ++k) {
        const std::uint32_t i = batch.body[k];
        while (old < last.size() && (last[old].wall < w || (last[old].wall == w && last[old].body < i))) ++old;
        const bool had = old < last.size() && last[old].wall == w && last[old].body == i;
        const Vec3 s = had ? last[old].s : Vec3{}, a = had ? last[old].rolling : Vec3{};
        batch.sx[k] = s.x, batch.sy[k] = s.y, batch.sz[k] = s.z;
        if (rolling) rolling->ax[k] = a.x, rolling->ay[k] = a.y, rolling->az[k] = a.z;
        next.push_back({s, i, w, a});
      }
      applyWallContacts(batch, rolling, next.data() + slot, law, reference, load, dt_history);
    }
  };
  for (std::uint32_t w = 0; w < planes_.size(); ++w)
    contactsWith(
        w,
        [&](std::size_t first) { return kernels.collect_plane(candidates, first, planes_[w], 1u << w, batch, rolling); },
        plane_law, planes_[w].point, plane_loads[w]);
  if (model_.cylinder)
    contactsWith(
        static_cast<std::uint32_t>(planes_.size()),
        [&](std::size_t first) { return kernels.collect_cylinder(candidates, first, *model_.cylinder, batch, rolling); },
        model_.contact, model_.cylinder->center, cylinder_load);
  wall_contacts_.commit(block);
}

// The law over the batch (one wall's contacts), then each contact's force, torque and count into
// its body's wrench and the wall's load, in the order they were collected; their displacements
// (and rolling angles, where `rolling` is given) into `contacts`, one per batch entry.
void Simulation::applyWallContacts(detail::ContactBatch& batch, detail::RollingBatch* rolling,
                                   detail::WallContact* contacts, const ContactParams& law, const Vec3& reference,
                                   WallLoad& load, double dt_history) {
  kernels_->contact_law(law, model_.dt, dt_history, batch);
  if (rolling) kernels_->rolling_law(law, dt_history, batch, *rolling);
  kernels_->apply_wall_forces(batch, rolling, kinematics_.data(), bodies_.wrench.data(), reference, load);
  for (std::size_t k = 0; k < batch.size; ++k) contacts[k].s = {batch.sx[k], batch.sy[k], batch.sz[k]};
  if (rolling)
    for (std::size_t k = 0; k < batch.size; ++k) contacts[k].rolling = {rolling->ax[k], rolling->ay[k], rolling->az[k]};
  batch.size = 0;
}

std::size_t Simulation::pairContactCount() const {
  std::array<double, 1> touching{0.0};  // contacts counted at both ends, walls' once
  for (std::size_t i = domain_.ownedBegin(); i < domain_.ownedEnd(); ++i) touching[0] += bodies_.wrench[i].contacts;
  domain_.sumCounts(touching);
  std::size_t wall = static_cast<std::size_t>(cylinder_load_.contacts);
  for (const auto& l : plane_loads_) wall += static_cast<std::size_t>(l.contacts);
  return (static_cast<std::size_t>(touching[0]) - wall) / 2;
}

std::vector<std::pair<std::int64_t, std::int64_t>> Simulation::calcTouchingPairs() const {
  const BodyStore& b = bodies_;
  // The rows of the owned bodies: each pair is in one of them. The ids, of every rank, travel as
  // doubles: whole numbers far below 2^53, exact.
  const std::size_t begin = list_.offsets[domain_.ownedBegin()], end = list_.offsets[domain_.ownedEnd()];
  const std::vector<double> overlap = pairOverlaps(begin, end);
  std::vector<double> mine;
  for (std::size_t e = begin; e < end; ++e) {
    const auto i = list_.owners[e], j = list_.partners[e];
    if (overlap[e - begin] > 0.0)
      mine.insert(mine.end(), {static_cast<double>(std::min(b.id[i], b.id[j])), static_cast<double>(std::max(b.id[i], b.id[j]))});
  }
  const std::vector<double> all = domain_.gatherAll(std::move(mine));
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  for (std::size_t k = 0; k + 1 < all.size(); k += 2)
    pairs.emplace_back(static_cast<std::int64_t>(all[k]), static_cast<std::int64_t>(all[k + 1]));
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

void Simulation::scaleVelocities(double factor) {
  syncBodies();
  BodyStore& b = bodies_;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (b.fixed[i]) continue;
    b.velocity[i] = factor * b.velocity[i];
    b.angular_velocity[i] = factor * b.angular_velocity[i];
  }
  packRecords();
}

Simulation::MotionNorms Simulation::calcMassWeightedNorms() const {
  const std::array<double, 2> n = sumByBlocks<2>([&](std::size_t i, std::array<double, 2>& sums) {
    if (bodies_.fixed[i]) return;
    const detail::KinematicRecord& k = kinematics_[i];
    const detail::SpinRecord& s = spin_[i];
    const Wrench& w = bodies_.wrench[i];
    sums[0] += bodies_.mass[i] * norm2(Vec3{k.vx, k.vy, k.vz});
    sums[1] += bodies_.inv_mass[i] * norm2(w.force) + s.inv_inertia * norm2(w.torque);
    if (s.inv_inertia > 0.0) sums[0] += norm2(Vec3{s.wx, s.wy, s.wz}) / s.inv_inertia;
  });
  return {n[0], n[1]};
}

void Simulation::steerVelocities(double keep, double toward) {
  const std::int64_t n = static_cast<std::int64_t>(bodies_.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    if (bodies_.fixed[i]) continue;
    detail::KinematicRecord& k = kinematics_[i];
    detail::SpinRecord& s = spin_[i];
    const Wrench& w = bodies_.wrench[i];
    const double a = toward * bodies_.inv_mass[i], b = toward * s.inv_inertia;
    k.vx = keep * k.vx + a * w.force.x;
    k.vy = keep * k.vy + a * w.force.y;
    k.vz = keep * k.vz + a * w.force.z;
    s.wx = keep * s.wx + b * w.torque.x;
    s.wy = keep * s.wy + b * w.torque.y;
    s.wz = keep * s.wz + b * w.torque.z;
  }
  bodies_behind_ = true;
}

// Per-body values summed block by block over the owned bodies, then the job's blocks in order,
// on every rank: the same sums for any rank count.
template <std::size_t K, class PerBody>
std::array<double, K> Simulation::sumByBlocks(const PerBody& add) const {
  std::vector<double> blocks;
  const std::size_t owned_end = domain_.ownedEnd();
  for (std::size_t begin = domain_.ownedBegin(); begin < owned_end; begin += kBlock) {
    std::array<double, K> sums{};
    for (std::size_t i = begin; i < std::min(owned_end, begin + kBlock); ++i) add(i, sums);
    blocks.insert(blocks.end(), sums.begin(), sums.end());
  }
  blocks = domain_.gatherAll(std::move(blocks));
  std::array<double, K> total{};
  for (std::size_t b = 0; b + K <= blocks.size(); b += K)
    for (std::size_t k = 0; k < K; ++k) total[k] += blocks[b + k];
  return total;
}

// The energies, powers and momenta read the packed records, which are current whether or not the
// store is.
double Simulation::calcKineticEnergy() const {
  const BodyStore& b = bodies_;
  return sumByBlocks<1>([&](std::size_t i, std::array<double, 1>& e) {
    const double inertia = 0.4 * b.mass[i] * b.radius[i] * b.radius[i];
    const Vec3 v{kinematics_[i].vx, kinematics_[i].vy, kinematics_[i].vz}, w{spin_[i].wx, spin_[i].wy, spin_[i].wz};
    e[0] += 0.5 * b.mass[i] * norm2(v) + (b.rotates[i] ? 0.5 * inertia * norm2(w) : 0.0);
  })[0];
}

double Simulation::calcElasticEnergy() const {
  const BodyStore& b = bodies_;
  const ContactParams& law = model_.contact;
  double e = 0.0;
  const std::vector<double> overlap = pairOverlaps(0, list_.entryCount());
  for (std::size_t k = 0; k < list_.entryCount(); ++k)
    if (overlap[k] > 0.0)
      e += contactElasticEnergy(law, overlap[k], list_.history(k),
                                rollingRadius(b.radius[list_.owners[k]], b.radius[list_.partners[k]]), list_.rolling(k));
  // The walls' contacts, found by the wall pass's collection with every body a candidate.
  std::vector<std::uint32_t> body, near;
  for (std::size_t i = 0; i < b.size(); ++i)
    if (b.touches_walls[i]) body.push_back(static_cast<std::uint32_t>(i)), near.push_back(0xffffu);
  const detail::WallCandidates candidates{kinematics_.data(), spin_.data(), body.data(), near.data(), body.size()};
  detail::ContactBatch batch;
  const auto add = [&](std::size_t wall, const auto& collect) {
    for (std::size_t first = 0; first < candidates.count; batch.size = 0) {
      first = collect(first);
      for (std::size_t k = 0; k < batch.size; ++k) {
        const detail::WallContact* c = wall_contacts_.find(batch.body[k], wall);
        if (c) e += contactElasticEnergy(law, batch.overlap[k], c->s, b.radius[batch.body[k]], c->rolling);
        else e += contactElasticEnergy(law, batch.overlap[k], {});
      }
    }
  };
  for (std::size_t w = 0; w < planes_.size(); ++w)
    add(w, [&](std::size_t first) {
      return kernels_->collect_plane(candidates, first, planes_[w], 1u << w, batch, nullptr);
    });
  if (model_.cylinder)
    add(planes_.size(), [&](std::size_t first) {
      return kernels_->collect_cylinder(candidates, first, *model_.cylinder, batch, nullptr);
    });
  return e;
}

// The overlap of the pairs of list entries [begin, end), 0 where a pair does not touch [m].
std::vector<double> Simulation::pairOverlaps(std::size_t begin, std::size_t end) const {
  std::vector<double> overlap(end - begin);
  // The overlaps read the records alone: no wrench, no histories.
  const detail::PairContext context{model_.contact, model_.dt, 0.0, kinematics_.data(), spin_.data(), nullptr,
                                    static_cast<std::uint32_t>(bodies_.size())};
  kernels_->pair_overlaps(context, {list_.owners.data(), list_.partners.data(), nullptr, nullptr, nullptr, begin, end},
                          overlap.data());
  return overlap;
}

double Simulation::calcContactPower() const {
  return sumByBlocks<1>([&](std::size_t i, std::array<double, 1>& p) {
    const detail::KinematicRecord& k = kinematics_[i];
    const detail::SpinRecord& s = spin_[i];
    const Wrench& w = bodies_.wrench[i];
    p[0] += dot(w.force, {k.vx, k.vy, k.vz}) + dot(w.torque, {s.wx, s.wy, s.wz});
  })[0];
}

Vec3 Simulation::calcLinearMomentum() const {
  const BodyStore& b = bodies_;
  Vec3 p;
  for (std::size_t i = 0; i < b.size(); ++i) p += b.mass[i] * Vec3{kinematics_[i].vx, kinematics_[i].vy, kinematics_[i].vz};
  return p;
}

Vec3 Simulation::calcAngularMomentum(const Vec3& origin) const {
  const BodyStore& b = bodies_;
  Vec3 l;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double inertia = 0.4 * b.mass[i] * b.radius[i] * b.radius[i];
    const Vec3 x = positionOf(kinematics_[i]), v{kinematics_[i].vx, kinematics_[i].vy, kinematics_[i].vz}, w{spin_[i].wx, spin_[i].wy, spin_[i].wz};
    l += b.mass[i] * cross(x - origin, v) + inertia * w;
  }
  return l;
}

}  // namespace triax
