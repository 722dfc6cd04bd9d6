#include <doctest/doctest.h>

#include <omp.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "demcal/calib/executor.hpp"
#include "support.hpp"
#include "demcal/calib/run_store.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/version.hpp"
#include "demcal/lab/identity_test.hpp"

using demcal::core::InputError;
using demcal::core::Parameter;
using demcal::core::ParameterSet;
using namespace demcal::calib;
using demcal::lab::IdentityTest;
using demcal::lab::IdentityTestConfig;
using demcal::lab::Responses;
using demcal::lab::RunOptions;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// A unique path under /tmp whose store files (the database, its -wal and -shm) are removed at scope exit.
struct TempStorePath {
  std::string path;
  TempStorePath() {
    static std::atomic<int> counter{0};
    path = fmt::format("/tmp/demcal-test-store-{}-{}-{:08x}.db", getpid(), counter++, std::random_device{}());
  }
  ~TempStorePath() {
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::remove((path + suffix).c_str());
  }
  TempStorePath(const TempStorePath&) = delete;
  TempStorePath& operator=(const TempStorePath&) = delete;
};

// Raw SQL on a store file, to build foreign or tampered files and to check integrity.
std::string sql(const std::string& path, const std::string& statement) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  std::string result;
  char* err = nullptr;
  const int rc = sqlite3_exec(
      db, statement.c_str(),
      [](void* out, int n, char** values, char**) {
        if (n > 0 && values[0]) *static_cast<std::string*>(out) = values[0];
        return 0;
      },
      &result, &err);
  const std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  REQUIRE_MESSAGE(rc == SQLITE_OK, msg);
  return result;
}

Parameter parameter(const std::string& name, double value) {
  Parameter p;
  p.name = name;
  p.value = value;
  p.unit = "-";
  p.source = "calibrated";
  p.stage = "test";
  return p;
}

const std::string mu_s = "seed-powder.static_friction";
const std::string mu_r = "seed-powder.rolling_friction";

ParameterSet params(double a, double b) {
  ParameterSet ps;
  ps.set(parameter(mu_s, a));
  ps.set(parameter(mu_r, b));
  return ps;
}

IdentityTestConfig identity_config() {
  IdentityTestConfig c;
  c.name = "identity";
  c.factors = {mu_s, mu_r};
  c.response = "y";
  c.unit = "rad";
  c.intercept = 0.3;
  c.linear = {0.5, -0.2};
  c.quadratic = {0.1, 0.0};
  c.interactions = {{mu_s, mu_r, 0.7}};
  c.noise_sd = 0.01;  // seeded: a result that came from another seed would show
  return c;
}

// An identity test that takes `sleep_ms` per run (to be killed mid-batch) and records the OpenMP
// thread count its run sees.
class SlowIdentity : public demcal::lab::VirtualTest {
public:
  SlowIdentity(int sleep_ms, std::atomic<int>* omp_seen) : inner_(identity_config()), sleep_ms_(sleep_ms), omp_seen_(omp_seen) {}
  std::string name() const override { return inner_.name(); }
  std::vector<std::string> factors() const override { return inner_.factors(); }
  std::vector<std::string> responses() const override { return inner_.responses(); }

protected:
  Responses evaluate(const ParameterSet& p, const std::vector<double>&, const RunOptions& o) const override {
    if (sleep_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_));
    if (omp_seen_) {
      int team = 0;
#pragma omp parallel
      {
#pragma omp single
        team = omp_get_num_threads();
      }
      omp_seen_->store(omp_get_max_threads() * 1000 + team);
    }
    return inner_.run(p, o);
  }

private:
  IdentityTest inner_;
  int sleep_ms_;
  std::atomic<int>* omp_seen_;
};

// A factory that counts the runs it is asked for.
TestFactory counting_factory(std::atomic<int>& calls, int sleep_ms = 0) {
  return [&calls, sleep_ms](const std::string&, const json&) -> std::unique_ptr<demcal::lab::VirtualTest> {
    ++calls;
    return std::make_unique<SlowIdentity>(sleep_ms, nullptr);
  };
}

