#include "triax/analysis/LocalMeasures.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <string>

#include "triax/granular/Error.hpp"

namespace triax::analysis {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, Kernel,
                                                               CGAL::Regular_triangulation_vertex_base_3<Kernel>>;
using CellBase = CGAL::Triangulation_cell_base_with_info_3<std::uint32_t, Kernel,
                                                           CGAL::Regular_triangulation_cell_base_3<Kernel>>;
using Tds = CGAL::Triangulation_data_structure_3<VertexBase, CellBase>;
using Regular = CGAL::Regular_triangulation_3<Kernel, Tds>;
using WeightedPoint = Kernel::Weighted_point_3;

Vec3 toVec3(const Kernel::Point_3& p) { return {p.x(), p.y(), p.z()}; }

// The adjugate of the 3x3 matrix with columns a, b, c (its inverse times its determinant).
void adjugate(const Vec3& a, const Vec3& b, const Vec3& c, double adj[3][3]) {
  // Rows of the adjugate of [a b c] are b x c, c x a, a x b.
  const Vec3 r0 = cross(b, c), r1 = cross(c, a), r2 = cross(a, b);
  const Vec3 rows[3] = {r0, r1, r2};
  for (int i = 0; i < 3; ++i) {
    adj[i][0] = rows[i].x;
    adj[i][1] = rows[i].y;
    adj[i][2] = rows[i].z;
  }
}

// The principal strains of a displacement gradient's symmetric part, ascending.
Eigen::Vector3d principalStrains(const double g[3][3]) {
  Eigen::Matrix3d eps;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) eps(i, j) = 0.5 * (g[i][j] + g[j][i]);
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(eps, Eigen::EigenvaluesOnly).eigenvalues();
}

}  // namespace

double shearIntensity(const double g[3][3]) {
  const Eigen::Vector3d k = principalStrains(g);
  const double mean = k.sum() / 3.0;
  return std::max({std::abs(k[0] - mean), std::abs(k[1] - mean), std::abs(k[2] - mean)});
}

double maximumShear(const double g[3][3]) {
  const Eigen::Vector3d k = principalStrains(g);
  return 0.5 * (k[2] - k[0]);
}

namespace {

void checkState(const GrainState& s) {
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    if (!(s.radius[i] > 0.0)) throw InputError("analysis: grain " + std::to_string(i) + " has a radius that is not positive");
    if (!isFinite(s.position[i])) throw InputError("analysis: grain " + std::to_string(i) + " has a non-finite position");
  }
}

Regular triangulate(const GrainState& s) {
  std::vector<std::pair<WeightedPoint, std::uint32_t>> points;
  points.reserve(s.position.size());
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    const Vec3& x = s.position[i];
    points.emplace_back(WeightedPoint(Kernel::Point_3(x.x, x.y, x.z), s.radius[i] * s.radius[i]),
                        static_cast<std::uint32_t>(i));
  }
  return Regular(points.begin(), points.end());
}

// Hull flags, and the power cells of the grains whose cell lies inside the hull (cells get their
// index in info()).
PowerCells powerCellsOf(const Regular& rt, const GrainState& s) {
  const std::size_t n = s.position.size();
  PowerCells out;
  out.void_ratio.assign(n, std::numeric_limits<double>::quiet_NaN());
  out.cell_volume.assign(n, 0.0);
  out.boundary.assign(n, 1);  // hidden grains stay boundary
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) out.boundary[v->info()] = 0;
  for (auto c = rt.all_cells_begin(); c != rt.all_cells_end(); ++c) {
    if (!rt.is_infinite(c)) continue;
    for (int k = 0; k < 4; ++k)
      if (!rt.is_infinite(c->vertex(k))) out.boundary[c->vertex(k)->info()] = 1;
  }
  // Power centres of the finite cells, and whether each lies inside the grains' convex hull.
  std::vector<Vec3> centre;
  std::vector<std::uint8_t> centre_inside;
  {
    std::uint32_t index = 0;
    for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
      c->info() = index++;
      ++out.finite_cells;
      const Kernel::Point_3 q = rt.dual(c);
      centre.push_back(toVec3(q));
      centre_inside.push_back(!rt.is_infinite(rt.locate(Kernel::Weighted_point_3(q), c)));
    }
  }
  // A cell is measured where it (the hull of its incident cells' power centres) lies inside the
  // grains' hull: next to the hull it reaches out to the far centres of flat cells.
  out.cell_inside.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) out.cell_inside[i] = !out.boundary[i];
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
    if (!centre_inside[c->info()])
      for (int k = 0; k < 4; ++k) out.cell_inside[c->vertex(k)->info()] = 0;
  const std::vector<std::uint8_t>& enclosed = out.cell_inside;
  // Power cells. The dual face of edge (v, w) is the polygon of the power centres of the cells
  // around the edge, in the radical plane of v and w, which the edge's line meets at m. Two cells
  // T, T' that share a facet give the face the triangle (m, c_T, c_T'), signed by the sense of
  // T -> T' about v -> w (so that a face m lies outside of still sums right); the cell volume is
  // the sum of the pyramids from the grain's centre to its faces (valid also where the centre
  // lies outside its cell). Every facet is visited once, from the cell with the lower index.
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    for (int f = 0; f < 4; ++f) {
      const auto other = c->neighbor(f);
      if (rt.is_infinite(other) || other->info() < c->info()) continue;
      const std::uint32_t b = c->vertex(f)->info();  // the vertex of c off the shared facet
      std::uint32_t facet[3];
      for (int k = 0, m = 0; k < 4; ++k)
        if (k != f) facet[m++] = c->vertex(k)->info();
      const Vec3 ct = centre[c->info()], co = centre[other->info()];
      for (int e = 0; e < 3; ++e) {
        const std::uint32_t v = facet[e], w = facet[(e + 1) % 3], a = facet[(e + 2) % 3];
        if (!enclosed[v] && !enclosed[w]) continue;
        const Vec3 pv = s.position[v], axis = s.position[w] - pv;
        const double t = 0.5 + (s.radius[v] * s.radius[v] - s.radius[w] * s.radius[w]) / (2.0 * norm2(axis));
        const Vec3 m = pv + t * axis;
        const double sense = dot(axis, cross(s.position[b] - pv, s.position[a] - pv)) >= 0.0 ? 0.5 : -0.5;
        const Vec3 area = sense * cross(ct - m, co - m);  // along v -> w when c, other turn positively
        if (enclosed[v]) out.cell_volume[v] += dot(area, m - pv) / 3.0;
        if (enclosed[w]) out.cell_volume[w] -= dot(area, m - s.position[w]) / 3.0;
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!enclosed[i]) {
      out.cell_volume[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const double grain = 4.0 / 3.0 * std::numbers::pi * s.radius[i] * s.radius[i] * s.radius[i];
    out.void_ratio[i] = (out.cell_volume[i] - grain) / grain;
  }
  return out;
}

}  // namespace

