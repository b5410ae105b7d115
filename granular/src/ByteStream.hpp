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

// Rows `rows` of every array of the store, array by array.
inline void putRows(const BodyStore& bodies, std::span<const std::uint32_t> rows, ByteWriter& out) {
  forEachStateField(bodies, [&](const std::string&, const auto& array) {
    for (const std::uint32_t i : rows) out.put(array[i]);
  });
}

// Appends `count` rows written by putRows.
inline void getRows(BodyStore& bodies, std::size_t count, ByteReader& in) {
  forEachStateField(bodies, [&](const std::string&, auto& array) {
    using Value = typename std::remove_reference_t<decltype(array)>::value_type;
    for (std::size_t k = 0; k < count; ++k) array.push_back(in.template get<Value>());
  });
}

// Appends rows `rows` of `from` to `to`: what putRows then getRows give, within one process.
inline void appendRows(const BodyStore& from, std::span<const std::uint32_t> rows, BodyStore& to) {
  std::apply(
      [&](const auto&... field) {
        const auto one = [&](const auto& f) {
          const auto& source = from.*(f.member);
          auto& target = to.*(f.member);
          target.reserve(target.size() + rows.size());
          for (const std::uint32_t i : rows) target.push_back(source[i]);
        };
        (one(field), ...);
      },
      StateFields<BodyStore>::fields());
}

// Keeps rows [begin, end) of every array.
inline void keepRows(BodyStore& bodies, std::size_t begin, std::size_t end) {
  forEachStateField(bodies, [&](const std::string&, auto& array) {
    array.erase(array.begin() + static_cast<std::ptrdiff_t>(end), array.end());
    array.erase(array.begin(), array.begin() + static_cast<std::ptrdiff_t>(begin));
  });
}

}  // namespace triax::detail
