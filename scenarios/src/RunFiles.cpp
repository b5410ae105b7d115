#include "triax/scenarios/RunFiles.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <tuple>

#include "triax/formats/AtomicFile.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/Hdf5File.hpp"
#include "triax/scenarios/StateHdf5.hpp"

namespace triax {
namespace {

void put(std::vector<double>& out, const Vec3& v) { out.insert(out.end(), {v.x, v.y, v.z}); }
}  // namespace

std::string seriesHeader() {
  return "step,time_s,axial_strain,sigma_Pa,sigma_over_sigma0,platen_load_N,volume_m3,volumetric_strain,tilt_x_rad,"
         "tilt_y_rad,kinetic_energy_J,coordination,grains_outside,sigma_area_Pa,friction_angle_deg,dilatancy_angle_deg,"
         "lateral_stress_Pa,lateral_friction_angle_deg,confining_pressure_Pa,p_Pa,q_Pa,steps_per_s\n";
}

std::string seriesLine(const TestMeasures& m, double steps_per_second) {
  char line[768];
  std::snprintf(line, sizeof line,
                "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%zu,%.9g,%.6g,%.6g,%.9g,%.6g,%.9g,%.9g,%.9g,%.4g\n",
                static_cast<long long>(m.step), m.time, m.axial_strain, m.stress, m.stress_ratio, m.platen_load, m.volume,
                m.volumetric_strain, m.tilt_x, m.tilt_y, m.kinetic_energy, m.coordination, m.grains_outside,
                m.stress_area, m.friction_angle_deg, m.dilatancy_angle_deg, m.lateral_stress,
                m.lateral_friction_angle_deg, m.confining_pressure, m.mean_stress, m.deviator_stress, steps_per_second);
  return line;
}

SnapshotEntry writeSnapshot(const std::string& run_dir, const std::string& file, const TriaxialTest& test,
                            const std::string& config_text, const std::string& version) {
  const Simulation& sim = test.granular();
  const std::size_t n = static_cast<std::size_t>(test.grainCount());
  // The engine's contacts among grains (membrane nodes have the ids above the grains').
  const auto touching = sim.calcTouchingPairs();
  const TestMeasures m = test.measure();
  const std::size_t triangle_count = sim.membrane().triangles().size();
  test.visitJobBodies([&](const BodyStore& b, std::span<const std::size_t> node_index) {
    std::vector<std::size_t> at(n);  // storage index of grain id k
    for (std::size_t i = 0; i < b.size(); ++i)
      if (b.id[i] < test.grainCount()) at[static_cast<std::size_t>(b.id[i])] = i;
    std::vector<std::int64_t> ids(n);
    std::vector<std::int32_t> contacts(n), grain_contacts(n, 0);
    for (const auto& [low, high] : touching)
      if (high < test.grainCount()) ++grain_contacts[static_cast<std::size_t>(low)], ++grain_contacts[static_cast<std::size_t>(high)];
    std::vector<double> position, velocity, spin, radius(n), orientation;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = at[k];
      ids[k] = b.id[i];
      put(position, b.position[i]);
      put(velocity, b.velocity[i]);
      put(spin, b.angular_velocity[i]);
      radius[k] = b.radius[i];
      const Quaternion& q = b.orientation[i];
      orientation.insert(orientation.end(), {q.w, q.x, q.y, q.z});
      contacts[k] = b.contactCount(i);
    }
    std::vector<std::int64_t> node_ids;
    std::vector<double> nodes;
    for (const std::size_t i : node_index) {
      node_ids.push_back(b.id[i]);
      put(nodes, b.position[i]);
    }
    std::vector<std::int32_t> triangles;
    for (const auto& t : sim.membrane().triangles())
      for (const auto corner : t) triangles.push_back(static_cast<std::int32_t>(corner));
    const rigid::PlatenState& p = test.platen();
    Hdf5Writer h5(run_dir + "/" + file, true);
    h5.write("grains/id", ids);
    h5.write("grains/position", position, 3);
    h5.write("grains/radius", radius);
    h5.write("grains/velocity", velocity, 3);
    h5.write("grains/angular_velocity", spin, 3);
    h5.write("grains/orientation", orientation, 4);
    h5.write("grains/contacts", contacts);
    h5.write("grains/grain_contacts", grain_contacts);
    h5.write("membrane/id", node_ids);
    h5.write("membrane/position", nodes, 3);
    h5.write("membrane/triangles", triangles, 3);
    h5.write("platen/position", std::vector<double>{p.position.x(), p.position.y(), p.position.z()});
    h5.write("platen/orientation",
             std::vector<double>{p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z()});
    h5.write("platen/tilt", std::vector<double>{p.tilt.x(), p.tilt.y()});
    h5.attribute("/", "time_s", m.time);
    h5.attribute("/", "step", static_cast<std::int64_t>(m.step));
    h5.attribute("/", "axial_strain", m.axial_strain);
    h5.attribute("/", "sigma_Pa", m.stress);
    h5.attribute("/", "sigma_over_sigma0", m.stress_ratio);
    h5.attribute("/", "config", config_text);
    h5.attribute("/", "program_version", version);
    h5.commit();
  });
  return {file, m.time, m.axial_strain, n, sim.membrane().nodeCount(), triangle_count};
}

