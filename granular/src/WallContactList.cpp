#include "triax/granular/detail/WallContactList.hpp"

#include <algorithm>

namespace triax::detail {

// The order of the lists: by block, then wall, then body.
bool WallContactList::before(const WallContact& a, const WallContact& b) const {
  const std::size_t block_a = a.body / block_size_, block_b = b.body / block_size_;
  if (block_a != block_b) return block_a < block_b;
  return a.wall != b.wall ? a.wall < b.wall : a.body < b.body;
}

void WallContactList::reset(std::size_t bodies, std::size_t block_size) {
  bodies_ = bodies;
  block_size_ = block_size;
  const std::size_t blocks = (bodies + block_size - 1) / block_size;
  last_.assign(blocks, {});
  next_.assign(blocks, {});
}

const WallContact* WallContactList::find(std::size_t body, std::size_t wall) const {
  const std::vector<WallContact>& block = last_[body / block_size_];
  const WallContact key{{}, static_cast<std::uint32_t>(body), static_cast<std::uint32_t>(wall), {}};
  const auto it = std::lower_bound(block.begin(), block.end(), key,
                                   [this](const WallContact& a, const WallContact& b) { return before(a, b); });
  return it != block.end() && it->body == body && it->wall == wall ? &*it : nullptr;
}

std::size_t WallContactList::size() const {
  std::size_t n = 0;
  for (const auto& block : last_) n += block.size();
  return n;
}

void WallContactList::fromPerBody(const WallRows& rows, std::uint16_t cylinder_bit) {
  const auto planes = static_cast<std::uint32_t>(rows.plane_histories.size());
  std::vector<WallContact> all;
  for (std::uint32_t i = 0; i < rows.wall_touch.size(); ++i) {
    const std::uint16_t touch = rows.wall_touch[i];
    for (std::uint32_t w = 0; w < planes; ++w)
      if (touch & (1u << w)) all.push_back({rows.plane_histories[w][i], i, w, rows.plane_rolling[w][i]});
    if (touch & cylinder_bit) all.push_back({rows.cylinder_history[i], i, planes, rows.cylinder_rolling[i]});
  }
  sortAndDistribute(std::move(all));
}

WallRows WallContactList::toPerBody(std::size_t planes, std::uint16_t cylinder_bit) const {
  WallRows rows{std::vector<std::vector<Vec3>>(planes, std::vector<Vec3>(bodies_)), std::vector<Vec3>(bodies_),
                std::vector<std::vector<Vec3>>(planes, std::vector<Vec3>(bodies_)), std::vector<Vec3>(bodies_),
                std::vector<std::uint16_t>(bodies_, 0)};
  for (const auto& block : last_)
    for (const WallContact& c : block) {
      if (c.wall < planes) {
        rows.plane_histories[c.wall][c.body] = c.s;
        rows.plane_rolling[c.wall][c.body] = c.rolling;
        rows.wall_touch[c.body] |= static_cast<std::uint16_t>(1u << c.wall);
      } else {
        rows.cylinder_history[c.body] = c.s;
        rows.cylinder_rolling[c.body] = c.rolling;
        rows.wall_touch[c.body] |= cylinder_bit;
      }
    }
  return rows;
}

void WallContactList::reorder(std::span<const std::uint32_t> order) {
  std::vector<std::uint32_t> new_index(order.size());
  for (std::uint32_t k = 0; k < order.size(); ++k) new_index[order[k]] = k;
  std::vector<WallContact> all;
  all.reserve(size());
  for (const auto& block : last_)
    for (WallContact c : block) {
      c.body = new_index[c.body];
      all.push_back(c);
    }
  sortAndDistribute(std::move(all));
}

void WallContactList::sortAndDistribute(std::vector<WallContact> all) {
  std::sort(all.begin(), all.end(), [this](const WallContact& a, const WallContact& b) { return before(a, b); });
  for (auto& block : last_) block.clear();
  for (const WallContact& c : all) last_[c.body / block_size_].push_back(c);
}

}  // namespace triax::detail
