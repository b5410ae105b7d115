#include "triax/granular/NeighborList.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <stdexcept>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

// Orientation: the stored s is of the lower storage index relative to the higher one; the
// id frame is of the lower id relative to the higher id.
std::vector<PairHistory> toIdFrame(const NeighborList& list, std::span<const std::int64_t> ids, std::size_t row_begin,
                                   std::size_t row_end) {
  std::vector<PairHistory> out;
  for (std::size_t i = row_begin; i < row_end; ++i)
    for (auto e = list.offsets[i]; e < list.offsets[i + 1]; ++e) {
      const ContactHistory h = list.histories(e);
      if (h == ContactHistory{}) continue;
      const auto a = ids[i], b = ids[list.partners[e]];
      const ContactHistory seen = a < b ? h : -h;
      out.push_back({std::min(a, b), std::max(a, b), seen.displacement, seen.rolling});
    }
  std::sort(out.begin(), out.end(), [](const PairHistory& p, const PairHistory& q) {
    return p.id_a != q.id_a ? p.id_a < q.id_a : p.id_b < q.id_b;
  });
  return out;
}

// Far-flung bodies would make the grid huge: its cells are widened by kCellGrowth until it has
// at most kCellsPerBody cells a body (plus kSpareCells, for tiny systems).
constexpr double kCellsPerBody = 4.0, kSpareCells = 64.0, kCellGrowth = 1.5;

// Candidate rows made slab by slab (rows[k] holds the partners of slab k's bodies, one body
// after the other; offsets[i + 1] the length of row i) joined into compressed rows.
void joinRows(const std::vector<std::vector<std::uint32_t>>& rows, const std::vector<std::uint32_t>& slab_begin,
              std::vector<std::uint32_t>& offsets, std::vector<std::uint32_t>& partners, int threads) {
  std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
  partners.resize(offsets.back());
  const auto slabs = static_cast<std::int64_t>(rows.size());
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::int64_t k = 0; k < slabs; ++k) {
    const auto& row = rows[static_cast<std::size_t>(k)];
    std::copy(row.begin(), row.end(), partners.begin() + offsets[slab_begin[k]]);
  }
}

}  // namespace

std::size_t PairHistoryTable::KeyHash::operator()(const std::pair<std::int64_t, std::int64_t>& k) const {
  const auto h = static_cast<std::uint64_t>(k.first) * 0x9E3779B97F4A7C15ULL ^
                 (static_cast<std::uint64_t>(k.second) + 0x632BE59BD9B4E019ULL);
  return static_cast<std::size_t>(h ^ (h >> 29));
}

void PairHistoryTable::insert(const PairHistory& h) { map_[{h.id_a, h.id_b}] = {h.displacement, h.rolling}; }

ContactHistory PairHistoryTable::find(std::int64_t id_a, std::int64_t id_b) const {
  const bool flip = id_b < id_a;
  const auto it = map_.find(flip ? std::pair{id_b, id_a} : std::pair{id_a, id_b});
  if (it == map_.end()) return {};
  return flip ? -it->second : it->second;
}

CellGrid CellGrid::spanning(const Vec3& lo, const Vec3& hi, double r_max, std::size_t count, double skin) {
  CellGrid g;
  if (count == 0) return g;  // an empty system: one cell
  g.origin = lo;
  g.edge = 2.0 * r_max + skin;
  const double budget = kCellsPerBody * static_cast<double>(count) + kSpareCells;
  for (;;) {
    g.nx = static_cast<std::int64_t>((hi.x - lo.x) / g.edge) + 1;
    g.ny = static_cast<std::int64_t>((hi.y - lo.y) / g.edge) + 1;
    g.nz = static_cast<std::int64_t>((hi.z - lo.z) / g.edge) + 1;
    if (static_cast<double>(g.nx) * static_cast<double>(g.ny) * static_cast<double>(g.nz) <= budget) break;
    g.edge *= kCellGrowth;
  }
  return g;
}

CellGrid CellGrid::over(const BodyStore& b, double skin) {
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  double r_max = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const Vec3& p = b.position[i];
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    r_max = std::max(r_max, b.radius[i]);
  }
  return spanning(lo, hi, r_max, b.size(), skin);
}

std::int64_t CellGrid::cellOf(const Vec3& p) const {
  auto clampIndex = [](double u, std::int64_t n) { return std::clamp(static_cast<std::int64_t>(u), std::int64_t{0}, n - 1); };
  const auto ix = clampIndex((p.x - origin.x) / edge, nx);
  const auto iy = clampIndex((p.y - origin.y) / edge, ny);
  const auto iz = clampIndex((p.z - origin.z) / edge, nz);
  return (iz * ny + iy) * nx + ix;
}

