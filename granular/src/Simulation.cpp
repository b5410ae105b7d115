#include "triax/granular/Simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <exception>
#include <numeric>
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
         r.walls.plane_histories.size() == planes && r.carried_by.size() == nodes &&
         r.carried_offsets.size() == nodes && r.carried_velocities.size() == nodes &&
         std::all_of(b.position.begin(), b.position.end(), finite) &&
         std::all_of(b.velocity.begin(), b.velocity.end(), finite) &&
         std::all_of(b.angular_velocity.begin(), b.angular_velocity.end(), finite) &&
         std::all_of(b.wrench.begin(), b.wrench.end(), [](const Wrench& w) { return isFinite(w.force) && isFinite(w.torque); });
}

}  // namespace

Simulation::Simulation(Model model, BodyStore bodies, int threads, KernelTarget kernel, RankLink* link)
    : model_(std::move(model)), link_(link), bodies_(std::move(bodies)) {
  setThreads(threads);
  setKernel(kernel);
  allocate();
  if (link_)
    redistribute({});  // each rank's window of the job, with its part of the lists
  else
    rebuildNeighbors();
  bodyContactPass(false, 0.0);
}

Simulation::Simulation(Model model, SimulationState r, Membrane membrane, int threads, KernelTarget kernel,
                       RankLink* link)
    : model_(std::move(model)), link_(link) {
  restore(std::move(r), std::move(membrane), threads, kernel);
}

void Simulation::restore(SimulationState r, Membrane membrane, int threads, KernelTarget kernel) {
  if (!restartFits(r, model_.planes.size(), membrane.nodeCount()))
    throw InputError("restart state does not fit the model, bodies and membrane (plane, body or node count), "
                     "or is not finite");
  NeighborList::checkSaved(r.list, r.bodies.size(), model_.skin, model_.contact_skin);
  if (link_) keepWindow(r);
  bodies_ = std::move(r.bodies);
  setThreads(threads);
  setKernel(kernel);
  allocate();
  if (link_) {
    const RankPart& part = parts_[static_cast<std::size_t>(link_->rank())];
    owned_begin_ = part.owned_begin - part.window_begin;
    owned_end_ = part.owned_end - part.window_begin;
  }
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
    carried_offset_ = std::move(r.carried_offsets);
    carried_velocity_ = std::move(r.carried_velocities);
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
  kinematics_.resize(n + 1);
  spin_.resize(n + 1);
  orientation_.resize(n);
  // The padding record: far from everything, so a padded vector lane never touches.
  kinematics_[n] = {1e30, 1e30, 1e30, 0.0, 0.0, 0.0, 0.0, 0.0};
  plane_loads_.assign(planes_.size(), WallLoad{});
  plane_contact_loads_.assign(planes_.size(), WallLoad{});
  owned_begin_ = 0;
  owned_end_ = n;
}

SimulationState Simulation::state() const {
  if (link_) throw std::logic_error("Simulation::state: on a job of several ranks, gatherState() gives the state");
  return {bodies(),        time_,         step_,         planes_, plane_rotation_, plane_loads_, plane_contact_loads_,
          cylinder_load_, wall_contacts_.toPerBody(planes_.size(), kCylinderBit), list_.state(), carried_by_,
          carried_offset_, carried_velocity_};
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
    const double inside0 = link_ ? link_->secondsInside() : 0.0;
    for (std::size_t k = 0; k < planes_.size(); ++k) {
      if (!pose_given_[k]) planes_[k].point += model_.dt * planes_[k].velocity;
      pose_given_[k] = 0;
    }
    moveCarriedNodes();
    bodyContactPass(true, model_.dt);
    time_ = time_origin_ + static_cast<double>(step_ + 1 - step_origin_) * model_.dt;
    ++step_;
    addMembraneForces(s + 1 < steps && between ? &between : nullptr, true);
    const double took = detail::secondsSince(t0);
    tuner_.stepTook(took);
    if (link_) busy_seconds_ += took - (link_->secondsInside() - inside0);
  }
  step_threads_ = threads_;
  if (sync == BodySync::Now) syncBodies();
}

