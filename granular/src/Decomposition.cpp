#include "triax/granular/Decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "triax/granular/Error.hpp"

namespace triax {

std::vector<RankPart> planRanks(std::span<const std::uint64_t> slab_bodies, int ranks, std::size_t block,
                                std::span<const double> shares) {
  const auto slabs = static_cast<std::int64_t>(slab_bodies.size());
  std::vector<std::uint64_t> first(slab_bodies.size() + 1, 0);  // first[z]: storage index of slab z's first body
  for (std::size_t z = 0; z < slab_bodies.size(); ++z) first[z + 1] = first[z] + slab_bodies[z];
  const std::uint64_t bodies = first.back(), blocks = (bodies + block - 1) / block;
  if (ranks < 1 || blocks < static_cast<std::uint64_t>(ranks))
    throw InputError(std::to_string(bodies) + " bodies make " + std::to_string(blocks) + " blocks of " +
                     std::to_string(block) + ": they cannot be cut among " + std::to_string(ranks) +
                     " ranks (at most one rank a block)");
  // The slab of storage index g (g < bodies): the last slab starting at or before it.
  const auto slabOf = [&](std::uint64_t g) {
    return static_cast<std::int64_t>(std::upper_bound(first.begin(), first.end(), g) - first.begin()) - 1;
  };
  if (!shares.empty() && shares.size() != static_cast<std::size_t>(ranks))
    throw std::logic_error("planRanks: one share a rank is needed");
  for (const double share : shares)
    if (!(share > 0.0 && std::isfinite(share))) throw std::logic_error("planRanks: the shares must be positive");
  // Each rank's first block, and the end (first_block[ranks]): the ranks below rank k take their
  // shares of the blocks, rounded, each at least one.
  const auto r_count = static_cast<std::uint64_t>(ranks);
  std::vector<std::uint64_t> first_block(r_count + 1, blocks);
  const double total = std::accumulate(shares.begin(), shares.end(), 0.0);
  double below = 0.0;
  for (std::uint64_t k = 0; k < r_count; ++k) {
    if (shares.empty()) {
      first_block[k] = blocks * k / r_count;
      continue;
    }
    const auto wanted = static_cast<std::uint64_t>(std::llround(static_cast<double>(blocks) * below / total));
    first_block[k] = k == 0 ? 0 : std::clamp(wanted, first_block[k - 1] + 1, blocks - (r_count - k));
    below += shares[k];
  }
  std::vector<RankPart> parts(static_cast<std::size_t>(ranks));
  for (int r = 0; r < ranks; ++r) {
    RankPart& p = parts[static_cast<std::size_t>(r)];
    const auto cut = [&](int k) { return std::min(bodies, block * first_block[static_cast<std::size_t>(k)]); };
    p.owned_begin = cut(r);
    p.owned_end = cut(r + 1);
    const std::int64_t rows_first = std::max<std::int64_t>(0, slabOf(p.owned_begin) - 1);
    const std::int64_t rows_last = slabOf(p.owned_end - 1);
    p.window_begin = first[static_cast<std::size_t>(rows_first)] / block * block;
    p.first_slab = slabOf(p.window_begin) / 2 * 2;
    const std::int64_t top = std::min(slabs - 1, rows_last + 1);
    p.window_end = first[static_cast<std::size_t>(top + 1)];
    p.slab_count = top - p.first_slab + 1;
    p.row_slab_begin = rows_first - p.first_slab;
    p.row_slab_end = rows_last + 1 - p.first_slab;
  }
  return parts;
}

IndexRun ghostsOf(const RankPart& from, const RankPart& to) {
  return {std::max(from.owned_begin, to.window_begin), std::min(from.owned_end, to.window_end)};
}

}  // namespace triax
