#include "triax/scenarios/GrainStates.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numeric>

#include "triax/granular/Error.hpp"
#include "triax/formats/ParticleCsv.hpp"
#include "triax/scenarios/Hdf5File.hpp"
#include "triax/scenarios/RunFiles.hpp"
#include "triax/scenarios/TriaxialConfig.hpp"

namespace triax {
namespace {

GrainSnapshot readSnapshotFile(const std::string& path) {
  const Hdf5Reader h5(path);
  GrainSnapshot s;
  s.source = path;
  s.is_snapshot = true;
  s.axial_strain = h5.numberAttribute("/", "axial_strain");
  s.id = h5.integers("grains/id", 1);
  const std::vector<double> x = h5.doubles("grains/position", 3), w = h5.doubles("grains/angular_velocity", 3);
  s.radius = h5.doubles("grains/radius", 1);
  if (x.size() != 3 * s.id.size() || w.size() != x.size() || s.radius.size() != s.id.size())
    throw InputError(path + ": the grain datasets differ in length");
  for (std::size_t k = 0; k < s.id.size(); ++k) {
    s.position.push_back({x[3 * k], x[3 * k + 1], x[3 * k + 2]});
    s.angular_velocity.push_back({w[3 * k], w[3 * k + 1], w[3 * k + 2]});
  }
  auto counts = [&](const char* name, std::vector<int>& out) {
    if (!h5.has(name)) return;
    const std::vector<std::int64_t> v = h5.integers(name, 1);
    if (v.size() != s.id.size()) throw InputError(path + ": '" + name + "' does not have one row per grain");
    out.assign(v.begin(), v.end());
  };
  if (h5.has("grains/orientation")) {
    const std::vector<double> q = h5.doubles("grains/orientation", 4);
    if (q.size() != 4 * s.id.size()) throw InputError(path + ": 'grains/orientation' does not have one row per grain");
    for (std::size_t k = 0; k < s.id.size(); ++k) s.orientation.push_back({q[4 * k], q[4 * k + 1], q[4 * k + 2], q[4 * k + 3]});
  }
  counts("grains/grain_contacts", s.grain_contacts);
  counts("grains/contacts", s.all_contacts);
  return s;
}

}  // namespace

GrainSnapshot readGrainState(const std::string& spec) {
  const auto at = spec.rfind('@');
  if (at != std::string::npos) {
    const std::string dir = spec.substr(0, at);
    const std::optional<double> asked = parseAxialStrain(spec.substr(at + 1));
    if (!asked) throw InputError("'" + spec + "': after @ comes an axial strain, 0.09 or 9%");
    const double strain = *asked;
    if (!std::filesystem::is_directory(dir)) throw InputError("'" + dir + "' is not a run folder");
    const std::vector<SnapshotEntry> all = listSnapshots(dir);
    if (all.empty()) throw InputError("'" + dir + "' has no snapshots");
    const auto nearest = std::min_element(all.begin(), all.end(), [&](const SnapshotEntry& a, const SnapshotEntry& b) {
      return std::abs(a.axial_strain - strain) < std::abs(b.axial_strain - strain);
    });
    // A snapshot a little off the asked strain (the run stops on whole steps) is the one meant.
    if (std::abs(nearest->axial_strain - strain) > 1e-3) {
      std::string list;
      for (const SnapshotEntry& e : all) {
        char entry[32];
        std::snprintf(entry, sizeof entry, " %.3g%%", 100.0 * e.axial_strain);  // (GCC 12 misreads "+=" of temporaries)
        list.append(entry);
      }
      throw InputError("'" + dir + "' has no snapshot at axial strain " + std::to_string(100.0 * strain) +
                       "% (it has:" + list + ")");
    }
    return readSnapshotFile(dir + "/" + nearest->file);
  }
  if (spec.ends_with(".h5")) return readSnapshotFile(spec);
  const ParticleFile file = readParticleCsv(spec, 7500.0);
  GrainSnapshot s;
  s.source = spec;
  s.axial_strain = std::numeric_limits<double>::quiet_NaN();
  const BodyStore& b = file.bodies;
  std::vector<std::size_t> order(b.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return b.id[p] < b.id[q]; });
  for (const std::size_t i : order) {
    s.id.push_back(b.id[i]);
    s.position.push_back(b.position[i]);
    s.angular_velocity.push_back(b.angular_velocity[i]);
    s.radius.push_back(b.radius[i]);
  }
  return s;
}

}  // namespace triax