std::vector<RunRequest> grid_batch(std::size_t n) {
  std::vector<RunRequest> batch;
  for (std::size_t i = 0; i < n; ++i) {
    RunRequest r;
    r.test = "identity";
    r.config = json{{"factors", 2}};
    r.params = params(0.5 + 0.01 * static_cast<double>(i % 10), 0.1 + 0.02 * static_cast<double>(i / 10));
    r.options.seed = 100 + i % 3;
    batch.push_back(r);
  }
  return batch;
}

std::string text(const Responses& r) { return json(r).dump(); }

}  // namespace

TEST_CASE("run store: put and find round trip exactly, and persist across reopening") {
  TempStorePath tmp;
  Responses r;
  r.values = {{"y", 0.1 + 0.2, "rad"}, {"z", -1.2345678901234567e-300, "m"}};
  r.diagnostics = json{{"particles", 13}, {"seed", 18446744073709551615ull}, {"why", "settled"}, {"t", 1.0 / 3.0}};
  RunOptions o;
  o.seed = 7;
  const auto key = make_run_key("identity", json{{"noise", 0.5}}, params(0.7, 0.2), o);
  CHECK(key.hash.rfind("fnv1a64:", 0) == 0);
  {
    RunStore store(tmp.path);
    CHECK_FALSE(store.find(key).has_value());
    CHECK(store.put(key, r, 1.5));
    const auto found = store.find(key);
    REQUIRE(found.has_value());
    CHECK(found->values[0].value == r.values[0].value);  // bit-exact, not approximately
    CHECK(found->values[1].value == r.values[1].value);
    CHECK(text(*found) == text(r));
    CHECK(store.count() == 1);
    CHECK(store.count("identity") == 1);
    CHECK(store.count("rebound") == 0);

    Responses other = r;
    other.values[0].value = 9;
    CHECK_FALSE(store.put(key, other, 2.0));  // a stored key is kept as first written
    CHECK(store.count() == 1);
    CHECK(store.find(key)->values[0].value == r.values[0].value);
  }
  RunStore reopened(tmp.path);
  REQUIRE(reopened.find(key).has_value());
  CHECK(text(*reopened.find(key)) == text(r));
  const auto rows = reopened.rows();
  REQUIRE(rows.size() == 1);
  CHECK(rows[0].key == key.hash);
  CHECK(rows[0].test == "identity");
  CHECK(rows[0].config == json{{"noise", 0.5}});
  CHECK(rows[0].parameters.at("parameters").at(mu_s).get<double>() == 0.7);
  CHECK(rows[0].profile == "quick");
  CHECK(rows[0].seed == 7);
  CHECK(rows[0].wall_time == 1.5);
  CHECK(rows[0].finished_at.size() == 24);
  CHECK(rows[0].demcal_version == demcal::core::build_id());
  CHECK(rows[0].executed_by.empty());
  CHECK(text(rows[0].responses) == text(r));
  CHECK(sql(tmp.path, "PRAGMA journal_mode") == "wal");

  Responses bad = r;
  bad.values[0].value = std::nan("");
  CHECK_THROWS_AS(reopened.put(make_run_key("identity", json::object(), params(0.1, 0.1), o), bad, 1), InputError);
}

