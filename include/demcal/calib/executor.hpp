// Runs a batch of virtual-test runs on local worker threads (and remote workers such as MPI ranks), reusing and
// filling a RunStore, so a killed batch resumes.
// With J local workers and T threads in total, each run gets max(1, T / J) OpenMP threads, so J·(T/J) ≤ T cores are busy.
#pragma once
#include <cstddef>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "demcal/calib/run_store.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::calib {

struct RunRequest {
  std::string test;                                   // a lab::virtual_test_names() entry, or a factory's name
  nlohmann::json config = nlohmann::json::object();   // the test's config object
  core::ParameterSet params;
  lab::RunOptions options;
};

struct RunProgress {
  std::size_t done = 0;     // requests with a result, cached ones included
  std::size_t total = 0;    // requests in the batch
  std::size_t cached = 0;   // of done, taken from the store instead of run
  double elapsed = 0;       // seconds since run_all started
};

// Builds the test object of a request. Called from worker threads, once per executed run, so it
// must be safe to call concurrently. Default: lab::make_virtual_test.
using TestFactory = std::function<std::unique_ptr<lab::VirtualTest>(const std::string& test, const nlohmann::json& config)>;

// What an executed run gives.
struct RunOutcome {
  lab::Responses responses;
  double wall_time = 0;  // seconds the test's run took
};

// Runs one request in the calling thread with `factory` (empty: lab::make_virtual_test); throws what the test throws.
RunOutcome execute_run(const TestFactory& factory, const RunRequest& request);

// Somewhere besides the local worker threads that executes runs, e.g. an MPI rank. run_all gives each
// one a thread of its own that takes the next pending request whenever the worker is free.
struct RemoteWorker {
  std::string name;  // stored with each run it executes (RunRecord::executed_by), e.g. "rank 1 on node7"
  // Executes the request and blocks until it is done; throws what the run threw (an InputError stays one).
  std::function<RunOutcome(const RunRequest&)> run;
};

// OpenMP threads for each of `processes_on_node` processes sharing a node, so together they do not
// oversubscribe it: `requested` (OMP_NUM_THREADS) when > 0, else max(1, min(usable_cpus, node_cpus /
// processes_on_node)), where usable_cpus is what the process may run on (its affinity mask: a launcher
// that binds a rank to cores, or Slurm's --cpus-per-task, limits it) and node_cpus all the node has.
int threads_per_process(int requested, int usable_cpus, int node_cpus, int processes_on_node);

struct ExecutorOptions {
  int jobs = 1;             // concurrent local runs, 1..256
  int threads_total = 0;    // OpenMP threads shared by all runs; 0: omp_get_max_threads() of the caller
  TestFactory factory;      // empty: lab::make_virtual_test
  std::vector<RemoteWorker> remote;  // run requests too, beside the local workers
  std::string local_name;   // stored with each run of a local worker (RunRecord::executed_by)
  // Called once after the store lookup and after every finished run; calls are serialized (never two
  // at once) but come from worker threads. An exception from it stops the batch like a failed run.
  std::function<void(const RunProgress&)> progress;
};

// A run that threw something other than an InputError, with the request it came from.
class RunError : public std::runtime_error {
public:
  RunError(std::size_t index, const RunRequest& request, const std::string& what);
  std::size_t index() const noexcept { return index_; }  // position in the request vector
private:
  std::size_t index_;
};

// The responses of every request, in request order. Each request is looked up in the store first
// (and again just before it runs, in case another process sharing the store finished it); the rest
// run on min(jobs, runs left) local std::threads and, while runs are left, on the remote workers
// (each stored, with where it ran, the moment it finishes). Requests with equal
// keys in one batch run once. Every result, run or cached, is returned as it reads back from the
// store, so a resumed batch returns exactly what an uninterrupted one does.
//
// Bad input found before any run (jobs, threads_total, a request's options or parameters) is an
// InputError; a request's field is prefixed "requests[i].". When runs fail, no new run starts; the
// workers finish their current runs (which stay stored) and then the first failure is rethrown: an
// InputError keeps its field and gets the request's test, profile and seed appended to its message,
// anything else becomes a RunError naming them.
std::vector<lab::Responses> run_all(const std::vector<RunRequest>& requests, RunStore& store,
                                    const ExecutorOptions& options = {});

}  // namespace demcal::calib
