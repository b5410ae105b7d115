#pragma once
// The bodies of a granular system, as a structure of arrays.
//
// Every body is a sphere. Storage order is not identity: the neighbour search re-sorts the
// arrays for locality, so a body is known by its id (stable, unique, what files and contact
// histories use). Kinds of body:
//   - a free grain: translates and rotates under its forces;
//   - a non-rotating body (inverse inertia 0): translates, its spin never changes (membrane nodes);
//   - a fixed body (inverse mass and inverse inertia 0): keeps the velocity and spin it was given
//     and moves with them; forces on it are still summed (so they can be read). Whoever drives it
//     (a platen carrying membrane nodes) sets its velocity.
// Velocities are the leap-frog half-step values v(t - dt/2); positions and forces are at t.
// Forces and torques of a body sit in one 64-byte record (Wrench), so a vector contact loop
// adds a pair's contribution with one load and one store.
#include <cstdint>
#include <numbers>
#include <span>
#include <tuple>
#include <vector>

#include "triax/granular/BodyRows.hpp"
#include "triax/granular/Quaternion.hpp"
#include "triax/granular/StateFields.hpp"
#include "triax/granular/Vec3.hpp"

namespace triax {

// What the contacts (grains and walls) put on a body: force [N], torque about its centre [N m],
// and the number of touching partners (a whole number, kept as a double so it adds with the rest).
struct alignas(64) Wrench {
  Vec3 force;
  Vec3 torque;
  double contacts = 0.0;
  double unused = 0.0;  // padding, which a vector loop may write
  bool operator==(const Wrench& o) const { return force == o.force && torque == o.torque && contacts == o.contacts; }
};

// Mass of a solid sphere [kg] of radius [m] and density [kg/m^3].
inline double sphereMass(double radius, double density) {
  return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

struct SphereSpec {
  std::int64_t id = 0;
  Vec3 position;          // [m]
  double radius = 0.0;    // [m]
  double density = 0.0;   // [kg/m^3]
  Vec3 velocity;          // [m/s]
  Vec3 angular_velocity;  // [rad/s]
  bool fixed = false;     // kinematic: not accelerated by forces
  bool rotates = true;    // false: spin stays as given (membrane nodes)
  std::int32_t group = -1;  // bodies of one non-negative group never touch (one membrane's nodes)
  bool touches_walls = true;  // false: walls ignore the body (membrane nodes lie outside the platens)
};

// Per-body rows (BodyRows.hpp): every array is one of the StateFields below, and whatever moves
// bodies walks that list, so a new per-body field is its member and its line there.
class BodyStore {
 public:
  std::vector<std::int64_t> id;
  std::vector<Vec3> position;          // [m]
  std::vector<Vec3> velocity;          // [m/s], half step behind position
  std::vector<Vec3> angular_velocity;  // [rad/s], ground frame, half step behind
  std::vector<Quaternion> orientation;
  std::vector<double> radius;       // [m]
  std::vector<double> density;      // [kg/m^3]
  std::vector<double> mass;         // [kg]
  std::vector<double> inv_mass;     // [1/kg], 0 for fixed bodies
  std::vector<double> inv_inertia;  // [1/(kg m^2)], 0 for fixed and non-rotating bodies
  std::vector<std::uint8_t> fixed;
  std::vector<std::uint8_t> rotates;
  std::vector<std::int32_t> group;  // exclusion group, -1 for none
  std::vector<std::uint8_t> touches_walls;
  std::vector<Wrench> wrench;  // contact forces at the current positions

  std::size_t size() const { return id.size(); }
  int contactCount(std::size_t i) const { return static_cast<int>(wrench[i].contacts); }

  // Appends a sphere; throws InputError on a non-positive radius or density, or a non-finite value.
  void add(const SphereSpec& spec);

  // Reorders every array: new index k holds the body that was at old index order[k].
  void permute(std::span<const std::uint32_t> order) { permuteRows(*this, order); }

  // Throws InputError naming the first id that occurs twice.
  void checkUniqueIds() const;

  SphereSpec spec(std::size_t i) const;

  bool operator==(const BodyStore&) const = default;
};

template <>
struct StateFields<BodyStore> {
  static constexpr auto fields() {
    using B = BodyStore;
    return std::tuple{StateField{"id", &B::id},
                      StateField{"position", &B::position},
                      StateField{"velocity", &B::velocity},
                      StateField{"angular_velocity", &B::angular_velocity},
                      StateField{"orientation", &B::orientation},
                      StateField{"radius", &B::radius},
                      StateField{"density", &B::density},
                      StateField{"mass", &B::mass},
                      StateField{"inv_mass", &B::inv_mass},
                      StateField{"inv_inertia", &B::inv_inertia},
                      StateField{"fixed", &B::fixed},
                      StateField{"rotates", &B::rotates},
                      StateField{"group", &B::group},
                      StateField{"touches_walls", &B::touches_walls},
                      StateField{"wrench", &B::wrench}};
  }
};

}  // namespace triax
