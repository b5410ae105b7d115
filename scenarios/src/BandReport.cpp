#include "triax/scenarios/BandReport.hpp"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

using nlohmann::json;
using analysis::BandGeometry;
using analysis::BandType;
using analysis::ConeNappes;

// JSON has no NaN: an undefined figure (a strain of a CSV state) is null.
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json surfaceJson(const analysis::SurfaceFit& f, double d) {
  return {{"found", f.found},
          {"thickness_d", f.thickness / d},
          {"explained", f.explained},
          {"chance", f.chance}};
}

template <class Enum, std::size_t N>
Enum byName(const std::string& name, const char* const (&names)[N], const std::string& path, const char* what) {
  for (std::size_t k = 0; k < N; ++k)
    if (name == names[k]) return static_cast<Enum>(k);
  throw InputError(path + ": unknown " + what + " '" + name + "'");
}

}  // namespace

BandGeometry fitBands(const GrainAnalysis& a, ShearMeasure measure, const analysis::BandOptions& options) {
  std::vector<std::uint8_t> use(a.measures.boundary.size());
  double diameter = 0.0;
  for (std::size_t i = 0; i < use.size(); ++i) {
    use[i] = !a.measures.boundary[i];
    diameter += 2.0 * a.reference.radius[i];
  }
  diameter /= static_cast<double>(use.size());
  const std::vector<double>& field =
      measure == ShearMeasure::Intensity ? a.measures.shear_intensity : a.measures.maximum_shear;
  return analysis::fitBandGeometry(a.reference.position, field, use, diameter, options);
}

std::string formatBandJson(const BandGeometry& g, const GrainAnalysis& a, ShearMeasure measure) {
  const double d = g.mean_diameter;
  json plane = surfaceJson(g.plane, d);
  plane["dip_deg"] = g.plane.dip_deg;
  plane["azimuth_deg"] = g.plane.azimuth_deg;
  plane["point_m"] = {g.plane.point.x, g.plane.point.y, g.plane.point.z};
  plane["normal"] = {g.plane.normal.x, g.plane.normal.y, g.plane.normal.z};
  json cone = surfaceJson(g.cone, d);
  cone["apex_deg"] = g.cone.apex_deg();
  cone["half_angle_deg"] = g.cone.half_angle_deg;
  cone["dip_deg"] = g.cone.dip_deg();
  cone["axis_xy_m"] = {g.cone.axis_x, g.cone.axis_y};
  cone["apex_z_m"] = g.cone.apex_z;
  cone["nappes"] = analysis::kConeNappesName[static_cast<int>(g.cone.nappes)];
  json horizontal = surfaceJson(g.horizontal, d);
  horizontal["z_m"] = g.horizontal.z;
  json hourglass = surfaceJson(g.hourglass, d);
  hourglass["axis_xy_m"] = {g.hourglass.axis_x, g.hourglass.axis_y};
  hourglass["upper_dip_deg"] = g.hourglass.upper_dip_deg;
  hourglass["lower_dip_deg"] = g.hourglass.lower_dip_deg;
  hourglass["upper_apex_z_m"] = g.hourglass.upper_apex_z;
  hourglass["lower_apex_z_m"] = g.hourglass.lower_apex_z;
  hourglass["dip_deg"] = g.hourglass.dip_deg();
  const auto name = [](BandType t) { return analysis::kBandTypeName[static_cast<int>(t)]; };
  // Each geometry's score: its excess (explained less chance), 0 where none was fitted.
  const auto score = [](const analysis::SurfaceFit& f) { return f.found ? f.excess() : 0.0; };
  json out = {{"format", "triax-bands-1"},
              {"type", name(g.type)},
              {"measure", kShearMeasureName[static_cast<int>(measure)]},
              {"best", name(g.best)},
              {"rival", name(g.rival)},
              {"margin", g.margin},
              {"generator_dip_deg", g.generator_dip_deg},
              {"scores", {{"planar", score(g.plane)}, {"conical", score(g.cone)}, {"horizontal", score(g.horizontal)},
                          {"hourglass", score(g.hourglass)}}},
              {"reference", a.reference.source},
              {"current", a.current.source},
              {"reference_strain", number(a.reference.axial_strain)},
              {"current_strain", number(a.current.axial_strain)},
              {"grains", g.grains},
              {"high_grains", g.high_grains},
              {"mean_diameter_m", d},
              {"plane", plane},
              {"cone", cone},
              {"horizontal", horizontal},
              {"hourglass", hourglass}};
  // The classified band's figures at the top level.
  if (g.type == BandType::Planar)
    for (const char* key : {"dip_deg", "azimuth_deg", "thickness_d", "explained", "chance"}) out[key] = plane[key];
  if (g.type == BandType::Conical)
    for (const char* key : {"apex_deg", "axis_xy_m", "apex_z_m", "nappes", "dip_deg", "thickness_d", "explained", "chance"})
      out[key] = cone[key];
  if (g.type == BandType::Horizontal)
    for (const char* key : {"z_m", "thickness_d", "explained", "chance"}) out[key] = horizontal[key];
  if (g.type == BandType::Hourglass)
    for (const char* key : {"upper_dip_deg", "lower_dip_deg", "upper_apex_z_m", "lower_apex_z_m", "dip_deg", "thickness_d",
                            "explained", "chance"})
      out[key] = hourglass[key];
  return out.dump(2) + "\n";
}