void Simulation::setMembrane(Membrane membrane, std::vector<int> carried_by) {
  if (membrane_.nodeCount() > 0) throw InputError("the simulation already has a membrane");
  attachMembrane(std::move(membrane), std::move(carried_by));
  carried_offset_.assign(node_index_.size(), Vec3{});
  carried_velocity_.assign(node_index_.size(), Vec3{});
  for (std::size_t k = 0; k < node_index_.size(); ++k)
    if (const int w = carried_by_[k]; w >= 0 && node_index_[k] != kAbsentNode)
      carried_offset_[k] = rotate(conjugate(plane_rotation_[w]), positionOf(kinematics_[node_index_[k]]) - planes_[w].point);
  if (link_) shareNodeValues(owned_nodes_, carried_offset_, carried_offset_);
  gatherNodes(0, bodies_.size());
  addMembraneForces(nullptr, false);
}

void Simulation::attachMembrane(Membrane membrane, std::vector<int> carried_by) {
  if (carried_by.size() != membrane.nodeCount())
    throw InputError("setMembrane: one carrying plane (or -1) is needed per membrane node");
  membrane_ = std::move(membrane);
  carried_by_ = std::move(carried_by);
  carried_nodes_.clear();
  for (std::size_t k = 0; k < carried_by_.size(); ++k)
    if (carried_by_[k] >= 0) carried_nodes_.push_back(static_cast<std::uint32_t>(k));
  indexNodes();
  for (std::size_t k = 0; k < node_index_.size(); ++k) {
    const std::int64_t id = membrane_.nodeIds()[k];
    const int plane = carried_by_[k];
    if (plane < -1 || plane >= static_cast<int>(planes_.size()))
      throw InputError("membrane node " + std::to_string(id) + ": no plane " + std::to_string(plane));
    if (plane >= 0 && node_index_[k] != kAbsentNode && !bodies_.fixed[node_index_[k]])
      throw InputError("membrane node " + std::to_string(id) + " is carried by a plane, so it must be fixed");
  }
  node_x_.resize(node_index_.size());
  node_v_.resize(node_index_.size());
  node_f_.resize(node_index_.size());
}

void Simulation::indexNodes() {
  std::unordered_map<std::int64_t, std::size_t> index_of_id;
  for (std::size_t i = 0; i < bodies_.size(); ++i) index_of_id[bodies_.id[i]] = i;
  node_index_.assign(membrane_.nodeCount(), kAbsentNode);
  owned_nodes_.clear();
  owned_carried_.clear();
  for (std::size_t k = 0; k < node_index_.size(); ++k) {
    const auto found = index_of_id.find(membrane_.nodeIds()[k]);
    if (found != index_of_id.end()) node_index_[k] = found->second;
    else if (!link_) throw InputError("membrane node " + std::to_string(membrane_.nodeIds()[k]) + " is not a body");
    if (link_ && found != index_of_id.end() && found->second >= owned_begin_ && found->second < owned_end_)
      owned_nodes_.push_back(static_cast<std::uint32_t>(k));
  }
  for (std::size_t m = 0; link_ && m < carried_nodes_.size(); ++m)
    if (const std::size_t i = node_index_[carried_nodes_[m]]; i >= owned_begin_ && i < owned_end_)
      owned_carried_.push_back(static_cast<std::uint32_t>(m));
  if (link_) {  // every node is a body of one rank
    std::array<double, 1> owned{static_cast<double>(owned_nodes_.size())};
    link_->sumCounts(owned);
    if (owned[0] != static_cast<double>(node_index_.size()))
      throw InputError("the membrane's " + std::to_string(node_index_.size()) + " nodes are not all bodies of the job");
    planNodeExchange();
    own_part_ = membrane_.part(owned_nodes_);
  }
  sortNodesByBody();
}

void Simulation::shareNodeValues(std::span<const std::uint32_t> owned, std::vector<Vec3>& a, std::vector<Vec3>& b) const {
  std::vector<double> mine;
  for (const std::uint32_t k : owned)
    mine.insert(mine.end(), {static_cast<double>(k), a[k].x, a[k].y, a[k].z, b[k].x, b[k].y, b[k].z});
  const std::vector<double> all = link_->gatherAll(mine);
  for (std::size_t m = 0; m + 6 < all.size(); m += 7) {
    const auto k = static_cast<std::size_t>(all[m]);
    a[k] = {all[m + 1], all[m + 2], all[m + 3]};
    b[k] = {all[m + 4], all[m + 5], all[m + 6]};
  }
}

