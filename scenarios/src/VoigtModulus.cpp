#include "triax/scenarios/VoigtModulus.hpp"

#include <cmath>
#include <unordered_map>

namespace triax {

double voigtModulus(const BodyStore& b, std::span<const std::pair<std::int64_t, std::int64_t>> pairs,
                    const ContactParams& law, double volume, const Vec3& e) {
  std::unordered_map<std::int64_t, std::size_t> index_of_id;
  for (std::size_t i = 0; i < b.size(); ++i) index_of_id[b.id[i]] = i;
  double sum = 0.0;  // [N m]
  for (const auto& [first, second] : pairs) {
    const std::size_t i = index_of_id.at(first), j = index_of_id.at(second);
    const Vec3 branch = b.position[i] - b.position[j];
    const double length = norm(branch), overlap = b.radius[i] + b.radius[j] - length;
    if (!(overlap > 0.0)) continue;
    const Vec3 n = (1.0 / length) * branch;
    const Vec3 en{e.x * n.x, e.y * n.y, e.z * n.z};
    const double s = dot(n, en);
    const double normal = 1.5 * law.kn * std::sqrt(overlap);  // dF_n/dd [N/m]
    sum += length * length * (normal * s * s + law.kt * (dot(en, en) - s * s));
  }
  return sum / volume;
}

double voigtAxialModulus(const BodyStore& b, std::span<const std::pair<std::int64_t, std::int64_t>> pairs,
                         const ContactParams& law, double volume) {
  return voigtModulus(b, pairs, law, volume, {0.0, 0.0, 1.0});
}

double voigtLateralModulus(const BodyStore& b, std::span<const std::pair<std::int64_t, std::int64_t>> pairs,
                           const ContactParams& law, double volume) {
  return voigtModulus(b, pairs, law, volume, {0.5, 0.5, 0.0});
}

}  // namespace triax
