// The parts of Simulation that a job of several ranks adds (Decomposition.hpp): the distributed
// rebuild, the ghosts of each step, the job's wall loads, and gathering the bodies.
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ByteStream.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/Simulation.hpp"

namespace triax {
namespace {

using detail::ByteReader;
using detail::ByteWriter;
using detail::kCylinderBit;

// What a body takes with it to another rank besides its BodyStore row.
struct Migrant {
  double mobility = 0.0;          // the damping mobility of this step (KinematicRecord)
  std::uint64_t old_index = 0;    // its job storage index before the rebuild
  std::uint8_t row_left = 0;      // its row's contacts wait for the new list
  std::uint16_t touch = 0;        // bit per wall it touched (WallContactList's per-body form)
};

std::vector<std::uint64_t> slabStarts(std::span<const std::uint64_t> slab_bodies) {
  std::vector<std::uint64_t> first(slab_bodies.size() + 1, 0);
  for (std::size_t z = 0; z < slab_bodies.size(); ++z) first[z + 1] = first[z] + slab_bodies[z];
  return first;
}

}  // namespace

Simulation::Simulation(Model model, BodyStore held, RankLink& link, int threads, KernelTarget kernel)
    : model_(std::move(model)), link_(&link), bodies_(std::move(held)) {
  setThreads(threads);
  setKernel(kernel);
  allocate();
  redistribute({});
  bodyContactPass(false, 0.0);
}

Simulation startJob(const Model& model, const BodyStore& bodies, RankLink* link, int threads, KernelTarget kernel) {
  if (!link) return Simulation(model, bodies, threads, kernel);
  const std::size_t n = bodies.size(), r = static_cast<std::size_t>(link->rank()), p = static_cast<std::size_t>(link->size());
  BodyStore share;
  for (std::size_t i = n * r / p; i < n * (r + 1) / p; ++i) share.add(bodies.spec(i));
  return Simulation(model, std::move(share), *link, threads, kernel);
}

void broadcastBodies(RankLink& link, BodyStore& bodies) {
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(link.size()));
  if (link.rank() == 0) {
    std::vector<std::uint32_t> rows(bodies.size());
    for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<std::uint32_t>(i);
    for (std::size_t q = 1; q < out.size(); ++q) {
      ByteWriter w(out[q]);
      w.put(static_cast<std::uint64_t>(rows.size()));
      detail::putRows(bodies, rows, w);
    }
  }
  const std::vector<std::vector<std::byte>> in = link.exchange(out);
  if (link.rank() == 0) return;
  ByteReader r(in[0]);
  bodies = BodyStore{};
  detail::getRows(bodies, static_cast<std::size_t>(r.get<std::uint64_t>()), r);
}

