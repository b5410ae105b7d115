#include "triax/scenarios/RunFiles.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <tuple>

#include "triax/granular/AtomicFile.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/Hdf5File.hpp"

namespace triax {
namespace {

void put(std::vector<double>& out, const Vec3& v) { out.insert(out.end(), {v.x, v.y, v.z}); }
Vec3 vec3At(const std::vector<double>& v, std::size_t i) { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }

std::vector<double> vec3s(const std::vector<Vec3>& values) {
  std::vector<double> out;
  out.reserve(3 * values.size());
  for (const Vec3& v : values) put(out, v);
  return out;
}

std::vector<Vec3> toVec3s(const std::vector<double>& v) {
  std::vector<Vec3> out(v.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = vec3At(v, i);
  return out;
}

std::vector<double> quaternions(const std::vector<Quaternion>& values) {
  std::vector<double> out;
  out.reserve(4 * values.size());
  for (const Quaternion& q : values) out.insert(out.end(), {q.w, q.x, q.y, q.z});
  return out;
}

std::vector<Quaternion> toQuaternions(const std::vector<double>& v) {
  std::vector<Quaternion> out(v.size() / 4);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {v[4 * i], v[4 * i + 1], v[4 * i + 2], v[4 * i + 3]};
  return out;
}

template <class To, class From>
std::vector<To> cast(const std::vector<From>& v) {
  return std::vector<To>(v.begin(), v.end());
}

}  // namespace

std::string seriesHeader() {
  return "step,time_s,axial_strain,sigma_Pa,sigma_over_sigma0,platen_load_N,volume_m3,volumetric_strain,tilt_x_rad,"
         "tilt_y_rad,kinetic_energy_J,coordination,grains_outside,sigma_area_Pa,friction_angle_deg,dilatancy_angle_deg,"
         "steps_per_s\n";
}

std::string seriesLine(const TestMeasures& m, double steps_per_second) {
  char line[512];
  std::snprintf(line, sizeof line, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%zu,%.9g,%.6g,%.6g,%.4g\n",
                static_cast<long long>(m.step), m.time, m.axial_strain, m.stress, m.stress_ratio, m.platen_load, m.volume,
                m.volumetric_strain, m.tilt_x, m.tilt_y, m.kinetic_energy, m.coordination, m.grains_outside,
                m.stress_area, m.friction_angle_deg, m.dilatancy_angle_deg, steps_per_second);
  return line;
}

SnapshotEntry writeSnapshot(const std::string& run_dir, const std::string& file, const TriaxialTest& test,
                            const std::string& config_text, const std::string& version) {
  const Simulation& sim = test.granular();
  const BodyStore& b = sim.bodies();
  const std::size_t n = static_cast<std::size_t>(test.grainCount());
  std::vector<std::size_t> at(n);  // storage index of grain id k
  for (std::size_t i = 0; i < b.size(); ++i)
    if (b.id[i] < test.grainCount()) at[static_cast<std::size_t>(b.id[i])] = i;

  std::vector<std::int64_t> ids(n);
  std::vector<std::int32_t> contacts(n), grain_contacts(n, 0);
  // The engine's contacts among grains (membrane nodes have the ids above the grains').
  for (const auto& [low, high] : sim.calcTouchingPairs())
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
  for (std::size_t k = 0; k < sim.membraneNodeIndex().size(); ++k) {
    node_ids.push_back(b.id[sim.membraneNodeIndex()[k]]);
    put(nodes, b.position[sim.membraneNodeIndex()[k]]);
  }
  std::vector<std::int32_t> triangles;
  for (const auto& t : sim.membrane().triangles())
    for (const auto corner : t) triangles.push_back(static_cast<std::int32_t>(corner));
  const rigid::PlatenState& p = test.platen();

  const TestMeasures m = test.measure();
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
  return {file, m.time, m.axial_strain, n, node_ids.size(), triangles.size() / 3};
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
  const BodyStore& b = s.bodies;
  h5.write("bodies/id", b.id);
  h5.write("bodies/position", vec3s(b.position), 3);
  h5.write("bodies/velocity", vec3s(b.velocity), 3);
  h5.write("bodies/angular_velocity", vec3s(b.angular_velocity), 3);
  h5.write("bodies/orientation", quaternions(b.orientation), 4);
  h5.write("bodies/radius", b.radius);
  h5.write("bodies/density", b.density);
  h5.write("bodies/mass", b.mass);
  h5.write("bodies/inv_mass", b.inv_mass);
  h5.write("bodies/inv_inertia", b.inv_inertia);
  h5.write("bodies/fixed", cast<std::int32_t>(b.fixed));
  h5.write("bodies/rotates", cast<std::int32_t>(b.rotates));
  h5.write("bodies/group", b.group);
  h5.write("bodies/touches_walls", cast<std::int32_t>(b.touches_walls));
  std::vector<double> wrench;
  for (const Wrench& w : b.wrench) {
    put(wrench, w.force);
    put(wrench, w.torque);
    wrench.push_back(w.contacts);
  }
  h5.write("bodies/wrench", wrench, 7);

  const SimulationRestart& r = s.restart;
  std::vector<double> planes;
  for (const PlaneWall& p : r.planes) {
    put(planes, p.point);
    put(planes, p.normal);
    put(planes, p.velocity);
    put(planes, p.angular_velocity);
  }
  h5.write("simulation/planes", planes, 12);
  h5.write("simulation/plane_rotations", quaternions(r.plane_rotations), 4);
  std::vector<double> loads;
  for (const auto* list : {&r.plane_loads, &r.plane_contact_loads})
    for (const WallLoad& l : *list) {
      put(loads, l.force);
      put(loads, l.torque);
      loads.push_back(l.contacts);
    }
  put(loads, r.cylinder_load.force);
  put(loads, r.cylinder_load.torque);
  loads.push_back(r.cylinder_load.contacts);
  h5.write("simulation/wall_loads", loads, 7);
  for (std::size_t k = 0; k < r.plane_histories.size(); ++k)
    h5.write("simulation/plane_history_" + std::to_string(k), vec3s(r.plane_histories[k]), 3);
  h5.write("simulation/cylinder_history", vec3s(r.cylinder_history), 3);
  h5.write("simulation/wall_touch", cast<std::int32_t>(r.wall_touch));
  const NeighborListState& l = r.list;
  h5.write("neighbors/offsets", cast<std::int64_t>(l.offsets));
  h5.write("neighbors/partners", cast<std::int64_t>(l.partners));
  h5.write("neighbors/owners", cast<std::int64_t>(l.owners));
  h5.write("neighbors/slab_begin", cast<std::int64_t>(l.slab_begin));
  h5.write("neighbors/history_x", l.history_x);
  h5.write("neighbors/history_y", l.history_y);
  h5.write("neighbors/history_z", l.history_z);
  h5.write("neighbors/build_position", vec3s(l.build_position), 3);
  h5.write("neighbors/candidate_offsets", cast<std::int64_t>(l.candidate_offsets));
  h5.write("neighbors/candidate_partners", cast<std::int64_t>(l.candidate_partners));
  h5.write("neighbors/listed_position", vec3s(l.listed_position), 3);
  h5.write("membrane/carried_by", cast<std::int32_t>(r.carried_by));
  h5.write("membrane/carried_offsets", vec3s(r.carried_offsets), 3);
  h5.write("platen/q", s.platen.q);
  h5.write("platen/u", s.platen.u);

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
  h5.attribute("/", "time_s", r.time);
  h5.attribute("/", "step", r.step);
  h5.attribute("/", "platen_step", s.platen.step);
  h5.attribute("/", "initial_stress_Pa", s.initial_stress);
  h5.attribute("/", "initial_volume_m3", s.initial_volume);
  h5.attribute("/", "first_step", s.first_step);
  h5.attribute("/", "series_bytes", static_cast<std::int64_t>(run.series_bytes));
  h5.attribute("/", "axial_strain", run.axial_strain);
  h5.attribute("/", "snapshot_files", snapshot_files);
  h5.attribute("/", "config", config_text);
  h5.commit();
}

double readCheckpointStrain(const std::string& path) { return Hdf5Reader(path).numberAttribute("/", "axial_strain"); }

void readCheckpoint(const std::string& path, const Model& model, TestState& s, RunBookkeeping& run) {
  const Hdf5Reader h5(path);
  BodyStore& b = s.bodies;
  b.id = h5.integers("bodies/id", 1);
  const std::size_t n = b.id.size();
  auto sized = [&](std::vector<double> v, std::size_t per, const char* name) {
    if (v.size() != per * n) throw InputError(path + ": '" + name + "' does not have one row per body");
    return v;
  };
  b.position = toVec3s(sized(h5.doubles("bodies/position", 3), 3, "bodies/position"));
  b.velocity = toVec3s(sized(h5.doubles("bodies/velocity", 3), 3, "bodies/velocity"));
  b.angular_velocity = toVec3s(sized(h5.doubles("bodies/angular_velocity", 3), 3, "bodies/angular_velocity"));
  b.orientation = toQuaternions(sized(h5.doubles("bodies/orientation", 4), 4, "bodies/orientation"));
  b.radius = sized(h5.doubles("bodies/radius", 1), 1, "bodies/radius");
  b.density = sized(h5.doubles("bodies/density", 1), 1, "bodies/density");
  b.mass = sized(h5.doubles("bodies/mass", 1), 1, "bodies/mass");
  b.inv_mass = sized(h5.doubles("bodies/inv_mass", 1), 1, "bodies/inv_mass");
  b.inv_inertia = sized(h5.doubles("bodies/inv_inertia", 1), 1, "bodies/inv_inertia");
  auto flags = [&](const char* name) {
    const std::vector<std::int64_t> v = h5.integers(name, 1);
    if (v.size() != n) throw InputError(path + ": '" + std::string(name) + "' does not have one row per body");
    return v;
  };
  b.fixed = cast<std::uint8_t>(flags("bodies/fixed"));
  b.rotates = cast<std::uint8_t>(flags("bodies/rotates"));
  b.group = cast<std::int32_t>(flags("bodies/group"));
  b.touches_walls = cast<std::uint8_t>(flags("bodies/touches_walls"));
  const std::vector<double> wrench = sized(h5.doubles("bodies/wrench", 7), 7, "bodies/wrench");
  b.wrench.assign(n, Wrench{});
  for (std::size_t i = 0; i < n; ++i) {
    const double* w = &wrench[7 * i];
    b.wrench[i].force = {w[0], w[1], w[2]};
    b.wrench[i].torque = {w[3], w[4], w[5]};
    b.wrench[i].contacts = w[6];
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!isFinite(b.position[i]) || !isFinite(b.velocity[i]) || !isFinite(b.angular_velocity[i]))
      throw InputError(path + ": body " + std::to_string(b.id[i]) + " has a non-finite state");

  SimulationRestart& r = s.restart;
  r.time = h5.numberAttribute("/", "time_s");
  r.step = h5.integerAttribute("/", "step");
  const std::vector<double> planes = h5.doubles("simulation/planes", 12);
  if (planes.size() != 12 * model.planes.size()) throw InputError(path + ": the planes do not match the sample's");
  r.planes = model.planes;
  for (std::size_t k = 0; k < r.planes.size(); ++k) {
    const std::vector<double> row(planes.begin() + 12 * k, planes.begin() + 12 * (k + 1));
    r.planes[k].point = vec3At(row, 0);
    r.planes[k].normal = vec3At(row, 1);
    r.planes[k].velocity = vec3At(row, 2);
    r.planes[k].angular_velocity = vec3At(row, 3);
  }
  r.plane_rotations = toQuaternions(h5.doubles("simulation/plane_rotations", 4));
  const std::vector<double> loads = h5.doubles("simulation/wall_loads", 7);
  const std::size_t plane_count = model.planes.size();
  if (loads.size() != 7 * (2 * plane_count + 1)) throw InputError(path + ": the wall loads do not match the planes");
  auto load = [&](std::size_t k) {
    const double* w = &loads[7 * k];
    WallLoad out{{w[0], w[1], w[2]}, {w[3], w[4], w[5]}, static_cast<int>(w[6])};
    return out;
  };
  r.plane_loads.clear();
  r.plane_contact_loads.clear();
  for (std::size_t k = 0; k < plane_count; ++k) r.plane_loads.push_back(load(k));
  for (std::size_t k = 0; k < plane_count; ++k) r.plane_contact_loads.push_back(load(plane_count + k));
  r.cylinder_load = load(2 * plane_count);
  r.plane_histories.clear();
  for (std::size_t k = 0; k < model.planes.size(); ++k)
    r.plane_histories.push_back(toVec3s(h5.doubles("simulation/plane_history_" + std::to_string(k), 3)));
  r.cylinder_history = toVec3s(h5.doubles("simulation/cylinder_history", 3));
  r.wall_touch = cast<std::uint16_t>(h5.integers("simulation/wall_touch", 1));
  NeighborListState& l = r.list;
  if (!h5.has("neighbors/candidate_offsets"))
    throw InputError(path + " was written by a triax whose neighbour lists had one level; "
                            "it cannot be resumed: run the test again");
  l.offsets = cast<std::uint32_t>(h5.integers("neighbors/offsets", 1));
  l.partners = cast<std::uint32_t>(h5.integers("neighbors/partners", 1));
  l.owners = cast<std::uint32_t>(h5.integers("neighbors/owners", 1));
  l.slab_begin = cast<std::uint32_t>(h5.integers("neighbors/slab_begin", 1));
  l.history_x = h5.doubles("neighbors/history_x", 1);
  l.history_y = h5.doubles("neighbors/history_y", 1);
  l.history_z = h5.doubles("neighbors/history_z", 1);
  l.build_position = toVec3s(h5.doubles("neighbors/build_position", 3));
  l.candidate_offsets = cast<std::uint32_t>(h5.integers("neighbors/candidate_offsets", 1));
  l.candidate_partners = cast<std::uint32_t>(h5.integers("neighbors/candidate_partners", 1));
  l.listed_position = toVec3s(h5.doubles("neighbors/listed_position", 3));
  r.carried_by = cast<int>(h5.integers("membrane/carried_by", 1));
  r.carried_offsets = toVec3s(h5.doubles("membrane/carried_offsets", 3));
  s.platen.q = h5.doubles("platen/q", 1);
  s.platen.u = h5.doubles("platen/u", 1);
  s.platen.step = h5.integerAttribute("/", "platen_step");
  s.initial_stress = h5.numberAttribute("/", "initial_stress_Pa");
  s.initial_volume = h5.numberAttribute("/", "initial_volume_m3");
  s.first_step = h5.integerAttribute("/", "first_step");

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