void writeXdmf(const std::string& path, const std::vector<SnapshotEntry>& snapshots) {
  AtomicFile out(path, true);
  std::ostream& o = out.stream();
  auto item = [&](const std::string& file, const std::string& set, std::size_t rows, int columns, const char* type,
                  int precision) {
    o << "          <DataItem Dimensions=\"" << rows;
    if (columns > 1) o << " " << columns;
    o << "\" NumberType=\"" << type << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << file << ":" << set
      << "</DataItem>\n";
  };
  o.precision(12);
  o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n";
  o << "    <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const SnapshotEntry& s : snapshots) {
    o << "      <Grid Name=\"grains\" GridType=\"Uniform\">\n        <Time Value=\"" << s.time << "\"/>\n";
    o << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << s.grains << "\" NodesPerElement=\"1\"/>\n";
    o << "        <Geometry GeometryType=\"XYZ\">\n";
    item(s.file, "/grains/position", s.grains, 3, "Float", 8);
    o << "        </Geometry>\n";
    const struct {
      const char *name, *type;
      int columns;
      const char* number;
      int precision;
    } fields[] = {{"id", "Scalar", 1, "Int", 8},           {"radius", "Scalar", 1, "Float", 8},
                  {"velocity", "Vector", 3, "Float", 8},   {"angular_velocity", "Vector", 3, "Float", 8},
                  {"contacts", "Scalar", 1, "Int", 4},     {"grain_contacts", "Scalar", 1, "Int", 4}};
    for (const auto& f : fields) {
      o << "        <Attribute Name=\"" << f.name << "\" AttributeType=\"" << f.type << "\" Center=\"Node\">\n";
      item(s.file, std::string("/grains/") + f.name, s.grains, f.columns, f.number, f.precision);
      o << "        </Attribute>\n";
    }
    // What triax analyze added to this snapshot (docs/formats.md).
    const std::string file = (std::filesystem::path(path).parent_path() / s.file).string();
    if (std::filesystem::exists(file) && Hdf5Reader(file).has("analysis/S"))
      for (const auto& [name, number, precision] : {std::tuple{"S", "Float", 8}, std::tuple{"void_ratio", "Float", 8},
                                                    std::tuple{"Z", "Int", 4}, std::tuple{"R", "Float", 8},
                                                    std::tuple{"boundary", "Int", 4}}) {
        o << "        <Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"Node\">\n";
        item(s.file, std::string("/analysis/") + name, s.grains, 1, number, precision);
        o << "        </Attribute>\n";
      }
    o << "      </Grid>\n";
  }
  o << "    </Grid>\n    <Grid Name=\"membrane\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const SnapshotEntry& s : snapshots) {
    o << "      <Grid Name=\"membrane\" GridType=\"Uniform\">\n        <Time Value=\"" << s.time << "\"/>\n";
    o << "        <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << s.triangles << "\">\n";
    item(s.file, "/membrane/triangles", s.triangles, 3, "Int", 4);
    o << "        </Topology>\n        <Geometry GeometryType=\"XYZ\">\n";
    item(s.file, "/membrane/position", s.nodes, 3, "Float", 8);
    o << "        </Geometry>\n      </Grid>\n";
  }
  o << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  out.commit();
}