Simulation::Rebuilt Simulation::redistribute(const std::vector<std::uint8_t>& row_left) {
  syncBodies();
  const int ranks = link_->size(), me = link_->rank();
  const std::size_t n = bodies_.size(), planes = planes_.size();

  // The job's grid, from its box and largest radius over every rank's owned bodies.
  std::array<double, 7> box{-INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, 0.0};  // -lo, hi, r_max
  for (std::size_t i = owned_begin_; i < owned_end_; ++i) {
    const Vec3& p = bodies_.position[i];
    box = {std::max(box[0], -p.x), std::max(box[1], -p.y), std::max(box[2], -p.z), std::max(box[3], p.x),
           std::max(box[4], p.y), std::max(box[5], p.z), std::max(box[6], bodies_.radius[i])};
  }
  link_->maxOver(box);
  std::array<double, 1> total{static_cast<double>(owned_end_ - owned_begin_)};
  link_->sumCounts(total);
  const CellGrid grid = CellGrid::spanning({-box[0], -box[1], -box[2]}, {box[3], box[4], box[5]}, box[6],
                                           static_cast<std::size_t>(total[0]), model_.skin);
  const std::int64_t layer_cells = grid.nx * grid.ny;

  // The job's bodies per slab, and the new parts.
  std::vector<std::int64_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) cell[i] = grid.cellOf(bodies_.position[i]);
  std::vector<double> per_slab(static_cast<std::size_t>(grid.nz), 0.0);
  for (std::size_t i = owned_begin_; i < owned_end_; ++i) per_slab[static_cast<std::size_t>(cell[i] / layer_cells)] += 1.0;
  link_->sumCounts(per_slab);
  const std::vector<std::uint64_t> slab_bodies(per_slab.begin(), per_slab.end());
  std::vector<RankPart> parts = planRanks(slab_bodies, ranks, kBlock, workShares());

  // Each owned body to every rank whose window holds its slab; each owned row's pair histories
  // to every rank that runs the pair's new row (that of its body first in the new order).
  std::vector<std::vector<std::uint32_t>> rows_to(static_cast<std::size_t>(ranks));
  for (std::size_t i = owned_begin_; i < owned_end_; ++i) {
    const std::int64_t z = cell[i] / layer_cells;
    for (int q = 0; q < ranks; ++q)
      if (parts[q].first_slab <= z && z <= parts[q].lastSlab()) rows_to[q].push_back(static_cast<std::uint32_t>(i));
  }
  // (This rank's new list finds those of its own rows in its old list.)
  std::vector<std::vector<PairHistory>> pairs_to(static_cast<std::size_t>(ranks));
  const bool listed = list_.offsets.size() == n + 1;
  if (listed && ranks > 1)
    for (std::size_t i = owned_begin_; i < owned_end_; ++i)  // half rows: each partner j is above i
      for (auto e = list_.offsets[i]; e < list_.offsets[i + 1]; ++e) {
        const Vec3 s = list_.history(e);  // of i relative to j
        if (s == Vec3{}) continue;
        const std::size_t j = list_.partners[e];
        const std::int64_t a = bodies_.id[i], b = bodies_.id[j];
        const PairHistory h = a < b ? PairHistory{a, b, s} : PairHistory{b, a, -s};
        const std::int64_t z = cell[cell[i] <= cell[j] ? i : j] / layer_cells;
        for (int q = 0; q < ranks; ++q)
          if (q != me && parts[q].first_slab + parts[q].row_slab_begin <= z &&
              z < parts[q].first_slab + parts[q].row_slab_end)
            pairs_to[q].push_back(h);
      }
  std::vector<std::vector<Vec3>> plane_history(planes);
  std::vector<Vec3> cylinder_history;
  std::vector<std::uint16_t> touch;
  wall_contacts_.toPerBody(plane_history, cylinder_history, touch, kCylinderBit);
  const auto migrantOf = [&](std::uint32_t i) {
    return Migrant{kin_[i].mobility, first_index_ + i, row_left.empty() ? std::uint8_t{0} : row_left[i], touch[i]};
  };

  // To each other rank its bodies and histories; this rank's own stay (the same rows, in the same
  // order, as a message to itself would bring).
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(ranks));
  for (int q = 0; q < ranks; ++q) {
    if (q == me) continue;
    ByteWriter w(out[q]);
    w.put(static_cast<std::uint64_t>(rows_to[q].size()));
    detail::putRows(bodies_, rows_to[q], w);
    for (const std::uint32_t i : rows_to[q]) {
      w.put(migrantOf(i));
      for (std::size_t p = 0; p < planes; ++p) w.put(plane_history[p][i]);
      w.put(cylinder_history[i]);
    }
    w.put(static_cast<std::uint64_t>(pairs_to[q].size()));
    for (const PairHistory& h : pairs_to[q]) w.put(h);
  }
  const std::vector<std::vector<std::byte>> in = link_->exchange(out);

  // This rank's window: every body of its slabs, sorted as one rank sorts the job, less the
  // lowest ones below its first block.
  BodyStore window;
  std::vector<Migrant> extra;
  std::vector<std::vector<Vec3>> window_plane_history(planes);
  std::vector<Vec3> window_cylinder_history;
  PairHistoryTable histories;
  for (int q = 0; q < ranks; ++q) {
    if (q == me) {
      const std::vector<std::uint32_t>& rows = rows_to[static_cast<std::size_t>(me)];
      detail::appendRows(bodies_, rows, window);
      for (const std::uint32_t i : rows) {
        extra.push_back(migrantOf(i));
        for (std::size_t p = 0; p < planes; ++p) window_plane_history[p].push_back(plane_history[p][i]);
        window_cylinder_history.push_back(cylinder_history[i]);
      }
      continue;
    }
    ByteReader r(in[static_cast<std::size_t>(q)]);
    const auto count = static_cast<std::size_t>(r.get<std::uint64_t>());
    detail::getRows(window, count, r);
    for (std::size_t k = 0; k < count; ++k) {
      extra.push_back(r.get<Migrant>());
      for (std::size_t p = 0; p < planes; ++p) window_plane_history[p].push_back(r.get<Vec3>());
      window_cylinder_history.push_back(r.get<Vec3>());
    }
    const auto pair_count = static_cast<std::size_t>(r.get<std::uint64_t>());
    for (std::size_t k = 0; k < pair_count; ++k) histories.insert(r.get<PairHistory>());
    if (!r.done()) throw std::logic_error("Simulation::redistribute: a message from another rank is too long");
  }
  const RankPart& part = parts[me];
  const std::vector<std::uint64_t> slab_first = slabStarts(slab_bodies);
  const std::uint64_t received_first = slab_first[static_cast<std::size_t>(part.first_slab)];
  if (window.size() != part.window_end - received_first)
    throw std::logic_error("Simulation::redistribute: rank " + std::to_string(me) + " received " +
                           std::to_string(window.size()) + " bodies for a window of " +
                           std::to_string(part.window_end - received_first));
  const std::vector<std::uint32_t> order = NeighborList::cellOrder(window, grid);
  window.permute(order);
  applyOrder(extra, order);
  for (auto& h : window_plane_history) applyOrder(h, order);
  applyOrder(window_cylinder_history, order);
  const std::size_t skip = part.window_begin - received_first, held = window.size();
  detail::keepRows(window, skip, held);
  const auto trim = [&](auto& values) { values.erase(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(skip)); };
  trim(extra);
  for (auto& h : window_plane_history) trim(h);
  trim(window_cylinder_history);

  // Each body's index in the old list, where this rank held it.
  std::vector<std::uint32_t> old_index(extra.size(), HistorySource::kNotListed);
  for (std::size_t k = 0; k < extra.size(); ++k)
    if (const std::uint64_t g = extra[k].old_index; listed && g >= first_index_ && g < first_index_ + n)
      old_index[k] = static_cast<std::uint32_t>(g - first_index_);
  const HistorySource history_source{old_index, listed ? owned_begin_ : 0, listed ? owned_end_ : 0, &histories};

  bodies_ = std::move(window);
  const std::size_t m = bodies_.size();
  parts_ = std::move(parts);
  first_index_ = part.window_begin;
  owned_begin_ = part.owned_begin - part.window_begin;
  owned_end_ = part.owned_end - part.window_begin;
  list_.buildWindow(bodies_, grid,
                    {part.first_slab, part.slab_count, part.row_slab_begin, part.row_slab_end, owned_begin_, owned_end_},
                    history_source, model_.skin, model_.contact_skin, threads_);
  std::vector<std::uint16_t> window_touch(m);
  std::vector<double> mobility(m);
  Rebuilt rebuilt{std::vector<std::uint64_t>(m), std::vector<std::uint8_t>(m)};
  for (std::size_t k = 0; k < m; ++k) {
    window_touch[k] = extra[k].touch;
    mobility[k] = extra[k].mobility;
    rebuilt.old_index[k] = extra[k].old_index;
    rebuilt.row_left[k] = extra[k].row_left;
  }
  wall_contacts_.reset(m, kBlock);
  wall_contacts_.fromPerBody(window_plane_history, window_cylinder_history, window_touch, kCylinderBit);
  kin_.resize(m + 1);
  spin_.resize(m + 1);
  orientation_.resize(m);
  kin_[m] = {1e30, 1e30, 1e30, 0.0, 0.0, 0.0, 0.0, 0.0};  // the padding record (allocate)
  packRecords(&mobility);
  displacement_bound_ = 0.0;
  if (membrane_.nodeCount() > 0) {
    indexNodes();
    gatherNodes(0, m);  // this step's, which the old owner gathered: the new one shares them
  }
  return rebuilt;
}

