#pragma once
// How the bodies of a job are cut among its ranks (docs/architecture.md, "Ranks").
//
// The job's storage order is the one a one-rank build makes (cell order on one grid, z slowest,
// then id), so it is the same for any rank count. Rank r owns a run of it, [owned_begin,
// owned_end), whole blocks of the body pass: it integrates those bodies and sums their wall
// contacts, block by block, as one rank would. It holds a window around them: every body whose
// contacts with them it must evaluate. A body's wrench gets the contacts of the rows of its own
// slab and of the slab below (a pair reaches only into the next slab), even slabs first, so the
// rank runs the rows of slabs [row_slab_begin, row_slab_end): from the slab below its first body
// to the slab of its last; the slabs beside an owner's boundary run on both sides, the same
// arithmetic in the same order, and each owned body gets the sums one rank would give it. The
// window reaches one slab above the rows (their partners), and down to a block boundary and an
// even slab (so local blocks and slab parities are the job's).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace triax {

struct RankPart {
  std::uint64_t owned_begin = 0, owned_end = 0;    // job storage indices
  std::uint64_t window_begin = 0, window_end = 0;  // the bodies it holds; window_begin % block == 0
  std::int64_t first_slab = 0, slab_count = 1;     // the grid's slabs it holds bodies of; first_slab even
  std::int64_t row_slab_begin = 0, row_slab_end = 1;  // the slabs whose rows it runs, from first_slab
  std::int64_t lastSlab() const { return first_slab + slab_count - 1; }
};

// The parts of `ranks` ranks for bodies counted per slab of the grid (slab_bodies[z]), cut into
// runs of whole blocks of `block` bodies, at least one a rank: as equal in bodies as blocks allow,
// or, given `shares` (one per rank, positive), rank r's share of the bodies as near
// shares[r] / sum(shares) as blocks allow. Throws InputError where there are fewer blocks than
// ranks.
std::vector<RankPart> planRanks(std::span<const std::uint64_t> slab_bodies, int ranks, std::size_t block,
                                std::span<const double> shares = {});

// A run of job storage indices [begin, end).
struct IndexRun {
  std::uint64_t begin = 0, end = 0;
  bool empty() const { return begin >= end; }
};

// What rank `from` owns of what rank `to` holds: the ghosts `to` receives from `from` each step.
IndexRun ghostsOf(const RankPart& from, const RankPart& to);

}  // namespace triax