void Simulation::sortNodesByBody() {
  const auto by_body = [&](std::uint32_t a, std::uint32_t b) { return node_index_[a] < node_index_[b]; };
  nodes_by_body_.clear();
  for (std::uint32_t k = 0; k < node_index_.size(); ++k)
    if (node_index_[k] != kAbsentNode) nodes_by_body_.push_back(k);
  std::sort(nodes_by_body_.begin(), nodes_by_body_.end(), by_body);
  carried_by_body_.clear();
  for (const std::uint32_t k : carried_nodes_)
    if (node_index_[k] != kAbsentNode) carried_by_body_.push_back(k);
  std::sort(carried_by_body_.begin(), carried_by_body_.end(), by_body);
}

// The nodes' positions and velocities in membrane order, from the bodies in [begin, end) (the
// body pass calls it for each block it has just moved, while the block is in cache).
void Simulation::gatherNodes(std::size_t begin, std::size_t end) {
  const auto by_body = [&](std::uint32_t k, std::size_t i) { return node_index_[k] < i; };
  const auto first = std::lower_bound(nodes_by_body_.begin(), nodes_by_body_.end(), begin, by_body);
  for (auto m = first; m != nodes_by_body_.end() && node_index_[*m] < end; ++m) {
    const detail::KinematicRecord& r = kinematics_[node_index_[*m]];
    node_x_[*m] = {r.x, r.y, r.z};
    node_v_[*m] = {r.vx, r.vy, r.vz};
  }
}

void Simulation::addMembraneForces(const std::function<void()>* between, bool step) {
  if (node_index_.empty()) {
    if (between) (*between)();
    return;
  }
  const auto t0 = Clock::now();
  const std::int64_t nodes = static_cast<std::int64_t>(nodes_by_body_.size());
  // node_x_ and node_v_ are current (the body pass gathered them; on a rank, those it owns: the
  // others come from their owners). A rank computes the forces on the nodes it owns.
  if (link_) exchangeNodes();
  membrane_.calcForces(node_x_, node_v_, node_f_, step_threads_, link_ ? &own_part_ : nullptr);
  // What acts on a carried node acts on its plane (torque about the plane's point), in membrane
  // order: its wrench so far plus its membrane force, the sum the scatter below stores.
  carried_force_.resize(carried_nodes_.size());
  carried_at_.resize(carried_nodes_.size());
  for (std::size_t m = 0; m < carried_nodes_.size(); ++m)
    if (const std::size_t i = node_index_[carried_nodes_[m]]; i != kAbsentNode) {
      carried_force_[m] = bodies_.wrench[i].force + node_f_[carried_nodes_[m]];
      carried_at_[m] = positionOf(kinematics_[i]);
    }
  if (link_) shareNodeValues(owned_carried_, carried_force_, carried_at_);
  // A sliding node pushes on its plane along the normal alone; the in-plane part moves it in the
  // plane's frame, at the pose it has now (the leap-frog of the bodies: what acts at a step's end
  // moves it in the next). Every rank steps every node alike from the shared forces.
  const MembraneParams& params = membrane_.params();
  const double step_over_mass = model_.dt / sphereMass(0.5 * params.node_diameter, params.node_density);
  for (std::size_t m = 0; m < carried_nodes_.size(); ++m) {
    const std::uint32_t k = carried_nodes_[m];
    const int w = carried_by_[k];
    const PlaneWall& p = planes_[w];
    Vec3 f = carried_force_[m];
    if (carried_slide_) {
      f = dot(f, p.normal) * p.normal;
      if (step) {
        carried_velocity_[k] += step_over_mass * rotate(conjugate(plane_rotation_[w]), carried_force_[m] - f);
        carried_offset_[k] += model_.dt * carried_velocity_[k];
      }
    }
    plane_loads_[w].force += f;
    plane_loads_[w].torque += cross(carried_at_[m] - p.point, f);
  }
  // The loads are complete: `between` runs on thread 0 while the others scatter the membrane's
  // forces into the bodies' wrenches, in storage order (the nodes lie scattered among the
  // grains; the membrane-order arrays are small enough to stay in cache).
  std::exception_ptr failure;
#pragma omp parallel num_threads(step_threads_)
  {
    const std::int64_t team = omp_get_num_threads(), t = omp_get_thread_num();
    const bool hook = between != nullptr;
    if (hook && t == 0) {
      try {
        (*between)();
      } catch (...) {
        failure = std::current_exception();
      }
    }
    const std::int64_t workers = hook && team > 1 ? team - 1 : team, w = hook && team > 1 ? t - 1 : t;
    if (w >= 0)
      for (std::int64_t m = nodes * w / workers; m < nodes * (w + 1) / workers; ++m) {
        const std::uint32_t k = nodes_by_body_[m];
        bodies_.wrench[node_index_[k]].force += node_f_[k];
      }
  }
  times_.membrane += secondsSince(t0);
  if (failure) std::rethrow_exception(failure);
}