std::vector<double> Simulation::workShares() {
  // Each rank's bodies and own work since the last plan, to every rank (the same plan on each).
  const std::vector<double> mine{static_cast<double>(owned_end_ - owned_begin_), busy_seconds_};
  const std::vector<double> all = link_->gatherAll(mine, std::vector<int>(static_cast<std::size_t>(link_->size()), 2));
  busy_seconds_ = 0.0;
  std::vector<double> shares;
  double bodies = 0.0, busy = 0.0;
  for (std::size_t r = 0; r + 1 < all.size(); r += 2) bodies += all[r], busy += all[r + 1];
  if (!(busy > kMinBusySeconds * static_cast<double>(link_->size()))) return shares;  // too little timed: by bodies
  // A rank's speed is its bodies over its work: at that speed, the bodies that take the mean work,
  // halfway from its present share (the timings are noisy, the cut is whole blocks), and within
  // half and twice the equal share.
  const double equal = bodies / static_cast<double>(link_->size()), mean_busy = busy / static_cast<double>(link_->size());
  for (std::size_t r = 0; r + 1 < all.size(); r += 2) {
    const double owned = all[r], work = std::max(all[r + 1], 1e-9);
    const double balanced = owned * mean_busy / work;
    shares.push_back(std::clamp(0.5 * (owned + balanced), 0.5 * equal, 2.0 * equal));
  }
  return shares;
}

