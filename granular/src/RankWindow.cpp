// A rank's window and its transfers (RankWindow.hpp): a saved state cut to a rank's window, the
// windows' owned rows gathered to rank 0 in the job's storage order, and the rows of a rebuild
// between the ranks.
#include "triax/granular/detail/RankWindow.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "ByteStream.hpp"
#include "triax/granular/BodyRows.hpp"
#include "triax/granular/NeighborList.hpp"

namespace triax::detail {
namespace {

// This rank's owned rows: runs of the job's storage order, in rank order over the ranks.
std::vector<std::uint32_t> ownedRows(const RankWindow& window) {
  std::vector<std::uint32_t> rows;
  for (std::size_t i = window.owned_begin; i < window.owned_end; ++i) rows.push_back(static_cast<std::uint32_t>(i));
  return rows;
}

}  // namespace

RankWindow cutToWindow(SimulationState& state, int rank, int ranks, std::size_t block) {
  // The parts the distributed rebuild made with this list: planned on its slabs' body counts.
  const std::vector<std::uint32_t>& slab_begin = state.list.slab_begin;
  std::vector<std::uint64_t> slab_bodies(slab_begin.size() - 1);
  for (std::size_t z = 0; z < slab_bodies.size(); ++z) slab_bodies[z] = slab_begin[z + 1] - slab_begin[z];
  RankWindow w;
  w.parts = planRanks(slab_bodies, ranks, block);
  const RankPart& part = w.parts[static_cast<std::size_t>(rank)];
  w.first_index = part.window_begin;
  w.owned_begin = part.owned_begin - part.window_begin;
  w.owned_end = part.owned_end - part.window_begin;
  const ListWindow window{part.first_slab, part.slab_count, part.row_slab_begin, part.row_slab_end,
                          part.owned_begin - part.window_begin, part.owned_end - part.window_begin};
  state.list = NeighborList::windowOf(state.list, part.window_begin, part.window_end, window);
  keepRows(state.bodies, part.window_begin, part.window_end);
  keepRows(state.walls, part.window_begin, part.window_end);
  return w;
}

SimulationState gatherJobState(const SimulationState& local, const RankWindow& window, RankLink& link) {
  // Each rank's owned rows to rank 0: they are runs of the job's storage order, in rank order.
  const std::size_t planes = local.planes.size();
  const WallRows& walls = local.walls;
  const NeighborListState& list = local.list;
  const auto first = static_cast<std::uint32_t>(window.first_index);
  const std::vector<std::uint32_t> rows = ownedRows(window);

  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(link.size()));
  ByteWriter w(out[0]);
  w.put(static_cast<std::uint64_t>(rows.size()));
  putRows(local.bodies, rows, w);
  putRows(walls, rows, w);
  putRows(list.body_rows, rows, w);
  for (const std::uint32_t i : rows) {
    // An owned body's rows are whole: every pair with it is its own or that of a body below.
    w.put(list.candidate_offsets[i + 1] - list.candidate_offsets[i]);
    for (auto c = list.candidate_offsets[i]; c < list.candidate_offsets[i + 1]; ++c) w.put(list.candidate_partners[c] + first);
    w.put(list.offsets[i + 1] - list.offsets[i]);
    for (auto e = list.offsets[i]; e < list.offsets[i + 1]; ++e) {
      w.put(list.partners[e] + first);
      w.put(Vec3{list.history_x[e], list.history_y[e], list.history_z[e]});
      w.put(Vec3{list.rolling_x[e], list.rolling_y[e], list.rolling_z[e]});
    }
  }
  // The owned bodies of each slab, for the job's slab starts.
  const std::int64_t first_slab = window.parts[static_cast<std::size_t>(link.rank())].first_slab;
  const std::size_t slab_count = list.slab_begin.size() - 1;
  w.put(static_cast<std::uint64_t>(slab_count));
  for (std::size_t z = 0; z < slab_count; ++z) {
    const std::size_t lo = std::max<std::size_t>(list.slab_begin[z], window.owned_begin);
    const std::size_t hi = std::min<std::size_t>(list.slab_begin[z + 1], window.owned_end);
    w.put(first_slab + static_cast<std::int64_t>(z));
    w.put(static_cast<std::uint64_t>(hi > lo ? hi - lo : 0));
  }
  const std::vector<std::vector<std::byte>> in = link.exchange(out);
  if (link.rank() != 0) return {};

