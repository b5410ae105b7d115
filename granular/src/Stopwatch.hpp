#pragma once
// Wall-clock intervals for the phase times of the step. Internal to the granular library.
#include <chrono>

namespace triax::detail {

using Clock = std::chrono::steady_clock;

inline double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace triax::detail
