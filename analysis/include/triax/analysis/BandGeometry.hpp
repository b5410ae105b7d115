#pragma once
// The geometry of a shear localisation, measured (docs/model.md, "Band geometry"): from the
// grains' positions and their local shear intensity S, is the shear concentrated on a plane (the
// failure plane of the tilting tests), on a cone with a vertical axis (the hourglass of the locked
// tests), or on neither (diffuse)? The paper describes its Fig. 2 by eye; this puts it in numbers.
//
// Method, for the grains that have an S:
//   1. the high-S grains: S at or above the high_quantile of all S (the top tenth by default);
//   2. each geometry is searched for the surface whose shell of width `search_width` holds the most
//      high-S grains beyond what the shell's share of all grains would hold by chance: a plane by
//      random triples of high-S grains, a cone by a grid of apex heights, half-angles and nappes
//      (above the apex, below it, or both) on the grains' mean axis; then refined by least
//      squares on the high-S grains within the shell (the plane's best fit through them; the
//      cone's apex, axis and angle by Gauss-Newton, in windows from three times the search width
//      down to it);
//   3. the thickness: the full width at half maximum of the mean S across the surface (bins of
//      half a grain diameter, the background the median of the mean S farther than 6 diameters);
//   4. explained: the share of the high-S grains within half the thickness of the surface; chance:
//      the share of all grains there. A geometry counts if explained >= min_explained and
//      explained >= min_lift x chance; of two that count, the one with the larger excess
//      (explained - chance) is the band. Neither: diffuse.
#include <cstddef>
#include <random>
#include <span>

#include "triax/granular/Vec3.hpp"

namespace triax::analysis {

struct BandOptions {
  double high_quantile = 0.9;  // the high-S grains: the top (1 - high_quantile)
  double search_width = 4.0;   // shell width of the search [mean grain diameters]
  double min_explained = 0.4;  // a geometry counts if it holds this share of the high-S grains ...
  double min_lift = 2.0;       // ... and this many times its share by chance
  int plane_trials = 4000;     // random triples for the plane
  std::uint64_t seed = 1;      // of those triples (the result is reproducible)
};

// One fitted surface and how well it holds the shear.
struct SurfaceFit {
  bool found = false;       // a surface was fitted at all
  double thickness = 0.0;   // full width at half maximum of S across it [m]
  double explained = 0.0;   // share of the high-S grains within thickness / 2
  double chance = 0.0;      // share of all grains there
  double excess() const { return explained - chance; }
};

struct PlaneFit : SurfaceFit {
  Vec3 point;               // a point of the plane (the centroid of its high-S grains) [m]
  Vec3 normal{0, 0, 1};     // unit, normal.z >= 0
  double dip_deg = 0.0;     // angle from the horizontal [degrees]
  double azimuth_deg = 0.0; // direction of steepest descent, from +x towards +y [degrees, 0-360)
};

// Which side of the apex the cone's surface lies on: above it (opening upwards: the V under the
// upper platen), below it, or both (an hourglass).
enum class ConeNappes { Upper, Lower, Both };
inline constexpr const char* kConeNappesName[3] = {"upper", "lower", "both"};

struct ConeFit : SurfaceFit {
  ConeNappes nappes = ConeNappes::Both;
  double axis_x = 0.0, axis_y = 0.0;  // the vertical axis [m]
  double apex_z = 0.0;                // [m]
  double half_angle_deg = 0.0;        // between the axis and the surface [degrees]
  double apex_deg() const { return 2.0 * half_angle_deg; }
  double dip_deg() const { return 90.0 - half_angle_deg; }  // of the generators from the horizontal
};

enum class BandType { Planar, Conical, Diffuse };
inline constexpr const char* kBandTypeName[3] = {"planar", "conical", "diffuse"};

struct BandGeometry {
  BandType type = BandType::Diffuse;
  PlaneFit plane;
  ConeFit cone;
  std::size_t grains = 0, high_grains = 0;
  double mean_diameter = 0.0;  // [m]
};

// position and S per grain; grains with use = 0 (no S: on the hull) are left out. Throws
// InputError if the spans differ in length or fewer than 100 grains remain.
BandGeometry fitBandGeometry(std::span<const Vec3> position, std::span<const double> S,
                             std::span<const std::uint8_t> use, double mean_diameter, const BandOptions& options = {});

}  // namespace triax::analysis