TEST_CASE("run store: keys differ in test, config, parameter value, profile and seed, not in order or vtk_dir") {
  RunOptions o;
  o.seed = 3;
  const json config{{"orientations", 4}, {"drop_height", 0.15}};
  const auto base = make_run_key("rebound", config, params(0.123456789012345, 0.2), o);

  RunOptions paper = o;
  paper.profile = "paper";
  RunOptions seed4 = o;
  seed4.seed = 4;
  std::vector<RunKey> variants{
      make_run_key("incline", config, params(0.123456789012345, 0.2), o),
      make_run_key("rebound", json{{"orientations", 5}, {"drop_height", 0.15}}, params(0.123456789012345, 0.2), o),
      make_run_key("rebound", config, params(0.123456789012346, 0.2), o),                          // 15th digit
      make_run_key("rebound", config, params(std::nextafter(0.123456789012345, 1.0), 0.2), o),     // last bit
      make_run_key("rebound", config, params(0.123456789012345, 0.2), paper),
      make_run_key("rebound", config, params(0.123456789012345, 0.2), seed4),
  };
  std::set<std::string> hashes{base.hash};
  for (const auto& v : variants) {
    CHECK(v.hash != base.hash);
    hashes.insert(v.hash);
  }
  CHECK(hashes.size() == variants.size() + 1);

  ParameterSet reversed;
  reversed.set(parameter(mu_r, 0.2));
  reversed.set(parameter(mu_s, 0.123456789012345));
  reversed.parameters[0].stage = "another stage";  // bookkeeping, not an input of the run
  CHECK(make_run_key("rebound", config, reversed, o).hash == base.hash);
  CHECK(make_run_key("rebound", json{{"drop_height", 0.15}, {"orientations", 4}}, params(0.123456789012345, 0.2), o).hash ==
        base.hash);
  RunOptions with_vtk = o;
  with_vtk.vtk_dir = "/tmp/somewhere";
  CHECK(make_run_key("rebound", config, params(0.123456789012345, 0.2), with_vtk).hash == base.hash);

  CHECK(canonical_parameters(params(0.1, -0.0)) ==
        R"({"contact_model":"hertz-mindlin-jkr","parameters":{"seed-powder.rolling_friction":0,)"
        R"("seed-powder.static_friction":0.10000000000000001},"scaling_factor":1})");
  CHECK_THROWS_AS(make_run_key("rebound", config, params(std::nan(""), 0.2), o), InputError);
  RunOptions bad_profile = o;
  bad_profile.profile = "fast";
  CHECK_THROWS_AS(make_run_key("rebound", config, params(0.1, 0.2), bad_profile), InputError);
}

TEST_CASE("run store: a run stored by another build of demcal is not reused by this one") {
  const std::string& this_build = demcal::core::build_id();
  CHECK(this_build.rfind(std::string(demcal::version) + "+", 0) == 0);
  CHECK(this_build.size() > std::string(demcal::version).size() + 1);
  RunOptions o;
  o.seed = 5;
  const json config{{"noise", 0.5}};
  const auto ours = make_run_key("identity", config, params(0.7, 0.2), o);
  const auto older = make_run_key("identity", config, params(0.7, 0.2), o, "0.1.0+0123abc");
  CHECK(ours.build == this_build);
  CHECK(ours.hash != older.hash);
  CHECK(ours.text.rfind("demcal.run-key/2\n{\"build\":\"" + this_build + "\",", 0) == 0);
  CHECK_THROWS_AS(make_run_key("identity", config, params(0.7, 0.2), o, ""), InputError);

  TempStorePath tmp;
  RunStore store(tmp.path);
  Responses r;
  r.values.push_back({"y", 0.25, "rad"});
  REQUIRE(store.put(older, r, 1.0, "rank 1 on node7"));
  CHECK_FALSE(store.find(ours).has_value());  // a new build reruns instead of trusting an old result
  REQUIRE(store.find(older).has_value());
  const auto rows = store.rows();
  REQUIRE(rows.size() == 1);
  CHECK(rows[0].demcal_version == "0.1.0+0123abc");
  CHECK(rows[0].executed_by == "rank 1 on node7");
}

TEST_CASE("run store: a schema-1 store gains the executed_by column and keeps its rows") {
  TempStorePath tmp;
  const auto key = make_run_key("identity", json::object(), params(0.7, 0.2), RunOptions{});
  Responses r;
  r.values.push_back({"y", 0.25, "rad"});
  {
    RunStore store(tmp.path);
    store.put(key, r, 1.0);
  }
  // What demcal before schema 2 wrote.
  sql(tmp.path, "ALTER TABLE runs DROP COLUMN executed_by; UPDATE demcal_schema SET version = 1");
  RunStore reopened(tmp.path);
  CHECK(sql(tmp.path, "SELECT version FROM demcal_schema") == std::to_string(RunStore::schema_version));
  REQUIRE(reopened.find(key).has_value());
  CHECK(reopened.rows().at(0).executed_by.empty());
  const auto second = make_run_key("identity", json::object(), params(0.8, 0.2), RunOptions{});
  CHECK(reopened.put(second, r, 1.0, "rank 0 on here"));
  CHECK(reopened.rows().at(1).executed_by == "rank 0 on here");
}

