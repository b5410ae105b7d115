// The parts of Simulation that a job of several ranks adds (Decomposition.hpp): the job's start,
// the ghosts of each step, the job's wall loads, the gathers of the bodies and the state (their
// transfer: RankWindow.cpp). The distributed rebuild is SimulationRebuild.cpp; the membrane's nodes
// between ranks, AttachedMembrane.cpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ByteStream.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/Simulation.hpp"

namespace triax {

using detail::ByteReader;
using detail::ByteWriter;

Simulation startJob(const Model& model, const BodyStore& bodies, RankLink* link, int threads, KernelTarget kernel) {
  if (!link) return Simulation(model, bodies, threads, kernel);
  const std::size_t n = bodies.size(), r = static_cast<std::size_t>(link->rank()), p = static_cast<std::size_t>(link->size());
  BodyStore share;
  for (std::size_t i = n * r / p; i < n * (r + 1) / p; ++i) share.add(bodies.spec(i));
  return Simulation(model, std::move(share), threads, kernel, link);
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

std::vector<std::uint8_t> Simulation::blocksHeldElsewhere() const {
  const std::uint64_t first_block = window_.first_index / kBlock, b0 = window_.owned_begin / kBlock;
  std::vector<std::uint8_t> held((window_.owned_end + kBlock - 1) / kBlock - b0, 0);
  for (int q = 0; q < link_->size(); ++q) {
    const IndexRun run = ghostsOf(window_.parts[link_->rank()], window_.parts[q]);
    if (q == link_->rank() || run.empty()) continue;
    for (std::uint64_t b = run.begin / kBlock; b <= (run.end - 1) / kBlock; ++b) held[b - first_block - b0] = 1;
  }
  return held;
}

void Simulation::shareGhosts(const std::function<void()>& meanwhile) {
  // Each ghost run is contiguous in both ranks' records, and both ranks know it from the parts:
  // its records and its blocks' displacements go straight from the owner's arrays into the ghost's.
  const int ranks = link_->size(), me = link_->rank();
  const std::uint64_t first_block = window_.first_index / kBlock;
  const auto bytesOf = [&](const IndexRun& run, int piece) {
    const std::size_t b0 = run.begin / kBlock - first_block, b1 = (run.end - 1) / kBlock + 1 - first_block;
    const std::size_t i0 = run.begin - window_.first_index, n = run.end - run.begin;
    switch (piece) {
      case 0: return std::as_writable_bytes(std::span(kinematics_).subspan(i0, n));
      case 1: return std::as_writable_bytes(std::span(spin_).subspan(i0, n));
      default: return std::as_writable_bytes(std::span(block_moved2_).subspan(b0, b1 - b0));
    }
  };
  std::vector<RankLink::Outgoing> sends;
  std::vector<RankLink::Incoming> receives;
  for (int q = 0; q < ranks; ++q) {
    if (q == me) continue;
    const IndexRun out = ghostsOf(window_.parts[me], window_.parts[q]), in = ghostsOf(window_.parts[q], window_.parts[me]);
    for (int piece = 0; piece < 3; ++piece) {
      if (!out.empty()) sends.push_back({q, piece, bytesOf(out, piece)});
      if (!in.empty()) receives.push_back({q, piece, bytesOf(in, piece)});
    }
  }
  link_->transfer(sends, receives, meanwhile);
  bodies_behind_ = true;
}

std::vector<WallLoad> Simulation::jobBlockLoads(double& moved2, double& speed2, double& non_finite_id) {
  // One gather: each rank's three findings, then its owned blocks' loads (7 values a wall). Every
  // rank knows every rank's count from the parts; the largest findings are exact in any order.
  const std::size_t per_block = planes_.size() + 1;
  constexpr std::size_t kFindings = 3, kPerLoad = 7;
  const auto countOf = [&](const RankPart& p) {
    const std::uint64_t blocks = (p.owned_end + kBlock - 1) / kBlock - p.owned_begin / kBlock;
    return static_cast<int>(kFindings + blocks * per_block * kPerLoad);
  };
  std::vector<int> counts;
  for (const RankPart& p : window_.parts) counts.push_back(countOf(p));
  std::vector<double> mine{moved2, speed2, non_finite_id};
  const std::size_t first = window_.owned_begin / kBlock, last = (window_.owned_end + kBlock - 1) / kBlock;
  for (std::size_t k = first * per_block; k < last * per_block; ++k) {
    const WallLoad& l = block_loads_[k];
    mine.insert(mine.end(), {l.force.x, l.force.y, l.force.z, l.torque.x, l.torque.y, l.torque.z,
                             static_cast<double>(l.contacts)});
  }
  const std::vector<double> all = link_->gatherAll(mine, counts);
  std::vector<WallLoad> loads;
  std::size_t at = 0;
  for (const int count : counts) {
    moved2 = std::max(moved2, all[at]), speed2 = std::max(speed2, all[at + 1]), non_finite_id = std::max(non_finite_id, all[at + 2]);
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
  return detail::gatherJobBodies(bodies(), window_, *link_);  // bodies() throws while the store is behind
}

SimulationState Simulation::gatherState() const {
  if (!link_) return state();
  return detail::gatherJobState(localState(), window_, *link_);
}

}  // namespace triax
