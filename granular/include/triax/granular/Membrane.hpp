#pragma once
// The flexible membrane: overlapping, non-rotating spheres (nodes) joined by linear springs
// along the edges of a triangulated surface, with a follower pressure on every triangle.
//
// The membrane knows its nodes by their index in the membrane (0..nodeCount()-1); the bodies
// that carry them are found by id. Forces (docs/model.md, "The membrane"):
//   - spring between nodes i and j: k_s (|x_j - x_i| - L0) along x_j - x_i on i (L0 = 0 by
//     default: the elongation is the whole distance, so the lattice is always in tension), and
//     beside it a dashpot c (v_j - v_i) on i (the rubber's own damping; not in the paper);
//   - pressure on triangle (a, b, c): -sigma_c * (b - a) x (c - a) / 2, that is sigma_c times the
//     area along the inward normal, on the current geometry; a third to each corner.
// Triangles are listed counterclockwise seen from outside (the side the pressure comes from).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "triax/granular/BodyStore.hpp"

namespace triax {

struct MembraneParams {
  double node_diameter = 1e-3;    // d_m [m]
  double node_density = 100.0;    // [kg/m^3]
  double spacing = 5e-4;          // initial distance of lattice neighbours [m]
  double spring_stiffness = 0.5;  // k_s [N/m]
  double rest_length = 0.0;       // L0 [m]
  double pressure = 500.0;        // sigma_c [Pa]
  double damping = 3.2e-4;        // c [N s/m] of each spring's dashpot: 2 sqrt(k_s m) of a default node
  void validate() const;          // throws InputError naming the first impossible value
};

using Triangle = std::array<std::uint32_t, 3>;

class Membrane {
 public:
  Membrane() = default;
  // Springs along every distinct triangle edge. node_ids[k] is the body id of node k.
  Membrane(MembraneParams params, std::vector<std::int64_t> node_ids, std::vector<Triangle> triangles);

  const MembraneParams& params() const { return params_; }
  // The confining pressure sigma_c from now on [Pa]: zero or positive (a membrane does not pull).
  void setPressure(double pressure);
  std::size_t nodeCount() const { return node_ids_.size(); }
  const std::vector<std::int64_t>& nodeIds() const { return node_ids_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  std::size_t springCount() const { return spring_count_; }
  // Lattice neighbours of node k (the other ends of its springs).
  std::span<const std::uint32_t> neighbours(std::size_t k) const;

  // Spring, dashpot and pressure forces on every node [N] at the given node positions and
  // velocities (membrane order; no velocities: no dashpot). Each node sums its own springs and
  // triangles in a fixed order: deterministic for any thread count. Not for concurrent calls on
  // one Membrane (it keeps a scratch buffer). With a Part: the forces of its nodes alone (the
  // same values), from the positions and velocities of the nodes it reaches; the others' left as
  // they are.
  struct Part {
    std::vector<std::uint32_t> nodes;      // whose forces are computed
    std::vector<std::uint32_t> triangles;  // those nodes' triangles, ascending
    std::vector<std::uint32_t> reached;    // those nodes and their lattice neighbours, ascending
  };
  Part part(std::span<const std::uint32_t> nodes) const;
  void calcForces(std::span<const Vec3> x, std::span<const Vec3> v, std::span<Vec3> force, int threads = 1,
                  const Part* part = nullptr) const;

 private:
  MembraneParams params_;
  std::vector<std::int64_t> node_ids_;
  std::vector<Triangle> triangles_;
  std::size_t spring_count_ = 0;
  // Per node, CSR: lattice neighbours, and the triangles it is a corner of.
  std::vector<std::uint32_t> neighbour_begin_, neighbour_;
  std::vector<std::uint32_t> triangle_begin_, triangle_of_node_;
  // Scratch of calcForces: per triangle, a third of its pressure force [N]; per node, k_s x + c v.
  mutable std::vector<Vec3> corner_force_, spring_pull_;
};

// A membrane on the outside of a vertical cylinder, and the bodies that carry it.
struct CylindricalMembrane {
  Membrane membrane;
  std::vector<SphereSpec> nodes;  // membrane order; ring-major, counterclockwise seen from above
  int rings = 0;                  // ring 0 at z_bottom, ring rings-1 at z_top
  int nodes_per_ring = 0;
  double node_radius = 0.0;       // distance of the node centres from the axis [m]
};

// Triangular lattice on the cylinder of radius sample_radius (the sample's outside), axis along
// z through axis_xy: node centres at sample_radius + d_m / 2, so the nodes' inner surface is the
// sample's surface; as many nodes per ring as make the spacing closest to params.spacing; rings
// a spacing * sqrt(3) / 2 apart, stretched evenly so the first ring lies at z_bottom and the last
// at z_top; every second ring turned by half a spacing. Node ids first_id, first_id + 1, ...;
// nodes do not rotate, do not touch each other (exclusion group `group`) or the walls.
CylindricalMembrane makeCylindricalMembrane(const MembraneParams& params, double sample_radius, double z_bottom,
                                            double z_top, double axis_x, double axis_y, std::int64_t first_id,
                                            std::int32_t group);

// Grains that have left the membrane: a grain is outside when its centre is farther from the
// axis than the membrane node nearest to it in (angle, height), or lies above or below every
// node. grains: indices of the grains in `bodies`; node_index: body index of each membrane node.
// The grains are tested on `threads` threads (the count does not depend on it).
std::size_t countGrainsOutside(const Membrane& membrane, const BodyStore& bodies, std::span<const std::size_t> grains,
                               std::span<const std::size_t> node_index, double axis_x, double axis_y, int threads = 1);

}  // namespace triax