// A carried node moves with its plane's velocity at its place, and its sliding velocity (the
// contact law sees it), ...
void Simulation::moveCarriedNodes() {
  for (const std::uint32_t k : carried_by_body_) {
    const PlaneWall& p = planes_[carried_by_[k]];
    const Quaternion& turn = plane_rotation_[carried_by_[k]];
    const Vec3 place = p.point + rotate(turn, carried_offset_[k]);
    const Vec3 v = p.velocity + cross(p.angular_velocity, place - p.point) + rotate(turn, carried_velocity_[k]);
    detail::KinematicRecord& r = kinematics_[node_index_[k]];
    r.vx = v.x, r.vy = v.y, r.vz = v.z;
  }
  if (!carried_nodes_.empty()) bodies_behind_ = true;
}

// ... and ends the step exactly at its place in the plane's frame (not where dt times that
// velocity took it, which drifts from the pose to second order in a turn). The body pass calls
// it for each block it has just moved.
void Simulation::placeCarriedNodes(std::size_t begin, std::size_t end) {
  const auto by_body = [&](std::uint32_t k, std::size_t i) { return node_index_[k] < i; };
  const auto first = std::lower_bound(carried_by_body_.begin(), carried_by_body_.end(), begin, by_body);
  for (auto m = first; m != carried_by_body_.end() && node_index_[*m] < end; ++m) {
    const std::uint32_t k = *m;
    const PlaneWall& p = planes_[carried_by_[k]];
    const Vec3 x = p.point + rotate(plane_rotation_[carried_by_[k]], carried_offset_[k]);
    detail::KinematicRecord& r = kinematics_[node_index_[k]];
    r.x = x.x, r.y = x.y, r.z = x.z;
    node_x_[k] = x;
  }
}

std::vector<std::uint32_t> Simulation::rebuildNeighbors() {
  syncBodies();
  std::vector<std::uint32_t> order = list_.build(bodies_, model_.skin, model_.contact_skin, threads_);
  displacement_bound_ = 0.0;
  wall_contacts_.reorder(order);
  std::vector<double> mobility(order.size());  // this step's, in the new order
  for (std::size_t k = 0; k < order.size(); ++k) mobility[k] = kinematics_[order[k]].mobility;
  if (!node_index_.empty()) {
    std::vector<std::size_t> new_index(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) new_index[order[k]] = k;
    for (auto& i : node_index_) i = new_index[i];
    sortNodesByBody();
  }
  packRecords(&mobility);
  return order;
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
        const Vec3 s = old < last.size() && last[old].wall == w && last[old].body == i ? last[old].s : Vec3{};
        batch.sx[k] = s.x, batch.sy[k] = s.y, batch.sz[k] = s.z;
        next.push_back({s, i, w});
      }
      applyWallContacts(batch, next.data() + slot, law, reference, load, dt_history);
    }
  };
  for (std::uint32_t w = 0; w < planes_.size(); ++w)
    contactsWith(
        w, [&](std::size_t first) { return kernels.collect_plane(candidates, first, planes_[w], 1u << w, batch); },
        plane_law, planes_[w].point, plane_loads[w]);
  if (model_.cylinder)
    contactsWith(
        static_cast<std::uint32_t>(planes_.size()),
        [&](std::size_t first) { return kernels.collect_cylinder(candidates, first, *model_.cylinder, batch); },
        model_.contact, model_.cylinder->center, cylinder_load);
  wall_contacts_.commit(block);
}

