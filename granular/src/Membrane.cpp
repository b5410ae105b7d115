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

void checkPressure(double pressure) {
  if (!(pressure >= 0.0) || !std::isfinite(pressure))
    throw InputError("membrane pressure must be zero or positive, got " + std::to_string(pressure));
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
  checkPressure(pressure);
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

void Membrane::setPressure(double pressure) {
  checkPressure(pressure);
  params_.pressure = pressure;
}

Membrane::Part Membrane::part(std::span<const std::uint32_t> nodes) const {
  Part p;
  p.nodes.assign(nodes.begin(), nodes.end());
  for (const std::uint32_t k : nodes) {
    p.reached.push_back(k);
    for (const std::uint32_t j : neighbours(k)) p.reached.push_back(j);
    for (std::uint32_t m = triangle_begin_[k]; m < triangle_begin_[k + 1]; ++m) p.triangles.push_back(triangle_of_node_[m]);
  }
  for (auto* list : {&p.reached, &p.triangles}) {
    std::sort(list->begin(), list->end());
    list->erase(std::unique(list->begin(), list->end()), list->end());
  }
  return p;
}

void Membrane::calcForces(std::span<const Vec3> x, std::span<const Vec3> v, std::span<Vec3> force, int threads,
                          const Part* part) const {
  const double ks = params_.spring_stiffness, rest = params_.rest_length, pressure = params_.pressure;
  const double c = v.empty() ? 0.0 : params_.damping;
  const std::int64_t n = static_cast<std::int64_t>(nodeCount());
  const std::int64_t triangles = static_cast<std::int64_t>(part ? part->triangles.size() : triangles_.size());
  const std::int64_t pulled = static_cast<std::int64_t>(part ? part->reached.size() : nodeCount());
  corner_force_.resize(triangles_.size());
  spring_pull_.resize(nodeCount());
#pragma omp parallel num_threads(threads)
  {
    // Each triangle's corner force once (it is the same for its three corners); and with zero
    // rest length, what each node's springs and dashpots pull its neighbours with, y = k_s x + c v:
    // the force on node i is then sum_j y_j - n_i y_i (n_i springs), one load per spring.
#pragma omp for schedule(static) nowait
    for (std::int64_t m = 0; m < triangles; ++m) {
      const std::int64_t t = part ? part->triangles[m] : m;
      const Triangle& tri = triangles_[t];
      corner_force_[t] = cornerPressureForce(pressure, x[tri[0]], x[tri[1]], x[tri[2]]);
    }
    if (rest == 0.0) {
#pragma omp for schedule(static)
      for (std::int64_t m = 0; m < pulled; ++m) {
        const std::int64_t i = part ? part->reached[m] : m;
        spring_pull_[i] = c > 0.0 ? ks * x[i] + c * v[i] : ks * x[i];
      }
    } else {
#pragma omp barrier
    }
    // ... then every node gathers its springs and its triangles' shares in a fixed order.
    const std::int64_t count = part ? static_cast<std::int64_t>(part->nodes.size()) : n;
#pragma omp for schedule(static)
    for (std::int64_t m = 0; m < count; ++m) {
      const std::int64_t i = part ? part->nodes[m] : m;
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

namespace {

// A point in cylindrical coordinates about the sample's axis.
struct Cylindrical {
  double angle, z, rho;  // [rad] in [-pi, pi], [m], [m]
};

// The membrane's nodes in bins of (arc length on the mean radius, height) at least one longest
// edge wide: a point of the surface has a corner of its triangle within one edge, so a 3 x 3
// search usually finds the nearest node (and nearestRho makes sure).
class NodeBins {
 public:
  NodeBins(const Membrane& membrane, const BodyStore& bodies, std::span<const std::size_t> node_index, double axis_x,
           double axis_y, int threads)
      : axis_x_(axis_x), axis_y_(axis_y), node_(membrane.nodeCount()) {
    const std::size_t n = node_.size();
    double rho_sum = 0.0, edge = 0.0;
    const auto nodes = static_cast<std::int64_t>(n);
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : edge)
    for (std::int64_t k = 0; k < nodes; ++k) {
      node_[k] = cylindrical(bodies.position[node_index[k]]);
      for (const std::uint32_t j : membrane.neighbours(k))
        edge = std::max(edge, norm(bodies.position[node_index[j]] - bodies.position[node_index[k]]));
    }
    for (const Cylindrical& c : node_) {  // in node order: the mean does not depend on the thread count
      rho_sum += c.rho;
      rho_min = std::min(rho_min, c.rho);
      z_min = std::min(z_min, c.z);
      z_max = std::max(z_max, c.z);
    }
    rho_mean_ = rho_sum / static_cast<double>(n);
    bins_around_ = std::max(1, static_cast<int>(kTwoPi * rho_mean_ / std::max(edge, 1e-12)));
    bins_high_ = std::max(1, static_cast<int>((z_max - z_min) / std::max(edge, 1e-12)));
    bin_width_ = std::min(kTwoPi * rho_mean_ / bins_around_, (z_max - z_min) / bins_high_);
    // The nodes of bin b are bin_nodes_[bin_begin_[b] .. bin_begin_[b + 1]).
    const std::size_t bin_count = static_cast<std::size_t>(bins_around_) * static_cast<std::size_t>(bins_high_);
    std::vector<std::uint32_t> bin_of(n);
    bin_begin_.assign(bin_count + 1, 0);
    bin_nodes_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      bin_of[k] = static_cast<std::uint32_t>(binHigh(node_[k].z) * bins_around_ + binAround(node_[k].angle));
      ++bin_begin_[bin_of[k] + 1];
    }
    std::partial_sum(bin_begin_.begin(), bin_begin_.end(), bin_begin_.begin());
    std::vector<std::uint32_t> filled(bin_begin_.begin(), bin_begin_.end() - 1);
    for (std::size_t k = 0; k < n; ++k) bin_nodes_[filled[bin_of[k]]++] = static_cast<std::uint32_t>(k);
  }

  Cylindrical cylindrical(const Vec3& p) const {
    const double dx = p.x - axis_x_, dy = p.y - axis_y_;
    return {std::atan2(dy, dx), p.z, std::hypot(dx, dy)};
  }

  // The radius of the node nearest to p on the unrolled surface. The 3 x 3 bins around p first; a
  // node outside a window of `reach` bins on each side is farther than reach bin widths, so where
  // the nearest found is farther than that (or none is found: under a tilted platen a grain near
  // the axis lies above the ring's local height), the window grows until it surely holds the
  // nearest node.
  double nearestRho(const Cylindrical& p) const {
    const int ba = binAround(p.angle), bh = binHigh(p.z);
    Nearest nearest;
    for (int reach = 1;; reach *= 2) {
      const bool all_around = 2 * reach + 1 >= bins_around_;
      for (int h = std::max(0, bh - reach); h <= std::min(bins_high_ - 1, bh + reach); ++h) {
        if (all_around)
          for (int a = 0; a < bins_around_; ++a) searchBin(a, h, p, nearest);
        else
          for (int da = -reach; da <= reach; ++da)
            searchBin(((ba + da) % bins_around_ + bins_around_) % bins_around_, h, p, nearest);
      }
      const double surely = reach * bin_width_;
      if (nearest.d2 <= surely * surely || (all_around && bh - reach <= 0 && bh + reach >= bins_high_ - 1)) break;
    }
    return nearest.rho;
  }

  double rho_min = std::numeric_limits<double>::infinity();  // of the nodes [m]
  double z_min = std::numeric_limits<double>::infinity(), z_max = -std::numeric_limits<double>::infinity();

 private:
  static constexpr double kTwoPi = 2.0 * std::numbers::pi;
  struct Nearest {
    double d2 = std::numeric_limits<double>::infinity(), rho = 0.0;
  };

  int binAround(double angle) const {
    return std::min(bins_around_ - 1, static_cast<int>((angle + std::numbers::pi) / kTwoPi * bins_around_));
  }
  int binHigh(double z) const {
    return std::clamp(static_cast<int>((z - z_min) / (z_max - z_min) * bins_high_), 0, bins_high_ - 1);
  }
  void searchBin(int a, int h, const Cylindrical& p, Nearest& nearest) const {
    const std::size_t bin = static_cast<std::size_t>(h * bins_around_ + a);
    for (std::uint32_t e = bin_begin_[bin]; e < bin_begin_[bin + 1]; ++e) {
      const Cylindrical& c = node_[bin_nodes_[e]];
      // Both angles lie in [-pi, pi]: one wrap brings the difference there (std::remainder
      // gives the same but costs tens of nanoseconds, and this runs ~10^6 times a check).
      double dangle = c.angle - p.angle;
      if (dangle > std::numbers::pi) dangle -= kTwoPi;
      else if (dangle < -std::numbers::pi) dangle += kTwoPi;
      const double arc = dangle * rho_mean_, dz = c.z - p.z;
      const double d2 = arc * arc + dz * dz;
      if (d2 < nearest.d2) nearest = {d2, c.rho};
    }
  }

  double axis_x_, axis_y_;
  std::vector<Cylindrical> node_;
  double rho_mean_ = 0.0, bin_width_ = 0.0;
  int bins_around_ = 1, bins_high_ = 1;
  std::vector<std::uint32_t> bin_begin_, bin_nodes_;
};

}  // namespace

std::size_t countGrainsOutside(const Membrane& membrane, const BodyStore& bodies, std::span<const std::size_t> grains,
                               std::span<const std::size_t> node_index, double axis_x, double axis_y, int threads) {
  if (membrane.nodeCount() == 0) return 0;
  const NodeBins bins(membrane, bodies, node_index, axis_x, axis_y, threads);
  std::size_t outside = 0;
  const auto count = static_cast<std::int64_t>(grains.size());
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : outside)
  for (std::int64_t q = 0; q < count; ++q) {
    const Vec3& x = bodies.position[grains[q]];
    if (x.z < bins.z_min || x.z > bins.z_max) {
      ++outside;
      continue;
    }
    // Nearer the axis than every node: inside, whichever node is nearest (most grains; their
    // angle is not needed).
    if (std::hypot(x.x - axis_x, x.y - axis_y) <= bins.rho_min) continue;
    const Cylindrical p = bins.cylindrical(x);
    if (p.rho > bins.nearestRho(p)) ++outside;
  }
  return outside;
}

}  // namespace triax
