// Checkpoints of a job of several ranks (Decomposition.hpp): the job's state gathered to rank 0
// in its storage order, as one rank's state() gives it, and a job of any rank count cut from one.
#include <algorithm>
#include <string>

#include "ByteStream.hpp"
#include "triax/granular/BodyRows.hpp"
#include "triax/granular/Simulation.hpp"

namespace triax {
namespace {

using detail::ByteReader;
using detail::ByteWriter;
using detail::kCylinderBit;

}  // namespace

void Simulation::keepWindow(SimulationState& s) {
  // The parts the distributed rebuild made with this list: planned on its slabs' body counts.
  const std::vector<std::uint32_t>& slab_begin = s.list.slab_begin;
  std::vector<std::uint64_t> slab_bodies(slab_begin.size() - 1);
  for (std::size_t z = 0; z < slab_bodies.size(); ++z) slab_bodies[z] = slab_begin[z + 1] - slab_begin[z];
  parts_ = planRanks(slab_bodies, link_->size(), kBlock);
  const RankPart& part = parts_[static_cast<std::size_t>(link_->rank())];
  first_index_ = part.window_begin;
  const ListWindow window{part.first_slab, part.slab_count, part.row_slab_begin, part.row_slab_end,
                          part.owned_begin - part.window_begin, part.owned_end - part.window_begin};
  s.list = NeighborList::windowOf(s.list, part.window_begin, part.window_end, window);
  keepRows(s.bodies, part.window_begin, part.window_end);
  keepRows(s.walls, part.window_begin, part.window_end);
}

SimulationState Simulation::gatherState() const {
  if (!link_) return state();
  bodies();  // throws while the store is behind
  // Each rank's owned rows to rank 0: they are runs of the job's storage order, in rank order.
  const std::size_t planes = planes_.size();
  const WallRows walls = wall_contacts_.toPerBody(planes, kCylinderBit);
  const NeighborListState list = list_.state();
  const auto first = static_cast<std::uint32_t>(first_index_);
  std::vector<std::uint32_t> rows;
  for (std::size_t i = owned_begin_; i < owned_end_; ++i) rows.push_back(static_cast<std::uint32_t>(i));

  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(link_->size()));
  ByteWriter w(out[0]);
  w.put(static_cast<std::uint64_t>(rows.size()));
  detail::putRows(bodies_, rows, w);
  detail::putRows(walls, rows, w);
  detail::putRows(list.body_rows, rows, w);
  for (const std::uint32_t i : rows) {
    // An owned body's rows are whole: every pair with it is its own or that of a body below.
    w.put(list.candidate_offsets[i + 1] - list.candidate_offsets[i]);
    for (auto c = list.candidate_offsets[i]; c < list.candidate_offsets[i + 1]; ++c) w.put(list.candidate_partners[c] + first);
    w.put(list.offsets[i + 1] - list.offsets[i]);
    for (auto e = list.offsets[i]; e < list.offsets[i + 1]; ++e) {
      w.put(list.partners[e] + first);
      w.put(Vec3{list.history_x[e], list.history_y[e], list.history_z[e]});
    }
  }
  // The owned bodies of each slab, for the job's slab starts.
  const std::int64_t first_slab = parts_[static_cast<std::size_t>(link_->rank())].first_slab;
  w.put(static_cast<std::uint64_t>(list_.slabCount()));
  for (std::size_t z = 0; z < list_.slabCount(); ++z) {
    const std::size_t lo = std::max<std::size_t>(list_.slabBegin(z), owned_begin_);
    const std::size_t hi = std::min<std::size_t>(list_.slabEnd(z), owned_end_);
    w.put(first_slab + static_cast<std::int64_t>(z));
    w.put(static_cast<std::uint64_t>(hi > lo ? hi - lo : 0));
  }
  const std::vector<std::vector<std::byte>> in = link_->exchange(out);
  if (link_->rank() != 0) return {};

  SimulationState s{{}, time_, step_, planes_, plane_rotation_, plane_loads_, plane_contact_loads_, cylinder_load_,
                    WallRows{std::vector<std::vector<Vec3>>(planes), {}, {}}, {}, membrane_.carriedBy(),
                    membrane_.carriedOffsets(), membrane_.carriedVelocities()};
  NeighborListState& job = s.list;
  job.offsets.assign(1, 0);
  job.candidate_offsets.assign(1, 0);
  std::vector<std::uint64_t> slab_bodies;
  for (const auto& message : in) {
    ByteReader r(message);
    const auto count = static_cast<std::size_t>(r.get<std::uint64_t>());
    detail::getRows(s.bodies, count, r);
    detail::getRows(s.walls, count, r);
    detail::getRows(job.body_rows, count, r);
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
      }
      job.offsets.push_back(static_cast<std::uint32_t>(job.partners.size()));
    }
    const auto slabs = static_cast<std::size_t>(r.get<std::uint64_t>());
    for (std::size_t k = 0; k < slabs; ++k) {
      const auto z = static_cast<std::size_t>(r.get<std::int64_t>());
      if (slab_bodies.size() <= z) slab_bodies.resize(z + 1, 0);
      slab_bodies[z] += r.get<std::uint64_t>();
    }
    if (!r.done()) throw std::logic_error("Simulation::gatherState: a message from another rank is too long");
  }
  job.slab_begin.assign(1, 0);
  for (const std::uint64_t b : slab_bodies) job.slab_begin.push_back(job.slab_begin.back() + static_cast<std::uint32_t>(b));
  return s;
}

}  // namespace triax
