#include "triax/granular/ReferenceSimulation.hpp"

#include <algorithm>

#include "triax/granular/ContactGeometry.hpp"
#include "triax/granular/Integrator.hpp"

namespace triax {

ReferenceSimulation::ReferenceSimulation(Model model, BodyStore bodies)
    : model_(std::move(model)), bodies_(std::move(bodies)), planes_(model_.planes) {
  model_.validate();
  bodies_.checkUniqueIds();
  computeForces(0.0);
}

void ReferenceSimulation::advance(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) {
    for (std::size_t i = 0; i < bodies_.size(); ++i) integrateBody(bodies_, i, model_.dt, model_.gravity);
    for (auto& p : planes_) p.point += model_.dt * p.velocity;
    computeForces(model_.dt);
  }
}

void ReferenceSimulation::computeForces(double dt_history) {
  BodyStore& b = bodies_;
  const std::size_t n = b.size();
  std::vector<double> mobility(n);
  for (std::size_t i = 0; i < n; ++i) {
    mobility[i] = dampingMobility(model_.tangential_damping, b.inv_mass[i], b.inv_inertia[i], b.radius[i], b.wrench[i].contacts);
    b.wrench[i].force = {};
    b.wrench[i].torque = {};
    b.wrench[i].contacts = 0;
  }
  auto kin = [&](std::size_t i) {
    return SphereKinematics{b.position[i], b.velocity[i], b.angular_velocity[i], b.radius[i]};
  };
  touching_.clear();
  // Histories live while their pair touches: the pairs touching now get theirs carried over.
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> kept_history;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i || b.id[i] > b.id[j]) continue;  // each pair once, i the lower id
      if (b.group[i] >= 0 && b.group[i] == b.group[j]) continue;
      Touch t;
      if (!touchSpheres(kin(i), kin(j), t)) continue;
      const auto key = std::make_pair(b.id[i], b.id[j]);
      t.input.mobility = mobility[i] + mobility[j];
      const auto old = pair_history_.find(key);
      Vec3 s = old == pair_history_.end() ? Vec3{} : old->second;
      const ContactForce f = evaluateContact(model_.contact, model_.dt, dt_history, t.input, s);
      if (s != Vec3{}) kept_history[key] = s;
      b.wrench[i].force += f.force_on_i;
      b.wrench[j].force -= f.force_on_i;
      b.wrench[i].torque -= t.lever_i * cross(t.input.normal, f.tangential);
      b.wrench[j].torque -= t.lever_j * cross(t.input.normal, f.tangential);
      ++b.wrench[i].contacts;
      ++b.wrench[j].contacts;
      touching_.push_back(key);
    }
  pair_history_ = std::move(kept_history);
  for (std::size_t i = 0; i < n; ++i) {
    if (!b.touches_walls[i]) continue;
    auto wall = [&](bool touches, const Touch& t, std::size_t w) {
      const auto key = std::make_pair(w, b.id[i]);
      if (!touches) {
        wall_history_.erase(key);
        return;
      }
      ContactInput in = t.input;
      in.mobility = mobility[i];
      const ContactForce f = evaluateContact(model_.contact, model_.dt, dt_history, in, wall_history_[key]);
      b.wrench[i].force += f.force_on_i;
      b.wrench[i].torque -= t.lever_i * cross(in.normal, f.tangential);
      ++b.wrench[i].contacts;
    };
    for (std::size_t w = 0; w < planes_.size(); ++w) {
      Touch t;
      const bool touches = touchPlane(kin(i), planes_[w], t);
      wall(touches, t, w);
    }
    if (model_.cylinder) {
      Touch t;
      const bool touches = touchCylinder(kin(i), *model_.cylinder, t);
      wall(touches, t, planes_.size());
    }
  }
  std::sort(touching_.begin(), touching_.end());
}

}  // namespace triax
