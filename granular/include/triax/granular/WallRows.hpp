#pragma once
// The grain-wall contacts in per-body rows (BodyRows.hpp): the form a saved state and a body
// moving to another rank give them (the step keeps them block by block: WallContactList.hpp).
#include <cstdint>
#include <tuple>
#include <vector>

#include "triax/granular/StateFields.hpp"
#include "triax/granular/Vec3.hpp"

namespace triax {

struct WallRows {
  std::vector<std::vector<Vec3>> plane_histories;  // per plane, per body: tangential displacement [m]
  std::vector<Vec3> cylinder_history;              // per body [m]
  std::vector<std::vector<Vec3>> plane_rolling;    // per plane, per body: rolling angle [rad]
  std::vector<Vec3> cylinder_rolling;              // per body [rad]
  std::vector<std::uint16_t> wall_touch;           // per body: bit k, touching wall k
  bool operator==(const WallRows&) const = default;
};

template <>
struct StateFields<WallRows> {
  static constexpr auto fields() {
    using W = WallRows;
    return std::tuple{StateField{"plane_histories", &W::plane_histories},
                      StateField{"cylinder_history", &W::cylinder_history},
                      StateField{"plane_rolling", &W::plane_rolling},
                      StateField{"cylinder_rolling", &W::cylinder_rolling},
                      StateField{"wall_touch", &W::wall_touch}};
  }
};

}  // namespace triax
