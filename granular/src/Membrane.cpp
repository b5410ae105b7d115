#include "triax/granular/Membrane.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>
#include <utility>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

// CSR of per-node lists from (node, value) pairs, each list in ascending value order.
void buildCsr(std::size_t nodes, std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs,
              std::vector<std::uint32_t>& begin, std::vector<std::uint32_t>& values) {
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  begin.assign(nodes + 1, 0);
  for (const auto& p : pairs) ++begin[p.first + 1];
  for (std::size_t k = 0; k < nodes; ++k) begin[k + 1] += begin[k];
  values.resize(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) values[k] = pairs[k].second;
}

// A third of the pressure force on triangle (a, b, c): -sigma_c (b - a) x (c - a) / 6.
inline Vec3 cornerPressureForce(double pressure, const Vec3& a, const Vec3& b, const Vec3& c) {
  return (-pressure / 6.0) * cross(b - a, c - a);
}

}  // namespace

void MembraneParams::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InputError(std::string("membrane ") + name + " must be positive and finite, got " + std::to_string(v));
  };
  positive(node_diameter, "node_diameter");
  positive(node_density, "node_density");
  positive(spacing, "spacing");
  positive(spring_stiffness, "spring_stiffness");
  if (!(rest_length >= 0.0) || !std::isfinite(rest_length))
    throw InputError("membrane rest_length must be zero or positive, got " + std::to_string(rest_length));
  if (!(pressure >= 0.0) || !std::isfinite(pressure))
    throw InputError("membrane pressure must be zero or positive, got " + std::to_string(pressure));
  if (!(damping >= 0.0) || !std::isfinite(damping))
    throw InputError("membrane damping must be zero or positive, got " + std::to_string(damping));
}

Membrane::Membrane(MembraneParams params, std::vector<std::int64_t> node_ids, std::vector<Triangle> triangles)
    : params_(params), node_ids_(std::move(node_ids)), triangles_(std::move(triangles)) {
  params_.validate();
  const std::size_t n = node_ids_.size();
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges, corners;
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const Triangle& tri = triangles_[t];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = tri[k], b = tri[(k + 1) % 3];
      if (a >= n || b >= n || a == b)
        throw InputError("membrane triangle " + std::to_string(t) + " has an invalid corner");
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
      corners.emplace_back(a, static_cast<std::uint32_t>(t));
    }
  }
  buildCsr(n, std::move(edges), neighbour_begin_, neighbour_);
  buildCsr(n, std::move(corners), triangle_begin_, triangle_of_node_);
  spring_count_ = neighbour_.size() / 2;
}

std::span<const std::uint32_t> Membrane::neighbours(std::size_t k) const {
  return {neighbour_.data() + neighbour_begin_[k], neighbour_.data() + neighbour_begin_[k + 1]};
}

void Membrane::calcForces(std::span<const Vec3> x, std::span<const Vec3> v, std::span<Vec3> force, int threads) const {
  const double ks = params_.spring_stiffness, rest = params_.rest_length, pressure = params_.pressure;
  const double c = v.empty() ? 0.0 : params_.damping;
  const std::int64_t n = static_cast<std::int64_t>(nodeCount());
  const std::int64_t triangles = static_cast<std::int64_t>(triangles_.size());
  corner_force_.resize(triangles_.size());
  spring_pull_.resize(nodeCount());
#pragma omp parallel num_threads(threads)
  {
    // Each triangle's corner force once (it is the same for its three corners); and with zero
    // rest length, what each node's springs and dashpots pull its neighbours with, y = k_s x + c v:
    // the force on node i is then sum_j y_j - n_i y_i (n_i springs), one load per spring.
#pragma omp for schedule(static) nowait
    for (std::int64_t t = 0; t < triangles; ++t) {
      const Triangle& tri = triangles_[t];
      corner_force_[t] = cornerPressureForce(pressure, x[tri[0]], x[tri[1]], x[tri[2]]);
    }
    if (rest == 0.0) {
#pragma omp for schedule(static)
      for (std::int64_t i = 0; i < n; ++i) spring_pull_[i] = c > 0.0 ? ks * x[i] + c * v[i] : ks * x[i];
    } else {
#pragma omp barrier
    }
    // ... then every node gathers its springs and its triangles' shares in a fixed order.
#pragma omp for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      Vec3 f;
      const std::uint32_t first = neighbour_begin_[i], last = neighbour_begin_[i + 1];
      if (rest == 0.0) {
        for (std::uint32_t k = first; k < last; ++k) f += spring_pull_[neighbour_[k]];
        f -= static_cast<double>(last - first) * spring_pull_[i];
      } else {
        for (std::uint32_t k = first; k < last; ++k) {
          const Vec3 d = x[neighbour_[k]] - x[i];
          f += (ks * (1.0 - rest / norm(d))) * d;
          if (c > 0.0) f += c * (v[neighbour_[k]] - v[i]);
        }
      }
      for (std::uint32_t k = triangle_begin_[i]; k < triangle_begin_[i + 1]; ++k) f += corner_force_[triangle_of_node_[k]];
      force[i] = f;
    }
  }
}

