#pragma once
// A small HDF5 file (C API underneath): datasets of doubles and integers with up to two
// dimensions, groups made on the way, attributes on the root or a group. Writing goes to a
// temporary name; commit() renames it into place, so no reader ever sees half a file. Errors
// throw InputError naming the file and the dataset.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace triax {

class Hdf5Writer {
 public:
  // overwrite = false: throws InputError if the final file exists.
  Hdf5Writer(std::string path, bool overwrite);
  // Adds to an existing file: a copy of it is written and renamed over it by commit(); a dataset
  // written again replaces the old one.
  struct Update {};
  Hdf5Writer(std::string path, Update);
  ~Hdf5Writer();
  Hdf5Writer(const Hdf5Writer&) = delete;
  Hdf5Writer& operator=(const Hdf5Writer&) = delete;

  // rows x columns (columns = 1: a vector); "a/b/c" makes the groups a and a/b.
  void write(const std::string& name, const std::vector<double>& values, std::size_t columns = 1);
  void write(const std::string& name, const std::vector<std::int64_t>& values, std::size_t columns = 1);
  void write(const std::string& name, const std::vector<std::int32_t>& values, std::size_t columns = 1);
  // Attributes of the object `at` ("/" the root, or a group or dataset already written).
  void attribute(const std::string& at, const std::string& name, double value);
  void attribute(const std::string& at, const std::string& name, std::int64_t value);
  void attribute(const std::string& at, const std::string& name, const std::string& value);
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class Hdf5Reader {
 public:
  explicit Hdf5Reader(const std::string& path);  // throws InputError if missing or not HDF5
  ~Hdf5Reader();
  Hdf5Reader(const Hdf5Reader&) = delete;
  Hdf5Reader& operator=(const Hdf5Reader&) = delete;

  bool has(const std::string& name) const;
  // Throws InputError if missing; `columns`, if given, is the width the caller expects.
  std::vector<double> doubles(const std::string& name, std::size_t columns = 0) const;
  std::vector<std::int64_t> integers(const std::string& name, std::size_t columns = 0) const;
  std::vector<std::size_t> shape(const std::string& name) const;
  double numberAttribute(const std::string& at, const std::string& name) const;
  std::int64_t integerAttribute(const std::string& at, const std::string& name) const;
  std::string textAttribute(const std::string& at, const std::string& name) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace triax
