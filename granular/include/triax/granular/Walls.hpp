#pragma once
// Rigid walls that grains touch with the grain contact law, the wall taken as a body of
// infinite radius and mass: planes (platens) that may move and turn, and the inside of a
// cylinder (the mould of sample preparation).
#include <string>

#include "triax/granular/Quaternion.hpp"
#include "triax/granular/Vec3.hpp"

namespace triax {

struct PlaneWall {
  std::string name;
  Vec3 point;     // a point of the plane [m]; the reference point of the wall's torque
  Vec3 normal;    // unit normal pointing to the side the grains are on
  Vec3 velocity;  // translation velocity [m/s]
  Vec3 angular_velocity{};  // [rad/s], about `point`: a contact point c moves with velocity + w x (c - point)
  bool operator==(const PlaneWall&) const = default;
};

// A plane's pose at the end of the coming step and its motion over that step (leap-frog: the
// velocities that carry it from the last pose to this one). rotation turns the plane from its
// pose in the model (normal and carried membrane nodes turn with it).
struct PlanePose {
  Vec3 point;               // [m]
  Quaternion rotation;      // relative to the model's plane
  Vec3 velocity;            // [m/s]
  Vec3 angular_velocity;    // [rad/s], ground frame
};

struct CylinderWall {
  Vec3 center;           // a point on the axis [m]; the reference point of the wall's torque
  Vec3 axis{0, 0, 1};    // unit axis direction
  double radius = 0.0;   // [m]; grains are inside
};

// What the grains put on one wall: total force and torque about the wall's reference point.
struct WallLoad {
  Vec3 force;    // [N]
  Vec3 torque;   // [N m]
  int contacts = 0;
  WallLoad& operator+=(const WallLoad& o) {
    force += o.force; torque += o.torque; contacts += o.contacts;
    return *this;
  }
  bool operator==(const WallLoad&) const = default;
};

}  // namespace triax
