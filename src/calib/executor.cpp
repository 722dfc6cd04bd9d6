#include "demcal/calib/executor.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <fmt/format.h>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "demcal/core/error.hpp"
#include "demcal/lab/registry.hpp"

namespace demcal::calib {

using core::InputError;

namespace {

std::string describe(std::size_t index, const RunRequest& r) {
  return fmt::format("run {} of the batch: test '{}', profile {}, seed {}", index, r.test, r.options.profile,
                     r.options.seed);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

RunError::RunError(std::size_t index, const RunRequest& request, const std::string& what)
    : std::runtime_error(fmt::format("{} failed: {}", describe(index, request), what)), index_(index) {}

RunOutcome execute_run(const TestFactory& factory, const RunRequest& request) {
  const auto test = factory ? factory(request.test, request.config) : lab::make_virtual_test(request.test, request.config);
  if (!test) throw std::runtime_error("the test factory returned no test for '" + request.test + "'");
  const auto start = std::chrono::steady_clock::now();
  RunOutcome out;
  out.responses = test->run(request.params, request.options);
  out.wall_time = seconds_since(start);
  return out;
}

int threads_per_process(int requested, int usable_cpus, int node_cpus, int processes_on_node) {
  if (requested > 0) return requested;
  return std::max(1, std::min(usable_cpus, node_cpus / std::max(1, processes_on_node)));
}

std::vector<lab::Responses> run_all(const std::vector<RunRequest>& requests, RunStore& store,
                                    const ExecutorOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.jobs < 1 || options.jobs > 256)
    throw InputError("jobs", fmt::format("{} must be an integer in [1, 256]", options.jobs));
  if (options.threads_total < 0)
    throw InputError("threads_total", fmt::format("{} must be >= 0 (0: as many as OpenMP would use)", options.threads_total));
  for (std::size_t w = 0; w < options.remote.size(); ++w)
    if (!options.remote[w].run) throw InputError(fmt::format("remote[{}].run", w), "must be a function that executes a run");
  // Read in the calling thread: it honours OMP_NUM_THREADS and the caller's own omp_set_num_threads.
  const int threads_total = options.threads_total > 0 ? options.threads_total : omp_get_max_threads();

  // Every key first, so bad input is reported before anything runs.
  std::vector<RunKey> keys;
  keys.reserve(requests.size());
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const auto& r = requests[i];
    try {
      keys.push_back(make_run_key(r.test, r.config, r.params, r.options));
    } catch (const InputError& e) {
      throw InputError(fmt::format("requests[{}].{}", i, e.field()), e.problem());
    }
  }

  // Equal keys in one batch are one run; `members` are the requests that share its result.
  struct Group {
    std::size_t first;
    std::vector<std::size_t> members;
  };
  std::vector<Group> groups;
  {
    std::map<std::string, std::size_t> by_hash;
    for (std::size_t i = 0; i < requests.size(); ++i) {
      const auto [it, fresh] = by_hash.try_emplace(keys[i].hash, groups.size());
      if (fresh) groups.push_back({i, {}});
      groups[it->second].members.push_back(i);
    }
  }

  std::vector<std::optional<lab::Responses>> results(requests.size());
  std::mutex progress_mutex;  // guards `results` bookkeeping counters and serializes the callback
  RunProgress progress;
  progress.total = requests.size();
  auto report = [&] {  // with progress_mutex held
    if (!options.progress) return;
    progress.elapsed = seconds_since(t0);
    options.progress(progress);
  };
  auto record = [&](const Group& g, const lab::Responses& r, bool cached) {  // with progress_mutex held
    for (std::size_t m : g.members) results[m] = r;
    progress.done += g.members.size();
    if (cached) progress.cached += g.members.size();
  };

  std::vector<std::size_t> pending;  // indices into groups
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (auto r = store.find(keys[groups[g].first])) record(groups[g], *r, true);
    else pending.push_back(g);
  }
  {
    std::lock_guard lock(progress_mutex);
    report();
  }

