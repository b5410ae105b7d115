// The job's start on its ranks and the gathers of its bodies and state (the rank domain's:
// RankDomain.hpp; the membrane's nodes between ranks, AttachedMembrane.cpp).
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

BodyStore Simulation::gatherBodies() const {
  return domain_.gatherBodies(bodies());  // bodies() throws while the store is behind
}

SimulationState Simulation::gatherState() const { return domain_.gatherState(localState()); }

}  // namespace triax
