// docs/model.md written out plainly: "Contact geometry", "The contact law", "The tangential
// dashpot", "Time integration". None of the engine's kernels is included on purpose.
#include "triax/granular/ReferenceContacts.hpp"

#include <algorithm>
#include <cmath>

namespace triax::reference {
namespace {

// The velocity of a sphere's surface point at lever `arm` along -n from its centre.
Vec3 surfaceVelocity(const Side& i, const Vec3& n, double arm) { return i.velocity + cross(i.spin, -arm * n); }

}  // namespace

bool sphereContact(const Side& i, const Side& j, PlainContact& c) {
  const Vec3 between = i.position - j.position;
  const double distance = norm(between);
  c.overlap = i.radius + j.radius - distance;
  if (c.overlap <= 0.0) return false;
  c.n = (1.0 / distance) * between;
  c.arm_i = i.radius - c.overlap / 2;
  c.arm_j = j.radius - c.overlap / 2;
  // j's contact point lies at +arm_j n from its centre.
  c.velocity = surfaceVelocity(i, c.n, c.arm_i) - surfaceVelocity(j, -1.0 * c.n, c.arm_j);
  c.spin = i.spin - j.spin;
  c.rolling_radius = i.radius * j.radius / (i.radius + j.radius);
  return true;
}

bool planeContact(const Side& i, const PlaneWall& w, PlainContact& c) {
  c.overlap = i.radius - dot(i.position - w.point, w.normal);
  if (c.overlap <= 0.0) return false;
  c.n = w.normal;
  c.arm_i = i.radius - c.overlap / 2;
  c.arm_j = 0.0;
  const Vec3 point = i.position - c.arm_i * c.n;
  c.velocity = surfaceVelocity(i, c.n, c.arm_i) - (w.velocity + cross(w.angular_velocity, point - w.point));
  c.spin = i.spin - w.angular_velocity;
  c.rolling_radius = i.radius;
  return true;
}

bool cylinderContact(const Side& i, const CylinderWall& w, PlainContact& c) {
  const Vec3 from_axis = (i.position - w.center) - dot(i.position - w.center, w.axis) * w.axis;
  const double rho = norm(from_axis);
  c.overlap = rho + i.radius - w.radius;
  if (c.overlap <= 0.0 || rho == 0.0) return false;
  c.n = (-1.0 / rho) * from_axis;
  c.arm_i = i.radius - c.overlap / 2;
  c.arm_j = 0.0;
  c.velocity = surfaceVelocity(i, c.n, c.arm_i);
  c.spin = i.spin;
  c.rolling_radius = i.radius;
  return true;
}

PlainForce contactLaw(const ContactParams& p, double dt, const PlainContact& c, double mobility, double dt_history,
                      Vec3& s) {
  const double vn = dot(c.velocity, c.n);
  const Vec3 vt = c.velocity - vn * c.n;
  const double fn = std::max(0.0, p.kn * std::pow(c.overlap, 1.5) - p.gamma_n * std::pow(c.overlap, 0.5) * vn);
  s = s - dot(s, c.n) * c.n + dt_history * vt;
  const double limit = p.mu * fn;
  if (norm(s) > limit / p.kt) s = (limit / p.kt / norm(s)) * s;
  const double gamma = p.gamma_t / (1.0 + dt * p.gamma_t * mobility);
  Vec3 ft = -p.kt * s - gamma * vt;
  if (norm(ft) > limit) ft = (limit / norm(ft)) * ft;
  return {fn * c.n + ft, ft, fn};
}

Vec3 rollingTorque(const ContactParams& p, const PlainContact& c, double normal_force, double inv_inertia,
                   double dt_history, Vec3& theta) {
  const Vec3 rolling_spin = c.spin - dot(c.spin, c.n) * c.n;
  theta = theta - dot(theta, c.n) * c.n + dt_history * rolling_spin;
  const double stiffness = p.rolling_stiffness * p.kt * c.rolling_radius * c.rolling_radius;
  const double limit = p.rolling_friction * c.rolling_radius * normal_force;
  if (stiffness * norm(theta) > limit) {  // at the cap: the spring alone
    theta = (limit / (stiffness * norm(theta))) * theta;
    return -stiffness * theta;
  }
  const double dashpot = inv_inertia > 0.0 ? 2.0 * p.rolling_damping * std::sqrt(3.5 * stiffness / inv_inertia) : 0.0;
  const Vec3 torque = -stiffness * theta - dashpot * rolling_spin;
  return norm(torque) > limit ? (limit / norm(torque)) * torque : torque;
}

double mobilityOf(TangentialDamping scheme, double inv_mass, double inv_inertia, double radius, double contacts) {
  const double own = inv_mass + radius * radius * inv_inertia;
  switch (scheme) {
    case TangentialDamping::Explicit: return 0.0;
    case TangentialDamping::ImplicitPair: return own;
    case TangentialDamping::ImplicitNetwork: return own * std::max(1.0, contacts);
  }
  return own;
}

void stepBody(BodyStore& b, std::size_t i, double dt, const Vec3& gravity) {
  if (b.inv_mass[i] > 0.0) b.velocity[i] = b.velocity[i] + dt * (b.inv_mass[i] * b.wrench[i].force + gravity);
  if (b.inv_inertia[i] > 0.0) b.angular_velocity[i] = b.angular_velocity[i] + (dt * b.inv_inertia[i]) * b.wrench[i].torque;
  b.position[i] = b.position[i] + dt * b.velocity[i];
  if (!b.rotates[i]) return;
  const Quaternion& q = b.orientation[i];
  const Vec3& w = b.angular_velocity[i];
  // (0, w) q
  const Quaternion dq{-w.x * q.x - w.y * q.y - w.z * q.z, w.x * q.w + w.y * q.z - w.z * q.y,
                      w.y * q.w + w.z * q.x - w.x * q.z, w.z * q.w + w.x * q.y - w.y * q.x};
  const Quaternion next{q.w + dt / 2 * dq.w, q.x + dt / 2 * dq.x, q.y + dt / 2 * dq.y, q.z + dt / 2 * dq.z};
  const double length = std::sqrt(next.w * next.w + next.x * next.x + next.y * next.y + next.z * next.z);
  b.orientation[i] = {next.w / length, next.x / length, next.y / length, next.z / length};
}

}  // namespace triax::reference
