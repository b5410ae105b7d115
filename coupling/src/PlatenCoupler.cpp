#include "triax/coupling/PlatenCoupler.hpp"

#include <array>
#include <cmath>
#include <string>

#include "triax/granular/Error.hpp"

namespace triax::coupling {
namespace {

Eigen::Vector3d toEigen(const Vec3& v) { return {v.x, v.y, v.z}; }
Vec3 toVec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The platen's pose from rank 0 to every rank of a job: 13 values.
void sendPose(RankLink& link, const PlanePose& p) {
  std::array<double, 13> v{p.point.x,          p.point.y,          p.point.z,          p.rotation.w,
                           p.rotation.x,       p.rotation.y,       p.rotation.z,       p.velocity.x,
                           p.velocity.y,       p.velocity.z,       p.angular_velocity.x, p.angular_velocity.y,
                           p.angular_velocity.z};
  link.broadcast(v, 0);
}

PlanePose receivePose(RankLink& link) {
  std::array<double, 13> v{};
  link.broadcast(v, 0);
  return {{v[0], v[1], v[2]}, Quaternion{v[3], v[4], v[5], v[6]}, {v[7], v[8], v[9]}, {v[10], v[11], v[12]}};
}

}  // namespace

PlanePose planePoseOf(const rigid::PlatenState& p) {
  const Eigen::Quaterniond& q = p.orientation;
  return {toVec3(p.position), Quaternion{q.w(), q.x(), q.y(), q.z()}, toVec3(p.velocity), toVec3(p.angular_velocity)};
}

PlatenCoupler::PlatenCoupler(Simulation sim, std::size_t plane, rigid::PlatenSystem platen)
    : sim_(std::move(sim)), plane_(plane), platen_(std::move(platen)) {
  if (plane_ >= sim_.planes().size()) throw InputError("coupler: the simulation has no plane " + std::to_string(plane_));
  const PlaneWall& face = sim_.planes()[plane_];
  const rigid::PlatenState& p = platen_.state();
  const double dt = sim_.model().dt;
  if (platen_.spec().step != dt)
    throw InputError("coupler: the platen's step (" + std::to_string(platen_.spec().step) +
                     " s) differs from the granular time step (" + std::to_string(dt) + " s)");
  if (std::abs(p.time - sim_.time()) > 1e-3 * dt)
    throw InputError("coupler: the platen is at time " + std::to_string(p.time) + " s, the grains at " +
                     std::to_string(sim_.time()) + " s");
  const Vec3 down = toVec3(p.orientation * Eigen::Vector3d(0, 0, -1));
  if (norm(toVec3(p.position) - face.point) > 1e-12 || norm(down - face.normal) > 1e-12)
    throw InputError("coupler: plane '" + face.name +
                     "' is not the platen's contact face (its point must be the platen's centre and its "
                     "normal the platen's -z axis)");
}

void PlatenCoupler::advance(std::int64_t steps) {
  if (steps <= 0) return;
  stepPlaten();
  // The platen's later steps overlap the end of the grains' steps (Simulation::advance).
  sim_.advance(steps, [this] { stepPlaten(); });
}

void PlatenCoupler::stepPlaten() {
  const auto t0 = std::chrono::steady_clock::now();
  if (RankLink* link = sim_.rankLink(); link && link->rank() != 0) {  // rank 0 steps the platen
    sim_.setPlanePose(plane_, receivePose(*link));
    coupling_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return;
  }
  const WallLoad& grains = sim_.planeLoads()[plane_];
  PlatenLoad load{grains.force, grains.torque};
  if (extra_) {
    const PlatenLoad more = extra_(platen_.state());
    load.force += more.force;
    load.torque += more.torque;
  }
  if (speed_control_)
    if (const std::optional<double> speed = speed_control_(sim_, platen_.state())) platen_.setAxialSpeed(*speed);
  platen_.step(toEigen(load.force), toEigen(load.torque));
  const PlanePose pose = planePoseOf(platen_.state());
  if (RankLink* link = sim_.rankLink()) sendPose(*link, pose);
  sim_.setPlanePose(plane_, pose);
  last_load_ = load;
  coupling_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace triax::coupling
