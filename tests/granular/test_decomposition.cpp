// How a job's bodies are cut among ranks (Decomposition.hpp): the parts tile the storage order
// in whole blocks, each window holds what its rows reach, and a rank's part of a saved list (a
// checkpoint resumed on ranks) is the list that rank builds.
#include <catch2/catch.hpp>

#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include "triax/granular/Decomposition.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/NeighborList.hpp"

using namespace triax;

namespace {

// The slab of storage index g, counted from the slabs' sizes.
std::int64_t slabOf(const std::vector<std::uint64_t>& slabs, std::uint64_t g) {
  std::uint64_t first = 0;
  for (std::size_t z = 0; z < slabs.size(); ++z) {
    if (g < first + slabs[z]) return static_cast<std::int64_t>(z);
    first += slabs[z];
  }
  return -1;
}

std::uint64_t firstOf(const std::vector<std::uint64_t>& slabs, std::int64_t z) {
  return std::accumulate(slabs.begin(), slabs.begin() + z, std::uint64_t{0});
}

}  // namespace

TEST_CASE("Ranks own whole blocks in storage order, and their windows hold what their rows reach", "[ranks]") {
  // 25 slabs, thin ends, two empty slabs, like a sample on a grid a little larger than it.
  std::vector<std::uint64_t> slabs{0, 90, 300, 700, 900, 1000, 1000, 0, 1000, 1000, 1000, 1000, 1000,
                                   1000, 1000, 1000, 1000, 1000, 1000, 950, 900, 700, 300, 80, 0};
  const std::uint64_t bodies = std::accumulate(slabs.begin(), slabs.end(), std::uint64_t{0});
  const std::size_t block = 512;
  for (const int ranks : {1, 2, 3, 7, 16}) {
    const std::vector<RankPart> parts = planRanks(slabs, ranks, block);
    REQUIRE(parts.size() == static_cast<std::size_t>(ranks));
    std::uint64_t next = 0, smallest = bodies, largest = 0;
    for (const RankPart& p : parts) {
      CHECK(p.owned_begin == next);
      CHECK(p.owned_begin % block == 0);
      CHECK(p.owned_end > p.owned_begin);
      next = p.owned_end;
      smallest = std::min(smallest, p.owned_end - p.owned_begin);
      largest = std::max(largest, p.owned_end - p.owned_begin);
      // The window: from a block boundary and an even slab, up to the slab above the last row.
      CHECK(p.window_begin % block == 0);
      CHECK(p.first_slab % 2 == 0);
      CHECK(firstOf(slabs, p.first_slab) <= p.window_begin);
      const std::int64_t first_row = std::max<std::int64_t>(0, slabOf(slabs, p.owned_begin) - 1);
      const std::int64_t last_row = slabOf(slabs, p.owned_end - 1);
      CHECK(p.first_slab + p.row_slab_begin == first_row);
      CHECK(p.first_slab + p.row_slab_end == last_row + 1);
      CHECK(p.window_begin <= firstOf(slabs, first_row));
      const std::int64_t top = std::min<std::int64_t>(static_cast<std::int64_t>(slabs.size()) - 1, last_row + 1);
      CHECK(p.lastSlab() == top);
      CHECK(p.window_end == firstOf(slabs, top + 1));
    }
    CHECK(next == bodies);
    CHECK(largest - smallest <= block);  // as equal as whole blocks allow
  }
}

TEST_CASE("Shares of the work set each rank's whole blocks, at least one each", "[ranks]") {
  const std::vector<std::uint64_t> slabs(40, 1000);  // 40 000 bodies: 79 blocks, the last part full
  const std::size_t block = 512;
  const auto blocksOf = [&](const RankPart& p) { return (p.owned_end - p.owned_begin + block - 1) / block; };
  // Rank 1 is to take three times rank 0's bodies, rank 2 twice: 1/6, 3/6 and 2/6 of 79 blocks.
  const std::vector<double> shares{1.0, 3.0, 2.0};
  const std::vector<RankPart> parts = planRanks(slabs, 3, block, shares);
  CHECK(parts[0].owned_begin == 0);
  CHECK(parts[1].owned_begin == parts[0].owned_end);
  CHECK(parts[2].owned_begin == parts[1].owned_end);
  CHECK(parts[2].owned_end == 40000);
  CHECK(blocksOf(parts[0]) == 13);  // round(79 / 6)
  CHECK(blocksOf(parts[1]) == 40);  // round(79 * 4 / 6) - 13
  CHECK(blocksOf(parts[2]) == 26);
  // Equal shares cut as by bodies; a share too small for a block still gets one.
  CHECK(planRanks(slabs, 2, block, std::vector<double>{1.0, 1.0})[1].owned_begin ==
        planRanks(slabs, 2, block)[1].owned_begin + block);  // round(39.5) against floor(39.5)
  const std::vector<RankPart> tiny = planRanks(slabs, 3, block, std::vector<double>{1e-6, 1.0, 1e-6});
  CHECK(blocksOf(tiny[0]) == 1);
  CHECK(blocksOf(tiny[2]) == 1);
  CHECK_THROWS_AS(planRanks(slabs, 2, block, std::vector<double>{1.0}), std::logic_error);
  CHECK_THROWS_AS(planRanks(slabs, 2, block, std::vector<double>{1.0, 0.0}), std::logic_error);
}