TEST_CASE("run store: a file that is not a store, or has a newer schema, is an InputError naming the path") {
  auto expect_rejected = [](const std::string& path, const std::string& words) {
    try {
      RunStore store(path);
      FAIL("opened " << path);
    } catch (const InputError& e) {
      CHECK(e.field() == path);
      CHECK_MESSAGE(std::string(e.what()).find(words) != std::string::npos, e.what());
    }
  };
  {
    TempStorePath tmp;
    std::ofstream(tmp.path) << "run,value\n1,2\nthis is a CSV file, not an SQLite database, long enough to have a header\n";
    expect_rejected(tmp.path, "not an SQLite database");
  }
  {
    TempStorePath tmp;
    sql(tmp.path, "CREATE TABLE measurements (x REAL)");
    expect_rejected(tmp.path, "not a demcal run store");
    CHECK(sql(tmp.path, "PRAGMA journal_mode") == "delete");  // a foreign database is left as it was
  }
  {
    TempStorePath tmp;
    { RunStore store(tmp.path); }
    sql(tmp.path, fmt::format("UPDATE demcal_schema SET version = {}", RunStore::schema_version + 1));
    expect_rejected(tmp.path, "newer");
  }
  {
    TempStorePath tmp;
    { RunStore store(tmp.path); }
    sql(tmp.path, "DROP TABLE runs");
    expect_rejected(tmp.path, "not a demcal run store");
  }
  {
    TempStorePath tmp;
    std::ofstream{tmp.path};  // an empty file, as mkstemp leaves: becomes a new store
    RunStore store(tmp.path);
    CHECK(store.count() == 0);
  }
  CHECK_THROWS_AS(RunStore("/nonexistent-dir-demcal/x.db"), InputError);
}

TEST_CASE("run_all with an identity test computes each request once and a second run_all runs nothing") {
  TempStorePath tmp;
  RunStore store(tmp.path);
  auto batch = grid_batch(12);
  batch.push_back(batch[3]);  // the same run twice in one batch: run once
  std::atomic<int> calls{0};
  std::vector<RunProgress> seen;
  ExecutorOptions opt;
  opt.jobs = 2;
  opt.factory = counting_factory(calls);
  opt.progress = [&](const RunProgress& p) { seen.push_back(p); };

  const auto first = run_all(batch, store, opt);
  CHECK(calls == 12);
  CHECK(store.count() == 12);
  REQUIRE(first.size() == batch.size());
  const IdentityTest reference(identity_config());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    CAPTURE(i);
    CHECK(first[i].value("y") == reference.run(batch[i].params, batch[i].options).value("y"));
  }
  CHECK(text(first[12]) == text(first[3]));
  REQUIRE_FALSE(seen.empty());
  CHECK(seen.front().done == 0);
  CHECK(seen.back().done == 13);
  CHECK(seen.back().total == 13);
  CHECK(seen.back().cached == 0);
  for (std::size_t k = 1; k < seen.size(); ++k) CHECK(seen[k].done > seen[k - 1].done);

  seen.clear();
  const auto second = run_all(batch, store, opt);
  CHECK(calls == 12);  // nothing ran
  CHECK(store.count() == 12);
  REQUIRE(seen.size() == 1);
  CHECK(seen[0].done == 13);
  CHECK(seen[0].cached == 13);
  for (std::size_t i = 0; i < batch.size(); ++i) CHECK(text(second[i]) == text(first[i]));
}