std::vector<std::uint32_t> NeighborList::cellOrder(const BodyStore& b, const CellGrid& grid) {
  const std::size_t n = b.size();
  std::vector<std::int64_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) cell[i] = grid.cellOf(b.position[i]);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t p, std::uint32_t q) {
    return cell[p] != cell[q] ? cell[p] < cell[q] : b.id[p] < b.id[q];
  });
  return order;
}

void NeighborList::setSkins(double skin, double contact_skin) {
  if (!(contact_skin >= 0.0 && contact_skin <= skin))
    throw InputError("neighbor.contact_skin must lie in [0, skin], got " + std::to_string(contact_skin) + " m with skin " +
                     std::to_string(skin) + " m");
  skin_ = skin;
  contact_skin_ = contact_skin;
}

std::vector<std::uint32_t> NeighborList::build(BodyStore& b, double skin, double contact_skin, int threads) {
  setSkins(skin, contact_skin);
  // Sort into cell order (z slowest), ties by id: the order depends on the state alone.
  const CellGrid grid = CellGrid::over(b, skin);
  std::vector<std::uint32_t> order = cellOrder(b, grid);
  b.permute(order);
  buildSorted(b, grid, order, skin, contact_skin, threads);
  return order;
}

void NeighborList::buildSorted(const BodyStore& b, const CellGrid& grid, std::span<const std::uint32_t> order,
                               double skin, double contact_skin, int threads) {
  // The histories from the list it replaces, where it was made on these bodies (before the sort).
  const HistorySource carried{order, 0, offsets.size() == b.size() + 1 ? b.size() : 0, nullptr};
  buildWindow(b, grid, {0, grid.nz, 0, grid.nz, 0, b.size()}, carried, skin, contact_skin, threads);
}

void NeighborList::buildWindow(const BodyStore& b, const CellGrid& grid, const ListWindow& window,
                               const HistorySource& histories, double skin, double contact_skin, int threads) {
  setSkins(skin, contact_skin);
  listCandidates(b, grid, window, threads);
  makeContactList(b, threads, &histories);
  ++builds_;
}

void NeighborList::listCandidates(const BodyStore& b, const CellGrid& grid, const ListWindow& window, int threads) {
  const std::size_t n = b.size();
  const std::int64_t layer_cells = grid.nx * grid.ny, first_cell = window.first_slab * layer_cells;
  const std::size_t cells = static_cast<std::size_t>(window.slab_count * layer_cells);
  // Cell of each body in the window's numbering (the grid's, less the slabs below it).
  std::vector<std::uint32_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t c = grid.cellOf(b.position[i]) - first_cell;
    if (c < 0 || c >= static_cast<std::int64_t>(cells) || (i > 0 && c < cell[i - 1]))
      throw std::logic_error("NeighborList: body " + std::to_string(b.id[i]) + " is outside the window or out of cell order");
    cell[i] = static_cast<std::uint32_t>(c);
  }
  std::vector<std::uint32_t> cell_begin(cells + 1, 0);
  for (std::size_t k = 0; k < n; ++k) ++cell_begin[cell[k] + 1];
  std::partial_sum(cell_begin.begin(), cell_begin.end(), cell_begin.begin());

  slab_begin_.assign(static_cast<std::size_t>(window.slab_count) + 1, 0);
  for (std::int64_t z = 0; z <= window.slab_count; ++z)
    slab_begin_[static_cast<std::size_t>(z)] = cell_begin[static_cast<std::size_t>(z * layer_cells)];

  // Half stencil in ascending cell order: the own cell (j > i), then the 13 forward cells.
  // Slabs are scanned in parallel into their own arrays, then joined in slab order.
  auto scanRow = [&](std::size_t i, std::vector<std::uint32_t>& out) {
    if (i >= window.owned_end) return;  // j > i: neither is owned
    // Below the owned bodies, the partners among them alone.
    const std::size_t lowest = i < window.owned_begin ? window.owned_begin : 0;
    const std::int64_t c = cell[i];
    const std::int64_t ix = c % grid.nx, iy = (c / grid.nx) % grid.ny, iz = c / layer_cells;
    for (int dz = 0; dz <= 1; ++dz)
      for (int dy = (dz ? -1 : 0); dy <= 1; ++dy)
        for (int dx = (dz || dy ? -1 : 0); dx <= 1; ++dx) {
          const std::int64_t jx = ix + dx, jy = iy + dy, jz = iz + dz;
          if (jx < 0 || jy < 0 || jx >= grid.nx || jy >= grid.ny || jz >= window.slab_count) continue;
          const auto cj = static_cast<std::size_t>((jz * grid.ny + jy) * grid.nx + jx);
          const std::uint32_t first = (dz || dy || dx) ? cell_begin[cj] : static_cast<std::uint32_t>(i + 1);
          for (std::uint32_t j = std::max<std::uint32_t>(first, static_cast<std::uint32_t>(lowest)); j < cell_begin[cj + 1]; ++j) {
            if (b.group[i] >= 0 && b.group[i] == b.group[j]) continue;
            const double reach = b.radius[i] + b.radius[j] + skin_;
            if (norm2(b.position[i] - b.position[j]) < reach * reach) out.push_back(j);
          }
        }
  };
  const std::int64_t slabs = window.slab_count;
  std::vector<std::vector<std::uint32_t>> slab_rows(static_cast<std::size_t>(slabs));
  candidate_offsets_.assign(n + 1, 0);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::int64_t k = window.row_slab_begin; k < window.row_slab_end; ++k) {
    auto& out = slab_rows[static_cast<std::size_t>(k)];
    for (std::size_t i = slab_begin_[k]; i < slab_begin_[k + 1]; ++i) {
      const std::size_t before = out.size();
      scanRow(i, out);
      candidate_offsets_[i + 1] = static_cast<std::uint32_t>(out.size() - before);
    }
  }
  joinRows(slab_rows, slab_begin_, candidate_offsets_, candidate_partners_, threads);
  build_position_ = b.position;
}