  // The job's rows come in; the rest is every rank's alike.
  SimulationState s{{},
                    local.time,
                    local.step,
                    local.planes,
                    local.plane_rotations,
                    local.plane_loads,
                    local.plane_contact_loads,
                    local.cylinder_load,
                    WallRows{std::vector<std::vector<Vec3>>(planes), {}, std::vector<std::vector<Vec3>>(planes), {}, {}},
                    {},
                    local.carried_by,
                    local.carried_offsets,
                    local.carried_velocities};
  NeighborListState& job = s.list;
  job.offsets.assign(1, 0);
  job.candidate_offsets.assign(1, 0);
  std::vector<std::uint64_t> slab_bodies;
  for (const auto& message : in) {
    ByteReader r(message);
    const auto count = static_cast<std::size_t>(r.get<std::uint64_t>());
    getRows(s.bodies, count, r);
    getRows(s.walls, count, r);
    getRows(job.body_rows, count, r);
    for (std::size_t k = 0; k < count; ++k) {
      const auto row = static_cast<std::uint32_t>(job.offsets.size() - 1);
      const auto candidates = r.get<std::uint32_t>();
      for (std::uint32_t c = 0; c < candidates; ++c) job.candidate_partners.push_back(r.get<std::uint32_t>());
      job.candidate_offsets.push_back(static_cast<std::uint32_t>(job.candidate_partners.size()));
      const auto entries = r.get<std::uint32_t>();
      for (std::uint32_t e = 0; e < entries; ++e) {
        job.partners.push_back(r.get<std::uint32_t>());
        job.owners.push_back(row);
        const Vec3 h = r.get<Vec3>();
        job.history_x.push_back(h.x);
        job.history_y.push_back(h.y);
        job.history_z.push_back(h.z);
        const Vec3 a = r.get<Vec3>();
        job.rolling_x.push_back(a.x);
        job.rolling_y.push_back(a.y);
        job.rolling_z.push_back(a.z);
      }
      job.offsets.push_back(static_cast<std::uint32_t>(job.partners.size()));
    }
    const auto slabs = static_cast<std::size_t>(r.get<std::uint64_t>());
    for (std::size_t k = 0; k < slabs; ++k) {
      const auto z = static_cast<std::size_t>(r.get<std::int64_t>());
      if (slab_bodies.size() <= z) slab_bodies.resize(z + 1, 0);
      slab_bodies[z] += r.get<std::uint64_t>();
    }
    if (!r.done()) throw std::logic_error("gatherJobState: a message from another rank is too long");
  }
  job.slab_begin.assign(1, 0);
  for (const std::uint64_t b : slab_bodies) job.slab_begin.push_back(job.slab_begin.back() + static_cast<std::uint32_t>(b));
  return s;
}

BodyStore gatherJobBodies(const BodyStore& local, const RankWindow& window, RankLink& link) {
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(link.size()));
  const std::vector<std::uint32_t> rows = ownedRows(window);
  ByteWriter w(out[0]);
  w.put(static_cast<std::uint64_t>(rows.size()));
  putRows(local, rows, w);
  const std::vector<std::vector<std::byte>> in = link.exchange(out);
  BodyStore all;
  if (link.rank() == 0)
    for (const auto& message : in) {
      ByteReader r(message);
      getRows(all, static_cast<std::size_t>(r.get<std::uint64_t>()), r);
    }
  return all;
}

ArrivedRows exchangeRows(RankLink& link, const TravellingRows& departing,
                         std::span<const std::vector<std::uint32_t>> rows_to,
                         std::span<const std::vector<PairHistory>> pairs_to, std::size_t planes) {
  const int ranks = link.size(), me = link.rank();
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(ranks));
  for (int q = 0; q < ranks; ++q) {
    if (q == me) continue;
    ByteWriter w(out[q]);
    w.put(static_cast<std::uint64_t>(rows_to[q].size()));
    putRows(departing, rows_to[q], w);
    w.put(static_cast<std::uint64_t>(pairs_to[q].size()));
    for (const PairHistory& h : pairs_to[q]) w.put(h);
  }
  const std::vector<std::vector<std::byte>> in = link.exchange(out);
  ArrivedRows arrived;
  arrived.rows.walls.plane_histories.resize(planes);
  arrived.rows.walls.plane_rolling.resize(planes);
  for (int q = 0; q < ranks; ++q) {
    if (q == me) {
      appendRows(departing, rows_to[q], arrived.rows);  // what putRows then getRows give
      continue;
    }
    ByteReader r(in[static_cast<std::size_t>(q)]);
    getRows(arrived.rows, static_cast<std::size_t>(r.get<std::uint64_t>()), r);
    const auto pair_count = static_cast<std::size_t>(r.get<std::uint64_t>());
    for (std::size_t k = 0; k < pair_count; ++k) arrived.pairs.push_back(r.get<PairHistory>());
    if (!r.done()) throw std::logic_error("exchangeRows: a message from another rank is too long");
  }
  return arrived;
}

}  // namespace triax::detail
