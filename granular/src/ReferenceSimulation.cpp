// The plain reference system: ReferenceContacts.hpp's formulas over all pairs, one thread,
// histories in ordered maps. None of the engine's kernels is included on purpose.
#include "triax/granular/ReferenceSimulation.hpp"

#include "triax/granular/ReferenceContacts.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace triax {
namespace {

using reference::PlainContact;
using reference::PlainForce;

reference::Side sideOf(const BodyStore& b, std::size_t i) {
  return {b.position[i], b.velocity[i], b.angular_velocity[i], b.radius[i]};
}

}  // namespace

ReferenceSimulation::ReferenceSimulation(Model model, BodyStore bodies)
    : model_(std::move(model)), bodies_(std::move(bodies)), planes_(model_.planes) {
  model_.validate();
  bodies_.checkUniqueIds();
  for (Wrench& w : bodies_.wrench) w = {};
  computeForces(0.0);
}

void ReferenceSimulation::advance(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) {
    integrate();
    computeForces(model_.dt);
  }
}

// Leap-frog: v(t + dt/2) = v(t - dt/2) + dt (F/m + g), x(t + dt) = x(t) + dt v(t + dt/2); the
// spin alike with T/I, then the orientation by an Euler step of dq/dt = (0, w) q / 2, normalised.
// Fixed bodies move on with their velocity and spin; non-rotating ones keep their spin.
void ReferenceSimulation::integrate() {
  const double dt = model_.dt;
  for (std::size_t i = 0; i < bodies_.size(); ++i) reference::stepBody(bodies_, i, dt, model_.gravity);
  for (PlaneWall& p : planes_) p.point = p.point + dt * p.velocity;
}

void ReferenceSimulation::computeForces(double dt_history) {
  BodyStore& b = bodies_;
  const std::size_t n = b.size();
  std::vector<double> mobility(n);
  for (std::size_t i = 0; i < n; ++i)
    mobility[i] = reference::mobilityOf(model_.tangential_damping, b.inv_mass[i], b.inv_inertia[i], b.radius[i],
                                        b.wrench[i].contacts);
  std::vector<Wrench> wrench(n);
  touching_.clear();
  plane_loads_.assign(planes_.size(), WallLoad{});
  // A contact's force on body i and its torque -arm n x F_t.
  const auto apply = [&](std::size_t i, const PlainContact& c, const PlainForce& f) {
    wrench[i].force = wrench[i].force + f.on_i;
    wrench[i].torque = wrench[i].torque - c.arm_i * cross(c.n, f.tangential);
    ++wrench[i].contacts;
  };
  // Histories live while their pair touches.
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> pair_history, pair_rolling;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i || b.id[i] > b.id[j]) continue;  // each pair once, i the lower id
      if (b.group[i] >= 0 && b.group[i] == b.group[j]) continue;
      PlainContact c;
      if (!reference::sphereContact(sideOf(b, i), sideOf(b, j), c)) continue;
      const auto key = std::make_pair(b.id[i], b.id[j]);
      const auto old = pair_history_.find(key);
      Vec3 s = old == pair_history_.end() ? Vec3{} : old->second;
      const PlainForce f = reference::contactLaw(model_.contact, model_.dt, c, mobility[i] + mobility[j], dt_history, s);
      if (s != Vec3{}) pair_history[key] = s;
      apply(i, c, f);
      wrench[j].force = wrench[j].force - f.on_i;
      wrench[j].torque = wrench[j].torque - c.arm_j * cross(c.n, f.tangential);
      ++wrench[j].contacts;
      if (model_.contact.rolls()) {
        const auto old_angle = pair_rolling_.find(key);
        Vec3 theta = old_angle == pair_rolling_.end() ? Vec3{} : old_angle->second;
        const Vec3 m = reference::rollingTorque(model_.contact, c, f.normal, b.inv_inertia[i] + b.inv_inertia[j],
                                                dt_history, theta);
        if (theta != Vec3{}) pair_rolling[key] = theta;
        wrench[i].torque = wrench[i].torque + m;
        wrench[j].torque = wrench[j].torque - m;
      }
      touching_.push_back(key);
    }
  pair_history_ = std::move(pair_history);
  pair_rolling_ = std::move(pair_rolling);
  std::map<std::pair<std::size_t, std::int64_t>, Vec3> wall_history, wall_rolling;
  const auto onWall = [&](std::size_t i, std::size_t wall, const PlainContact& c) {
    const auto key = std::make_pair(wall, b.id[i]);
    const auto old = wall_history_.find(key);
    Vec3 s = old == wall_history_.end() ? Vec3{} : old->second;
    ContactParams law = model_.contact;  // the planes' own friction where the model gives one
    if (wall < planes_.size() && model_.plane_friction) law.mu = *model_.plane_friction;
    const PlainForce f = reference::contactLaw(law, model_.dt, c, mobility[i], dt_history, s);
    if (s != Vec3{}) wall_history[key] = s;
    apply(i, c, f);
    Vec3 m;  // the rolling torque on the body; the wall takes -m
    if (law.rolls()) {
      const auto old_angle = wall_rolling_.find(key);
      Vec3 theta = old_angle == wall_rolling_.end() ? Vec3{} : old_angle->second;
      m = reference::rollingTorque(law, c, f.normal, b.inv_inertia[i], dt_history, theta);
      if (theta != Vec3{}) wall_rolling[key] = theta;
      wrench[i].torque = wrench[i].torque + m;
    }
    return std::make_pair(f, m);
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!b.touches_walls[i]) continue;
    for (std::size_t w = 0; w < planes_.size(); ++w) {
      PlainContact c;
      if (!reference::planeContact(sideOf(b, i), planes_[w], c)) continue;
      const auto [f, rolling] = onWall(i, w, c);
      const Vec3 point = b.position[i] - c.arm_i * c.n;
      plane_loads_[w].force = plane_loads_[w].force - f.on_i;
      plane_loads_[w].torque = plane_loads_[w].torque - cross(point - planes_[w].point, f.on_i) - rolling;
      ++plane_loads_[w].contacts;
    }
    PlainContact c;
    if (model_.cylinder && reference::cylinderContact(sideOf(b, i), *model_.cylinder, c)) onWall(i, planes_.size(), c);
  }
  wall_history_ = std::move(wall_history);
  wall_rolling_ = std::move(wall_rolling);
  for (std::size_t i = 0; i < n; ++i) b.wrench[i] = wrench[i];
  std::sort(touching_.begin(), touching_.end());
}

}  // namespace triax
