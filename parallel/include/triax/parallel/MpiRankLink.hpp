#pragma once
// RankLink (triax/granular/RankLink.hpp) on MPI_COMM_WORLD: the collectives a job's step uses.
#include "triax/granular/RankLink.hpp"
#include "triax/parallel/Ranks.hpp"

namespace triax::parallel {

class MpiRankLink final : public RankLink {
 public:
  // Throws std::logic_error where `ranks` did not start MPI.
  explicit MpiRankLink(const Ranks& ranks);
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void maxOver(std::span<double> values) override;
  void sumCounts(std::span<double> values) override;
  void broadcast(std::span<double> values, int root) override;
  std::vector<double> gatherAll(std::span<const double> mine) override;
  std::vector<std::vector<std::byte>> exchange(const std::vector<std::vector<std::byte>>& to_rank) override;

 private:
  int rank_ = 0, size_ = 1;
};

}  // namespace triax::parallel
