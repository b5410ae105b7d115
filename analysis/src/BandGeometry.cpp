#include "triax/analysis/BandGeometry.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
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
  // Walk out from the peak to where the profile first falls below half; interpolate there
  // between the last bin above and that one, passing over bins too sparse for a mean (a layer
  // of grains parallel to the surface leaves every other bin nearly empty).
  auto edge = [&](int step) {
    int k = peak;  // the last bin with a mean at or above half
    for (int j = peak + step; j >= 0 && j < bins; j += step) {
      if (!std::isfinite(mean[j])) continue;
      if (mean[j] < half) {
        const double f = (mean[k] - half) / (mean[k] - mean[j]);
        return centreOf(k) + step * f * std::abs(j - k) * bin;
      }
      k = j;
    }
    return centreOf(k) + 0.5 * step * bin;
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
  if (high.size() < 3) return {};  // no plane through fewer (the grains outside a band that holds all)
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

// ---- the horizontal zone: the plane z = height ----

struct Level {
  double z;
  double operator()(const Vec3& x) const { return x.z - z; }
};

HorizontalFit fitHorizontal(const Grains& g, const BandOptions& o) {
  const double half = 0.5 * o.search_width * g.d;
  Level best{0.0};
  double best_excess = -1.0;
  for (double z = g.z_low; z <= g.z_high; z += 0.5 * g.d) {
    const auto [explained, chance] = sharesWithin(g, Level{z}, 0.0, half);
    if (explained - chance > best_excess) best_excess = explained - chance, best = Level{z};
  }
  HorizontalFit fit;
  if (best_excess < 0.0) return fit;
  // The mean height of the high-S grains within the shell whose mirror image lies in the sample.
  for (int k = 0; k < 8; ++k) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < g.x.size(); ++i)
      if (const double d = best(g.x[i]); g.high[i] && std::abs(d) <= half && g.inside(g.x[i] - Vec3{0, 0, 2.0 * d}))
        sum += g.x[i].z, ++n;
    if (n < 3) return fit;
    best.z = sum / static_cast<double>(n);
  }
  double shift = 0.0;
  measureShell(g, best, half, fit, shift);
  fit.found = true;
  fit.z = best.z + shift;
  return fit;
}

// ---- the hourglass: two single cones on the axis, through the top and bottom edges ----

struct Hourglass {
  Cone upper, lower;
  // Apexes [m] and generator dips [rad].
  Hourglass(const Grains& g, double upper_apex, double upper_dip, double lower_apex, double lower_dip)
      : upper{g.cx, g.cy, upper_apex, 0.5 * std::numbers::pi - upper_dip, ConeNappes::Upper},
        lower{g.cx, g.cy, lower_apex, 0.5 * std::numbers::pi - lower_dip, ConeNappes::Lower} {}
  // Through the top and the bottom edge of the grains.
  Hourglass(const Grains& g, double upper_dip, double lower_dip)
      : Hourglass(g, g.z_high - g.rho_max * std::tan(upper_dip), upper_dip, g.z_low + g.rho_max * std::tan(lower_dip),
                  lower_dip) {}
  // The signed distance to the nearer of the two surfaces.
  double operator()(const Vec3& x) const {
    const double a = upper(x), b = lower(x);
    return std::abs(a) <= std::abs(b) ? a : b;
  }
};

