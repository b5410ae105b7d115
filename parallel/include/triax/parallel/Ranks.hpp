#pragma once
// The processes of a job: one, or the ranks of an MPI job (started by mpirun or mpiexec).
//
// A process joins MPI only when an MPI launcher started it (its environment says so). A process
// started on its own is a single rank without MPI: Open MPI's singleton start brings up its
// runtime, which a one-rank run does not need and which some containers refuse.
#include <string>

namespace triax::parallel {

class Ranks {
 public:
  // Joins the MPI job if there is one (MPI_Init_thread, threads funnelled through the main one).
  // Throws std::runtime_error if MPI cannot start. One per process.
  Ranks(int& argc, char**& argv);
  ~Ranks();  // MPI_Finalize, where MPI was started
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool usesMpi() const { return mpi_; }
  // Ends every rank of the job with `code` (MPI_Abort; without MPI, this process).
  [[noreturn]] void abortJob(int code) const;

  // The process's live one; throws std::logic_error where none was made.
  static const Ranks& current();

 private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
};

// What a job runs on, for reports: "1 rank x 2 threads", "3 ranks x 1 thread".
std::string describeRanks(int ranks, int threads_per_rank);

// Whether an MPI launcher started this process (Open MPI, PMIx or PMI environments).
bool startedByMpiLauncher();

}  // namespace triax::parallel
