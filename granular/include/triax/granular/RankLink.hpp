#pragma once
// What one rank of a job needs of the others, as the step uses it. The granular core knows no
// MPI: parallel/ implements this on MPI (MpiRankLink), and a job of one rank needs none.
// Every call but transfer is collective: every rank of the job makes it, in the same order.
#include <cstddef>
#include <functional>
#include <span>
#include <vector>

namespace triax {

class RankLink {
 public:
  virtual ~RankLink() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Each value becomes its largest over the ranks (exact in any order).
  virtual void maxOver(std::span<double> values) = 0;
  // Each value becomes its sum over the ranks; whole numbers only (below 2^53: exact in any order).
  virtual void sumCounts(std::span<double> values) = 0;
  // Rank `root`'s values, to every rank.
  virtual void broadcast(std::span<double> values, int root) = 0;
  // Every rank's values, concatenated in rank order.
  virtual std::vector<double> gatherAll(std::span<const double> mine) = 0;
  // The same where every rank knows how many values each rank gives (counts[q], by rank): one
  // call fewer, since no counts travel.
  virtual std::vector<double> gatherAll(std::span<const double> mine, std::span<const int> counts) = 0;
  // Sends to_rank[q] to rank q (q = rank() included) and returns what each rank sent here, by rank.
  virtual std::vector<std::vector<std::byte>> exchange(const std::vector<std::vector<std::byte>>& to_rank) = 0;

  // Bytes between two ranks that both know their size; `tag` tells a pair's messages apart.
  struct Outgoing {
    int rank = 0, tag = 0;
    std::span<const std::byte> bytes;
  };
  struct Incoming {
    int rank = 0, tag = 0;
    std::span<std::byte> bytes;
  };
  // Sends every `sends` message and fills every `receives` buffer with the message of its rank and
  // tag, straight from and into the caller's memory, running `meanwhile` (if any) while they
  // travel: it must touch neither. It returns once every receive is in; the sends end by the next
  // call on the link (they wait for their receivers, which this rank need not), and their memory
  // must stay as it is until then. Not collective: only the ranks named take part, and each
  // message must be received by the rank it names, with the same size.
  virtual void transfer(std::span<const Outgoing> sends, std::span<const Incoming> receives,
                        const std::function<void()>& meanwhile) = 0;
  // Seconds this rank has spent inside the link's calls so far (sending, and waiting for the
  // others): what a rank's own work is not.
  virtual double secondsInside() const = 0;
  // Waits until the last transfer's sends have ended (every other call begins with it): before
  // their memory changes.
  virtual void awaitSends() = 0;
};

}  // namespace triax
