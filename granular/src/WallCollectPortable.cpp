// The wall contacts' collection one body at a time (WallContacts.hpp), with the contact
// geometry of ContactGeometry.hpp. Compiled with -ffp-contract=off: the AVX-512 collection does
// the same operations in the same order, so the two agree bit for bit.
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/WallContacts.hpp"

namespace triax::detail {
namespace {

std::size_t findCandidates(const std::uint16_t* near, const std::uint8_t* touches_walls, std::size_t begin,
                           std::size_t end, std::uint32_t* body, std::uint32_t* bits) {
  std::size_t count = 0;
  for (std::size_t i = begin; i < end; ++i)
    if (near[i] != 0 && touches_walls[i]) body[count] = static_cast<std::uint32_t>(i), bits[count++] = near[i];
  return count;
}

// The loop both walls share: touch(kinematics, t) says whether the body touches the wall.
template <class TouchWall>
std::size_t collect(const WallCandidates& c, std::size_t first, std::uint32_t bit, WallContactBatch& batch,
                    const TouchWall& touch) {
  for (; first < c.count && batch.hasRoomForEight(); ++first) {
    if (!(c.near[first] & bit)) continue;
    const std::uint32_t i = c.body[first];
    Touch t;
    if (touch(kinematicsOf(c.kin[i], c.spin[i]), t)) batch.add(i, t, c.kin[i].mobility);
  }
  return first;
}

std::size_t collectPlane(const WallCandidates& c, std::size_t first, const PlaneWall& wall, std::uint32_t bit,
                         WallContactBatch& batch) {
  return collect(c, first, bit, batch, [&](const SphereKinematics& k, Touch& t) { return touchPlane(k, wall, t); });
}

std::size_t collectCylinder(const WallCandidates& c, std::size_t first, const CylinderWall& wall,
                            WallContactBatch& batch) {
  return collect(c, first, kCylinderBit, batch,
                 [&](const SphereKinematics& k, Touch& t) { return touchCylinder(k, wall, t); });
}

void applyForces(const WallContactBatch& b, const KinematicRecord* kin, Wrench* wrench, const Vec3& reference,
                 WallLoad& load) {
  for (std::size_t k = 0; k < b.size; ++k) {
    const Vec3 n{b.nx[k], b.ny[k], b.nz[k]}, ft{b.ftx[k], b.fty[k], b.ftz[k]};
    const Vec3 force = b.fn[k] * n + ft;
    const double lever = b.lever[k];
    const KinematicRecord& body = kin[b.body[k]];
    Wrench& w = wrench[b.body[k]];
    w.force += force;
    w.torque -= lever * cross(n, ft);
    w.contacts += 1.0;
    const Vec3 contact_point = Vec3{body.x, body.y, body.z} - lever * n;
    load.force -= force;
    load.torque -= cross(contact_point - reference, force);
    ++load.contacts;
  }
}

}  // namespace

const WallCollector& portableWallCollector() {
  static const WallCollector collector{findCandidates, collectPlane, collectCylinder, applyForces};
  return collector;
}

}  // namespace triax::detail
