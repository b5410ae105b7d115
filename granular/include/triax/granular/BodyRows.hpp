#pragma once
// Per-body rows: a composite state (StateFields.hpp) each of whose leaves is a column of one value
// per body in storage order (std::vector<T>), or a set of such columns (std::vector<std::vector<T>>,
// one per plane, say). What moves bodies (the neighbour search's re-sort, the cut of a job's state
// to a rank's window, a rank's bodies to another rank, a gather, the checkpoint) walks the
// columns with these operations, so a field added to such a struct, with its line in the struct's
// StateFields (which the compiler requires), goes along with no further edit.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "triax/granular/StateFields.hpp"

namespace triax {
namespace detail {

template <class T>
inline constexpr bool kColumnSet = false;
template <class T>
inline constexpr bool kColumnSet<std::vector<std::vector<T>>> = true;

template <class T>
using Plain = std::remove_const_t<std::remove_reference_t<T>>;

}  // namespace detail

// Calls f(column) for every per-body column of `rows` (const or not).
template <class Rows, class F>
void forEachColumn(Rows& rows, F&& f) {
  forEachStateField(rows, [&](const std::string&, auto& leaf) {
    if constexpr (detail::kColumnSet<detail::Plain<decltype(leaf)>>)
      for (auto& column : leaf) f(column);
    else
      f(leaf);
  });
}

// Calls f(from_column, to_column) for the like columns of two rows of one type; a set of columns
// of `to` that is empty gets as many columns as `from`'s.
template <class Rows, class F>
void forEachColumnPair(const Rows& from, Rows& to, F&& f) {
  forEachStateFieldPair(from, to, [&](const auto& x, auto& y) {
    if constexpr (detail::kColumnSet<detail::Plain<decltype(x)>>) {
      if (y.empty()) y.resize(x.size());
      for (std::size_t k = 0; k < x.size(); ++k) f(x[k], y[k]);
    } else {
      f(x, y);
    }
  });
}

// values reordered so that new index k holds what was at old index order[k].
template <class T>
void applyOrder(std::vector<T>& values, std::span<const std::uint32_t> order) {
  std::vector<T> sorted(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) sorted[k] = values[order[k]];
  values.swap(sorted);
}

// Whether every column has n rows.
template <class Rows>
bool hasRows(const Rows& rows, std::size_t n) {
  bool all = true;
  forEachColumn(rows, [&](const auto& column) { all &= column.size() == n; });
  return all;
}

// Every column reordered: new row k holds old row order[k].
template <class Rows>
void permuteRows(Rows& rows, std::span<const std::uint32_t> order) {
  forEachColumn(rows, [&](auto& column) { applyOrder(column, order); });
}

// Keeps rows [begin, end) of every column.
template <class Rows>
void keepRows(Rows& rows, std::size_t begin, std::size_t end) {
  forEachColumn(rows, [&](auto& column) {
    column.erase(column.begin() + static_cast<std::ptrdiff_t>(end), column.end());
    column.erase(column.begin(), column.begin() + static_cast<std::ptrdiff_t>(begin));
  });
}

// Appends rows `which` of `from` to `to`, column by column.
template <class Rows>
void appendRows(const Rows& from, std::span<const std::uint32_t> which, Rows& to) {
  forEachColumnPair(from, to, [&](const auto& source, auto& target) {
    target.reserve(target.size() + which.size());
    for (const std::uint32_t i : which) target.push_back(source[i]);
  });
}

// Every column n rows long, new rows value-initialised.
template <class Rows>
void resizeRows(Rows& rows, std::size_t n) {
  forEachColumn(rows, [&](auto& column) { column.resize(n); });
}

}  // namespace triax
