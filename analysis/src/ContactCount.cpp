#include "triax/analysis/ContactCount.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace triax::analysis {

std::vector<int> countContacts(std::span<const Vec3> x, std::span<const double> r) {
  const std::size_t n = x.size();
  std::vector<int> count(n, 0);
  if (n == 0) return count;
  // Cells as wide as the largest contact distance: touching grains are in neighbouring cells.
  const double cell = 2.0 * *std::max_element(r.begin(), r.end());
  Vec3 low = x[0];
  for (const Vec3& p : x) low = {std::min(low.x, p.x), std::min(low.y, p.y), std::min(low.z, p.z)};
  auto index = [&](double v, double v0) { return static_cast<long>(std::floor((v - v0) / cell)) + 1; };
  constexpr long kSpan = 1L << 20;  // cells per axis the key can tell apart
  auto key = [&](long i, long j, long k) { return (i * kSpan + j) * kSpan + k; };
  std::unordered_map<long, std::vector<std::size_t>> cells;
  for (std::size_t a = 0; a < n; ++a)
    cells[key(index(x[a].x, low.x), index(x[a].y, low.y), index(x[a].z, low.z))].push_back(a);
  for (std::size_t a = 0; a < n; ++a) {
    const long ci = index(x[a].x, low.x), cj = index(x[a].y, low.y), ck = index(x[a].z, low.z);
    for (long di = -1; di <= 1; ++di)
      for (long dj = -1; dj <= 1; ++dj)
        for (long dk = -1; dk <= 1; ++dk) {
          const auto found = cells.find(key(ci + di, cj + dj, ck + dk));
          if (found == cells.end()) continue;
          for (const std::size_t b : found->second) {
            const double reach = r[a] + r[b];
            if (b != a && norm2(x[a] - x[b]) < reach * reach) ++count[a];
          }
        }
  }
  return count;
}

}  // namespace triax::analysis
