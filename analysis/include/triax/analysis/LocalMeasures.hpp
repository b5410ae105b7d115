#pragma once
// Per-grain measures of the paper's analysis, from two states of the same grains (CGAL stays
// inside this library's one source file):
//   - local shear intensity S: the regular (weighted Delaunay, weights r^2) triangulation of the
//     reference state; the displacement field to the current state, linear in each tetrahedron;
//     per grain, the mean displacement gradient over its incident tetrahedra (the volume integral
//     of the gradient, which the divergence theorem makes the surface integral of n_i u_j over
//     the neighbourhood's boundary, over its volume); eps = its symmetric part;
//     S = max_k |eps_k - tr(eps) / 3| over the eigenvalues eps_k;
//   - local void ratio nu = (V_cell - V_grain) / V_grain from the grain's power cell (the
//     regular Voronoi cell, dual of the regular triangulation of a state: computeLocalMeasures
//     gives the reference state's, computePowerCells any state's).
// Grains with an infinite incident cell (on the hull) have an unbounded power cell and no
// bounded neighbourhood: they get no S and no nu and are marked as boundary grains, as are grains
// the weights hide (not vertices of the triangulation). The power cell of a grain near the hull
// is bounded but may reach out through the hull layer to the far power centres of the flat
// tetrahedra there, so nu is given only for grains whose power cell lies inside the grains'
// convex hull (NaN for the others).
#include <cstdint>
#include <span>
#include <vector>

#include "triax/granular/Vec3.hpp"

namespace triax::analysis {

struct GrainState {
  std::vector<Vec3> position;  // [m], grain k in both states is the same grain
  std::vector<double> radius;  // [m]
};

// The power cells of one state (the regular triangulation's dual).
struct PowerCells {
  std::vector<double> void_ratio;       // nu per grain (NaN where the cell is not measured)
  std::vector<double> cell_volume;      // power cell volume [m^3] (NaN likewise)
  std::vector<std::uint8_t> boundary;   // 1: on the hull or hidden (no bounded cell)
  std::vector<std::uint8_t> cell_inside;  // 1: the power cell lies inside the grains' hull (nu measured)
  std::size_t finite_cells = 0;         // tetrahedra of the triangulation
};

// S between two states, with the reference state's power cells.
struct LocalMeasures : PowerCells {
  std::vector<double> shear_intensity;  // S per grain (0 for boundary grains)
  std::vector<double> maximum_shear;    // (eps1 - eps3) / 2 per grain, from the same local strain (0 likewise)
};

// Throws InputError when the radii do not match the positions or a radius is not positive.
PowerCells computePowerCells(const GrainState& state);

// Throws InputError when the states do not match or a radius is not positive.
LocalMeasures computeLocalMeasures(const GrainState& reference, std::span<const Vec3> current_position);

// The symmetric part's largest deviatoric eigenvalue magnitude of a displacement gradient
// (G_ij = du_i / dx_j), the definition of S for one grain.
double shearIntensity(const double gradient[3][3]);

// The local maximum shear strain (eps1 - eps3) / 2 of the same symmetric part, eps1 and eps3 its
// largest and smallest principal strains. S is 4/3 of it in axisymmetric strain (eps, -eps/2,
// -eps/2) and equal to it in simple shear: S favours zones strained axisymmetrically.
double maximumShear(const double gradient[3][3]);

}  // namespace triax::analysis