CylindricalMembrane makeCylindricalMembrane(const MembraneParams& params, double sample_radius, double z_bottom,
                                            double z_top, double axis_x, double axis_y, std::int64_t first_id,
                                            std::int32_t group) {
  params.validate();
  if (!(sample_radius > 0.0)) throw InputError("membrane: the sample radius must be positive");
  if (!(z_top > z_bottom)) throw InputError("membrane: the top must lie above the bottom");
  CylindricalMembrane out;
  out.node_radius = sample_radius + 0.5 * params.node_diameter;
  const double circumference = 2.0 * std::numbers::pi * out.node_radius;
  out.nodes_per_ring = std::max(3, static_cast<int>(std::lround(circumference / params.spacing)));
  // The chord between ring neighbours sets the lattice spacing actually used.
  const double chord = 2.0 * out.node_radius * std::sin(std::numbers::pi / out.nodes_per_ring);
  const double ring_gap = chord * std::sqrt(3.0) / 2.0;
  out.rings = std::max(2, static_cast<int>(std::lround((z_top - z_bottom) / ring_gap)) + 1);
  const double dz = (z_top - z_bottom) / (out.rings - 1);
  const int m = out.nodes_per_ring;

  std::vector<std::int64_t> ids;
  for (int r = 0; r < out.rings; ++r)
    for (int k = 0; k < m; ++k) {
      const double angle = 2.0 * std::numbers::pi * (k + 0.5 * (r % 2)) / m;
      SphereSpec s;
      s.id = first_id + static_cast<std::int64_t>(ids.size());
      s.position = {axis_x + out.node_radius * std::cos(angle), axis_y + out.node_radius * std::sin(angle),
                    r == out.rings - 1 ? z_top : z_bottom + r * dz};
      s.radius = 0.5 * params.node_diameter;
      s.density = params.node_density;
      s.rotates = false;
      s.group = group;
      s.touches_walls = false;
      out.nodes.push_back(s);
      ids.push_back(s.id);
    }

  // Node k of ring r sits at 2k + (r % 2) half-spacings around the ring. Between rings r and r+1:
  // a triangle on each lower edge, pointing up, and one on each upper edge, pointing down.
  auto node = [m](int r, int k) { return static_cast<std::uint32_t>(r * m + ((k % m) + m) % m); };
  std::vector<Triangle> triangles;
  for (int r = 0; r + 1 < out.rings; ++r) {
    const int up_shift = r % 2;        // upper node above lower edge (k, k+1): k + up_shift
    const int down_shift = 1 - r % 2;  // lower node below upper edge (k, k+1): k + down_shift
    for (int k = 0; k < m; ++k) {
      triangles.push_back({node(r, k), node(r, k + 1), node(r + 1, k + up_shift)});
      triangles.push_back({node(r, k + down_shift), node(r + 1, k + 1), node(r + 1, k)});
    }
  }
  out.membrane = Membrane(params, std::move(ids), std::move(triangles));
  return out;
}

