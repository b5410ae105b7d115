#include "triax/analysis/BandGeometry.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "triax/granular/Error.hpp"

namespace triax::analysis {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

struct Grains {
  std::vector<Vec3> x;
  std::vector<double> S;
  std::vector<std::uint8_t> high;
  std::size_t high_count = 0;
  double d = 0.0;  // mean grain diameter [m]
  // The region the grains fill: a vertical cylinder about their mean axis.
  double cx = 0.0, cy = 0.0, rho_max = 0.0, z_low = 0.0, z_high = 0.0;

  void measureExtent() {
    z_low = z_high = x[0].z;
    for (const Vec3& p : x) {
      cx += p.x, cy += p.y;
      z_low = std::min(z_low, p.z), z_high = std::max(z_high, p.z);
    }
    cx /= static_cast<double>(x.size()), cy /= static_cast<double>(x.size());
    for (const Vec3& p : x) rho_max = std::max(rho_max, std::hypot(p.x - cx, p.y - cy));
  }
  bool inside(const Vec3& p) const { return std::hypot(p.x - cx, p.y - cy) <= rho_max && p.z >= z_low && p.z <= z_high; }
};

// Share of the high-S grains and of all grains whose distance lies within [centre - half, centre + half].
template <class Distance>
std::pair<double, double> sharesWithin(const Grains& g, const Distance& distance, double centre, double half) {
  std::size_t high = 0, all = 0;
  for (std::size_t i = 0; i < g.x.size(); ++i)
    if (std::abs(distance(g.x[i]) - centre) <= half) {
      ++all;
      high += g.high[i];
    }
  return {static_cast<double>(high) / static_cast<double>(g.high_count),
          static_cast<double>(all) / static_cast<double>(g.x.size())};
}

// The full width at half maximum of the mean S across a surface, and the middle of that width
// (its offset from the surface) [m]; width 0 if the profile has no peak above its background.
struct Profile {
  double width = 0.0, centre = 0.0;
};

template <class Distance>
Profile profileAcross(const Grains& g, const Distance& distance, double search_half) {
  const double bin = 0.5 * g.d, reach = 10.0 * g.d;
  const int bins = static_cast<int>(std::lround(2.0 * reach / bin));
  std::vector<double> sum(bins, 0.0);
  std::vector<int> count(bins, 0);
  for (std::size_t i = 0; i < g.x.size(); ++i) {
    const double u = (distance(g.x[i]) + reach) / bin;
    if (u < 0.0 || u >= bins) continue;
    sum[static_cast<int>(u)] += g.S[i];
    ++count[static_cast<int>(u)];
  }
  auto centreOf = [&](int k) { return -reach + (k + 0.5) * bin; };
  std::vector<double> mean(bins, std::nan("")), far;
  for (int k = 0; k < bins; ++k) {
    if (count[k] < 3) continue;
    mean[k] = sum[k] / count[k];
    if (std::abs(centreOf(k)) > 6.0 * g.d) far.push_back(mean[k]);
  }
  int peak = -1;
  for (int k = 0; k < bins; ++k)
    if (std::abs(centreOf(k)) <= search_half && std::isfinite(mean[k]) && (peak < 0 || mean[k] > mean[peak])) peak = k;
  if (peak < 0 || far.empty()) return {};
  std::nth_element(far.begin(), far.begin() + far.size() / 2, far.end());
  const double background = far[far.size() / 2];
  if (!(mean[peak] > 1.5 * background)) return {};
  const double half = 0.5 * (background + mean[peak]);
  // Walk out from the peak to where the profile first falls below half; interpolate there.
  auto edge = [&](int step) {
    int k = peak;
    while (k + step >= 0 && k + step < bins && !(mean[k + step] < half)) k += step;
    if (k + step < 0 || k + step >= bins) return centreOf(k) + 0.5 * step * bin;
    const double a = mean[k], b = mean[k + step];
    const double f = std::isfinite(b) && a != b ? (a - half) / (a - b) : 0.5;
    return centreOf(k) + step * f * bin;
  };
  const double low = edge(-1), high = edge(+1);
  return {high - low, 0.5 * (high + low)};
}

// The thickness, explained and chance of a surface from its profile, the surface moved to the
// profile's middle (shift receives that offset).
template <class Distance>
void measureShell(const Grains& g, const Distance& distance, double search_half, SurfaceFit& fit, double& shift) {
  const Profile p = profileAcross(g, distance, search_half);
  shift = p.centre;
  fit.thickness = p.width;
  if (!(p.width > 0.0)) return;
  const auto [explained, chance] = sharesWithin(g, distance, p.centre, 0.5 * std::max(p.width, g.d));
  fit.explained = explained;
  fit.chance = chance;
}

// ---- the plane ----

struct Plane {
  Vec3 point, normal;
  double operator()(const Vec3& x) const { return dot(x - point, normal); }
};

bool planeThrough(const Vec3& a, const Vec3& b, const Vec3& c, Plane& out) {
  const Vec3 n = cross(b - a, c - a);
  const double length = norm(n);
  if (!(length > 0.0)) return false;
  out = {a, (1.0 / length) * n};
  return true;
}

// The least-squares plane through the high-S grains within `half` of `plane` whose mirror image
// across it lies in the sample too: where the sample's side or ends cut the band's shell on one
// side of the surface first, the grains there would tilt the fit.
bool refinePlane(const Grains& g, double half, Plane& plane) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<const Vec3*> in;
  for (std::size_t i = 0; i < g.x.size(); ++i)
    if (const double d = plane(g.x[i]); g.high[i] && std::abs(d) <= half && g.inside(g.x[i] - 2.0 * d * plane.normal)) {
      in.push_back(&g.x[i]);
      mean += Eigen::Vector3d(g.x[i].x, g.x[i].y, g.x[i].z);
    }
  if (in.size() < 3) return false;
  mean /= static_cast<double>(in.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Vec3* x : in) {
    const Eigen::Vector3d r = Eigen::Vector3d(x->x, x->y, x->z) - mean;
    covariance += r * r.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  const Eigen::Vector3d n = eigen.eigenvectors().col(0);  // smallest eigenvalue
  plane = {{mean.x(), mean.y(), mean.z()}, {n.x(), n.y(), n.z()}};
  return true;
}

PlaneFit fitPlane(const Grains& g, const BandOptions& o) {
  const double half = 0.5 * o.search_width * g.d;
  std::vector<std::size_t> high;
  for (std::size_t i = 0; i < g.x.size(); ++i)
    if (g.high[i]) high.push_back(i);
  std::mt19937_64 random(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, high.size() - 1);
  Plane best{};
  double best_excess = -1.0;
  for (int t = 0; t < o.plane_trials; ++t) {
    Plane candidate;
    if (!planeThrough(g.x[high[pick(random)]], g.x[high[pick(random)]], g.x[high[pick(random)]], candidate)) continue;
    const auto [explained, chance] = sharesWithin(g, candidate, 0.0, half);
    if (explained - chance > best_excess) best_excess = explained - chance, best = candidate;
  }
  PlaneFit fit;
  if (best_excess < 0.0) return fit;
  for (int k = 0; k < 8; ++k)
    if (!refinePlane(g, half, best)) return fit;
  double shift = 0.0;
  measureShell(g, best, half, fit, shift);
  best.point = best.point + shift * best.normal;
  if (best.normal.z < 0.0) best.normal = -1.0 * best.normal;
  fit.found = true;
  fit.point = best.point;
  fit.normal = best.normal;
  fit.dip_deg = std::acos(std::clamp(best.normal.z, -1.0, 1.0)) / kDegree;
  // Steepest descent: z = z0 - (n_x x + n_y y) / n_z falls fastest along (n_x, n_y).
  const double azimuth = std::atan2(best.normal.y, best.normal.x) / kDegree;
  fit.azimuth_deg = std::hypot(best.normal.x, best.normal.y) > 1e-12 ? std::fmod(azimuth + 360.0, 360.0) : 0.0;
  return fit;
}

// ---- the cone: vertical axis through (x0, y0), apex at z0, half-angle beta ----

struct Cone {
  double x0, y0, z0, beta;
  ConeNappes nappes;
  double cos_beta = std::cos(beta), sin_beta = std::sin(beta);
  // +1 on the side of the apex a nappe is modelled on, -1 beyond it.
  double side(const Vec3& x) const {
    const double h = x.z - z0;
    return nappes == ConeNappes::Both ? 1.0 : (nappes == ConeNappes::Upper) == (h >= 0.0) ? 1.0 : -1.0;
  }
  // Signed distance to the surface, negative inside (towards the axis); beyond the apex of a
  // single nappe, the distance to the apex.
  double operator()(const Vec3& x) const {
    const double rho = std::hypot(x.x - x0, x.y - y0), h = std::abs(x.z - z0);
    if (side(x) < 0.0) return std::hypot(rho, h);
    return rho * cos_beta - h * sin_beta;
  }
};

// Gauss-Newton (Levenberg-damped) on the high-S grains within `half` of the cone, each weighted by
// 1 / rho: a shell around a cone holds more grains on its outer side, in proportion to rho, and
// unweighted the fit would be pulled outwards where the cone is narrow (near the apex). As for the
// plane, only grains whose mirror image across the surface lies in the sample and on the
// modelled side of the apex.
void refineCone(const Grains& g, double half, Cone& cone) {
  auto used = [&](const Vec3& x, const Cone& c) {
    if (c.side(x) < 0.0) return false;
    const double d = c(x);
    if (std::abs(d) > half) return false;
    const double rho = std::max(std::hypot(x.x - c.x0, x.y - c.y0), 1e-12);
    const Vec3 normal{c.cos_beta * (x.x - c.x0) / rho, c.cos_beta * (x.y - c.y0) / rho,
                      (x.z > c.z0 ? -1.0 : 1.0) * c.sin_beta};
    const Vec3 mirror = x - 2.0 * d * normal;
    return g.inside(mirror) && c.side(mirror) > 0.0;
  };
  auto weight = [&](const Vec3& x, const Cone& c) { return 1.0 / std::max(std::hypot(x.x - c.x0, x.y - c.y0), g.d); };
  double lambda = 1e-3;
  for (int iteration = 0; iteration < 30; ++iteration) {
    Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
    Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
    double cost = 0.0;
    std::size_t count = 0;
    const double c = cone.cos_beta, s = cone.sin_beta;
    for (std::size_t i = 0; i < g.x.size(); ++i) {
      const Vec3& x = g.x[i];
      if (!g.high[i] || !used(x, cone)) continue;
      const double r = cone(x), w = weight(x, cone);
      const double dx = x.x - cone.x0, dy = x.y - cone.y0, dz = x.z - cone.z0;
      const double rho = std::max(std::hypot(dx, dy), 1e-12);
      const Eigen::Vector4d j(-dx / rho * c, -dy / rho * c, (dz > 0 ? 1.0 : -1.0) * s, -rho * s - std::abs(dz) * c);
      normal += w * j * j.transpose();
      rhs -= w * j * r;
      cost += w * r * r;
      ++count;
    }
    if (count < 8) return;
    Eigen::Matrix4d damped = normal;
    damped.diagonal() *= 1.0 + lambda;
    const Eigen::Vector4d step = damped.ldlt().solve(rhs);
    if (!step.allFinite()) return;
    const Cone next{cone.x0 + step[0], cone.y0 + step[1], cone.z0 + step[2],
                    std::clamp(cone.beta + step[3], 5.0 * kDegree, 85.0 * kDegree), cone.nappes};
    double next_cost = 0.0;  // over the same grains
    for (std::size_t i = 0; i < g.x.size(); ++i)
      if (g.high[i] && used(g.x[i], cone)) next_cost += weight(g.x[i], next) * next(g.x[i]) * next(g.x[i]);
    if (next_cost < cost) {
      cone = next;
      lambda *= 0.3;
      if (step.head<3>().norm() < 1e-9 && std::abs(step[3]) < 1e-9) return;
    } else {
      lambda *= 10.0;
    }
  }
}

ConeFit fitCone(const Grains& g, const BandOptions& o) {
  const double half = 0.5 * o.search_width * g.d;
  // The grid: one nappe opening upwards (apex below), one opening downwards, or both (an
  // hourglass); apex heights a grain diameter apart, half-angles 2 degrees apart.
  std::vector<double> rho(g.x.size());
  for (std::size_t i = 0; i < g.x.size(); ++i) rho[i] = std::hypot(g.x[i].x - g.cx, g.x[i].y - g.cy);
  Cone best{g.cx, g.cy, 0.0, 0.0, ConeNappes::Upper};
  double best_excess = -1.0;
  for (const ConeNappes nappes : {ConeNappes::Upper, ConeNappes::Lower, ConeNappes::Both})
    for (double beta_deg = 10.0; beta_deg <= 80.0 + 1e-9; beta_deg += 2.0)
      for (double z0 = g.z_low - g.rho_max; z0 <= g.z_high + g.rho_max; z0 += g.d) {
        const Cone candidate{g.cx, g.cy, z0, beta_deg * kDegree, nappes};
        std::size_t high = 0, all = 0;  // sharesWithin, with the grains' rho computed once
        for (std::size_t i = 0; i < g.x.size(); ++i) {
          const double h = g.x[i].z - z0;
          if ((nappes == ConeNappes::Upper && h < 0.0) || (nappes == ConeNappes::Lower && h > 0.0)) continue;
          if (std::abs(rho[i] * candidate.cos_beta - std::abs(h) * candidate.sin_beta) <= half) {
            ++all;
            high += g.high[i];
          }
        }
        const double excess = static_cast<double>(high) / static_cast<double>(g.high_count) -
                              static_cast<double>(all) / static_cast<double>(g.x.size());
        if (excess > best_excess) best_excess = excess, best = candidate;
      }
  ConeFit fit;
  if (best_excess < 0.0) return fit;
  // Wide windows first, so that a start a little off does not trim the band's far part away.
  for (const double window : {3.0, 2.0, 1.0}) refineCone(g, window * half, best);
  // The profile's middle is not moved into the apex: along the normal it would move the two
  // nappes' apexes apart. The least-squares fit centres the surface on its high-S grains already.
  double shift = 0.0;
  measureShell(g, best, half, fit, shift);
  fit.found = true;
  fit.axis_x = best.x0;
  fit.axis_y = best.y0;
  fit.apex_z = best.z0;
  fit.half_angle_deg = best.beta / kDegree;
  fit.nappes = best.nappes;
  return fit;
}

bool counts(const SurfaceFit& f, const BandOptions& o) {
  return f.found && f.thickness > 0.0 && f.explained >= o.min_explained && f.explained >= o.min_lift * f.chance;
}

}  // namespace