bool NeighborList::refresh(const BodyStore& b, int threads) {
  const std::size_t n = b.size();
  if (build_position_.size() != n || candidate_offsets_.size() != n + 1) return false;
  return refresh(b, buildDisplacement2(b, 0, n, threads), threads);
}

double NeighborList::buildDisplacement2(const BodyStore& b, std::size_t begin, std::size_t end, int threads) const {
  if (build_position_.size() != b.size()) return INFINITY;  // no build for these bodies
  double moved2 = 0.0;
  const auto first = static_cast<std::int64_t>(begin), last = static_cast<std::int64_t>(end);
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : moved2)
  for (std::int64_t i = first; i < last; ++i) moved2 = std::max(moved2, norm2(b.position[i] - build_position_[i]));
  return moved2;
}

bool NeighborList::refresh(const BodyStore& b, double moved2_since_build, int threads) {
  const double allowed = 0.5 * (skin_ - contact_skin_);
  if (build_position_.size() != b.size() || candidate_offsets_.size() != b.size() + 1 ||
      !(moved2_since_build <= allowed * allowed))
    return false;
  makeContactList(b, threads);
  ++refreshes_;
  return true;
}

void NeighborList::makeContactList(const BodyStore& b, int threads, const HistorySource* histories) {
  const std::size_t n = b.size();
  // The list it replaces carries its histories over; its memory is reused next time.
  Rows& old = previous_;
  std::swap(old.offsets, offsets);
  std::swap(old.partners, partners);
  std::swap(old.x, history_x);
  std::swap(old.y, history_y);
  std::swap(old.z, history_z);
  std::swap(old.rx, rolling_x);
  std::swap(old.ry, rolling_y);
  std::swap(old.rz, rolling_z);
  const std::size_t old_rows = old.offsets.empty() ? 0 : old.offsets.size() - 1;
  const bool same_order = histories == nullptr && old_rows == n;
  const bool listed = histories && histories->rows_begin < histories->rows_end;
  if (histories && (histories->rows_begin > histories->rows_end || histories->rows_end > old_rows ||
                    (listed && histories->old_index.size() != n)))
    throw std::logic_error("NeighborList: the histories' source does not fit the bodies or the list it replaces");
  // History of the pair (i, j) in the old list, oriented i relative to j. Same order: the old
  // row of i, whose partners ascend like the candidates', is walked along (cursor). Otherwise
  // the pair sits in the old row of its lower old index, where a binary search finds it, or
  // it was not listed there and comes by ids.
  const auto oldEntry = [&](std::size_t k) -> ContactHistory {
    return {{old.x[k], old.y[k], old.z[k]}, {old.rx[k], old.ry[k], old.rz[k]}};
  };
  auto oldHistory = [&](std::uint32_t i, std::uint32_t j, std::size_t& cursor) -> ContactHistory {
    if (same_order) {
      const std::size_t row_end = old.offsets[i + 1];
      while (cursor < row_end && old.partners[cursor] < j) ++cursor;
      if (cursor == row_end || old.partners[cursor] != j) return {};
      return oldEntry(cursor);
    }
    if (!histories) return {};
    const std::uint32_t a = listed ? histories->old_index[i] : HistorySource::kNotListed;
    const std::uint32_t c = listed ? histories->old_index[j] : HistorySource::kNotListed;
    const std::uint32_t lo = std::min(a, c), hi = std::max(a, c);
    if (hi == HistorySource::kNotListed || lo < histories->rows_begin || lo >= histories->rows_end)
      return histories->received ? histories->received->find(b.id[i], b.id[j]) : ContactHistory{};
    const auto first = old.partners.begin() + old.offsets[lo], last = old.partners.begin() + old.offsets[lo + 1];
    const auto it = std::lower_bound(first, last, hi);
    if (it == last || *it != hi) return {};
    const auto k = static_cast<std::size_t>(it - old.partners.begin());
    // Stored: of the lower storage index relative to the higher.
    return a == lo ? oldEntry(k) : -oldEntry(k);
  };

  // Pass 1: row i's kept partners go to the start of its candidate row in a scratch array.
  std::vector<std::uint32_t>& kept = kept_partners_;
  kept.resize(candidate_partners_.size());
  offsets.assign(n + 1, 0);
  const auto rows = static_cast<std::int64_t>(n);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::int64_t row = 0; row < rows; ++row) {
    const auto i = static_cast<std::uint32_t>(row);
    std::uint32_t* out = &kept[candidate_offsets_[i]];
    std::uint32_t count = 0;
    for (auto c = candidate_offsets_[i]; c < candidate_offsets_[i + 1]; ++c) {
      const std::uint32_t j = candidate_partners_[c];
      const double reach = b.radius[i] + b.radius[j] + contact_skin_;
      out[count] = j;  // kept only if close: no branch
      count += norm2(b.position[i] - b.position[j]) < reach * reach ? 1 : 0;
    }
    offsets[i + 1] = count;
  }
  std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
  // Pass 2: the rows in place, with their histories.
  const std::size_t entries = offsets[n];
  partners.resize(entries);
  owners.resize(entries);
  history_x.resize(entries);
  history_y.resize(entries);
  history_z.resize(entries);
  rolling_x.resize(entries);
  rolling_y.resize(entries);
  rolling_z.resize(entries);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::int64_t row = 0; row < rows; ++row) {
    const auto i = static_cast<std::uint32_t>(row);
    const std::uint32_t* in = &kept[candidate_offsets_[i]];
    std::size_t cursor = same_order ? old.offsets[i] : 0;
    for (std::size_t e = offsets[i]; e < offsets[i + 1]; ++e) {
      const std::uint32_t j = *in++;
      const ContactHistory h = oldHistory(i, j, cursor);
      partners[e] = j;
      owners[e] = i;
      history_x[e] = h.displacement.x, history_y[e] = h.displacement.y, history_z[e] = h.displacement.z;
      rolling_x[e] = h.rolling.x, rolling_y[e] = h.rolling.y, rolling_z[e] = h.rolling.z;
    }
  }
  listed_position_ = b.position;
}