TEST_CASE("run_all gives each worker threads_total / jobs OpenMP threads and leaves the caller's setting") {
  const int before = omp_get_max_threads();
  for (auto [jobs, total, expected] : {std::tuple{2, 4, 2}, std::tuple{3, 4, 1}, std::tuple{1, 3, 3}}) {
    CAPTURE(jobs);
    TempStorePath tmp;
    RunStore store(tmp.path);
    std::atomic<int> omp_seen{-1};
    ExecutorOptions opt;
    opt.jobs = jobs;
    opt.threads_total = total;
    opt.factory = [&](const std::string&, const json&) { return std::make_unique<SlowIdentity>(0, &omp_seen); };
    // One run per worker (the last one to finish is recorded; all see the same setting).
    run_all(grid_batch(static_cast<std::size_t>(jobs)), store, opt);
    CHECK(omp_seen / 1000 == expected);  // the ICV of the worker thread
    CHECK(omp_seen % 1000 == expected);  // the team a parallel region in the run actually got
  }
  CHECK(omp_get_max_threads() == before);
}

TEST_CASE("run_all rejects bad options and requests before running anything") {
  TempStorePath tmp;
  RunStore store(tmp.path);
  std::atomic<int> calls{0};
  ExecutorOptions opt;
  opt.factory = counting_factory(calls);
  for (int jobs : {0, -1, 257}) {
    opt.jobs = jobs;
    try {
      run_all(grid_batch(3), store, opt);
      FAIL("jobs = " << jobs << " accepted");
    } catch (const InputError& e) {
      CHECK(e.field() == "jobs");
    }
  }
  opt.jobs = 1;
  auto batch = grid_batch(3);
  batch[1].options.profile = "fastest";
  try {
    run_all(batch, store, opt);
    FAIL("a bad profile was accepted");
  } catch (const InputError& e) {
    CHECK(e.field() == "requests[1].profile");
  }
  CHECK(calls == 0);
  CHECK(store.count() == 0);
}

TEST_CASE("run_all reports a failing run with its test and seed after the finished runs are stored") {
  TempStorePath tmp;
  RunStore store(tmp.path);
  std::vector<RunRequest> batch = grid_batch(8);
  for (std::size_t i = 0; i < batch.size(); ++i) batch[i].options.seed = i + 1;
  std::atomic<int> calls{0};
  ExecutorOptions opt;
  opt.jobs = 1;  // in order: seeds 1-4 finish, seed 5 throws, 6-8 never start
  opt.factory = [&](const std::string&, const json&) -> std::unique_ptr<demcal::lab::VirtualTest> {
    ++calls;
    if (calls == 5) throw std::runtime_error("the solver diverged");
    return std::make_unique<SlowIdentity>(0, nullptr);
  };
  try {
    run_all(batch, store, opt);
    FAIL("the failure was swallowed");
  } catch (const RunError& e) {
    const std::string what = e.what();
    CHECK(e.index() == 4);
    CHECK_MESSAGE(what.find("test 'identity'") != std::string::npos, what);
    CHECK_MESSAGE(what.find("seed 5") != std::string::npos, what);
    CHECK_MESSAGE(what.find("the solver diverged") != std::string::npos, what);
  }
  CHECK(calls == 5);
  CHECK(store.count() == 4);

  // An InputError from a run keeps its field and gains the run's identity.
  batch[6].params.parameters.pop_back();  // the identity test's second factor is missing
  std::atomic<int> calls2{0};
  opt.factory = counting_factory(calls2);
  try {
    run_all(batch, store, opt);
    FAIL("the missing factor was not reported");
  } catch (const InputError& e) {
    CHECK(e.field().find(mu_r) != std::string::npos);
    CHECK_MESSAGE(std::string(e.what()).find("seed 7") != std::string::npos, e.what());
  }
  CHECK(calls2 == 3);  // seeds 5, 6 and the failing 7; 1-4 came from the store
  CHECK(store.count() == 6);
}