std::size_t countGrainsOutside(const Membrane& membrane, const BodyStore& bodies, std::span<const std::size_t> grains,
                               std::span<const std::size_t> node_index, double axis_x, double axis_y, int threads) {
  const std::size_t n = membrane.nodeCount();
  if (n == 0) return 0;
  struct Cyl {
    double angle, z, rho;
  };
  auto cylindrical = [&](const Vec3& p) {
    const double dx = p.x - axis_x, dy = p.y - axis_y;
    return Cyl{std::atan2(dy, dx), p.z, std::hypot(dx, dy)};
  };
  std::vector<Cyl> node(n);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double rho_sum = 0.0, rho_min = kInf, z_min = kInf, z_max = -kInf, edge = 0.0;
  const auto nodes = static_cast<std::int64_t>(n);
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : edge)
  for (std::int64_t k = 0; k < nodes; ++k) {
    node[k] = cylindrical(bodies.position[node_index[k]]);
    for (const std::uint32_t j : membrane.neighbours(k))
      edge = std::max(edge, norm(bodies.position[node_index[j]] - bodies.position[node_index[k]]));
  }
  for (const Cyl& c : node) {  // in node order: the mean does not depend on the thread count
    rho_sum += c.rho;
    rho_min = std::min(rho_min, c.rho);
    z_min = std::min(z_min, c.z);
    z_max = std::max(z_max, c.z);
  }
  // Bins in (arc length on the mean radius, height) at least one longest edge wide: a point of
  // the surface has a corner of its triangle within one edge, so a 3 x 3 search usually finds
  // the nearest node (and the search below makes sure).
  const double rho_mean = rho_sum / static_cast<double>(n);
  const double two_pi = 2.0 * std::numbers::pi;
  const int bins_around = std::max(1, static_cast<int>(two_pi * rho_mean / std::max(edge, 1e-12)));
  const int bins_high = std::max(1, static_cast<int>((z_max - z_min) / std::max(edge, 1e-12)));
  const double bin_width = std::min(two_pi * rho_mean / bins_around, (z_max - z_min) / bins_high);
  auto bin_around = [&](double angle) {
    return std::min(bins_around - 1, static_cast<int>((angle + std::numbers::pi) / two_pi * bins_around));
  };
  auto bin_high = [&](double z) {
    return std::clamp(static_cast<int>((z - z_min) / (z_max - z_min) * bins_high), 0, bins_high - 1);
  };
  // The nodes of bin b are bin_nodes[bin_begin[b] .. bin_begin[b + 1]).
  const std::size_t bin_count = static_cast<std::size_t>(bins_around) * static_cast<std::size_t>(bins_high);
  std::vector<std::uint32_t> bin_of(n), bin_begin(bin_count + 1, 0), bin_nodes(n);
  for (std::size_t k = 0; k < n; ++k) {
    bin_of[k] = static_cast<std::uint32_t>(bin_high(node[k].z) * bins_around + bin_around(node[k].angle));
    ++bin_begin[bin_of[k] + 1];
  }
  std::partial_sum(bin_begin.begin(), bin_begin.end(), bin_begin.begin());
  {
    std::vector<std::uint32_t> filled(bin_begin.begin(), bin_begin.end() - 1);
    for (std::size_t k = 0; k < n; ++k) bin_nodes[filled[bin_of[k]]++] = static_cast<std::uint32_t>(k);
  }

  std::size_t outside = 0;
  const auto count = static_cast<std::int64_t>(grains.size());
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : outside)
  for (std::int64_t q = 0; q < count; ++q) {
    const Vec3& x = bodies.position[grains[q]];
    if (x.z < z_min || x.z > z_max) {
      ++outside;
      continue;
    }
    // Nearer the axis than every node: inside, whichever node is nearest (most grains; their
    // angle is not needed).
    if (std::hypot(x.x - axis_x, x.y - axis_y) <= rho_min) continue;
    const Cyl p = cylindrical(x);
    const int ba = bin_around(p.angle), bh = bin_high(p.z);
    double best = std::numeric_limits<double>::infinity(), rho_nearest = 0.0;
    auto searchBin = [&](int a, int h) {
      const std::size_t bin = static_cast<std::size_t>(h * bins_around + a);
      for (std::uint32_t e = bin_begin[bin]; e < bin_begin[bin + 1]; ++e) {
        const std::uint32_t k = bin_nodes[e];
        // Both angles lie in [-pi, pi]: one wrap brings the difference there (std::remainder
        // gives the same but costs tens of nanoseconds, and this runs ~10^6 times a check).
        double dangle = node[k].angle - p.angle;
        if (dangle > std::numbers::pi) dangle -= two_pi;
        else if (dangle < -std::numbers::pi) dangle += two_pi;
        const double arc = dangle * rho_mean, dz = node[k].z - p.z;
        const double d2 = arc * arc + dz * dz;
        if (d2 < best) {
          best = d2;
          rho_nearest = node[k].rho;
        }
      }
    };
    // The 3 x 3 bins around the grain first; a node outside a window of `reach` bins on each side
    // is farther than reach bin widths, so where the nearest found is farther than that (or none
    // is found: under a tilted platen a grain near the axis lies above the ring's local height),
    // the window grows until it surely holds the nearest node.
    for (int reach = 1;; reach *= 2) {
      const bool all_around = 2 * reach + 1 >= bins_around;
      for (int h = std::max(0, bh - reach); h <= std::min(bins_high - 1, bh + reach); ++h) {
        if (all_around)
          for (int a = 0; a < bins_around; ++a) searchBin(a, h);
        else
          for (int da = -reach; da <= reach; ++da) searchBin(((ba + da) % bins_around + bins_around) % bins_around, h);
      }
      const double surely = reach * bin_width;
      if (best <= surely * surely || (all_around && bh - reach <= 0 && bh + reach >= bins_high - 1)) break;
    }
    if (p.rho > rho_nearest) ++outside;
  }
  return outside;
}

}  // namespace triax