std::vector<PairHistory> NeighborList::pairHistories(std::span<const std::int64_t> ids) const {
  return toIdFrame(*this, ids, 0, offsets.empty() ? 0 : offsets.size() - 1);
}

std::vector<PairHistory> NeighborList::pairHistories(std::span<const std::int64_t> ids, std::size_t row_begin,
                                                     std::size_t row_end) const {
  return toIdFrame(*this, ids, row_begin, row_end);
}

NeighborListState NeighborList::state() const {
  return {offsets,   partners,  owners,    slab_begin_,        history_x,           history_y,
          history_z, rolling_x, rolling_y, rolling_z,          candidate_offsets_, candidate_partners_,
          {build_position_, listed_position_}};
}

void NeighborList::checkSaved(const NeighborListState& s, std::size_t bodies, double skin, double contact_skin) {
  // Half rows: every partner above its row, within the bodies.
  auto rowsFit = [&](const std::vector<std::uint32_t>& offs, const std::vector<std::uint32_t>& parts) {
    bool fit = offs.size() == bodies + 1 && offs.front() == 0 && offs.back() == parts.size();
    for (std::size_t k = 0; fit && k < bodies; ++k) fit = offs[k] <= offs[k + 1];
    for (std::size_t k = 0; fit && k < bodies; ++k)
      for (std::size_t e = offs[k]; fit && e < offs[k + 1]; ++e) fit = parts[e] > k && parts[e] < bodies;
    return fit;
  };
  const std::size_t entries = s.partners.size();
  bool ok = rowsFit(s.offsets, s.partners) && rowsFit(s.candidate_offsets, s.candidate_partners) &&
            s.owners.size() == entries && s.history_x.size() == entries && s.history_y.size() == entries &&
            s.history_z.size() == entries && s.rolling_x.size() == entries && s.rolling_y.size() == entries &&
            s.rolling_z.size() == entries && hasRows(s.body_rows, bodies) &&
            s.slab_begin.size() >= 2 && s.slab_begin.front() == 0 && s.slab_begin.back() == bodies &&
            std::is_sorted(s.slab_begin.begin(), s.slab_begin.end()) && contact_skin >= 0.0 && contact_skin <= skin;
  for (std::size_t k = 0; ok && k < bodies; ++k)
    for (std::size_t e = s.offsets[k]; ok && e < s.offsets[k + 1]; ++e) ok = s.owners[e] == k;
  if (!ok) throw InputError("saved neighbour list is not consistent with " + std::to_string(bodies) + " bodies");
}