TEST_CASE("kill-and-resume: a batch killed with SIGKILL resumes without rerunning a stored run") {
  constexpr std::size_t n = 40;
  const auto batch = grid_batch(n);
  TempStorePath tmp;
  { RunStore create(tmp.path); }  // created before the fork; no connection crosses it

  std::fflush(nullptr);  // nothing buffered is written twice
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    int rc = 0;
    try {
      RunStore store(tmp.path);
      std::atomic<int> calls{0};
      ExecutorOptions opt;
      opt.jobs = 2;
      opt.factory = counting_factory(calls, 20);
      run_all(batch, store, opt);
    } catch (...) {
      rc = 3;
    }
    _exit(rc);  // never back into the test runner
  }

  RunStore watcher(tmp.path, RunStore::Access::read);  // the child holds the write lock
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  bool child_exited = false;
  while (watcher.count() < 5 && std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(child, &status, WNOHANG) == child) {
      child_exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (!child_exited) {
    REQUIRE(kill(child, SIGKILL) == 0);
    int status = 0;
    REQUIRE(waitpid(child, &status, 0) == child);
    CHECK(WIFSIGNALED(status));
    CHECK(WTERMSIG(status) == SIGKILL);
  }
  REQUIRE_FALSE(child_exited);  // the child must die by the kill, mid-batch
  RunStore store(tmp.path);  // its lock died with it
  const std::size_t stored_by_child = store.count();
  CHECK(stored_by_child >= 5);
  REQUIRE(stored_by_child < n);
  CHECK(sql(tmp.path, "PRAGMA integrity_check") == "ok");

  std::atomic<int> calls{0};
  ExecutorOptions opt;
  opt.jobs = 2;
  opt.factory = counting_factory(calls);
  const auto resumed = run_all(batch, store, opt);
  CHECK(static_cast<std::size_t>(calls) == n - stored_by_child);
  CHECK(store.count() == n);
  std::set<std::string> keys;
  for (const auto& row : store.rows()) keys.insert(row.key);
  CHECK(keys.size() == n);
  for (const auto& r : batch) CHECK(keys.count(make_run_key(r.test, r.config, r.params, r.options).hash) == 1);

  TempStorePath fresh_path;
  RunStore fresh(fresh_path.path);
  std::atomic<int> fresh_calls{0};
  opt.factory = counting_factory(fresh_calls);
  const auto uninterrupted = run_all(batch, fresh, opt);
  CHECK(fresh_calls == static_cast<int>(n));
  for (std::size_t i = 0; i < n; ++i) {
    CAPTURE(i);
    CHECK(text(resumed[i]) == text(uninterrupted[i]));
  }
}

TEST_CASE("run store: a second writer is refused at once and told who holds the store; a reader is not; the lock dies with its holder") {
  const auto dir = test_support::fresh_dir("store_lock");
  fs::create_directories(dir);
  const std::string path = (dir / "runs.db").string();
  {
    RunStore first(path);
    try {
      RunStore second(path);
      FAIL("expected an InputError");
    } catch (const InputError& e) {
      CHECK(e.field() == path);
      CHECK(std::string(e.what()).find(fmt::format("is in use by demcal process {} on ", ::getpid())) != std::string::npos);
      CHECK(std::string(e.what()).find("another --out or --store") != std::string::npos);
    }
    RunStore reader(path, RunStore::Access::read);
    CHECK(reader.count() == 0);
  }
  RunStore again(path);  // the first closed: free
  CHECK(again.count() == 0);
  // A holder killed with SIGKILL leaves its lock file, not its lock. The child says through a pipe
  // when it holds the store (a probe open would take the lock itself).
  const std::string other = (dir / "killed.db").string();
  int ready[2];
  REQUIRE(::pipe(ready) == 0);
  std::fflush(nullptr);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::close(ready[0]);
    try {
      RunStore held(other);
      const char byte = 1;
      if (::write(ready[1], &byte, 1) != 1) ::_exit(2);
      ::pause();
    } catch (...) {
      ::_exit(3);
    }
    ::_exit(0);
  }
  ::close(ready[1]);
  char byte = 0;
  REQUIRE(::read(ready[0], &byte, 1) == 1);
  ::close(ready[0]);
  const std::string held_by = fmt::format("is in use by demcal process {} on ", child);
  CHECK_THROWS_WITH_AS(RunStore{other}, doctest::Contains(held_by.c_str()), InputError);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  CHECK(fs::exists(other + ".lock"));
  CHECK_NOTHROW(RunStore{other});
  CHECK_THROWS_AS(RunStore((dir / "absent.db").string(), RunStore::Access::read), InputError);  // a reader creates nothing
  fs::remove_all(dir);
}