std::string formatBandLine(const BandGeometry& g) {
  const double d = g.mean_diameter;
  char line[600];
  if (g.type == BandType::Planar) {
    std::snprintf(line, sizeof line,
                  "planar band: dip %.1f deg, azimuth %.1f deg, %.1f grain diameters thick, holds %.0f %% of the "
                  "high-S grains (%.0f %% by chance)",
                  g.plane.dip_deg, g.plane.azimuth_deg, g.plane.thickness / d, 100 * g.plane.explained,
                  100 * g.plane.chance);
  } else if (g.type == BandType::Conical) {
    std::snprintf(line, sizeof line,
                  "conical band (%s nappe%s): apex angle %.1f deg, axis at (%.2f, %.2f) mm, apex at z = %.2f mm, "
                  "%.1f grain diameters thick, holds %.0f %% of the high-S grains (%.0f %% by chance)",
                  analysis::kConeNappesName[static_cast<int>(g.cone.nappes)],
                  g.cone.nappes == ConeNappes::Both ? "s" : "", g.cone.apex_deg(), 1e3 * g.cone.axis_x,
                  1e3 * g.cone.axis_y, 1e3 * g.cone.apex_z, g.cone.thickness / d, 100 * g.cone.explained,
                  100 * g.cone.chance);
  } else if (g.type == BandType::Horizontal) {
    std::snprintf(line, sizeof line,
                  "horizontal zone: at z = %.2f mm, %.1f grain diameters thick, holds %.0f %% of the high-S grains "
                  "(%.0f %% by chance)",
                  1e3 * g.horizontal.z, g.horizontal.thickness / d, 100 * g.horizontal.explained, 100 * g.horizontal.chance);
  } else if (g.type == BandType::Hourglass) {
    std::snprintf(line, sizeof line,
                  "hourglass: generators dipping %.1f deg (upper cone, apex at z = %.2f mm) and %.1f deg (lower, "
                  "%.2f mm), %.1f grain diameters thick, holds %.0f %% of the high-S grains (%.0f %% by chance)",
                  g.hourglass.upper_dip_deg, 1e3 * g.hourglass.upper_apex_z, g.hourglass.lower_dip_deg,
                  1e3 * g.hourglass.lower_apex_z, g.hourglass.thickness / d, 100 * g.hourglass.explained,
                  100 * g.hourglass.chance);
  } else if (g.type == BandType::Unresolved) {
    std::snprintf(line, sizeof line, "unresolved: %s leads %s by %.3f of the high-S grains",
                  analysis::kBandTypeName[static_cast<int>(g.best)], analysis::kBandTypeName[static_cast<int>(g.rival)],
                  g.margin);
  } else {
    std::snprintf(line, sizeof line,
                  "diffuse: no geometry holds the shear (best plane %.0f %% of the high-S grains, %.0f %% by "
                  "chance; best cone %.0f %%, %.0f %% by chance)",
                  100 * g.plane.explained, 100 * g.plane.chance, 100 * g.cone.explained, 100 * g.cone.chance);
  }
  if (g.type != BandType::Diffuse && g.type != BandType::Unresolved) {
    const std::size_t used = std::strlen(line);
    std::snprintf(line + used, sizeof line - used, "; margin %.3f over %s", g.margin,
                  analysis::kBandTypeName[static_cast<int>(g.rival)]);
  }
  return line;
}

