#include "triax/parallel/MpiRankLink.hpp"

#include <mpi.h>

#include <climits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace triax::parallel {
namespace {

int countOf(std::size_t n) {
  if (n > static_cast<std::size_t>(INT_MAX))
    throw std::runtime_error("a message between ranks of " + std::to_string(n) + " bytes is over MPI's 2 GiB count");
  return static_cast<int>(n);
}

// Displacements of blocks of the given sizes laid end to end.
std::vector<int> startsOf(const std::vector<int>& sizes) {
  std::vector<int> starts(sizes.size(), 0);
  std::size_t at = 0;
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    starts[k] = countOf(at);
    at += static_cast<std::size_t>(sizes[k]);
  }
  countOf(at);
  return starts;
}

}  // namespace

void MpiRankLink::count(double messages, double bytes, double seconds, bool collective) {
  if (collective) counts_.collectives += 1;
  else counts_.transfer_seconds += seconds;
  counts_.messages += messages;
  counts_.bytes += bytes;
  counts_.seconds += seconds;
  seconds_inside_ += seconds;
}

struct MpiRankLink::SendsInFlight {
  std::vector<MPI_Request> requests;
};

MpiRankLink::MpiRankLink(const Ranks& ranks)
    : rank_(ranks.rank()), size_(ranks.size()), sends_(std::make_unique<SendsInFlight>()) {
  if (!ranks.usesMpi()) throw std::logic_error("MpiRankLink: this process did not start MPI");
}

MpiRankLink::~MpiRankLink() {
  int finalized = 1;
  MPI_Finalized(&finalized);
  if (!finalized) awaitSends();
}

void MpiRankLink::awaitSends() {
  std::vector<MPI_Request>& r = sends_->requests;
  if (r.empty()) return;
  const double t0 = MPI_Wtime();
  MPI_Waitall(static_cast<int>(r.size()), r.data(), MPI_STATUSES_IGNORE);
  r.clear();
  const double seconds = MPI_Wtime() - t0;
  counts_.seconds += seconds;
  counts_.transfer_seconds += seconds;
  seconds_inside_ += seconds;
}