HourglassFit fitHourglass(const Grains& g, const BandOptions& o) {
  const double half = 0.5 * o.search_width * g.d;
  // The share of high-S and of all grains within the shell of the two cones of generator dips
  // (dips[u], dips[l]), each grain's distance to each cone computed once per dip.
  auto search = [&](const std::vector<double>& dips, double& upper_dip, double& lower_dip) {
    std::vector<std::vector<std::uint8_t>> near_upper(dips.size()), near_lower(dips.size());
    for (std::size_t k = 0; k < dips.size(); ++k) {
      const Hourglass h(g, dips[k], dips[k]);
      near_upper[k].resize(g.x.size()), near_lower[k].resize(g.x.size());
      for (std::size_t i = 0; i < g.x.size(); ++i)
        near_upper[k][i] = std::abs(h.upper(g.x[i])) <= half, near_lower[k][i] = std::abs(h.lower(g.x[i])) <= half;
    }
    double best_excess = -1.0;
    for (std::size_t u = 0; u < dips.size(); ++u)
      for (std::size_t l = 0; l < dips.size(); ++l) {
        std::size_t high = 0, all = 0;
        for (std::size_t i = 0; i < g.x.size(); ++i)
          if (near_upper[u][i] | near_lower[l][i]) ++all, high += g.high[i];
        const double excess = static_cast<double>(high) / static_cast<double>(g.high_count) -
                              static_cast<double>(all) / static_cast<double>(g.x.size());
        if (excess > best_excess) best_excess = excess, upper_dip = dips[u], lower_dip = dips[l];
      }
    return best_excess;
  };
  // Dips 10-80 degrees, 2 apart.
  std::vector<double> coarse;
  for (double dip = 10.0; dip <= 80.0 + 1e-9; dip += 2.0) coarse.push_back(dip * kDegree);
  double upper_dip = 0.0, lower_dip = 0.0;
  HourglassFit fit;
  if (search(coarse, upper_dip, lower_dip) < 0.0) return fit;
  // Least squares, a cone at a time, as for the free cone (its high-S grains within a window
  // of it, nearer to it than to the other, weighted by 1 / rho), over its apex and dip: the
  // search alone favours the shallower cones once the shell holds the band (their shells are
  // smaller), and a dead cone need not start at the very edge.
  double upper_apex = g.z_high - g.rho_max * std::tan(upper_dip), lower_apex = g.z_low + g.rho_max * std::tan(lower_dip);
  for (const double window : {3.0, 2.0, 1.0})
    for (int side = 0; side < 2; ++side) {
      const Hourglass start(g, upper_apex, upper_dip, lower_apex, lower_dip);
      std::vector<const Vec3*> near;
      for (std::size_t i = 0; i < g.x.size(); ++i) {
        const double a = start.upper(g.x[i]), b = start.lower(g.x[i]);
        const double mine = side == 0 ? a : b, other = side == 0 ? b : a;
        if (g.high[i] && std::abs(mine) <= window * half && std::abs(mine) <= std::abs(other)) near.push_back(&g.x[i]);
      }
      if (near.size() < 8) break;
      double& dip = side == 0 ? upper_dip : lower_dip;
      double& apex = side == 0 ? upper_apex : lower_apex;
      double best_cost = -1.0, best_dip = dip, best_apex = apex;
      for (double trial = dip - 6.0 * kDegree; trial <= dip + 6.0 * kDegree + 1e-12; trial += 0.5 * kDegree)
        for (double z0 = apex - 4.0 * g.d; z0 <= apex + 4.0 * g.d + 1e-12; z0 += 0.25 * g.d) {
          if (trial < 5.0 * kDegree || trial > 85.0 * kDegree) continue;
          const Cone c{g.cx, g.cy, z0, 0.5 * std::numbers::pi - trial, side == 0 ? ConeNappes::Upper : ConeNappes::Lower};
          double cost = 0.0;
          for (const Vec3* x : near) cost += c(*x) * c(*x) / std::max(std::hypot(x->x - c.x0, x->y - c.y0), g.d);
          if (best_cost < 0.0 || cost < best_cost) best_cost = cost, best_dip = trial, best_apex = z0;
        }
      dip = best_dip, apex = best_apex;
    }
  const Hourglass best(g, upper_apex, upper_dip, lower_apex, lower_dip);
  double shift = 0.0;
  measureShell(g, best, half, fit, shift);
  fit.found = true;
  fit.axis_x = g.cx, fit.axis_y = g.cy;
  fit.upper_dip_deg = upper_dip / kDegree, fit.lower_dip_deg = lower_dip / kDegree;
  fit.upper_apex_z = best.upper.z0, fit.lower_apex_z = best.lower.z0;
  return fit;
}

// ---- which geometry is the band ----

// A geometry's band: the grains whose distance lies within half of centre.
struct Band {
  BandType type;
  const SurfaceFit* fit;
  std::function<double(const Vec3&)> distance;
  double centre = 0.0;
  bool counts = false;
  bool holds(const Grains& g, const Vec3& x) const { return std::abs(distance(x) - centre) <= 0.5 * std::max(fit->thickness, g.d); }
};

// The share of the high-S grains of band a that band b holds too.
double sharedShare(const Grains& g, const Band& a, const Band& b) {
  std::size_t in_a = 0, both = 0;
  for (std::size_t i = 0; i < g.x.size(); ++i)
    if (g.high[i] && a.holds(g, g.x[i])) ++in_a, both += b.holds(g, g.x[i]);
  return in_a > 0 ? static_cast<double>(both) / static_cast<double>(in_a) : 0.0;
}

// Fewer parameters first: a height; a plane's three; two cones' dips and apexes; a cone's five.
int simplicity(BandType t) {
  switch (t) {
    case BandType::Horizontal: return 0;
    case BandType::Planar: return 1;
    case BandType::Hourglass: return 2;
    default: return 3;
  }
}

