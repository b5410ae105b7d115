#include "triax/granular/NeighborList.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <unordered_map>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

struct PairKey {
  std::int64_t a, b;
  bool operator==(const PairKey&) const = default;
};
struct PairKeyHash {
  std::size_t operator()(const PairKey& k) const {
    const auto h = static_cast<std::uint64_t>(k.a) * 0x9E3779B97F4A7C15ULL ^
                   (static_cast<std::uint64_t>(k.b) + 0x632BE59BD9B4E019ULL);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};
using HistoryMap = std::unordered_map<PairKey, Vec3, PairKeyHash>;

// Orientation: the stored s is of the lower storage index relative to the higher one; the
// id frame is of the lower id relative to the higher id.
HistoryMap toIdFrame(const NeighborList& list, std::span<const std::int64_t> ids) {
  HistoryMap map;
  for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i)
    for (auto e = list.offsets[i]; e < list.offsets[i + 1]; ++e) {
      const Vec3 s = list.history(e);
      if (s == Vec3{}) continue;
      const auto a = ids[i], b = ids[list.partners[e]];
      if (a < b) map[{a, b}] = s;
      else map[{b, a}] = -s;
    }
  return map;
}

void fromIdFrame(NeighborList& list, std::span<const std::int64_t> ids, const HistoryMap& map) {
  for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i)
    for (auto e = list.offsets[i]; e < list.offsets[i + 1]; ++e) {
      const auto a = ids[i], b = ids[list.partners[e]];
      const auto it = map.find(a < b ? PairKey{a, b} : PairKey{b, a});
      list.setHistory(e, it == map.end() ? Vec3{} : (a < b ? it->second : -it->second));
    }
}

struct Grid {
  Vec3 origin;
  double edge = 1.0;
  std::int64_t nx = 1, ny = 1, nz = 1;

  std::int64_t cellOf(const Vec3& p) const {
    auto clampIndex = [](double u, std::int64_t n) {
      return std::clamp(static_cast<std::int64_t>(u), std::int64_t{0}, n - 1);
    };
    const auto ix = clampIndex((p.x - origin.x) / edge, nx);
    const auto iy = clampIndex((p.y - origin.y) / edge, ny);
    const auto iz = clampIndex((p.z - origin.z) / edge, nz);
    return (iz * ny + iy) * nx + ix;
  }
};

Grid makeGrid(const BodyStore& b, double skin) {
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  double r_max = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const Vec3& p = b.position[i];
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    r_max = std::max(r_max, b.radius[i]);
  }
  Grid g;
  if (b.size() == 0) return g;  // an empty system: one cell
  g.origin = lo;
  g.edge = 2.0 * r_max + skin;
  // Far-flung bodies would make the grid huge: widen cells until it has at most ~4 per body.
  const double budget = 4.0 * static_cast<double>(b.size()) + 64.0;
  for (;;) {
    g.nx = static_cast<std::int64_t>((hi.x - lo.x) / g.edge) + 1;
    g.ny = static_cast<std::int64_t>((hi.y - lo.y) / g.edge) + 1;
    g.nz = static_cast<std::int64_t>((hi.z - lo.z) / g.edge) + 1;
    if (static_cast<double>(g.nx) * static_cast<double>(g.ny) * static_cast<double>(g.nz) <= budget) break;
    g.edge *= 1.5;
  }
  return g;
}

}  // namespace