std::vector<SnapshotEntry> listSnapshots(const std::string& run_dir) {
  std::vector<std::string> files;
  const std::filesystem::path dir = std::filesystem::path(run_dir) / "snapshots";
  if (std::filesystem::is_directory(dir))
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name.starts_with("snapshot-") && name.ends_with(".h5")) files.push_back("snapshots/" + name);
    }
  std::sort(files.begin(), files.end());
  std::vector<SnapshotEntry> out;
  for (const std::string& f : files) {
    const Hdf5Reader h5(run_dir + "/" + f);
    out.push_back({f, h5.numberAttribute("/", "time_s"), h5.numberAttribute("/", "axial_strain"),
                   h5.shape("grains/id")[0], h5.shape("membrane/id")[0], h5.shape("membrane/triangles")[0]});
  }
  return out;
}

void writeCheckpoint(const std::string& path, const TestState& s, const RunBookkeeping& run,
                     const std::string& config_text) {
  Hdf5Writer h5(path, true);
  writeState(h5, s, "state/");
  std::vector<double> snapshot_numbers;
  std::vector<std::int64_t> snapshot_sizes;
  std::string snapshot_files;
  for (const SnapshotEntry& e : run.snapshots) {
    snapshot_numbers.insert(snapshot_numbers.end(), {e.time, e.axial_strain});
    snapshot_sizes.insert(snapshot_sizes.end(), {static_cast<std::int64_t>(e.grains), static_cast<std::int64_t>(e.nodes),
                                                 static_cast<std::int64_t>(e.triangles)});
    snapshot_files += e.file + "\n";
  }
  h5.write("run/snapshot_time_strain", snapshot_numbers, 2);
  h5.write("run/snapshot_sizes", snapshot_sizes, 3);
  h5.attribute("/", "time_s", s.granular.time);
  h5.attribute("/", "step", s.granular.step);
  h5.attribute("/", "series_bytes", static_cast<std::int64_t>(run.series_bytes));
  h5.attribute("/", "axial_strain", run.axial_strain);
  h5.attribute("/", "snapshot_files", snapshot_files);
  h5.attribute("/", "config", config_text);
  h5.commit();
}

double readCheckpointStrain(const std::string& path) { return Hdf5Reader(path).numberAttribute("/", "axial_strain"); }

void readCheckpoint(const std::string& path, const Model& model, TestState& s, RunBookkeeping& run) {
  const Hdf5Reader h5(path);
  if (!h5.has("state"))
    throw InputError(path + " holds no 'state' group: an older triax wrote it, and it cannot be resumed; "
                            "run the test again");
  s = {};
  s.granular.planes = model.planes;  // the file holds their motion; their names are the model's
  readState(h5, path, s, "state/");

  run = {};
  run.series_bytes = static_cast<std::uint64_t>(h5.integerAttribute("/", "series_bytes"));
  run.axial_strain = h5.numberAttribute("/", "axial_strain");
  const std::vector<double> numbers = h5.doubles("run/snapshot_time_strain", 2);
  const std::vector<std::int64_t> sizes = h5.integers("run/snapshot_sizes", 3);
  std::istringstream files(h5.textAttribute("/", "snapshot_files"));
  std::string file;
  for (std::size_t k = 0; std::getline(files, file); ++k) {
    if (2 * k + 1 >= numbers.size() || 3 * k + 2 >= sizes.size()) throw InputError(path + ": snapshot list is damaged");
    run.snapshots.push_back({file, numbers[2 * k], numbers[2 * k + 1], static_cast<std::size_t>(sizes[3 * k]),
                             static_cast<std::size_t>(sizes[3 * k + 1]), static_cast<std::size_t>(sizes[3 * k + 2])});
  }
}

}  // namespace triax
