#include "triax/formats/ParticleCsv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numeric>
#include <unordered_set>
#include <vector>

#include "triax/formats/AtomicFile.hpp"
#include "triax/granular/Error.hpp"

namespace triax {
namespace {

const std::vector<std::string> kRequired{"id", "x", "y", "z", "r", "vx", "vy", "vz", "wx", "wy", "wz"};
// Columns the writer adds; a file written by triax can be read back, and these are ignored.
const std::vector<std::string> kDerived{"fx", "fy", "fz", "tx", "ty", "tz", "contacts"};

std::vector<std::string> splitFields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto comma = line.find(',', start);
    std::string f = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto b = f.find_first_not_of(" \t\r"), e = f.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : f.substr(b, e - b + 1));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

double parseNumber(const std::string& field, const std::string& column, const std::string& where) {
  double v = 0.0;
  const auto* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, v);
  if (ec != std::errc() || ptr != end || field.empty())
    throw InputError(where + ": column '" + column + "': '" + field + "' is not a number");
  if (!std::isfinite(v)) throw InputError(where + ": column '" + column + "' is not finite");
  return v;
}

}  // namespace

ParticleFile readParticleCsv(const std::string& path, double default_density) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read particle file '" + path + "'");
  std::string line;
  if (!std::getline(in, line)) throw InputError(path + ": empty file (expected a header line)");
  const auto header = splitFields(line);
  std::map<std::string, std::size_t> column;
  for (std::size_t k = 0; k < header.size(); ++k) {
    const auto& name = header[k];
    const bool known = std::find(kRequired.begin(), kRequired.end(), name) != kRequired.end() ||
                       std::find(kDerived.begin(), kDerived.end(), name) != kDerived.end() || name == "density" ||
                       name == "fixed";
    if (!known) throw InputError(path + ":1: unknown column '" + name + "'");
    if (!column.emplace(name, k).second) throw InputError(path + ":1: column '" + name + "' appears twice");
  }
  for (const auto& name : kRequired)
    if (!column.count(name)) throw InputError(path + ":1: missing column '" + name + "'");

  ParticleFile file;
  file.has_density = column.count("density") > 0;
  file.has_fixed = column.count("fixed") > 0;
  std::unordered_set<std::int64_t> ids;
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(number);
    const auto fields = splitFields(line);
    if (fields.size() != header.size())
      throw InputError(where + ": expected " + std::to_string(header.size()) + " fields, found " +
                       std::to_string(fields.size()));
    auto get = [&](const char* name) { return parseNumber(fields[column.at(name)], name, where); };
    SphereSpec s;
    const double id = get("id");
    if (id != std::floor(id) || std::abs(id) > 9e15) throw InputError(where + ": id must be an integer");
    s.id = static_cast<std::int64_t>(id);
    if (!ids.insert(s.id).second) throw InputError(where + ": duplicate id " + std::to_string(s.id));
    s.position = {get("x"), get("y"), get("z")};
    s.radius = get("r");
    if (!(s.radius > 0.0)) throw InputError(where + ": radius must be positive, got " + fields[column.at("r")]);
    s.velocity = {get("vx"), get("vy"), get("vz")};
    s.angular_velocity = {get("wx"), get("wy"), get("wz")};
    s.density = file.has_density ? get("density") : default_density;
    if (!(s.density > 0.0)) throw InputError(where + ": density must be positive");
    if (file.has_fixed) {
      const double f = get("fixed");
      if (f != 0.0 && f != 1.0) throw InputError(where + ": fixed must be 0 or 1");
      s.fixed = f == 1.0;
    }
    file.bodies.add(s);
  }
  if (file.bodies.size() == 0) throw InputError(path + ": no particles");
  return file;
}

void writeParticleCsv(const std::string& path, const BodyStore& b, bool with_density, bool with_fixed,
                      bool overwrite) {
  AtomicFile file(path, overwrite);
  auto& out = file.stream();
  out << "id,x,y,z,r,vx,vy,vz,wx,wy,wz" << (with_density ? ",density" : "") << (with_fixed ? ",fixed" : "")
      << ",fx,fy,fz,tx,ty,tz,contacts\n";
  std::vector<std::size_t> order(b.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return b.id[p] < b.id[q]; });
  char buf[64];
  auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.17g", v);
    out << buf;
  };
  auto putVec = [&](const Vec3& v) { put(v.x); put(v.y); put(v.z); };
  for (const auto i : order) {
    out << b.id[i];
    putVec(b.position[i]);
    put(b.radius[i]);
    putVec(b.velocity[i]);
    putVec(b.angular_velocity[i]);
    if (with_density) put(b.density[i]);
    if (with_fixed) out << ',' << int(b.fixed[i]);
    putVec(b.wrench[i].force);
    putVec(b.wrench[i].torque);
    out << ',' << b.contactCount(i) << '\n';
  }
  file.commit();
}

}  // namespace triax