BandGeometry readBandJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": no such file");
  try {
    const json j = json::parse(in);
    if (j.value("format", "") != "triax-bands-1") throw InputError(path + ": not a band file of triax bands");
    BandGeometry g;
    g.type = byName<BandType>(j.at("type").get<std::string>(), analysis::kBandTypeName, path, "band type");
    g.grains = j.at("grains").get<std::size_t>();
    g.high_grains = j.at("high_grains").get<std::size_t>();
    g.mean_diameter = j.at("mean_diameter_m").get<double>();
    auto surface = [&](const json& s, analysis::SurfaceFit& f) {
      f.found = s.at("found").get<bool>();
      f.thickness = s.at("thickness_d").get<double>() * g.mean_diameter;
      f.explained = s.at("explained").get<double>();
      f.chance = s.at("chance").get<double>();
    };
    const json& p = j.at("plane");
    surface(p, g.plane);
    g.plane.dip_deg = p.at("dip_deg").get<double>();
    g.plane.azimuth_deg = p.at("azimuth_deg").get<double>();
    const auto point = p.at("point_m").get<std::vector<double>>(), normal = p.at("normal").get<std::vector<double>>();
    if (point.size() != 3 || normal.size() != 3) throw InputError(path + ": plane point and normal need 3 numbers");
    g.plane.point = {point[0], point[1], point[2]};
    g.plane.normal = {normal[0], normal[1], normal[2]};
    const json& c = j.at("cone");
    surface(c, g.cone);
    g.cone.half_angle_deg = c.at("half_angle_deg").get<double>();
    const auto axis = c.at("axis_xy_m").get<std::vector<double>>();
    if (axis.size() != 2) throw InputError(path + ": cone axis_xy_m needs 2 numbers");
    g.cone.axis_x = axis[0];
    g.cone.axis_y = axis[1];
    g.cone.apex_z = c.at("apex_z_m").get<double>();
    g.cone.nappes = byName<ConeNappes>(c.at("nappes").get<std::string>(), analysis::kConeNappesName, path, "nappes");
    // The horizontal zone, the hourglass and the margin: absent from files older than them.
    if (j.contains("horizontal")) {
      const json& h = j.at("horizontal");
      surface(h, g.horizontal);
      g.horizontal.z = h.at("z_m").get<double>();
    }
    if (j.contains("hourglass")) {
      const json& h = j.at("hourglass");
      surface(h, g.hourglass);
      const auto hourglass_axis = h.at("axis_xy_m").get<std::vector<double>>();
      if (hourglass_axis.size() != 2) throw InputError(path + ": hourglass axis_xy_m needs 2 numbers");
      g.hourglass.axis_x = hourglass_axis[0], g.hourglass.axis_y = hourglass_axis[1];
      g.hourglass.upper_dip_deg = h.at("upper_dip_deg").get<double>();
      g.hourglass.lower_dip_deg = h.at("lower_dip_deg").get<double>();
      g.hourglass.upper_apex_z = h.at("upper_apex_z_m").get<double>();
      g.hourglass.lower_apex_z = h.at("lower_apex_z_m").get<double>();
    }
    if (j.contains("margin")) {
      g.best = byName<BandType>(j.at("best").get<std::string>(), analysis::kBandTypeName, path, "band type");
      g.rival = byName<BandType>(j.at("rival").get<std::string>(), analysis::kBandTypeName, path, "band type");
      g.margin = j.at("margin").get<double>();
      g.generator_dip_deg = j.at("generator_dip_deg").get<double>();
    } else {
      g.best = g.type;
      g.generator_dip_deg = g.type == BandType::Planar ? g.plane.dip_deg : g.type == BandType::Conical ? g.cone.dip_deg() : 0.0;
    }
    return g;
  } catch (const json::exception& e) {
    throw InputError(path + ": " + e.what());
  }
}

}  // namespace triax
