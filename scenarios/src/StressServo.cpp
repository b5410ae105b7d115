#include "triax/scenarios/StressServo.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

namespace triax {

double StressServo::reachedAt() const { return std::abs(target - start_stress) / rate; }

double StressServo::targetAt(double time) const {
  if (time >= reachedAt()) return target;
  return start_stress + std::copysign(rate * time, target - start_stress);
}

double StressServo::speed(double stress, double time) const {
  return std::clamp(gain * (targetAt(time) - stress), -max_speed, max_speed);
}

double voigtAxialModulus(const BodyStore& b, std::span<const std::pair<std::int64_t, std::int64_t>> pairs,
                         const ContactParams& law, double volume) {
  std::unordered_map<std::int64_t, std::size_t> index_of_id;
  for (std::size_t i = 0; i < b.size(); ++i) index_of_id[b.id[i]] = i;
  double sum = 0.0;  // [N m]
  for (const auto& [first, second] : pairs) {
    const std::size_t i = index_of_id.at(first), j = index_of_id.at(second);
    const Vec3 branch = b.position[i] - b.position[j];
    const double length = norm(branch), overlap = b.radius[i] + b.radius[j] - length;
    if (!(overlap > 0.0)) continue;
    const double nz2 = branch.z * branch.z / (length * length);
    const double normal = 1.5 * law.kn * std::sqrt(overlap);  // dF_n/dd [N/m]
    sum += length * length * (normal * nz2 * nz2 + law.kt * nz2 * (1.0 - nz2));
  }
  return sum / volume;
}

double stressServoGain(double axial_modulus, double bulk_density) {
  return 1.0 / (2.0 * std::numbers::e * std::sqrt(axial_modulus * bulk_density));
}

}  // namespace triax
