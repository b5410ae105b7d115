#include "triax/granular/Simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "triax/granular/ContactGeometry.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/Integrator.hpp"

namespace triax {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

SphereKinematics kinematics(const BodyStore& b, std::size_t i) {
  return {b.position[i], b.velocity[i], b.angular_velocity[i], b.radius[i]};
}

}  // namespace

Simulation::Simulation(Model model, BodyStore bodies, int threads)
    : model_(std::move(model)), bodies_(std::move(bodies)), planes_(model_.planes) {
  model_.validate();
  bodies_.checkUniqueIds();
  setThreads(threads);
  plane_history_.assign(planes_.size(), std::vector<Vec3>(bodies_.size()));
  cylinder_history_.assign(bodies_.size(), Vec3{});
  mobility_.assign(bodies_.size(), 0.0);
  plane_loads_.assign(planes_.size(), WallLoad{});
  rebuildNeighbors();
  computeForces(0.0);
}

void Simulation::setThreads(int threads) {
  if (threads < 1) throw InputError("thread count must be at least 1, got " + std::to_string(threads));
  threads_ = threads;
}

void Simulation::setPlaneMotion(std::size_t k, const Vec3& point, const Vec3& velocity) {
  planes_.at(k).point = point;
  planes_.at(k).velocity = velocity;
}

void Simulation::advance(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) {
    auto t0 = Clock::now();
    integrate();
    for (auto& p : planes_) p.point += model_.dt * p.velocity;
    time_ = static_cast<double>(step_ + 1) * model_.dt;
    ++step_;
    times_.integrate += secondsSince(t0);

    const double half_skin = 0.5 * model_.skin;
    t0 = Clock::now();
    if (list_.maxDisplacement2(bodies_.position) > half_skin * half_skin) rebuildNeighbors();
    times_.neighbor += secondsSince(t0);

    computeForces(model_.dt);
  }
}

void Simulation::rebuildNeighbors() {
  std::vector<std::vector<Vec3>*> per_body;
  for (auto& h : plane_history_) per_body.push_back(&h);
  per_body.push_back(&cylinder_history_);
  list_.build(bodies_, model_.skin, per_body);
}

void Simulation::integrate() {
  const std::int64_t n = static_cast<std::int64_t>(bodies_.size());
  int bad = -1;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : bad)
  for (std::int64_t i = 0; i < n; ++i) {
    integrateBody(bodies_, static_cast<std::size_t>(i), model_.dt, model_.gravity);
    if (!isFinite(bodies_.position[i]) || !isFinite(bodies_.velocity[i])) bad = std::max(bad, static_cast<int>(i));
  }
  if (bad >= 0)
    throw std::runtime_error("body " + std::to_string(bodies_.id[bad]) + " has a non-finite state at step " +
                             std::to_string(step_ + 1) + " (time step too large for the contact stiffness?)");
}

void Simulation::computeForces(double dt_history) {
  BodyStore& b = bodies_;
  const std::int64_t n = static_cast<std::int64_t>(b.size());

  auto t0 = Clock::now();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    mobility_[i] = dampingMobility(model_.tangential_damping, b.inv_mass[i], b.inv_inertia[i], b.radius[i],
                                   b.contacts[i]);
    b.force[i] = {};
    b.torque[i] = {};
    b.contacts[i] = 0;
  }
  const std::int64_t slabs = static_cast<std::int64_t>(list_.slabCount());
  for (std::int64_t parity = 0; parity < 2; ++parity) {
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
    for (std::int64_t k = parity; k < slabs; k += 2) computePairForces(static_cast<std::size_t>(k), dt_history);
  }
  std::size_t touching = 0;
  for (std::int64_t i = 0; i < n; ++i) touching += static_cast<std::size_t>(b.contacts[i]);
  pair_contacts_ = touching / 2;
  times_.pairs += secondsSince(t0);

  t0 = Clock::now();
  std::vector<std::vector<WallLoad>> slab_planes(slabs, std::vector<WallLoad>(planes_.size()));
  std::vector<WallLoad> slab_cylinder(slabs);
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
  for (std::int64_t k = 0; k < slabs; ++k)
    for (auto i = list_.slabBegin(k); i < list_.slabEnd(k); ++i)
      slab_cylinder[k] += computeWallForces(i, dt_history, slab_planes[k]);
  plane_loads_.assign(planes_.size(), WallLoad{});
  cylinder_load_ = {};
  for (std::int64_t k = 0; k < slabs; ++k) {
    for (std::size_t w = 0; w < planes_.size(); ++w) plane_loads_[w] += slab_planes[k][w];
    cylinder_load_ += slab_cylinder[k];
  }
  times_.walls += secondsSince(t0);
}

