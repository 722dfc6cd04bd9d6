// Runs as JSON messages (what MPI ranks exchange) and run_all's remote workers, without MPI: a remote
// worker here is an in-process round trip through the message text, as rank 0 and a worker rank do it.
#include <doctest/doctest.h>

#include <atomic>
#include <cstdio>
#include <fmt/format.h>
#include <random>
#include <set>
#include <string>
#include <unistd.h>

#include "demcal/calib/campaign.hpp"
#include "demcal/calib/run_messages.hpp"
#include "demcal/calib/run_store.hpp"
#include "demcal/core/error.hpp"

using namespace demcal;
using nlohmann::json;

namespace {

calib::CampaignConfig identity_campaign() { return calib::read_campaign(DEMCAL_SOURCE_DIR "/data/campaigns/identity.json"); }

// A remote worker that sends each request through message text to `factory`, as a worker rank would.
calib::RemoteWorker message_worker(const std::string& name, const calib::TestFactory& factory, std::atomic<int>& runs) {
  return {name, [factory, &runs](const calib::RunRequest& r) {
            const json request = json::parse(calib::request_to_json(r).dump());
            const json reply = json::parse(calib::serve_request(factory, request).dump());
            ++runs;
            return calib::outcome_from_reply(reply);
          }};
}

struct TempStore {
  std::string path = fmt::format("/tmp/demcal-test-messages-{}-{:08x}.db", getpid(), std::random_device{}());
  ~TempStore() {
    for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  }
};

}  // namespace

TEST_CASE("run messages: a campaign's requests survive the JSON round trip exactly") {
  const auto config = identity_campaign();
  std::vector<calib::RunRequest> seen;
  const calib::BatchRunner record = [&](const std::vector<calib::RunRequest>& batch) {
    seen.insert(seen.end(), batch.begin(), batch.end());
    return calib::run_plainly(batch, calib::campaign_test_factory(config));
  };
  (void)calib::run_campaign(config, record);
  REQUIRE(seen.size() > 20);
  for (const auto& r : seen) {
    const calib::RunRequest back = calib::request_from_json(json::parse(calib::request_to_json(r).dump()));
    CHECK(calib::make_run_key(back.test, back.config, back.params, back.options).text ==
          calib::make_run_key(r.test, r.config, r.params, r.options).text);
  }

  json bad = calib::request_to_json(seen.front());
  bad["options"]["seed"] = -1;
  CHECK_THROWS_WITH_AS(calib::request_from_json(bad), doctest::Contains("request.run_options.seed"), core::InputError);
  bad = calib::request_to_json(seen.front());
  bad["priority"] = 1;
  CHECK_THROWS_WITH_AS(calib::request_from_json(bad), doctest::Contains("request.priority"), core::InputError);
}

TEST_CASE("run messages: an InputError comes back as the same InputError, anything else as its message") {
  const json input = calib::error_to_json(std::make_exception_ptr(core::InputError("parameters[2].value", "must be in [0, 1]")));
  try {
    calib::throw_error_json(json::parse(input.dump()));
    FAIL("no exception");
  } catch (const core::InputError& e) {
    CHECK(e.field() == "parameters[2].value");
    CHECK(e.problem() == "must be in [0, 1]");
  }
  const json other = calib::error_to_json(std::make_exception_ptr(std::runtime_error("overlap beyond 5 % of the radius")));
  CHECK_THROWS_WITH_AS(calib::throw_error_json(other), "overlap beyond 5 % of the radius", std::runtime_error);

  // A request for a test the factory does not know fails on the worker and is an error reply, not a crash.
  calib::RunRequest r;
  r.test = "no-such-test";
  const json reply = calib::serve_request({}, calib::request_to_json(r));
  REQUIRE(reply.contains("error"));
  CHECK_THROWS_AS(calib::outcome_from_reply(reply), core::InputError);
  CHECK_THROWS_AS(calib::outcome_from_reply(json{{"responses", 1}}), core::InputError);
}

TEST_CASE("run_all with remote workers: same results as a serial campaign, each run stored once with where it ran") {
  const auto config = identity_campaign();
  const auto factory = calib::campaign_test_factory(config);
  const auto serial = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& b) { return calib::run_plainly(b, factory); });

  TempStore tmp;
  calib::RunStore store(tmp.path);
  std::atomic<int> remote_runs{0};
  calib::ExecutorOptions eo;
  eo.factory = factory;
  eo.local_name = "rank 0 on here";
  eo.remote = {message_worker("rank 1 on there", factory, remote_runs), message_worker("rank 2 on there", factory, remote_runs)};
  std::set<std::string> distinct_runs;
  const auto distributed = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& b) {
    for (const auto& r : b) distinct_runs.insert(calib::make_run_key(r.test, r.config, r.params, r.options).hash);
    return calib::run_all(b, store, eo);
  });
  for (const auto& p : serial.parameters.parameters) CHECK(distributed.parameters.get(p.name).value == p.value);
  CHECK(distributed.verification_mean == serial.verification_mean);

  const auto rows = store.rows();
  CHECK(rows.size() == distinct_runs.size());  // a repeated request (same key) is one run
  std::size_t remote_rows = 0;
  for (const auto& row : rows) {
    CHECK((row.executed_by == "rank 0 on here" || row.executed_by == "rank 1 on there" || row.executed_by == "rank 2 on there"));
    remote_rows += row.executed_by != "rank 0 on here";
  }
  CHECK(remote_rows == static_cast<std::size_t>(remote_runs.load()));
  CHECK(remote_runs.load() > 0);
}

TEST_CASE("threads per process: OMP_NUM_THREADS wins, else the node's share within the affinity mask") {
  CHECK(calib::threads_per_process(3, 1, 8, 4) == 3);   // requested
  CHECK(calib::threads_per_process(0, 8, 8, 4) == 2);   // unbound: 8 cores / 4 ranks
  CHECK(calib::threads_per_process(0, 1, 2, 2) == 1);   // bound to one core
  CHECK(calib::threads_per_process(0, 4, 32, 2) == 4);  // Slurm --cpus-per-task=4 on a 32-core node
  CHECK(calib::threads_per_process(0, 2, 2, 4) == 1);   // oversubscribed: never 0
}