BandGeometry fitBandGeometry(std::span<const Vec3> position, std::span<const double> S, std::span<const std::uint8_t> use,
                             double mean_diameter, const BandOptions& o) {
  if (position.size() != S.size() || use.size() != S.size())
    throw InputError("band geometry: positions, S and flags must have one entry per grain");
  if (!(mean_diameter > 0.0)) throw InputError("band geometry: the mean grain diameter must be positive");
  if (!(o.high_quantile > 0.0 && o.high_quantile < 1.0)) throw InputError("band geometry: high_quantile must lie in (0, 1)");
  Grains g;
  g.d = mean_diameter;
  for (std::size_t i = 0; i < S.size(); ++i)
    if (use[i] && std::isfinite(S[i])) {
      g.x.push_back(position[i]);
      g.S.push_back(S[i]);
    }
  if (g.x.size() < 100) throw InputError("band geometry: fewer than 100 grains with a shear intensity");
  g.measureExtent();
  std::vector<double> sorted = g.S;
  const std::size_t at = static_cast<std::size_t>(o.high_quantile * static_cast<double>(sorted.size()));
  std::nth_element(sorted.begin(), sorted.begin() + at, sorted.end());
  const double threshold = sorted[at];
  // Ties at the threshold (an affine field: every S equal) are broken by order, so that the high
  // set is always the top (1 - high_quantile) and never all grains.
  const std::size_t wanted = sorted.size() - at;
  g.high.assign(g.x.size(), 0);
  for (std::size_t i = 0; i < g.x.size() && g.high_count < wanted; ++i)
    if (g.S[i] > threshold) g.high[i] = 1, ++g.high_count;
  for (std::size_t i = 0; i < g.x.size() && g.high_count < wanted; ++i)
    if (g.S[i] == threshold) g.high[i] = 1, ++g.high_count;

  BandGeometry out;
  out.grains = g.x.size();
  out.high_grains = g.high_count;
  out.mean_diameter = mean_diameter;
  out.plane = fitPlane(g, o);
  out.cone = fitCone(g, o);
  const bool planar = counts(out.plane, o), conical = counts(out.cone, o);
  if (planar && (!conical || out.plane.excess() >= out.cone.excess())) out.type = BandType::Planar;
  else if (conical) out.type = BandType::Conical;
  return out;
}

}  // namespace triax::analysis
