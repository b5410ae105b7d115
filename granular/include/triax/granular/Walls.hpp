#pragma once
// Rigid walls that grains touch with the grain contact law, the wall taken as a body of
// infinite radius and mass: planes (platens) that may move, and the inside of a cylinder
// (the mould of sample preparation).
#include <string>

#include "triax/granular/Vec3.hpp"

namespace triax {

struct PlaneWall {
  std::string name;
  Vec3 point;     // a point of the plane [m]; the reference point of the wall's torque
  Vec3 normal;    // unit normal pointing to the side the grains are on
  Vec3 velocity;  // translation velocity [m/s]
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
};

}  // namespace triax
