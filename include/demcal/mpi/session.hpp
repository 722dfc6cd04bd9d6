// A campaign's runs over MPI ranks: rank 0 coordinates (store, report, progress), every other rank executes the runs it is sent.
// Messages are JSON text (calib/run_messages.hpp); the next request goes to whichever rank is free.
#pragma once
#include <exception>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/calib/executor.hpp"

namespace demcal::mpi {

// True when a launcher (mpirun/mpiexec, or srun) started this process as one rank of a parallel job, as
// told by the environment it sets (OMPI_COMM_WORLD_SIZE, PMIX_RANK, PMI_RANK, PMI_SIZE). A plain start
// never initializes MPI, so it behaves and costs exactly as before MPI support (no singleton daemon).
bool launched_by_mpi();

// "rank 1 on node7": how a rank is named in messages and in the run store (RunRecord::executed_by).
std::string rank_name(int rank, const std::string& host);

struct RankInfo {
  int rank = 0;
  std::string host;
  std::string build;           // core::build_id()
  nlohmann::json startup_error;  // null, or calib::error_to_json of what failed before the runs started
};

// MPI for the lifetime of one command: MPI_Init_thread in the constructor, MPI_Finalize in the destructor.
// MPI_THREAD_SERIALIZED is enough: rank 0's remote-worker threads take turns in MPI through one mutex
// and poll (MPI_Iprobe/MPI_Test with a short sleep) instead of blocking in MPI, which also keeps idle
// ranks from spinning a core at 100 % as a blocking receive does in OpenMPI.
class Session {
public:
  Session();  // std::runtime_error if MPI cannot give MPI_THREAD_SERIALIZED
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  const std::string& host() const { return host_; }
  // OpenMP threads for each run of this rank: calib::threads_per_process over the ranks sharing its node.
  int threads_per_rank() const { return threads_per_rank_; }

  // Collective (every rank, before any run): each rank's host, build and startup error (null
  // exception_ptr: none). Rank 0 gets every rank's, in rank order; the others get an empty vector.
  std::vector<RankInfo> gather(const std::exception_ptr& startup_error);
  // Collective: rank 0 says whether the runs start; every rank returns rank 0's word.
  bool broadcast_go(bool go);

  // Rank 0: one RemoteWorker per other rank (named rank_name(r, ranks[r].host)).
  std::vector<calib::RemoteWorker> remote_workers(const std::vector<RankInfo>& ranks);
  // Rank 0: tells every other rank to stop serving. Call it once, with no remote run in flight.
  void stop_workers();
  // Rank > 0: executes the requests rank 0 sends, with `factory` and threads_per_rank() OpenMP threads,
  // and answers each (calib::serve_request) until rank 0 says stop.
  void serve(const calib::TestFactory& factory);

private:
  void send(int to, int tag, const std::string& text);
  std::string receive(int from, int& tag);
  int rank_ = 0, size_ = 1, threads_per_rank_ = 1;
  std::string host_;
  std::mutex mpi_mutex_;  // one thread in MPI at a time (MPI_THREAD_SERIALIZED)
};

}  // namespace demcal::mpi