// The law over the batch (one wall's contacts), then each contact's force, torque and count into
// its body's wrench and the wall's load, in the order they were collected; their displacements
// into `contacts`, one per batch entry.
void Simulation::applyWallContacts(detail::ContactBatch& batch, detail::WallContact* contacts, const ContactParams& law,
                                   const Vec3& reference, WallLoad& load, double dt_history) {
  kernels_->contact_law(law, model_.dt, dt_history, batch);
  kernels_->apply_wall_forces(batch, kinematics_.data(), bodies_.wrench.data(), reference, load);
  for (std::size_t k = 0; k < batch.size; ++k) contacts[k].s = {batch.sx[k], batch.sy[k], batch.sz[k]};
  batch.size = 0;
}

std::size_t Simulation::pairContactCount() const {
  std::array<double, 1> touching{0.0};  // contacts counted at both ends, walls' once
  for (std::size_t i = owned_begin_; i < owned_end_; ++i) touching[0] += bodies_.wrench[i].contacts;
  if (link_) link_->sumCounts(touching);
  std::size_t wall = static_cast<std::size_t>(cylinder_load_.contacts);
  for (const auto& l : plane_loads_) wall += static_cast<std::size_t>(l.contacts);
  return (static_cast<std::size_t>(touching[0]) - wall) / 2;
}

std::vector<std::pair<std::int64_t, std::int64_t>> Simulation::calcTouchingPairs() const {
  const BodyStore& b = bodies_;
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  // Where there are ranks, the rows of the owned bodies: each pair is in one of them.
  const std::size_t begin = list_.offsets[owned_begin_], end = list_.offsets[owned_end_];
  const std::vector<double> overlap = pairOverlaps(begin, end);
  for (std::size_t e = begin; e < end; ++e) {
    const auto i = list_.owners[e], j = list_.partners[e];
    if (overlap[e - begin] > 0.0) pairs.emplace_back(std::min(b.id[i], b.id[j]), std::max(b.id[i], b.id[j]));
  }
  if (link_) {  // ids are whole numbers far below 2^53: exact as doubles
    std::vector<double> mine;
    for (const auto& [low, high] : pairs) mine.insert(mine.end(), {static_cast<double>(low), static_cast<double>(high)});
    const std::vector<double> all = link_->gatherAll(mine);
    pairs.clear();
    for (std::size_t k = 0; k + 1 < all.size(); k += 2)
      pairs.emplace_back(static_cast<std::int64_t>(all[k]), static_cast<std::int64_t>(all[k + 1]));
  }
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
  for (std::size_t begin = owned_begin_; begin < owned_end_; begin += kBlock) {
    std::array<double, K> sums{};
    for (std::size_t i = begin; i < std::min(owned_end_, begin + kBlock); ++i) add(i, sums);
    blocks.insert(blocks.end(), sums.begin(), sums.end());
  }
  if (link_) blocks = link_->gatherAll(blocks);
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
    if (overlap[k] > 0.0) e += contactElasticEnergy(law, overlap[k], list_.history(k));
  // The walls' contacts, found by the wall pass's collection with every body a candidate.
  std::vector<std::uint32_t> body, near;
  for (std::size_t i = 0; i < b.size(); ++i)
    if (b.touches_walls[i]) body.push_back(static_cast<std::uint32_t>(i)), near.push_back(0xffffu);
  const detail::WallCandidates candidates{kinematics_.data(), spin_.data(), body.data(), near.data(), body.size()};
  detail::ContactBatch batch;
  const auto add = [&](std::size_t wall, const auto& collect) {
    for (std::size_t first = 0; first < candidates.count; batch.size = 0) {
      first = collect(first);
      for (std::size_t k = 0; k < batch.size; ++k)
        e += contactElasticEnergy(law, batch.overlap[k], wall_contacts_.history(batch.body[k], wall));
    }
  };
  for (std::size_t w = 0; w < planes_.size(); ++w)
    add(w, [&](std::size_t first) {
      return kernels_->collect_plane(candidates, first, planes_[w], 1u << w, batch);
    });
  if (model_.cylinder)
    add(planes_.size(), [&](std::size_t first) {
      return kernels_->collect_cylinder(candidates, first, *model_.cylinder, batch);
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
