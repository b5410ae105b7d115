#pragma once
// A state (StateFields.hpp) in an HDF5 file, field by field: every leaf becomes one dataset named
// by its path. Numbers are doubles, integers int64 (a scalar is a dataset of one row); an array
// of small structs (Vec3, Quaternion, Wrench, wall loads and poses) is a table of doubles, one
// row each; an array of arrays is a group of datasets 0, 1, ... Reading checks every dataset's
// width and, where the state already holds rows (the planes, whose names come from the model),
// its length.
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/StateFields.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/scenarios/Hdf5File.hpp"

namespace triax {

// How one struct element is a row of doubles. kKeepsRows: reading fills the rows the state has
// already (what the file does not hold, like a plane's name, stays).
template <class T>
struct StateRow;

template <>
struct StateRow<Vec3> {
  static constexpr std::size_t kColumns = 3;
  static constexpr bool kKeepsRows = false;
  static void put(double* out, const Vec3& v) { out[0] = v.x, out[1] = v.y, out[2] = v.z; }
  static void get(const double* in, Vec3& v) { v = {in[0], in[1], in[2]}; }
};

template <>
struct StateRow<Quaternion> {
  static constexpr std::size_t kColumns = 4;
  static constexpr bool kKeepsRows = false;
  static void put(double* out, const Quaternion& q) { out[0] = q.w, out[1] = q.x, out[2] = q.y, out[3] = q.z; }
  static void get(const double* in, Quaternion& q) { q = {in[0], in[1], in[2], in[3]}; }
};

// force, torque, contact count (a whole number)
template <>
struct StateRow<Wrench> {
  static constexpr std::size_t kColumns = 7;
  static constexpr bool kKeepsRows = false;
  static void put(double* out, const Wrench& w) {
    StateRow<Vec3>::put(out, w.force), StateRow<Vec3>::put(out + 3, w.torque), out[6] = w.contacts;
  }
  static void get(const double* in, Wrench& w) {
    w = {};
    StateRow<Vec3>::get(in, w.force), StateRow<Vec3>::get(in + 3, w.torque), w.contacts = in[6];
  }
};

template <>
struct StateRow<WallLoad> {
  static constexpr std::size_t kColumns = 7;
  static constexpr bool kKeepsRows = false;
  static void put(double* out, const WallLoad& l) {
    StateRow<Vec3>::put(out, l.force), StateRow<Vec3>::put(out + 3, l.torque), out[6] = l.contacts;
  }
  static void get(const double* in, WallLoad& l) {
    StateRow<Vec3>::get(in, l.force), StateRow<Vec3>::get(in + 3, l.torque), l.contacts = static_cast<int>(in[6]);
  }
};

// point, normal, velocity, angular velocity; the name is the model's
template <>
struct StateRow<PlaneWall> {
  static constexpr std::size_t kColumns = 12;
  static constexpr bool kKeepsRows = true;
  static void put(double* out, const PlaneWall& p) {
    StateRow<Vec3>::put(out, p.point), StateRow<Vec3>::put(out + 3, p.normal);
    StateRow<Vec3>::put(out + 6, p.velocity), StateRow<Vec3>::put(out + 9, p.angular_velocity);
  }
  static void get(const double* in, PlaneWall& p) {
    StateRow<Vec3>::get(in, p.point), StateRow<Vec3>::get(in + 3, p.normal);
    StateRow<Vec3>::get(in + 6, p.velocity), StateRow<Vec3>::get(in + 9, p.angular_velocity);
  }
};

template <class T>
concept StateRowType = requires { StateRow<T>::kColumns; };

namespace detail {

template <class T>
void writeStateLeaf(Hdf5Writer& h5, const std::string& name, const T& value) {
  if constexpr (std::is_floating_point_v<T>) {
    h5.write(name, std::vector<double>{value});
  } else if constexpr (std::is_integral_v<T>) {
    h5.write(name, std::vector<std::int64_t>{static_cast<std::int64_t>(value)});
  } else if constexpr (StateRowType<T>) {
    writeStateLeaf(h5, name, std::vector<T>{value});
  } else {
    using E = typename T::value_type;
    if constexpr (std::is_floating_point_v<E>) {
      h5.write(name, std::vector<double>(value.begin(), value.end()));
    } else if constexpr (std::is_integral_v<E>) {
      h5.write(name, std::vector<std::int64_t>(value.begin(), value.end()));
    } else if constexpr (StateRowType<E>) {
      constexpr std::size_t columns = StateRow<E>::kColumns;
      std::vector<double> table(columns * value.size());
      for (std::size_t i = 0; i < value.size(); ++i) StateRow<E>::put(&table[columns * i], value[i]);
      h5.write(name, table, columns);
    } else {  // an array of arrays
      for (std::size_t k = 0; k < value.size(); ++k) writeStateLeaf(h5, name + "/" + std::to_string(k), value[k]);
    }
  }
}

template <class T>
void readStateLeaf(const Hdf5Reader& h5, const std::string& file, const std::string& name, T& value) {
  const auto one = [&](auto values) {
    if (values.size() != 1) throw InputError(file + ": '" + name + "' must hold one value");
    return values[0];
  };
  if constexpr (std::is_floating_point_v<T>) {
    value = static_cast<T>(one(h5.doubles(name, 1)));
  } else if constexpr (std::is_integral_v<T>) {
    value = static_cast<T>(one(h5.integers(name, 1)));
  } else if constexpr (StateRowType<T>) {
    std::vector<T> rows{value};
    readStateLeaf(h5, file, name, rows);
    if (rows.size() != 1) throw InputError(file + ": '" + name + "' must hold one row");
    value = rows[0];
  } else {
    using E = typename T::value_type;
    if constexpr (std::is_floating_point_v<E>) {
      const std::vector<double> v = h5.doubles(name, 1);
      value.assign(v.begin(), v.end());
    } else if constexpr (std::is_integral_v<E>) {
      const std::vector<std::int64_t> v = h5.integers(name, 1);
      value.assign(v.begin(), v.end());
    } else if constexpr (StateRowType<E>) {
      constexpr std::size_t columns = StateRow<E>::kColumns;
      const std::vector<double> table = h5.doubles(name, columns);
      const std::size_t rows = table.size() / columns;
      if (StateRow<E>::kKeepsRows && rows != value.size())
        throw InputError(file + ": '" + name + "' has " + std::to_string(rows) + " rows where the model has " +
                         std::to_string(value.size()));
      value.resize(rows);
      for (std::size_t i = 0; i < rows; ++i) StateRow<E>::get(&table[columns * i], value[i]);
    } else {
      value.clear();
      for (std::size_t k = 0; h5.has(name + "/" + std::to_string(k)); ++k)
        readStateLeaf(h5, file, name + "/" + std::to_string(k), value.emplace_back());
    }
  }
}

}  // namespace detail

// Every field of `state` as a dataset under `prefix` ("a/b/"; empty: the root).
template <class State>
void writeState(Hdf5Writer& h5, const State& state, const std::string& prefix = {}) {
  forEachStateField(state, [&](const std::string& name, const auto& value) { detail::writeStateLeaf(h5, name, value); },
                    prefix);
}

// Reads what writeState wrote into `state`, which holds already the rows a StateRow keeps.
// Throws InputError naming `file` and the dataset that is missing or does not fit.
template <class State>
void readState(const Hdf5Reader& h5, const std::string& file, State& state, const std::string& prefix = {}) {
  forEachStateField(state, [&](const std::string& name, auto& value) { detail::readStateLeaf(h5, file, name, value); },
                    prefix);
}

}  // namespace triax