void Simulation::planNodeExchange() {
  const auto ranks = static_cast<std::size_t>(link_->size());
  // Every node's owner (the node lists of all ranks, tagged).
  std::vector<double> mine;
  for (const std::uint32_t k : owned_nodes_) mine.insert(mine.end(), {static_cast<double>(link_->rank()), static_cast<double>(k)});
  const std::vector<double> all = link_->gatherAll(mine);
  std::vector<int> owner(node_index_.size(), -1);
  for (std::size_t m = 0; m + 1 < all.size(); m += 2) owner[static_cast<std::size_t>(all[m + 1])] = static_cast<int>(all[m]);
  // The nodes this rank's nodes pull (their springs; a triangle's corners are ends of its springs).
  std::vector<std::uint8_t> needed(node_index_.size(), 0);
  for (const std::uint32_t k : owned_nodes_)
    for (const std::uint32_t j : membrane_.neighbours(k)) needed[j] = owner[j] != link_->rank();
  node_receives_.assign(ranks, {});
  for (std::uint32_t k = 0; k < needed.size(); ++k)
    if (needed[k]) node_receives_[static_cast<std::size_t>(owner[k])].push_back(k);
  // Each owner learns what to send.
  std::vector<std::vector<std::byte>> requests(ranks);
  for (std::size_t q = 0; q < ranks; ++q) {
    ByteWriter w(requests[q]);
    for (const std::uint32_t k : node_receives_[q]) w.put(k);
  }
  const std::vector<std::vector<std::byte>> asked = link_->exchange(requests);
  node_sends_.assign(ranks, {});
  for (std::size_t q = 0; q < ranks; ++q) {
    ByteReader r(asked[q]);
    while (!r.done()) node_sends_[q].push_back(r.get<std::uint32_t>());
  }
}

void Simulation::exchangeNodes() {
  // Position and velocity of each node, in the order both ranks planned (planNodeExchange).
  const auto ranks = static_cast<std::size_t>(link_->size());
  link_->awaitSends();  // node_out_ may still be going out
  node_out_.resize(ranks);
  node_in_.resize(ranks);
  std::vector<RankLink::Outgoing> sends;
  std::vector<RankLink::Incoming> receives;
  for (std::size_t q = 0; q < ranks; ++q) {
    std::vector<Vec3>& out = node_out_[q];
    out.clear();
    for (const std::uint32_t k : node_sends_[q]) out.insert(out.end(), {node_x_[k], node_v_[k]});
    node_in_[q].resize(2 * node_receives_[q].size());
    const int rank = static_cast<int>(q);
    if (!out.empty()) sends.push_back({rank, 0, std::as_bytes(std::span(out))});
    if (!node_in_[q].empty()) receives.push_back({rank, 0, std::as_writable_bytes(std::span(node_in_[q]))});
  }
  link_->transfer(sends, receives, {});
  for (std::size_t q = 0; q < ranks; ++q)
    for (std::size_t m = 0; m < node_receives_[q].size(); ++m) {
      node_x_[node_receives_[q][m]] = node_in_[q][2 * m];
      node_v_[node_receives_[q][m]] = node_in_[q][2 * m + 1];
    }
}

std::vector<std::uint8_t> Simulation::blocksHeldElsewhere() const {
  const std::uint64_t first_block = first_index_ / kBlock, b0 = owned_begin_ / kBlock;
  std::vector<std::uint8_t> held((owned_end_ + kBlock - 1) / kBlock - b0, 0);
  for (int q = 0; q < link_->size(); ++q) {
    const IndexRun run = ghostsOf(parts_[link_->rank()], parts_[q]);
    if (q == link_->rank() || run.empty()) continue;
    for (std::uint64_t b = run.begin / kBlock; b <= (run.end - 1) / kBlock; ++b) held[b - first_block - b0] = 1;
  }
  return held;
}

