#pragma once
// Plain values to and from a byte buffer, for what ranks send each other (RankLink::exchange).
// Both ends are the same build on the same kind of machine: values go as their bytes.
#include <cstddef>
#include <cstring>
#include <span>
#include <stdexcept>
#include <tuple>
#include <type_traits>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/SimulationState.hpp"

namespace triax::detail {

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::byte>& out) : out_(out) {}
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t at = out_.size();
    out_.resize(at + sizeof(T));
    std::memcpy(out_.data() + at, &value, sizeof(T));
  }

 private:
  std::vector<std::byte>& out_;
};

class ByteReader {
 public:
  explicit ByteReader(std::span<const std::byte> in) : in_(in) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (at_ + sizeof(T) > in_.size()) throw std::logic_error("ByteReader: a message from another rank is short");
    T value;
    std::memcpy(&value, in_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  bool done() const { return at_ == in_.size(); }

 private:
  std::span<const std::byte> in_;
  std::size_t at_ = 0;
};

// Rows `rows` of every column of per-body rows (BodyRows.hpp), column by column.
template <class Rows>
void putRows(const Rows& of, std::span<const std::uint32_t> rows, ByteWriter& out) {
  forEachColumn(of, [&](const auto& column) {
    for (const std::uint32_t i : rows) out.put(column[i]);
  });
}

// Appends `count` rows written by putRows (a set of columns must have its count of columns).
template <class Rows>
void getRows(Rows& into, std::size_t count, ByteReader& in) {
  forEachColumn(into, [&](auto& column) {
    using Value = typename std::remove_reference_t<decltype(column)>::value_type;
    for (std::size_t k = 0; k < count; ++k) column.push_back(in.template get<Value>());
  });
}

}  // namespace triax::detail
