#include "triax/scenarios/StressServo.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace triax {

double StressServo::reachedAt() const { return std::abs(target - start_stress) / rate; }

double StressServo::targetAt(double time) const {
  if (time >= reachedAt()) return target;
  return start_stress + std::copysign(rate * time, target - start_stress);
}

double StressServo::speed(double stress, double time) const {
  return std::clamp(gain * (targetAt(time) - stress), -max_speed, max_speed);
}

double stressServoGain(double axial_modulus, double bulk_density) {
  return 1.0 / (2.0 * std::numbers::e * std::sqrt(axial_modulus * bulk_density));
}

}  // namespace triax
