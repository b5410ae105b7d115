#pragma once
// One description of what a state holds. Each composite part of a run's state (a plain struct)
// names its fields once, in a specialisation of StateFields; whatever moves a state (the
// checkpoint, a transfer between processes) walks those lists with forEachStateField instead of
// naming the fields again. Every list is checked at compile time to name as many fields as its
// struct has members, so a member added to a state cannot be left out of what is saved.
#include <cstddef>
#include <string>
#include <tuple>
#include <type_traits>

namespace triax {

template <class Struct, class Member>
struct StateField {
  // A path segment: letters, digits and '_'. Empty for a composite member whose fields sit at
  // the level of their container (a part split out of a struct keeps its fields' paths).
  const char* name;
  Member Struct::*member;
};

// Specialised for each composite part of a state: static constexpr auto fields() returns a tuple
// of StateField, one per member, in declaration order.
template <class Struct>
struct StateFields;

template <class T>
concept CompositeState = requires { StateFields<std::remove_const_t<T>>::fields(); };

namespace detail {

// Converts to anything; only named in unevaluated contexts, to count an aggregate's members.
struct AnyMember {
  template <class T>
  operator T() const;
};

template <class T, class... Initializers>
constexpr std::size_t aggregateMemberCount() {
  if constexpr (requires { T{Initializers{}..., AnyMember{}}; })
    return aggregateMemberCount<T, Initializers..., AnyMember>();
  else
    return sizeof...(Initializers);
}

}  // namespace detail

// Calls visit(path, value) for every leaf of `state` (a member whose type has no StateFields),
// depth first in declaration order; path joins the names from the top with '/', after `prefix`.
// `state` may be const (the values are then const).
template <class State, class Visit>
void forEachStateField(State& state, Visit&& visit, const std::string& prefix = {}) {
  using Plain = std::remove_const_t<State>;
  constexpr auto fields = StateFields<Plain>::fields();
  static_assert(std::tuple_size_v<decltype(fields)> == detail::aggregateMemberCount<Plain>(),
                "a StateFields list must name every member of its struct");
  std::apply(
      [&](const auto&... field) {
        const auto one = [&](const auto& f) {
          auto& value = state.*(f.member);
          const std::string path = prefix + f.name;
          if constexpr (CompositeState<std::remove_reference_t<decltype(value)>>)
            forEachStateField(value, visit, *f.name ? path + "/" : prefix);
          else
            visit(path, value);
        };
        (one(field), ...);
      },
      fields);
}

// Calls visit(a_value, b_value) for every pair of like leaves of `a` and `b`, two states of one
// type, in the order of forEachStateField (for what reads one state and writes the other).
template <class State, class Other, class Visit>
  requires std::is_same_v<std::remove_const_t<State>, std::remove_const_t<Other>>
void forEachStateFieldPair(State& a, Other& b, Visit&& visit) {
  using Plain = std::remove_const_t<State>;
  static_assert(std::tuple_size_v<decltype(StateFields<Plain>::fields())> == detail::aggregateMemberCount<Plain>(),
                "a StateFields list must name every member of its struct");
  std::apply(
      [&](const auto&... field) {
        const auto one = [&](const auto& f) {
          auto& x = a.*(f.member);
          auto& y = b.*(f.member);
          if constexpr (CompositeState<std::remove_reference_t<decltype(x)>>)
            forEachStateFieldPair(x, y, visit);
          else
            visit(x, y);
        };
        (one(field), ...);
      },
      StateFields<Plain>::fields());
}

}  // namespace triax
