#include "triax/formats/PackingFile.hpp"

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

bool findNumber(const std::string& line, const std::regex& pattern, double& out) {
  std::smatch m;
  if (!std::regex_search(line, m, pattern)) return false;
  out = std::stod(m[1].str());
  return true;
}

}  // namespace

Packing readPacking(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read packing file '" + path + "'");
  Packing p;
  const std::regex radius(R"(radius\s+([-+0-9.eE]+))"), bottom(R"(bottom plane z=([-+0-9.eE]+))"),
      top(R"(top plane z=([-+0-9.eE]+))");
  bool has_radius = false, has_top = false;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      has_radius = findNumber(line, radius, p.cylinder_radius) || has_radius;
      findNumber(line, bottom, p.bottom_z);
      has_top = findNumber(line, top, p.top_z) || has_top;
      continue;
    }
    std::istringstream fields(line);
    PackedSphere s{};
    std::string extra;
    if (!(fields >> s.position.x >> s.position.y >> s.position.z >> s.radius) || (fields >> extra))
      throw InputError(path + ":" + std::to_string(number) + ": expected four numbers 'x y z radius'");
    if (!isFinite(s.position) || !(s.radius > 0.0) || !std::isfinite(s.radius))
      throw InputError(path + ":" + std::to_string(number) + ": radius must be positive and values finite");
    p.spheres.push_back(s);
  }
  if (!has_radius || !has_top) throw InputError(path + ": header does not name the cylinder radius and top plane");
  if (p.spheres.empty()) throw InputError(path + ": no spheres");
  return p;
}

PackedSystem makePackedSystem(const Packing& packing, const Model& base, double density, double top_speed,
                              double top_z) {
  PackedSystem sys{base, {}};
  const double top = top_z > 0.0 ? top_z : packing.top_z;
  std::int64_t id = 0;
  for (const auto& s : packing.spheres) {
    ++id;
    if (top_z > 0.0 && s.position.z + s.radius > top_z) continue;
    SphereSpec spec;
    spec.id = id;
    spec.position = s.position;
    spec.radius = s.radius;
    spec.density = density;
    sys.bodies.add(spec);
  }
  sys.model.cylinder = CylinderWall{{0, 0, 0}, {0, 0, 1}, packing.cylinder_radius};
  sys.model.planes = {PlaneWall{"bottom", {0, 0, packing.bottom_z}, {0, 0, 1}, {}},
                      PlaneWall{"top", {0, 0, top}, {0, 0, -1}, {0, 0, -top_speed}}};
  return sys;
}

}  // namespace triax
