#include "triax/granular/detail/AttachedMembrane.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <exception>
#include <string>
#include <unordered_map>

#include "ByteStream.hpp"
#include "triax/granular/Error.hpp"

namespace triax::detail {
namespace {

Vec3 positionOf(const KinematicRecord& k) { return {k.x, k.y, k.z}; }

}  // namespace

AttachedMembrane::AttachedMembrane(Membrane membrane, std::vector<int> carried_by, std::size_t planes,
                                   const BodyStore& bodies, const BodyOwnership& own)
    : membrane_(std::move(membrane)), link_(own.link), carried_by_(std::move(carried_by)) {
  if (carried_by_.size() != membrane_.nodeCount())
    throw InputError("setMembrane: one carrying plane (or -1) is needed per membrane node");
  for (std::size_t k = 0; k < carried_by_.size(); ++k)
    if (carried_by_[k] >= 0) carried_nodes_.push_back(static_cast<std::uint32_t>(k));
  indexById(bodies);
  finishIndex(own.owned_begin, own.owned_end);
  for (std::size_t k = 0; k < node_index_.size(); ++k) {
    const std::int64_t id = membrane_.nodeIds()[k];
    const int plane = carried_by_[k];
    if (plane < -1 || plane >= static_cast<int>(planes))
      throw InputError("membrane node " + std::to_string(id) + ": no plane " + std::to_string(plane));
    if (plane >= 0 && node_index_[k] != kAbsentNode && !bodies.fixed[node_index_[k]])
      throw InputError("membrane node " + std::to_string(id) + " is carried by a plane, so it must be fixed");
  }
  node_x_.resize(node_index_.size());
  node_v_.resize(node_index_.size());
  node_f_.resize(node_index_.size());
}

void AttachedMembrane::restoreCarried(std::vector<Vec3> offsets, std::vector<Vec3> velocities) {
  carried_offset_ = std::move(offsets);
  carried_velocity_ = std::move(velocities);
}

void AttachedMembrane::placeInFrames(const PlaneFrames& frames, std::span<const KinematicRecord> kinematics) {
  carried_offset_.assign(node_index_.size(), Vec3{});
  carried_velocity_.assign(node_index_.size(), Vec3{});
  for (std::size_t k = 0; k < node_index_.size(); ++k)
    if (const int w = carried_by_[k]; w >= 0 && node_index_[k] != kAbsentNode)
      carried_offset_[k] = rotate(conjugate(frames.rotations[w]), positionOf(kinematics[node_index_[k]]) - frames.planes[w].point);
  if (link_) share(owned_nodes_, carried_offset_, carried_offset_);
}

void AttachedMembrane::reindex(const BodyStore& bodies, std::span<const std::uint64_t> old_index, std::uint64_t old_first,
                               std::size_t old_count, const BodyOwnership& own) {
  if (!present()) return;
  // A body the old window held is found by its old index; one new to the window (from another
  // rank) by its id.
  std::vector<std::size_t> new_of_old(old_count, kAbsentNode);
  std::unordered_map<std::int64_t, std::size_t> arrived;
  for (std::size_t k = 0; k < old_index.size(); ++k) {
    if (old_index[k] >= old_first && old_index[k] - old_first < old_count) new_of_old[old_index[k] - old_first] = k;
    else arrived[bodies.id[k]] = k;
  }
  for (std::size_t k = 0; k < node_index_.size(); ++k) {
    std::size_t& i = node_index_[k];
    i = i == kAbsentNode ? kAbsentNode : new_of_old[i];
    if (const auto found = arrived.find(membrane_.nodeIds()[k]); i == kAbsentNode && found != arrived.end()) i = found->second;
  }
  finishIndex(own.owned_begin, own.owned_end);
}

void AttachedMembrane::indexById(const BodyStore& bodies) {
  std::unordered_map<std::int64_t, std::size_t> index_of_id;
  for (std::size_t i = 0; i < bodies.size(); ++i) index_of_id[bodies.id[i]] = i;
  node_index_.assign(membrane_.nodeCount(), kAbsentNode);
  for (std::size_t k = 0; k < node_index_.size(); ++k) {
    const auto found = index_of_id.find(membrane_.nodeIds()[k]);
    if (found != index_of_id.end()) node_index_[k] = found->second;
    else if (!link_) throw InputError("membrane node " + std::to_string(membrane_.nodeIds()[k]) + " is not a body");
  }
}

void AttachedMembrane::finishIndex(std::size_t owned_begin, std::size_t owned_end) {
  owned_nodes_.clear();
  owned_carried_.clear();
  for (std::size_t k = 0; link_ && k < node_index_.size(); ++k)
    if (node_index_[k] >= owned_begin && node_index_[k] < owned_end) owned_nodes_.push_back(static_cast<std::uint32_t>(k));
  for (std::size_t m = 0; link_ && m < carried_nodes_.size(); ++m)
    if (const std::size_t i = node_index_[carried_nodes_[m]]; i >= owned_begin && i < owned_end)
      owned_carried_.push_back(static_cast<std::uint32_t>(m));
  if (link_) {  // every node is a body of one rank
    std::array<double, 1> owned{static_cast<double>(owned_nodes_.size())};
    link_->sumCounts(owned);
    if (owned[0] != static_cast<double>(node_index_.size()))
      throw InputError("the membrane's " + std::to_string(node_index_.size()) + " nodes are not all bodies of the job");
    planExchange();
    own_part_ = membrane_.part(owned_nodes_);
  }
  sortByBody();
}

void AttachedMembrane::share(std::span<const std::uint32_t> owned, std::vector<Vec3>& a, std::vector<Vec3>& b) const {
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

void AttachedMembrane::sortByBody() {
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

void AttachedMembrane::planExchange() {
  const auto ranks = static_cast<std::size_t>(link_->size());
  // Every node's owner (the node lists of all ranks, tagged).
  std::vector<double> mine;
  for (const std::uint32_t k : owned_nodes_) mine.insert(mine.end(), {static_cast<double>(link_->rank()), static_cast<double>(k)});
  const std::vector<double> all = link_->gatherAll(mine);
  std::vector<int> owner(node_index_.size(), -1);
  for (std::size_t m = 0; m + 1 < all.size(); m += 2) owner[static_cast<std::size_t>(all[m + 1])] = static_cast<int>(all[m]);
  // The nodes this rank's nodes pull (their springs; a triangle's corners are ends of its springs).
  std::vector<std::uint8_t> needed(node_index_.size(), 0);
  for (const std::uint32_t k : owned_nodes_)
    for (const std::uint32_t j : membrane_.neighbours(k)) needed[j] = owner[j] != link_->rank();
  receives_.assign(ranks, {});
  for (std::uint32_t k = 0; k < needed.size(); ++k)
    if (needed[k]) receives_[static_cast<std::size_t>(owner[k])].push_back(k);
  // Each owner learns what to send.
  std::vector<std::vector<std::byte>> requests(ranks);
  for (std::size_t q = 0; q < ranks; ++q) {
    ByteWriter w(requests[q]);
    for (const std::uint32_t k : receives_[q]) w.put(k);
  }
  const std::vector<std::vector<std::byte>> asked = link_->exchange(requests);
  sends_.assign(ranks, {});
  for (std::size_t q = 0; q < ranks; ++q) {
    ByteReader r(asked[q]);
    while (!r.done()) sends_[q].push_back(r.get<std::uint32_t>());
  }
}

void AttachedMembrane::exchange() {
  // Position and velocity of each node, in the order both ranks planned (planExchange).
  const auto ranks = static_cast<std::size_t>(link_->size());
  link_->awaitSends();  // out_ may still be going out
  out_.resize(ranks);
  in_.resize(ranks);
  std::vector<RankLink::Outgoing> sends;
  std::vector<RankLink::Incoming> receives;
  for (std::size_t q = 0; q < ranks; ++q) {
    std::vector<Vec3>& out = out_[q];
    out.clear();
    for (const std::uint32_t k : sends_[q]) out.insert(out.end(), {node_x_[k], node_v_[k]});
    in_[q].resize(2 * receives_[q].size());
    const int rank = static_cast<int>(q);
    if (!out.empty()) sends.push_back({rank, 0, std::as_bytes(std::span(out))});
    if (!in_[q].empty()) receives.push_back({rank, 0, std::as_writable_bytes(std::span(in_[q]))});
  }
  link_->transfer(sends, receives, {});
  for (std::size_t q = 0; q < ranks; ++q)
    for (std::size_t m = 0; m < receives_[q].size(); ++m) {
      node_x_[receives_[q][m]] = in_[q][2 * m];
      node_v_[receives_[q][m]] = in_[q][2 * m + 1];
    }
}

// A carried node moves with its plane's velocity at its place, and its sliding velocity (the
// contact law sees it), ...
bool AttachedMembrane::moveCarried(const PlaneFrames& frames, std::span<KinematicRecord> kinematics) const {
  for (const std::uint32_t k : carried_by_body_) {
    const PlaneWall& p = frames.planes[carried_by_[k]];
    const Quaternion& turn = frames.rotations[carried_by_[k]];
    const Vec3 place = p.point + rotate(turn, carried_offset_[k]);
    const Vec3 v = p.velocity + cross(p.angular_velocity, place - p.point) + rotate(turn, carried_velocity_[k]);
    KinematicRecord& r = kinematics[node_index_[k]];
    r.vx = v.x, r.vy = v.y, r.vz = v.z;
  }
  return !carried_nodes_.empty();
}

// ... and ends the step exactly at its place in the plane's frame (not where dt times that
// velocity took it, which drifts from the pose to second order in a turn).
void AttachedMembrane::placeCarried(std::size_t begin, std::size_t end, const PlaneFrames& frames,
                                    std::span<KinematicRecord> kinematics) {
  const auto by_body = [&](std::uint32_t k, std::size_t i) { return node_index_[k] < i; };
  const auto first = std::lower_bound(carried_by_body_.begin(), carried_by_body_.end(), begin, by_body);
  for (auto m = first; m != carried_by_body_.end() && node_index_[*m] < end; ++m) {
    const std::uint32_t k = *m;
    const PlaneWall& p = frames.planes[carried_by_[k]];
    const Vec3 x = p.point + rotate(frames.rotations[carried_by_[k]], carried_offset_[k]);
    KinematicRecord& r = kinematics[node_index_[k]];
    r.x = x.x, r.y = x.y, r.z = x.z;
    node_x_[k] = x;
  }
}

// The nodes' positions and velocities in membrane order, from the bodies in [begin, end) (while
// the block is in cache).
void AttachedMembrane::gather(std::size_t begin, std::size_t end, std::span<const KinematicRecord> kinematics) {
  const auto by_body = [&](std::uint32_t k, std::size_t i) { return node_index_[k] < i; };
  const auto first = std::lower_bound(nodes_by_body_.begin(), nodes_by_body_.end(), begin, by_body);
  for (auto m = first; m != nodes_by_body_.end() && node_index_[*m] < end; ++m) {
    const KinematicRecord& r = kinematics[node_index_[*m]];
    node_x_[*m] = {r.x, r.y, r.z};
    node_v_[*m] = {r.vx, r.vy, r.vz};
  }
}

void AttachedMembrane::addForces(std::span<Wrench> wrench, std::span<const KinematicRecord> kinematics,
                                 const PlaneFrames& frames, std::span<WallLoad> plane_loads, double dt, int threads,
                                 const std::function<void()>* between, bool step) {
  const std::int64_t nodes = static_cast<std::int64_t>(nodes_by_body_.size());
  // node_x_ and node_v_ are current (the body pass gathered them; on a rank, those it owns: the
  // others come from their owners). A rank computes the forces on the nodes it owns.
  if (link_) exchange();
  membrane_.calcForces(node_x_, node_v_, node_f_, threads, link_ ? &own_part_ : nullptr);
  // What acts on a carried node acts on its plane (torque about the plane's point), in membrane
  // order: its wrench so far plus its membrane force, the sum the scatter below stores.
  carried_force_.resize(carried_nodes_.size());
  carried_at_.resize(carried_nodes_.size());
  for (std::size_t m = 0; m < carried_nodes_.size(); ++m)
    if (const std::size_t i = node_index_[carried_nodes_[m]]; i != kAbsentNode) {
      carried_force_[m] = wrench[i].force + node_f_[carried_nodes_[m]];
      carried_at_[m] = positionOf(kinematics[i]);
    }
  if (link_) share(owned_carried_, carried_force_, carried_at_);
  // A sliding node pushes on its plane along the normal alone; the in-plane part moves it in the
  // plane's frame, at the pose it has now (the leap-frog of the bodies: what acts at a step's end
  // moves it in the next). Every rank steps every node alike from the shared forces.
  const MembraneParams& params = membrane_.params();
  const double step_over_mass = dt / sphereMass(0.5 * params.node_diameter, params.node_density);
  for (std::size_t m = 0; m < carried_nodes_.size(); ++m) {
    const std::uint32_t k = carried_nodes_[m];
    const int w = carried_by_[k];
    const PlaneWall& p = frames.planes[w];
    Vec3 f = carried_force_[m];
    if (slide_) {
      f = dot(f, p.normal) * p.normal;
      if (step) {
        carried_velocity_[k] += step_over_mass * rotate(conjugate(frames.rotations[w]), carried_force_[m] - f);
        carried_offset_[k] += dt * carried_velocity_[k];
      }
    }
    plane_loads[w].force += f;
    plane_loads[w].torque += cross(carried_at_[m] - p.point, f);
  }
  // The loads are complete: `between` runs on thread 0 while the others scatter the membrane's
  // forces into the bodies' wrenches, in storage order (the nodes lie scattered among the
  // grains; the membrane-order arrays are small enough to stay in cache).
  std::exception_ptr failure;
#pragma omp parallel num_threads(threads)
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
        wrench[node_index_[k]].force += node_f_[k];
      }
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace triax::detail
