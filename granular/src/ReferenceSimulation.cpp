// docs/model.md written out plainly: "Contact geometry", "The contact law", "The tangential
// dashpot", "Time integration". None of the engine's physics headers is included on purpose.
#include "triax/granular/ReferenceSimulation.hpp"

#include <algorithm>
#include <cmath>

namespace triax {
namespace {

// One contact as the law sees it: the unit normal towards body i, the overlap, the velocity of i
// relative to the other side at the contact point, and each side's lever arm.
struct PlainContact {
  Vec3 n;
  double overlap = 0.0;
  Vec3 velocity;
  double arm_i = 0.0, arm_j = 0.0;
};

struct PlainForce {
  Vec3 on_i;        // [N]
  Vec3 tangential;  // [N]
};

// Hertz with its dashpot, then Cundall-Strack: s kept in the tangent plane and advanced by v_t
// dt_history, clipped to mu F_n / k_t, F_t = -k_t s - g_t' v_t capped at mu F_n.
PlainForce contactLaw(const Model& model, const PlainContact& c, double mobility, double dt_history, Vec3& s) {
  const ContactParams& p = model.contact;
  const double vn = dot(c.velocity, c.n);
  const Vec3 vt = c.velocity - vn * c.n;
  const double fn = std::max(0.0, p.kn * std::pow(c.overlap, 1.5) - p.gamma_n * std::pow(c.overlap, 0.5) * vn);
  s = s - dot(s, c.n) * c.n + dt_history * vt;
  const double limit = p.mu * fn;
  if (norm(s) > limit / p.kt) s = (limit / p.kt / norm(s)) * s;
  const double gamma = p.gamma_t / (1.0 + model.dt * p.gamma_t * mobility);
  Vec3 ft = -p.kt * s - gamma * vt;
  if (norm(ft) > limit) ft = (limit / norm(ft)) * ft;
  return {fn * c.n + ft, ft};
}

// How fast a tangential force at the surface of body i changes its contact point's velocity,
// 1/m + r^2/I, for the scheme of the dashpot (contacts: the body's count at the last pass).
double mobilityOf(const Model& model, const BodyStore& b, std::size_t i) {
  const double own = b.inv_mass[i] + b.radius[i] * b.radius[i] * b.inv_inertia[i];
  switch (model.tangential_damping) {
    case TangentialDamping::Explicit: return 0.0;
    case TangentialDamping::ImplicitPair: return own;
    case TangentialDamping::ImplicitNetwork: return own * std::max(1.0, static_cast<double>(b.wrench[i].contacts));
  }
  return own;
}

// The velocity of body i's surface point at lever `arm` along -n from its centre.
Vec3 surfaceVelocity(const BodyStore& b, std::size_t i, const Vec3& n, double arm) {
  return b.velocity[i] + cross(b.angular_velocity[i], -arm * n);
}

bool sphereContact(const BodyStore& b, std::size_t i, std::size_t j, PlainContact& c) {
  const Vec3 between = b.position[i] - b.position[j];
  const double distance = norm(between);
  c.overlap = b.radius[i] + b.radius[j] - distance;
  if (c.overlap <= 0.0) return false;
  c.n = (1.0 / distance) * between;
  c.arm_i = b.radius[i] - c.overlap / 2;
  c.arm_j = b.radius[j] - c.overlap / 2;
  // j's contact point lies at +arm_j n from its centre.
  c.velocity = surfaceVelocity(b, i, c.n, c.arm_i) - surfaceVelocity(b, j, -1.0 * c.n, c.arm_j);
  return true;
}

bool planeContact(const BodyStore& b, std::size_t i, const PlaneWall& w, PlainContact& c) {
  c.overlap = b.radius[i] - dot(b.position[i] - w.point, w.normal);
  if (c.overlap <= 0.0) return false;
  c.n = w.normal;
  c.arm_i = b.radius[i] - c.overlap / 2;
  const Vec3 point = b.position[i] - c.arm_i * c.n;
  c.velocity = surfaceVelocity(b, i, c.n, c.arm_i) - (w.velocity + cross(w.angular_velocity, point - w.point));
  return true;
}

bool cylinderContact(const BodyStore& b, std::size_t i, const CylinderWall& w, PlainContact& c) {
  const Vec3 from_axis = (b.position[i] - w.center) - dot(b.position[i] - w.center, w.axis) * w.axis;
  const double rho = norm(from_axis);
  c.overlap = rho + b.radius[i] - w.radius;
  if (c.overlap <= 0.0 || rho == 0.0) return false;
  c.n = (-1.0 / rho) * from_axis;
  c.arm_i = b.radius[i] - c.overlap / 2;
  c.velocity = surfaceVelocity(b, i, c.n, c.arm_i);
  return true;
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
  BodyStore& b = bodies_;
  const double dt = model_.dt;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (b.inv_mass[i] > 0.0) b.velocity[i] = b.velocity[i] + dt * (b.inv_mass[i] * b.wrench[i].force + model_.gravity);
    if (b.inv_inertia[i] > 0.0) b.angular_velocity[i] = b.angular_velocity[i] + (dt * b.inv_inertia[i]) * b.wrench[i].torque;
    b.position[i] = b.position[i] + dt * b.velocity[i];
    if (!b.rotates[i]) continue;
    const Quaternion& q = b.orientation[i];
    const Vec3& w = b.angular_velocity[i];
    // (0, w) q
    const Quaternion dq{-w.x * q.x - w.y * q.y - w.z * q.z, w.x * q.w + w.y * q.z - w.z * q.y,
                        w.y * q.w + w.z * q.x - w.x * q.z, w.z * q.w + w.x * q.y - w.y * q.x};
    Quaternion next{q.w + dt / 2 * dq.w, q.x + dt / 2 * dq.x, q.y + dt / 2 * dq.y, q.z + dt / 2 * dq.z};
    const double length = std::sqrt(next.w * next.w + next.x * next.x + next.y * next.y + next.z * next.z);
    b.orientation[i] = {next.w / length, next.x / length, next.y / length, next.z / length};
  }
  for (PlaneWall& p : planes_) p.point = p.point + dt * p.velocity;
}

void ReferenceSimulation::computeForces(double dt_history) {
  BodyStore& b = bodies_;
  const std::size_t n = b.size();
  std::vector<double> mobility(n);
  for (std::size_t i = 0; i < n; ++i) mobility[i] = mobilityOf(model_, b, i);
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
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> pair_history;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i || b.id[i] > b.id[j]) continue;  // each pair once, i the lower id
      if (b.group[i] >= 0 && b.group[i] == b.group[j]) continue;
      PlainContact c;
      if (!sphereContact(b, i, j, c)) continue;
      const auto key = std::make_pair(b.id[i], b.id[j]);
      const auto old = pair_history_.find(key);
      Vec3 s = old == pair_history_.end() ? Vec3{} : old->second;
      const PlainForce f = contactLaw(model_, c, mobility[i] + mobility[j], dt_history, s);
      if (s != Vec3{}) pair_history[key] = s;
      apply(i, c, f);
      wrench[j].force = wrench[j].force - f.on_i;
      wrench[j].torque = wrench[j].torque - c.arm_j * cross(c.n, f.tangential);
      ++wrench[j].contacts;
      touching_.push_back(key);
    }
  pair_history_ = std::move(pair_history);
  std::map<std::pair<std::size_t, std::int64_t>, Vec3> wall_history;
  const auto onWall = [&](std::size_t i, std::size_t wall, const PlainContact& c) {
    const auto key = std::make_pair(wall, b.id[i]);
    const auto old = wall_history_.find(key);
    Vec3 s = old == wall_history_.end() ? Vec3{} : old->second;
    const PlainForce f = contactLaw(model_, c, mobility[i], dt_history, s);
    if (s != Vec3{}) wall_history[key] = s;
    apply(i, c, f);
    return f;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!b.touches_walls[i]) continue;
    for (std::size_t w = 0; w < planes_.size(); ++w) {
      PlainContact c;
      if (!planeContact(b, i, planes_[w], c)) continue;
      const PlainForce f = onWall(i, w, c);
      const Vec3 point = b.position[i] - c.arm_i * c.n;
      plane_loads_[w].force = plane_loads_[w].force - f.on_i;
      plane_loads_[w].torque = plane_loads_[w].torque - cross(point - planes_[w].point, f.on_i);
      ++plane_loads_[w].contacts;
    }
    PlainContact c;
    if (model_.cylinder && cylinderContact(b, i, *model_.cylinder, c)) onWall(i, planes_.size(), c);
  }
  wall_history_ = std::move(wall_history);
  for (std::size_t i = 0; i < n; ++i) b.wrench[i] = wrench[i];
  std::sort(touching_.begin(), touching_.end());
}

}  // namespace triax
