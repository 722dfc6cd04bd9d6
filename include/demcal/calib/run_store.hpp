// A durable store of finished virtual-test runs in one SQLite file, keyed by what determines a run's result.
// key = content_hash(canonical text of build, test, config, parameters, profile, seed); a campaign reads a
// key before running and writes it the moment the run ends, so a killed campaign resumes without rerunning.
// The build (core::build_id()) is part of the key: another build of demcal never reuses a stored run,
// since a changed program may compute another result; the same binary resumes its own runs.
#pragma once
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "demcal/core/build_id.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/lab/virtual_test.hpp"

struct sqlite3;  // kept out of the header so users of the store need not see SQLite

namespace demcal::calib {

// The identity of a run. `text` is the canonical form that `hash` is taken of; the parts are kept
// so the store can record them in readable columns and detect a hash collision on lookup.
struct RunKey {
  std::string hash;         // core::content_hash(text): "fnv1a64:<16 hex>"
  std::string text;         // "demcal.run-key/2\n" + a JSON object of the parts below
  std::string build;        // core::build_id() of the program the run is for
  std::string test;
  std::string config;       // config.dump(): nlohmann's objects sort their keys, its doubles round-trip
  std::string parameters;   // canonical_parameters(params)
  std::string profile;
  std::uint64_t seed = 0;
};

// The parameter set as canonical JSON text: {"contact_model":..,"parameters":{name: value, ...},
// "scaling_factor":..}, names sorted, values printed with "{:.17g}" (exact round trip), -0 as 0.
// Only what can change a run's result is included: units are fixed by the names, and source, stage,
// ranges, uncertainties and provenance are bookkeeping. InputError("parameters[i].value") for a
// non-finite value, InputError("parameters") for a name given twice.
std::string canonical_parameters(const core::ParameterSet& params);

// Keyed by build, test, config, parameters, profile and seed; not by options.vtk_dir, which only decides
// whether snapshots are written. options.validate() is applied (InputError("profile", ...)).
RunKey make_run_key(const std::string& test, const nlohmann::json& config, const core::ParameterSet& params,
                    const lab::RunOptions& options, const std::string& build = core::build_id());

// lab::Responses from the JSON that lab::to_json(Responses) writes: {"values": [{name, value, unit}],
// "diagnostics": {...}}. InputError naming the field ("responses.values[2].value") for anything else.
lab::Responses responses_from_json(const nlohmann::json& j);

// One stored run, as listed for reports.
struct RunRecord {
  std::string key;
  std::string test;
  nlohmann::json config;
  nlohmann::json parameters;     // the canonical parameter JSON of the key
  std::string profile;
  std::uint64_t seed = 0;
  lab::Responses responses;
  double wall_time = 0;          // seconds the run took
  std::string finished_at;       // UTC, ISO 8601 with milliseconds: "2024-05-01T12:34:56.789Z"
  std::string demcal_version;    // core::build_id() of the program that ran it (the key's build)
  std::string executed_by;       // where it ran, e.g. "rank 1 on node7" under MPI; "" for a local run
};

// The store. One SQLite connection guarded by a mutex: put/find/count may be called from any
// thread; runs take seconds, so serializing the store's millisecond-scale statements costs nothing.
// Several processes may share one file (SQLite's file locks, WAL readers do not block the writer).
//
// Durability: WAL journal with synchronous=FULL, one transaction per put. Once put() returns, the
// run survives kill -9 of this process and also an OS crash or power loss (FULL syncs the WAL at
// each commit; NORMAL would survive kill -9 but could lose the last commits on power loss, and an
// fsync per run of seconds to hours is negligible). A process killed inside put() loses only that
// run: SQLite ignores the uncommitted WAL frames on the next open.
class RunStore {
public:
  // 2 added runs.executed_by; a version-1 store gains the column (empty) when opened.
  static constexpr int schema_version = 2;

  // write: the one process that runs and stores runs. It holds an exclusive lock (flock on
  // "<path>.lock", released when the store closes or the process dies, kill -9 included), so a
  // second campaign on the same store is refused at once with who holds it, instead of both doing
  // every run; and it proves the store writable when opened. read: a reader beside a running
  // campaign (progress, counts): no lock, no writes to the database, the store must exist.
  enum class Access { write, read };

  // Opens `path`, creating a new store if the file is absent or empty (write). InputError naming the
  // path if it cannot be opened or written, is locked by another process, is not an SQLite database,
  // is an SQLite database that is not a demcal run store, or was written with a newer schema than
  // this demcal reads.
  explicit RunStore(std::string path, Access access = Access::write);
  ~RunStore();
  RunStore(const RunStore&) = delete;
  RunStore& operator=(const RunStore&) = delete;

  const std::string& path() const { return path_; }
  // ":memory:" opens a store that lives only as long as this object (SQLite's in-memory database, no WAL):
  // for batches whose runs need not survive the process, such as lab --replicates without --store.
  bool in_memory() const { return path_ == ":memory:"; }

  // The stored responses of `key`, or nullopt. Throws std::runtime_error if the row under this hash
  // was stored for different inputs (a 64-bit hash collision), rather than return another run's result.
  std::optional<lab::Responses> find(const RunKey& key) const;

  // Stores a finished run in its own transaction. A second put of a stored key is a no-op that keeps
  // the first row and returns false (two processes sharing a store may both finish the same run, and
  // a run's result is a function of its key); true when the row was written. InputError for a
  // non-finite response value ("responses.values[i].value") or wall time ("wall_time").
  // `executed_by` says where the run ran (RunRecord::executed_by).
  bool put(const RunKey& key, const lab::Responses& responses, double wall_time, const std::string& executed_by = "");

  std::size_t count() const;
  std::size_t count(const std::string& test) const;
  // Every row, in the order they were stored.
  std::vector<RunRecord> rows() const;

private:
  void open_or_create();
  std::string path_;
  Access access_ = Access::write;
  int lock_fd_ = -1;  // the flock'd "<path>.lock" of a writing store
  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
};

}  // namespace demcal::calib