  if (!pending.empty()) {
    // Local workers first: with fewer runs left than workers, a run here needs no message round trip.
    const std::size_t local_workers = std::min<std::size_t>(static_cast<std::size_t>(options.jobs), pending.size());
    const std::size_t remote_workers = std::min(options.remote.size(), pending.size() - local_workers);
    // Divided by the workers actually started: a batch with fewer runs left than jobs gives each more threads.
    const int threads_per_run = std::max(1, threads_total / static_cast<int>(local_workers));
    const std::function<RunOutcome(const RunRequest&)> run_locally = [&options](const RunRequest& r) {
      return execute_run(options.factory, r);
    };

    std::atomic<std::size_t> next{0};
    std::atomic<bool> stop{false};
    std::mutex failure_mutex;
    std::exception_ptr first_failure;
    std::size_t failed_index = 0, failures = 0;

    auto worker = [&](const std::function<RunOutcome(const RunRequest&)>& execute, const std::string& executed_by,
                      bool local) {
      // The nthreads ICV belongs to the calling thread's implicit task (libgomp: omp_set_num_threads
      // writes gomp_icv(true), a per-thread copy made on first write), so this limits the OpenMP teams
      // this worker's runs start without touching the caller's or the other workers' setting.
      if (local) omp_set_num_threads(threads_per_run);
      while (!stop.load()) {
        const std::size_t k = next.fetch_add(1);
        if (k >= pending.size()) break;
        const Group& g = groups[pending[k]];
        const std::size_t i = g.first;
        const RunRequest& req = requests[i];
        try {
          std::optional<lab::Responses> r = store.find(keys[i]);  // another process may have done it meanwhile
          const bool cached = r.has_value();
          if (!cached) {
            const RunOutcome out = execute(req);
            store.put(keys[i], out.responses, out.wall_time, executed_by);
            // What the store gives back (JSON round trip; e.g. a NaN diagnostic reads back as null), so
            // a resumed batch and an uninterrupted one return the same.
            r = responses_from_json(nlohmann::json(out.responses));
          }
          std::lock_guard lock(progress_mutex);
          record(g, *r, cached);
          report();
        } catch (...) {
          std::lock_guard lock(failure_mutex);
          if (!first_failure) {
            first_failure = std::current_exception();
            failed_index = i;
          }
          ++failures;
          stop.store(true);
        }
      }
    };

    std::vector<std::thread> threads;
    threads.reserve(local_workers + remote_workers);
    try {
      for (std::size_t w = 0; w < local_workers; ++w)
        threads.emplace_back(worker, std::cref(run_locally), std::cref(options.local_name), true);
      for (std::size_t w = 0; w < remote_workers; ++w)
        threads.emplace_back(worker, std::cref(options.remote[w].run), std::cref(options.remote[w].name), false);
    } catch (...) {  // could not start a thread: let the started ones finish their current run
      stop.store(true);
      for (auto& t : threads) t.join();
      throw;
    }
    for (auto& t : threads) t.join();

    if (first_failure) {
      const RunRequest& req = requests[failed_index];
      const std::string others = failures > 1 ? fmt::format("; {} other runs failed too", failures - 1) : "";
      try {
        std::rethrow_exception(first_failure);
      } catch (const InputError& e) {
        throw InputError(e.field(), fmt::format("{} ({}{})", e.problem(), describe(failed_index, req), others));
      } catch (const std::exception& e) {
        throw RunError(failed_index, req, e.what() + others);
      } catch (...) {
        throw RunError(failed_index, req, "an exception that is not a std::exception" + others);
      }
    }
  }

  std::vector<lab::Responses> out;
  out.reserve(results.size());
  for (auto& r : results) out.push_back(std::move(*r));
  return out;
}

}  // namespace demcal::calib
