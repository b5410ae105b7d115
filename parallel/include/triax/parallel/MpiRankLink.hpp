#pragma once
// RankLink (triax/granular/RankLink.hpp) on MPI_COMM_WORLD: the collectives and point-to-point
// messages a job's step uses.
#include <memory>

#include "triax/granular/RankLink.hpp"
#include "triax/parallel/Ranks.hpp"

namespace triax::parallel {

// What a rank has sent and waited for since the counts were reset: the figures of the scaling model
// (docs/performance.md).
struct CommCounts {
  double collectives = 0;  // collective calls (a transfer is none)
  double messages = 0;     // to other ranks: one per non-empty message of an exchange, one per
                           // collective for the reductions, gathers and broadcasts
  double bytes = 0;        // this rank's payload to other ranks
  double seconds = 0.0;    // inside MPI (sending, and waiting for the others)
  double transfer_seconds = 0.0;  // of which in point-to-point transfers
};

class MpiRankLink final : public RankLink {
 public:
  // Throws std::logic_error where `ranks` did not start MPI.
  explicit MpiRankLink(const Ranks& ranks);
  ~MpiRankLink() override;
  MpiRankLink(const MpiRankLink&) = delete;
  MpiRankLink& operator=(const MpiRankLink&) = delete;
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void maxOver(std::span<double> values) override;
  void sumCounts(std::span<double> values) override;
  void broadcast(std::span<double> values, int root) override;
  std::vector<double> gatherAll(std::span<const double> mine) override;
  std::vector<double> gatherAll(std::span<const double> mine, std::span<const int> counts) override;
  std::vector<std::vector<std::byte>> exchange(const std::vector<std::vector<std::byte>>& to_rank) override;
  void transfer(std::span<const Outgoing> sends, std::span<const Incoming> receives,
                const std::function<void()>& meanwhile) override;
  void awaitSends() override;
  double secondsInside() const override { return seconds_inside_; }

  const CommCounts& counts() const { return counts_; }
  void resetCounts() { counts_ = {}; }

 private:
  void count(double messages, double bytes, double seconds, bool collective = true);
  int rank_ = 0, size_ = 1;
  CommCounts counts_;
  double seconds_inside_ = 0.0;  // as counts_.seconds, never reset
  struct SendsInFlight;  // the last transfer's send requests (MpiRankLink.cpp: the header knows no MPI)
  std::unique_ptr<SendsInFlight> sends_;
};

}  // namespace triax::parallel
