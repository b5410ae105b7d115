#include "triax/parallel/Ranks.hpp"

#include <mpi.h>

#include <cstdlib>
#include <stdexcept>

namespace triax::parallel {
namespace {

const Ranks* g_current = nullptr;

}  // namespace

bool startedByMpiLauncher() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
    if (std::getenv(name)) return true;
  return false;
}

Ranks::Ranks(int& argc, char**& argv) {
  if (g_current) throw std::logic_error("Ranks: one per process");
  if (startedByMpiLauncher()) {
    int provided = 0;
    if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
      throw std::runtime_error("MPI did not start");
    mpi_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  g_current = this;
}

Ranks::~Ranks() {
  if (mpi_) MPI_Finalize();
  g_current = nullptr;
}

void Ranks::abortJob(int code) const {
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

const Ranks& Ranks::current() {
  if (!g_current) throw std::logic_error("Ranks::current: none was made");
  return *g_current;
}

std::string describeRanks(int ranks, int threads_per_rank) {
  return std::to_string(ranks) + (ranks == 1 ? " rank" : " ranks") + " x " + std::to_string(threads_per_rank) +
         (threads_per_rank == 1 ? " thread" : " threads");
}

}  // namespace triax::parallel