void MpiRankLink::maxOver(std::span<double> values) {
  awaitSends();
  const double t0 = MPI_Wtime();
  MPI_Allreduce(MPI_IN_PLACE, values.data(), countOf(values.size()), MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  count(1, 8.0 * static_cast<double>(values.size()), MPI_Wtime() - t0);
}

void MpiRankLink::sumCounts(std::span<double> values) {
  awaitSends();
  const double t0 = MPI_Wtime();
  MPI_Allreduce(MPI_IN_PLACE, values.data(), countOf(values.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  count(1, 8.0 * static_cast<double>(values.size()), MPI_Wtime() - t0);
}

void MpiRankLink::broadcast(std::span<double> values, int root) {
  awaitSends();
  const double t0 = MPI_Wtime();
  MPI_Bcast(values.data(), countOf(values.size()), MPI_DOUBLE, root, MPI_COMM_WORLD);
  count(1, rank_ == root ? 8.0 * static_cast<double>(values.size()) : 0.0, MPI_Wtime() - t0);
}

std::vector<double> MpiRankLink::gatherAll(std::span<const double> mine) {
  awaitSends();
  const double t0 = MPI_Wtime();
  const int count = countOf(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size_));
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  const std::vector<int> starts = startsOf(counts);
  std::vector<double> all(static_cast<std::size_t>(starts.back()) + static_cast<std::size_t>(counts.back()));
  MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), starts.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  this->count(2, 8.0 * static_cast<double>(mine.size()), MPI_Wtime() - t0);
  return all;
}

std::vector<double> MpiRankLink::gatherAll(std::span<const double> mine, std::span<const int> counts) {
  awaitSends();
  const double t0 = MPI_Wtime();
  if (counts.size() != static_cast<std::size_t>(size_) || counts[static_cast<std::size_t>(rank_)] != countOf(mine.size()))
    throw std::logic_error("MpiRankLink::gatherAll: the counts do not match the ranks or this rank's values");
  const std::vector<int> sizes(counts.begin(), counts.end()), starts = startsOf(sizes);
  std::vector<double> all(static_cast<std::size_t>(starts.back()) + static_cast<std::size_t>(sizes.back()));
  MPI_Allgatherv(mine.data(), countOf(mine.size()), MPI_DOUBLE, all.data(), sizes.data(), starts.data(), MPI_DOUBLE,
                 MPI_COMM_WORLD);
  count(1, 8.0 * static_cast<double>(mine.size()), MPI_Wtime() - t0);
  return all;
}

void MpiRankLink::transfer(std::span<const Outgoing> sends, std::span<const Incoming> receives,
                           const std::function<void()>& meanwhile) {
  awaitSends();
  double t0 = MPI_Wtime();
  std::vector<MPI_Request> received;
  received.reserve(receives.size());
  for (const Incoming& m : receives)
    MPI_Irecv(m.bytes.data(), countOf(m.bytes.size()), MPI_BYTE, m.rank, m.tag, MPI_COMM_WORLD, &received.emplace_back());
  double bytes = 0;
  for (const Outgoing& m : sends) {
    // MPI_Isend's buffer is const since MPI 3.
    MPI_Isend(m.bytes.data(), countOf(m.bytes.size()), MPI_BYTE, m.rank, m.tag, MPI_COMM_WORLD,
              &sends_->requests.emplace_back());
    bytes += static_cast<double>(m.bytes.size());
  }
  if (meanwhile) {  // its time is not MPI's
    const double t1 = MPI_Wtime();
    meanwhile();
    t0 += MPI_Wtime() - t1;
  }
  // A large send ends when its receiver has copied it, in that rank's wait for its own receives:
  // waiting for it here would hold this rank until the other arrives.
  MPI_Waitall(static_cast<int>(received.size()), received.data(), MPI_STATUSES_IGNORE);
  count(static_cast<double>(sends.size()), bytes, MPI_Wtime() - t0, false);
}

std::vector<std::vector<std::byte>> MpiRankLink::exchange(const std::vector<std::vector<std::byte>>& to_rank) {
  awaitSends();
  const double t0 = MPI_Wtime();
  const auto ranks = static_cast<std::size_t>(size_);
  if (to_rank.size() != ranks) throw std::logic_error("MpiRankLink::exchange: one message per rank is needed");
  std::vector<int> send_counts(ranks), receive_counts(ranks);
  for (std::size_t q = 0; q < ranks; ++q) send_counts[q] = countOf(to_rank[q].size());
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  std::vector<std::byte> sent;
  for (const auto& m : to_rank) sent.insert(sent.end(), m.begin(), m.end());
  const std::vector<int> send_starts = startsOf(send_counts), receive_starts = startsOf(receive_counts);
  std::vector<std::byte> received(static_cast<std::size_t>(receive_starts.back()) +
                                  static_cast<std::size_t>(receive_counts.back()));
  MPI_Alltoallv(sent.data(), send_counts.data(), send_starts.data(), MPI_BYTE, received.data(), receive_counts.data(),
                receive_starts.data(), MPI_BYTE, MPI_COMM_WORLD);
  std::vector<std::vector<std::byte>> from(ranks);
  for (std::size_t q = 0; q < ranks; ++q) {
    const auto first = received.begin() + receive_starts[q];
    from[q].assign(first, first + receive_counts[q]);
  }
  double messages = 1, bytes = 0;  // the sizes' all-to-all, then the non-empty messages
  for (std::size_t q = 0; q < ranks; ++q)
    if (static_cast<int>(q) != rank_ && !to_rank[q].empty()) {
      messages += 1;
      bytes += static_cast<double>(to_rank[q].size());
    }
  count(messages, bytes, MPI_Wtime() - t0);
  return from;
}

}  // namespace triax::parallel