PowerCells computePowerCells(const GrainState& state) {
  if (state.radius.size() != state.position.size())
    throw InputError("analysis: a state needs one radius per position");
  checkState(state);
  return powerCellsOf(triangulate(state), state);
}

LocalMeasures computeLocalMeasures(const GrainState& ref, std::span<const Vec3> current) {
  const std::size_t n = ref.position.size();
  if (ref.radius.size() != n || current.size() != n)
    throw InputError("analysis: the two states must hold the same grains (" + std::to_string(n) + " positions, " +
                     std::to_string(ref.radius.size()) + " radii, " + std::to_string(current.size()) +
                     " current positions)");
  checkState(ref);
  for (std::size_t i = 0; i < n; ++i)
    if (!isFinite(current[i])) throw InputError("analysis: grain " + std::to_string(i) + " has a non-finite position");
  const Regular rt = triangulate(ref);
  LocalMeasures out;
  static_cast<PowerCells&>(out) = powerCellsOf(rt, ref);
  out.shear_intensity.assign(n, 0.0);
  out.maximum_shear.assign(n, 0.0);
  // S: per grain, the sum over its incident tetrahedra of V_T grad(u)_T = U adj(D) / 6 (no
  // division, so flat tetrahedra do no harm), over the sum of their volumes det(D) / 6.
  std::vector<double> gradient(9 * n, 0.0), volume(n, 0.0);
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    std::uint32_t id[4];
    for (int k = 0; k < 4; ++k) id[k] = c->vertex(k)->info();
    const Vec3 p0 = ref.position[id[0]];
    const Vec3 d1 = ref.position[id[1]] - p0, d2 = ref.position[id[2]] - p0, d3 = ref.position[id[3]] - p0;
    const Vec3 u0 = current[id[0]] - p0;
    const Vec3 e[3] = {current[id[1]] - ref.position[id[1]] - u0, current[id[2]] - ref.position[id[2]] - u0,
                       current[id[3]] - ref.position[id[3]] - u0};
    double adj[3][3];
    adjugate(d1, d2, d3, adj);
    const double det = dot(d1, cross(d2, d3));
    // G det(D) = U adj(D): U has columns e[0], e[1], e[2].
    double g[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double ui[3] = {i == 0 ? e[0].x : i == 1 ? e[0].y : e[0].z, i == 0 ? e[1].x : i == 1 ? e[1].y : e[1].z,
                              i == 0 ? e[2].x : i == 1 ? e[2].y : e[2].z};
        g[i][j] = (ui[0] * adj[0][j] + ui[1] * adj[1][j] + ui[2] * adj[2][j]) / 6.0;
      }
    for (int k = 0; k < 4; ++k) {
      double* acc = &gradient[9 * id[k]];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) acc[3 * i + j] += g[i][j];
      volume[id[k]] += det / 6.0;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (out.boundary[i] || !(volume[i] > 0.0)) continue;
    double g[3][3];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) g[a][b] = gradient[9 * i + 3 * a + b] / volume[i];
    out.shear_intensity[i] = shearIntensity(g);
    out.maximum_shear[i] = maximumShear(g);
  }

  return out;
}

}  // namespace triax::analysis