void NeighborList::restore(NeighborListState s, std::size_t bodies, double skin, double contact_skin) {
  checkSaved(s, bodies, skin, contact_skin);
  offsets = std::move(s.offsets);
  partners = std::move(s.partners);
  owners = std::move(s.owners);
  history_x = std::move(s.history_x);
  history_y = std::move(s.history_y);
  history_z = std::move(s.history_z);
  rolling_x = std::move(s.rolling_x);
  rolling_y = std::move(s.rolling_y);
  rolling_z = std::move(s.rolling_z);
  slab_begin_ = std::move(s.slab_begin);
  build_position_ = std::move(s.body_rows.build_position);
  candidate_offsets_ = std::move(s.candidate_offsets);
  candidate_partners_ = std::move(s.candidate_partners);
  listed_position_ = std::move(s.body_rows.listed_position);
  skin_ = skin;
  contact_skin_ = contact_skin;
}

NeighborListState NeighborList::windowOf(const NeighborListState& job, std::uint64_t begin, std::uint64_t end,
                                         const ListWindow& w) {
  NeighborListState s;
  const std::size_t n = end - begin;
  s.slab_begin.resize(static_cast<std::size_t>(w.slab_count) + 1);
  for (std::size_t z = 0; z < s.slab_begin.size(); ++z)
    s.slab_begin[z] = static_cast<std::uint32_t>(
        std::max<std::uint64_t>(job.slab_begin.at(static_cast<std::size_t>(w.first_slab) + z), begin) - begin);
  // The rows a rank runs (listCandidates), each with the pairs that include an owned body.
  const std::size_t row_lo = s.slab_begin[static_cast<std::size_t>(w.row_slab_begin)];
  const std::size_t row_hi = std::min<std::size_t>(s.slab_begin[static_cast<std::size_t>(w.row_slab_end)], w.owned_end);
  s.offsets.assign(1, 0);
  s.candidate_offsets.assign(1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (i >= row_lo && i < row_hi) {
      const std::size_t g = begin + i;
      const std::uint64_t lowest = i < w.owned_begin ? begin + w.owned_begin : 0;
      for (auto c = job.candidate_offsets[g]; c < job.candidate_offsets[g + 1]; ++c)
        if (job.candidate_partners[c] >= lowest)
          s.candidate_partners.push_back(static_cast<std::uint32_t>(job.candidate_partners[c] - begin));
      for (auto e = job.offsets[g]; e < job.offsets[g + 1]; ++e)
        if (job.partners[e] >= lowest) {
          s.partners.push_back(static_cast<std::uint32_t>(job.partners[e] - begin));
          s.owners.push_back(static_cast<std::uint32_t>(i));
          s.history_x.push_back(job.history_x[e]);
          s.history_y.push_back(job.history_y[e]);
          s.history_z.push_back(job.history_z[e]);
          s.rolling_x.push_back(job.rolling_x[e]);
          s.rolling_y.push_back(job.rolling_y[e]);
          s.rolling_z.push_back(job.rolling_z[e]);
        }
    }
    s.offsets.push_back(static_cast<std::uint32_t>(s.partners.size()));
    s.candidate_offsets.push_back(static_cast<std::uint32_t>(s.candidate_partners.size()));
  }
  const auto b = static_cast<std::ptrdiff_t>(begin), e = static_cast<std::ptrdiff_t>(end);
  forEachColumnPair(job.body_rows, s.body_rows,
                    [&](const auto& from, auto& to) { to.assign(from.begin() + b, from.begin() + e); });
  return s;
}

}  // namespace triax
