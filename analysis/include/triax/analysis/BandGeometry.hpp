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
//      explained >= min_lift x chance. None: diffuse.
//   5. beside the free plane and cone, two restricted ones: a horizontal zone (a plane of dip 0,
//      searched by height) and the hourglass of two cones from the platens' rims (the sample's
//      top and bottom edges), each opening towards its platen, their generators' dips searched.
//   6. of the geometries that count, the one of the largest excess is the band. A simpler
//      geometry (horizontal, planar, hourglass, conical) whose shell holds same_band of the band's
//      high-S grains, its excess within min_margin of the band's, names it: a cone of nearly flat
//      generators on a horizontal zone is that zone. The rival: the four geometries fitted again
//      to the high-S grains outside the band, the one of the largest excess (its shares still of
//      all the high-S grains), named the same way. The margin: the band's excess less the
//      rival's; below min_margin the band is unresolved.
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
  double min_margin = 0.05;    // below this margin over another band: unresolved
  double same_band = 0.7;      // a geometry holding this share of a band's high-S grains fits that band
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

// A horizontal zone: the plane z = height.
struct HorizontalFit : SurfaceFit {
  double z = 0.0;  // [m]
};

// Two cones on the sample's axis, through the top and the bottom edge of the grains, the upper
// opening upwards (apex below the top platen), the lower downwards: the dead cones of locked
// platens, whose surfaces are the paper's hourglass.
struct HourglassFit : SurfaceFit {
  double axis_x = 0.0, axis_y = 0.0;                // [m]
  double upper_dip_deg = 0.0, lower_dip_deg = 0.0;  // the generators' dips from the horizontal [degrees]
  double upper_apex_z = 0.0, lower_apex_z = 0.0;    // [m]
  double dip_deg() const { return 0.5 * (upper_dip_deg + lower_dip_deg); }
};

enum class BandType { Planar, Conical, Diffuse, Horizontal, Hourglass, Unresolved };
inline constexpr const char* kBandTypeName[6] = {"planar", "conical", "diffuse", "horizontal", "hourglass", "unresolved"};

struct BandGeometry {
  BandType type = BandType::Diffuse;
  BandType best = BandType::Diffuse;  // the band's geometry, as named (type, unless unresolved)
  BandType rival = BandType::Diffuse; // the best geometry of the grains outside the band (Diffuse: none)
  double margin = 0.0;                // best's excess less rival's
  double generator_dip_deg = 0.0;     // of best: the plane's dip, the cones' generators', 0 for a horizontal zone
  PlaneFit plane;
  ConeFit cone;
  HorizontalFit horizontal;
  HourglassFit hourglass;
  std::size_t grains = 0, high_grains = 0;
  double mean_diameter = 0.0;  // [m]
};

// position and S per grain; grains with use = 0 (no S: on the hull) are left out. Throws
// InputError if the spans differ in length or fewer than 100 grains remain.
BandGeometry fitBandGeometry(std::span<const Vec3> position, std::span<const double> S,
                             std::span<const std::uint8_t> use, double mean_diameter, const BandOptions& options = {});

}  // namespace triax::analysis
