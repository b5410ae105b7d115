#include "triax/scenarios/Hdf5File.hpp"

#include <hdf5.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

// Closes an HDF5 handle of any kind when it goes out of scope.
struct Handle {
  hid_t id = H5I_INVALID_HID;
  herr_t (*close)(hid_t) = nullptr;
  Handle(hid_t h, herr_t (*c)(hid_t)) : id(h), close(c) {}
  ~Handle() {
    if (id >= 0 && close) close(id);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id; }
};

void quietErrors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

template <class T>
hid_t memoryType();
template <>
hid_t memoryType<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t memoryType<std::int64_t>() { return H5T_NATIVE_INT64; }
template <>
hid_t memoryType<std::int32_t>() { return H5T_NATIVE_INT32; }

}  // namespace

struct Hdf5Writer::Impl {
  std::string path, temp;
  hid_t file = H5I_INVALID_HID;
  bool committed = false;

  [[noreturn]] void fail(const std::string& what) const { throw InputError(path + ": cannot write " + what); }

  void makeGroups(const std::string& name) {
    std::string sofar;
    std::size_t start = 1;
    while (true) {
      const auto slash = name.find('/', start);
      if (slash == std::string::npos) break;
      sofar = name.substr(0, slash);
      if (H5Lexists(file, sofar.c_str(), H5P_DEFAULT) <= 0) {
        Handle g(H5Gcreate2(file, sofar.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
        if (g < 0) fail("group " + sofar);
      }
      start = slash + 1;
    }
  }

  template <class T>
  void write(const std::string& raw, const std::vector<T>& values, std::size_t columns) {
    const std::string name = raw.front() == '/' ? raw : "/" + raw;
    if (columns == 0 || values.size() % columns != 0) fail(name + " (size not a multiple of its columns)");
    makeGroups(name);
    if (H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0) H5Ldelete(file, name.c_str(), H5P_DEFAULT);
    const hsize_t dims[2] = {values.size() / columns, columns};
    Handle space(H5Screate_simple(columns == 1 ? 1 : 2, dims, nullptr), H5Sclose);
    Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (dims[0] > 0) {  // chunked and deflated: positions of 27 000 grains shrink by a third
      const hsize_t chunk[2] = {std::min<hsize_t>(dims[0], 16384), columns};
      H5Pset_chunk(plist, columns == 1 ? 1 : 2, chunk);
      H5Pset_deflate(plist, 4);
    }
    Handle set(H5Dcreate2(file, name.c_str(), memoryType<T>(), space, H5P_DEFAULT, plist, H5P_DEFAULT), H5Dclose);
    if (set < 0 || H5Dwrite(set, memoryType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) fail(name);
  }

  hid_t openObject(const std::string& at) const {
    return H5Oopen(file, at.c_str(), H5P_DEFAULT);
  }
  void attribute(const std::string& at, const std::string& name, hid_t type, const void* value) {
    Handle object(openObject(at), H5Oclose);
    if (object >= 0 && H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());  // written again
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle attr(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (object < 0 || attr < 0 || H5Awrite(attr, type, value) < 0) fail("attribute " + at + ":" + name);
  }
};

Hdf5Writer::Hdf5Writer(std::string path, bool overwrite) : impl_(std::make_unique<Impl>()) {
  quietErrors();
  impl_->path = std::move(path);
  if (!overwrite && std::filesystem::exists(impl_->path))
    throw InputError("'" + impl_->path + "' exists; pass --force to overwrite it");
  impl_->temp = impl_->path + ".partial." + std::to_string(::getpid());
  impl_->file = H5Fcreate(impl_->temp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (impl_->file < 0) impl_->fail("the file (is the folder there and writable?)");
}

Hdf5Writer::Hdf5Writer(std::string path, Update) : impl_(std::make_unique<Impl>()) {
  quietErrors();
  impl_->path = std::move(path);
  if (!std::filesystem::exists(impl_->path)) throw InputError(impl_->path + ": no such file");
  impl_->temp = impl_->path + ".partial." + std::to_string(::getpid());
  std::error_code error;
  std::filesystem::copy_file(impl_->path, impl_->temp, std::filesystem::copy_options::overwrite_existing, error);
  if (error) impl_->fail("a copy of the file (" + error.message() + ")");
  impl_->file = H5Fopen(impl_->temp.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (impl_->file < 0) impl_->fail("the file (not HDF5?)");
}

Hdf5Writer::~Hdf5Writer() {
  if (impl_->file >= 0) H5Fclose(impl_->file);
  if (!impl_->committed) std::remove(impl_->temp.c_str());
}

void Hdf5Writer::write(const std::string& n, const std::vector<double>& v, std::size_t c) { impl_->write(n, v, c); }
void Hdf5Writer::write(const std::string& n, const std::vector<std::int64_t>& v, std::size_t c) { impl_->write(n, v, c); }
void Hdf5Writer::write(const std::string& n, const std::vector<std::int32_t>& v, std::size_t c) { impl_->write(n, v, c); }

void Hdf5Writer::attribute(const std::string& at, const std::string& name, double value) {
  impl_->attribute(at, name, H5T_NATIVE_DOUBLE, &value);
}
void Hdf5Writer::attribute(const std::string& at, const std::string& name, std::int64_t value) {
  impl_->attribute(at, name, H5T_NATIVE_INT64, &value);
}
void Hdf5Writer::attribute(const std::string& at, const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, value.size() + 1);
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  impl_->attribute(at, name, type, value.c_str());
}

void Hdf5Writer::commit() {
  if (H5Fclose(impl_->file) < 0) {
    impl_->file = H5I_INVALID_HID;
    impl_->fail("the file (closing it failed)");
  }
  impl_->file = H5I_INVALID_HID;
  std::error_code error;
  std::filesystem::rename(impl_->temp, impl_->path, error);
  if (error) impl_->fail("the file (rename: " + error.message() + ")");
  impl_->committed = true;
}

struct Hdf5Reader::Impl {
  std::string path;
  hid_t file = H5I_INVALID_HID;

  [[noreturn]] void fail(const std::string& what) const { throw InputError(path + ": " + what); }

  template <class T>
  std::vector<T> read(const std::string& name, std::size_t columns) const {
    Handle set(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (set < 0) fail("no dataset '" + name + "'");
    Handle space(H5Dget_space(set), H5Sclose);
    hsize_t dims[2] = {0, 1};
    const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
    if (rank < 1 || rank > 2) fail("dataset '" + name + "' is not a vector or a table");
    if (columns > 0 && (rank == 1 ? 1 : dims[1]) != columns)
      fail("dataset '" + name + "' has " + std::to_string(rank == 1 ? 1 : dims[1]) + " columns, expected " +
           std::to_string(columns));
    std::vector<T> values(static_cast<std::size_t>(dims[0] * (rank == 1 ? 1 : dims[1])));
    if (H5Dread(set, memoryType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
      fail("cannot read dataset '" + name + "'");
    return values;
  }

  template <class T>
  T readAttribute(const std::string& at, const std::string& name) const {
    Handle attr(H5Aopen_by_name(file, at.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    T value{};
    if (attr < 0 || H5Aread(attr, memoryType<T>(), &value) < 0) fail("no attribute '" + name + "' on " + at);
    return value;
  }
};

Hdf5Reader::Hdf5Reader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  quietErrors();
  impl_->path = path;
  if (!std::filesystem::exists(path)) impl_->fail("no such file");
  impl_->file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (impl_->file < 0) impl_->fail("not an HDF5 file");
}

Hdf5Reader::~Hdf5Reader() {
  if (impl_->file >= 0) H5Fclose(impl_->file);
}

bool Hdf5Reader::has(const std::string& name) const {
  // Every group on the way must exist for H5Lexists to answer.
  std::size_t start = 1;
  while (true) {
    const auto slash = name.find('/', start);
    const std::string part = name.substr(0, slash);
    if (H5Lexists(impl_->file, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) return true;
    start = slash + 1;
  }
}

std::vector<double> Hdf5Reader::doubles(const std::string& name, std::size_t columns) const {
  return impl_->read<double>(name, columns);
}
std::vector<std::int64_t> Hdf5Reader::integers(const std::string& name, std::size_t columns) const {
  return impl_->read<std::int64_t>(name, columns);
}

std::vector<std::size_t> Hdf5Reader::shape(const std::string& name) const {
  Handle set(H5Dopen2(impl_->file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (set < 0) impl_->fail("no dataset '" + name + "'");
  Handle space(H5Dget_space(set), H5Sclose);
  hsize_t dims[2] = {0, 0};
  const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
  std::vector<std::size_t> out;
  for (int k = 0; k < rank && k < 2; ++k) out.push_back(static_cast<std::size_t>(dims[k]));
  return out;
}

double Hdf5Reader::numberAttribute(const std::string& at, const std::string& name) const {
  return impl_->readAttribute<double>(at, name);
}
std::int64_t Hdf5Reader::integerAttribute(const std::string& at, const std::string& name) const {
  return impl_->readAttribute<std::int64_t>(at, name);
}

std::string Hdf5Reader::textAttribute(const std::string& at, const std::string& name) const {
  Handle attr(H5Aopen_by_name(impl_->file, at.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (attr < 0) impl_->fail("no attribute '" + name + "' on " + at);
  Handle type(H5Aget_type(attr), H5Tclose);
  const std::size_t size = H5Tget_size(type);
  std::string value(size, '\0');
  if (H5Aread(attr, type, value.data()) < 0) impl_->fail("cannot read attribute '" + name + "'");
  while (!value.empty() && value.back() == '\0') value.pop_back();
  return value;
}

}  // namespace triax