TEST_CASE("The ghosts a rank receives are what its neighbour owns of its window", "[ranks]") {
  const std::vector<std::uint64_t> slabs(30, 400);
  const std::vector<RankPart> parts = planRanks(slabs, 3, 512);
  for (std::size_t a = 0; a < parts.size(); ++a)
    for (std::size_t b = 0; b < parts.size(); ++b) {
      const IndexRun run = ghostsOf(parts[a], parts[b]);
      if (run.empty()) continue;
      CHECK(run.begin >= parts[a].owned_begin);
      CHECK(run.end <= parts[a].owned_end);
      CHECK(run.begin >= parts[b].window_begin);
      CHECK(run.end <= parts[b].window_end);
    }
  // Neighbours see each other; the ends of a three-rank job do not (the middle one is thick).
  CHECK_FALSE(ghostsOf(parts[0], parts[1]).empty());
  CHECK_FALSE(ghostsOf(parts[1], parts[0]).empty());
  CHECK(ghostsOf(parts[0], parts[2]).empty());
}

TEST_CASE("More ranks than blocks are refused", "[ranks]") {
  const std::vector<std::uint64_t> slabs{600, 600};  // 1200 bodies: 3 blocks
  CHECK_NOTHROW(planRanks(slabs, 3, 512));
  CHECK_THROWS_AS(planRanks(slabs, 4, 512), InputError);
}

TEST_CASE("A rank's part of a saved list is the list its own build makes", "[ranks]") {
  // 2880 spheres on a jittered lattice, close enough that most neighbours are candidates and many
  // touch; histories made up for every listed pair.
  BodyStore bodies;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> jitter(-1e-4, 1e-4), size(4.5e-4, 5.5e-4);
  std::int64_t id = 0;
  for (int z = 0; z < 20; ++z)
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 12; ++x) {
        SphereSpec s;
        s.id = id++;
        s.position = {1.05e-3 * x + jitter(rng), 1.05e-3 * y + jitter(rng), 1.05e-3 * z + jitter(rng)};
        s.radius = size(rng);
        s.density = 2500.0;
        bodies.add(s);
      }
  const double skin = 2e-4, contact_skin = 5e-5;
  NeighborList job;
  job.build(bodies, skin, contact_skin);
  for (std::size_t e = 0; e < job.entryCount(); ++e)
    job.setHistory(e, {1e-9 * static_cast<double>(e + 1), -2e-9, 3e-9 * static_cast<double>(e % 7)});
  PairHistoryTable histories;
  for (const PairHistory& h : job.pairHistories(bodies.id)) histories.insert(h);
  const CellGrid grid = CellGrid::over(bodies, skin);  // the job's, as the build made it
  std::vector<std::uint64_t> slabs;
  for (std::size_t k = 0; k < job.slabCount(); ++k) slabs.push_back(job.slabEnd(k) - job.slabBegin(k));
  REQUIRE(job.slabCount() >= 6);
  for (const int ranks : {2, 3, 5}) {
    for (const RankPart& part : planRanks(slabs, ranks, 512)) {
      BodyStore window;
      for (std::uint64_t g = part.window_begin; g < part.window_end; ++g) window.add(bodies.spec(g));
      const ListWindow w{part.first_slab, part.slab_count, part.row_slab_begin, part.row_slab_end,
                         part.owned_begin - part.window_begin, part.owned_end - part.window_begin};
      NeighborList built;
      built.buildWindow(window, grid, w, HistorySource{{}, 0, 0, &histories}, skin, contact_skin);
      const NeighborListState cut = NeighborList::windowOf(job.state(), part.window_begin, part.window_end, w);
      CHECK(cut.partners.size() > 0);
      CHECK(cut == built.state());
      // Built again on the same bodies, the pairs of its own rows come from its first list
      // (by index), the others (the rows below its own bodies) by ids from a table that lacks
      // its own rows' pairs.
      PairHistoryTable others;
      for (const PairHistory& h : job.pairHistories(bodies.id, part.window_begin, part.owned_begin)) others.insert(h);
      std::vector<std::uint32_t> same(window.size());
      std::iota(same.begin(), same.end(), 0u);
      const HistorySource carried{same, w.owned_begin, w.owned_end, &others};
      built.buildWindow(window, grid, w, carried, skin, contact_skin);
      CHECK(cut == built.state());
    }
  }
}