std::vector<std::uint32_t> NeighborList::build(BodyStore& b, double skin, int threads) {
  const std::size_t n = b.size();
  // The old list, in the old storage order, to carry its histories over.
  const std::vector<std::uint32_t> old_offsets = std::move(offsets), old_partners = std::move(partners);
  const std::vector<double> old_x = std::move(history_x), old_y = std::move(history_y), old_z = std::move(history_z);

  // Sort into cell order (z slowest), ties by id: the order depends on the state alone.
  const Grid grid = makeGrid(b, skin);
  std::vector<std::int64_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) cell[i] = grid.cellOf(b.position[i]);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t p, std::uint32_t q) {
    return cell[p] != cell[q] ? cell[p] < cell[q] : b.id[p] < b.id[q];
  });
  b.permute(order);

  const std::size_t cells = static_cast<std::size_t>(grid.nx * grid.ny * grid.nz);
  std::vector<std::uint32_t> cell_begin(cells + 1, 0);
  for (std::size_t k = 0; k < n; ++k) ++cell_begin[static_cast<std::size_t>(cell[order[k]]) + 1];
  std::partial_sum(cell_begin.begin(), cell_begin.end(), cell_begin.begin());

  slab_begin_.assign(static_cast<std::size_t>(grid.nz) + 1, 0);
  for (std::int64_t z = 0; z <= grid.nz; ++z)
    slab_begin_[static_cast<std::size_t>(z)] = cell_begin[static_cast<std::size_t>(z * grid.ny * grid.nx)];

  // Half stencil in ascending cell order: the own cell (j > i), then the 13 forward cells.
  // Slabs are scanned in parallel into their own arrays, then joined in slab order.
  auto scanRow = [&](std::size_t i, std::vector<std::uint32_t>& out) {
    const std::int64_t c = grid.cellOf(b.position[i]);
    const std::int64_t ix = c % grid.nx, iy = (c / grid.nx) % grid.ny, iz = c / (grid.nx * grid.ny);
    for (int dz = 0; dz <= 1; ++dz)
      for (int dy = (dz ? -1 : 0); dy <= 1; ++dy)
        for (int dx = (dz || dy ? -1 : 0); dx <= 1; ++dx) {
          const std::int64_t jx = ix + dx, jy = iy + dy, jz = iz + dz;
          if (jx < 0 || jy < 0 || jx >= grid.nx || jy >= grid.ny || jz >= grid.nz) continue;
          const auto cj = static_cast<std::size_t>((jz * grid.ny + jy) * grid.nx + jx);
          const std::uint32_t first = (dz || dy || dx) ? cell_begin[cj] : static_cast<std::uint32_t>(i + 1);
          for (std::uint32_t j = first; j < cell_begin[cj + 1]; ++j) {
            if (b.group[i] >= 0 && b.group[i] == b.group[j]) continue;
            const double reach = b.radius[i] + b.radius[j] + skin;
            if (norm2(b.position[i] - b.position[j]) < reach * reach) out.push_back(j);
          }
        }
  };
  const std::int64_t slabs = static_cast<std::int64_t>(slabCount());
  std::vector<std::vector<std::uint32_t>> slab_partners(static_cast<std::size_t>(slabs));
  offsets.assign(n + 1, 0);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::int64_t k = 0; k < slabs; ++k) {
    auto& out = slab_partners[static_cast<std::size_t>(k)];
    for (std::size_t i = slab_begin_[k]; i < slab_begin_[k + 1]; ++i) {
      const std::size_t before = out.size();
      scanRow(i, out);
      offsets[i + 1] = static_cast<std::uint32_t>(out.size() - before);
    }
  }
  std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
  partners.resize(offsets[n]);
  owners.resize(offsets[n]);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::int64_t k = 0; k < slabs; ++k) {
    const auto& row = slab_partners[static_cast<std::size_t>(k)];
    std::copy(row.begin(), row.end(), partners.begin() + offsets[slab_begin_[k]]);
    for (std::size_t i = slab_begin_[k]; i < slab_begin_[k + 1]; ++i)
      std::fill(owners.begin() + offsets[i], owners.begin() + offsets[i + 1], static_cast<std::uint32_t>(i));
  }
  history_x.assign(partners.size(), 0.0);
  history_y.assign(partners.size(), 0.0);
  history_z.assign(partners.size(), 0.0);
  // A pair listed before sits in the old row of its lower old index, whose partners ascend:
  // a binary search finds it. The stored s is of the lower storage index relative to the higher.
  if (old_offsets.size() == n + 1)
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t e = 0; e < partners.size(); ++e) {
      const std::uint32_t a = order[owners[e]], c = order[partners[e]];
      const std::uint32_t lo = std::min(a, c), hi = std::max(a, c);
      const auto first = old_partners.begin() + old_offsets[lo], last = old_partners.begin() + old_offsets[lo + 1];
      const auto it = std::lower_bound(first, last, hi);
      if (it == last || *it != hi) continue;
      const auto k = static_cast<std::size_t>(it - old_partners.begin());
      const double sign = a == lo ? 1.0 : -1.0;
      history_x[e] = sign * old_x[k];
      history_y[e] = sign * old_y[k];
      history_z[e] = sign * old_z[k];
    }
  build_position_ = b.position;
  ++builds_;
  return order;
}

std::vector<PairHistory> NeighborList::exportHistories(std::span<const std::int64_t> ids) const {
  std::vector<PairHistory> out;
  for (const auto& [key, s] : toIdFrame(*this, ids)) out.push_back({key.a, key.b, s});
  std::sort(out.begin(), out.end(), [](const PairHistory& p, const PairHistory& q) {
    return p.id_a != q.id_a ? p.id_a < q.id_a : p.id_b < q.id_b;
  });
  return out;
}

void NeighborList::importHistories(std::span<const std::int64_t> ids, std::span<const PairHistory> h) {
  HistoryMap map;
  for (const auto& p : h) map[{p.id_a, p.id_b}] = p.displacement;
  fromIdFrame(*this, ids, map);
}

NeighborListState NeighborList::saved() const {
  return {offsets, partners, owners, slab_begin_, history_x, history_y, history_z, build_position_};
}

void NeighborList::restore(NeighborListState s, std::size_t bodies) {
  const std::size_t entries = s.partners.size();
  bool ok = s.offsets.size() == bodies + 1 && s.owners.size() == entries && s.history_x.size() == entries &&
            s.history_y.size() == entries && s.history_z.size() == entries && s.build_position.size() == bodies &&
            s.slab_begin.size() >= 2 && s.offsets.back() == entries && s.slab_begin.back() == bodies;
  for (std::size_t e = 0; ok && e < entries; ++e) ok = s.partners[e] < bodies && s.owners[e] < bodies;
  for (std::size_t k = 0; ok && k + 1 < s.offsets.size(); ++k) ok = s.offsets[k] <= s.offsets[k + 1];
  if (!ok) throw InputError("saved neighbour list is not consistent with " + std::to_string(bodies) + " bodies");
  offsets = std::move(s.offsets);
  partners = std::move(s.partners);
  owners = std::move(s.owners);
  history_x = std::move(s.history_x);
  history_y = std::move(s.history_y);
  history_z = std::move(s.history_z);
  slab_begin_ = std::move(s.slab_begin);
  build_position_ = std::move(s.build_position);
}

}  // namespace triax