// The name of the band `lead` fits: the simplest geometry whose shell holds same_band of lead's
// high-S grains with an excess within min_margin of lead's (a cone of nearly flat generators on
// a horizontal zone is that zone); lead's own where none does.
const Band& nameOf(const Grains& g, const BandOptions& o, const std::vector<Band>& bands, const Band& lead) {
  const Band* named = &lead;
  for (const Band& b : bands)
    if (&b != &lead && simplicity(b.type) < simplicity(named->type) && b.fit->excess() >= lead.fit->excess() - o.min_margin &&
        sharedShare(g, lead, b) >= o.same_band)
      named = &b;
  return *named;
}

bool counts(const SurfaceFit& f, const BandOptions& o) {
  return f.found && f.thickness > 0.0 && f.explained >= o.min_explained && f.explained >= o.min_lift * f.chance;
}

struct Fits {
  PlaneFit plane;
  ConeFit cone;
  HorizontalFit horizontal;
  HourglassFit hourglass;
};

Fits fitAll(const Grains& g, const BandOptions& o) {
  return {fitPlane(g, o), fitCone(g, o), fitHorizontal(g, o), fitHourglass(g, o)};
}

// The geometries found, by decreasing excess, each with its band.
std::vector<Band> bandsOf(const Grains& g, const BandOptions& o, const Fits& f) {
  const double search_half = 0.5 * o.search_width * g.d;
  // The cones' shells are centred where their profiles peak (the cones are not moved there).
  const auto centreOf = [&](const auto& distance) {
    double shift = 0.0;
    SurfaceFit scratch;
    measureShell(g, distance, search_half, scratch, shift);
    return shift;
  };
  const Cone cone{f.cone.axis_x, f.cone.axis_y, f.cone.apex_z, f.cone.half_angle_deg * kDegree, f.cone.nappes};
  const Hourglass hourglass(g, f.hourglass.upper_apex_z, f.hourglass.upper_dip_deg * kDegree, f.hourglass.lower_apex_z,
                            f.hourglass.lower_dip_deg * kDegree);
  std::vector<Band> bands;
  if (f.plane.found) bands.push_back({BandType::Planar, &f.plane, Plane{f.plane.point, f.plane.normal}, 0.0});
  if (f.cone.found) bands.push_back({BandType::Conical, &f.cone, cone, centreOf(cone)});
  if (f.horizontal.found) bands.push_back({BandType::Horizontal, &f.horizontal, Level{f.horizontal.z}, 0.0});
  if (f.hourglass.found) bands.push_back({BandType::Hourglass, &f.hourglass, hourglass, centreOf(hourglass)});
  std::erase_if(bands, [](const Band& b) { return !(b.fit->thickness > 0.0); });
  for (Band& b : bands) b.counts = counts(*b.fit, o);
  std::stable_sort(bands.begin(), bands.end(), [](const Band& a, const Band& b) { return a.fit->excess() > b.fit->excess(); });
  return bands;
}

void classify(const Grains& g, const BandOptions& o, BandGeometry& out) {
  const Fits fits{out.plane, out.cone, out.horizontal, out.hourglass};
  const std::vector<Band> bands = bandsOf(g, o, fits);
  const auto best = std::find_if(bands.begin(), bands.end(), [](const Band& b) { return b.counts; });
  if (best == bands.end()) return;  // diffuse
  // The rival: every geometry fitted again to the high-S grains outside the band (their shares
  // still of all the high-S grains), the best of them found.
  Grains rest = g;
  for (std::size_t i = 0; i < g.x.size(); ++i)
    if (g.high[i] && best->holds(g, g.x[i])) rest.high[i] = 0;
  const Fits others = fitAll(rest, o);
  const std::vector<Band> rivals = bandsOf(rest, o, others);
  const Band* rival = rivals.empty() ? nullptr : &nameOf(rest, o, rivals, rivals.front());
  const Band& named = nameOf(g, o, bands, *best);
  out.best = named.type;
  out.rival = rival ? rival->type : BandType::Diffuse;
  out.margin = best->fit->excess() - (rival ? rival->fit->excess() : 0.0);
  out.type = out.margin >= o.min_margin ? named.type : BandType::Unresolved;
  switch (named.type) {
    case BandType::Planar: out.generator_dip_deg = out.plane.dip_deg; break;
    case BandType::Conical: out.generator_dip_deg = out.cone.dip_deg(); break;
    case BandType::Hourglass: out.generator_dip_deg = out.hourglass.dip_deg(); break;
    default: out.generator_dip_deg = 0.0;
  }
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
  const Fits fits = fitAll(g, o);
  out.plane = fits.plane, out.cone = fits.cone, out.horizontal = fits.horizontal, out.hourglass = fits.hourglass;
  classify(g, o, out);
  return out;
}

}  // namespace triax::analysis