void Simulation::computePairForces(std::size_t slab, double dt_history) {
  BodyStore& b = bodies_;
  const ContactParams& law = model_.contact;
  for (auto i = list_.slabBegin(slab); i < list_.slabEnd(slab); ++i) {
    const SphereKinematics ki = kinematics(b, i);
    Vec3 force_i, torque_i;
    int contacts_i = 0;
    for (auto e = list_.offsets[i]; e < list_.offsets[i + 1]; ++e) {
      const auto j = list_.partners[e];
      Touch t;
      if (!touchSpheres(ki, kinematics(b, j), t)) {
        list_.history[e] = {};
        continue;
      }
      t.input.mobility = mobility_[i] + mobility_[j];
      const ContactForce f = evaluateContact(law, model_.dt, dt_history, t.input, list_.history[e]);
      const Vec3 n_x_ft = cross(t.input.normal, f.tangential);
      force_i += f.force_on_i;
      torque_i -= t.lever_i * n_x_ft;
      b.force[j] -= f.force_on_i;
      b.torque[j] -= t.lever_j * n_x_ft;
      ++contacts_i;
      ++b.contacts[j];
    }
    b.force[i] += force_i;
    b.torque[i] += torque_i;
    b.contacts[i] += contacts_i;
  }
}

WallLoad Simulation::computeWallForces(std::size_t i, double dt_history, std::vector<WallLoad>& plane_loads) {
  BodyStore& b = bodies_;
  const SphereKinematics ki = kinematics(b, i);
  auto apply = [&](const Touch& t, Vec3& s, const Vec3& reference, WallLoad& load) {
    ContactInput in = t.input;
    in.mobility = mobility_[i];
    const ContactForce f = evaluateContact(model_.contact, model_.dt, dt_history, in, s);
    b.force[i] += f.force_on_i;
    b.torque[i] -= t.lever_i * cross(in.normal, f.tangential);
    ++b.contacts[i];
    const Vec3 contact_point = ki.position - t.lever_i * in.normal;
    load.force -= f.force_on_i;
    load.torque -= cross(contact_point - reference, f.force_on_i);
    ++load.contacts;
  };
  for (std::size_t w = 0; w < planes_.size(); ++w) {
    Touch t;
    if (touchPlane(ki, planes_[w], t)) apply(t, plane_history_[w][i], planes_[w].point, plane_loads[w]);
    else plane_history_[w][i] = {};
  }
  WallLoad cylinder;
  if (model_.cylinder) {
    Touch t;
    if (touchCylinder(ki, *model_.cylinder, t)) apply(t, cylinder_history_[i], model_.cylinder->center, cylinder);
    else cylinder_history_[i] = {};
  }
  return cylinder;
}

std::vector<std::pair<std::int64_t, std::int64_t>> Simulation::calcTouchingPairs() const {
  const BodyStore& b = bodies_;
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  for (std::size_t i = 0; i < b.size(); ++i)
    for (auto e = list_.offsets[i]; e < list_.offsets[i + 1]; ++e) {
      const auto j = list_.partners[e];
      Touch t;
      if (touchSpheres(kinematics(b, i), kinematics(b, j), t))
        pairs.emplace_back(std::min(b.id[i], b.id[j]), std::max(b.id[i], b.id[j]));
    }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

double Simulation::calcKineticEnergy() const {
  const BodyStore& b = bodies_;
  double e = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double inertia = 0.4 * b.mass[i] * b.radius[i] * b.radius[i];
    e += 0.5 * b.mass[i] * norm2(b.velocity[i]) + (b.rotates[i] ? 0.5 * inertia * norm2(b.angular_velocity[i]) : 0.0);
  }
  return e;
}

double Simulation::calcElasticEnergy() const {
  const BodyStore& b = bodies_;
  const ContactParams& law = model_.contact;
  double e = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const SphereKinematics ki = kinematics(b, i);
    for (auto k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
      Touch t;
      if (touchSpheres(ki, kinematics(b, list_.partners[k]), t))
        e += contactElasticEnergy(law, t.input.overlap, list_.history[k]);
    }
    for (std::size_t w = 0; w < planes_.size(); ++w) {
      Touch t;
      if (touchPlane(ki, planes_[w], t)) e += contactElasticEnergy(law, t.input.overlap, plane_history_[w][i]);
    }
    Touch t;
    if (model_.cylinder && touchCylinder(ki, *model_.cylinder, t))
      e += contactElasticEnergy(law, t.input.overlap, cylinder_history_[i]);
  }
  return e;
}

Vec3 Simulation::calcLinearMomentum() const {
  Vec3 p;
  for (std::size_t i = 0; i < bodies_.size(); ++i) p += bodies_.mass[i] * bodies_.velocity[i];
  return p;
}

Vec3 Simulation::calcAngularMomentum(const Vec3& origin) const {
  const BodyStore& b = bodies_;
  Vec3 l;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double inertia = 0.4 * b.mass[i] * b.radius[i] * b.radius[i];
    l += b.mass[i] * cross(b.position[i] - origin, b.velocity[i]) + inertia * b.angular_velocity[i];
  }
  return l;
}

}  // namespace triax