void Simulation::shareGhosts(const std::function<void()>& meanwhile) {
  // Each ghost run is contiguous in both ranks' records, and both ranks know it from the parts:
  // its records and its blocks' displacements go straight from the owner's arrays into the ghost's.
  const int ranks = link_->size(), me = link_->rank();
  const std::uint64_t first_block = first_index_ / kBlock;
  const auto bytesOf = [&](const IndexRun& run, int piece) {
    const std::size_t b0 = run.begin / kBlock - first_block, b1 = (run.end - 1) / kBlock + 1 - first_block;
    const std::size_t i0 = run.begin - first_index_, n = run.end - run.begin;
    switch (piece) {
      case 0: return std::as_writable_bytes(std::span(kin_).subspan(i0, n));
      case 1: return std::as_writable_bytes(std::span(spin_).subspan(i0, n));
      default: return std::as_writable_bytes(std::span(block_moved2_).subspan(b0, b1 - b0));
    }
  };
  std::vector<RankLink::Outgoing> sends;
  std::vector<RankLink::Incoming> receives;
  for (int q = 0; q < ranks; ++q) {
    if (q == me) continue;
    const IndexRun out = ghostsOf(parts_[me], parts_[q]), in = ghostsOf(parts_[q], parts_[me]);
    for (int piece = 0; piece < 3; ++piece) {
      if (!out.empty()) sends.push_back({q, piece, bytesOf(out, piece)});
      if (!in.empty()) receives.push_back({q, piece, bytesOf(in, piece)});
    }
  }
  link_->transfer(sends, receives, meanwhile);
  bodies_behind_ = true;
}

std::vector<WallLoad> Simulation::jobBlockLoads(double& moved2, double& speed2, double& bad_id) {
  // One gather: each rank's three findings, then its owned blocks' loads (7 values a wall). Every
  // rank knows every rank's count from the parts; the largest findings are exact in any order.
  const std::size_t per_block = planes_.size() + 1;
  constexpr std::size_t kFindings = 3, kPerLoad = 7;
  const auto countOf = [&](const RankPart& p) {
    const std::uint64_t blocks = (p.owned_end + kBlock - 1) / kBlock - p.owned_begin / kBlock;
    return static_cast<int>(kFindings + blocks * per_block * kPerLoad);
  };
  std::vector<int> counts;
  for (const RankPart& p : parts_) counts.push_back(countOf(p));
  std::vector<double> mine{moved2, speed2, bad_id};
  const std::size_t first = owned_begin_ / kBlock, last = (owned_end_ + kBlock - 1) / kBlock;
  for (std::size_t k = first * per_block; k < last * per_block; ++k) {
    const WallLoad& l = block_loads_[k];
    mine.insert(mine.end(), {l.force.x, l.force.y, l.force.z, l.torque.x, l.torque.y, l.torque.z,
                             static_cast<double>(l.contacts)});
  }
  const std::vector<double> all = link_->gatherAll(mine, counts);
  std::vector<WallLoad> loads;
  std::size_t at = 0;
  for (const int count : counts) {
    moved2 = std::max(moved2, all[at]), speed2 = std::max(speed2, all[at + 1]), bad_id = std::max(bad_id, all[at + 2]);
    for (std::size_t k = at + kFindings; k < at + static_cast<std::size_t>(count); k += kPerLoad) {
      const double* v = &all[k];
      loads.push_back({{v[0], v[1], v[2]}, {v[3], v[4], v[5]}, static_cast<int>(v[6])});
    }
    at += static_cast<std::size_t>(count);
  }
  return loads;
}

BodyStore Simulation::gatherBodies() const {
  if (!link_) return bodies();
  bodies();  // throws while the store is behind
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(link_->size()));
  std::vector<std::uint32_t> rows;
  for (std::size_t i = owned_begin_; i < owned_end_; ++i) rows.push_back(static_cast<std::uint32_t>(i));
  ByteWriter w(out[0]);
  w.put(static_cast<std::uint64_t>(rows.size()));
  detail::putRows(bodies_, rows, w);
  const std::vector<std::vector<std::byte>> in = link_->exchange(out);
  BodyStore all;
  if (link_->rank() == 0)
    for (const auto& message : in) {
      ByteReader r(message);
      detail::getRows(all, static_cast<std::size_t>(r.get<std::uint64_t>()), r);
    }
  return all;
}

}  // namespace triax
