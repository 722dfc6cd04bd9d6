// `mpirun -np 2 demcal calibrate` on one machine: the same calibrated set as a serial run, each run stored
// once, rank 1 executing some; a resumed MPI campaign runs nothing; bad input ends the job with the serial
// run's clear error and a non-zero exit instead of hanging (every command runs under `timeout`).
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "demcal/calib/run_store.hpp"
#include "demcal/core/parameter_set.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using test_support::CliResult;

namespace {

const std::string identity_config = DEMCAL_SOURCE_DIR "/data/campaigns/identity.json";

// `demcal <args>` on `ranks` MPI ranks. CI runs as root, which OpenMPI refuses unless told; a CI machine
// may have fewer cores than ranks. The variables are OpenMPI's and harmless to other launchers.
CliResult mpirun(int ranks, const std::string& args) {
  return test_support::run_command(fmt::format(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 "
      "timeout 120 {} {} {} {} {}",
      DEMCAL_MPIEXEC, DEMCAL_MPIEXEC_NUMPROC_FLAG, ranks, DEMCAL_CLI, args));
}

CliResult timed_cli(const std::string& args) { return test_support::run_command("timeout 120 " DEMCAL_CLI " " + args); }

std::map<std::string, double> values(const fs::path& parameters_json) {
  std::map<std::string, double> out;
  for (const auto& p : demcal::core::read_parameter_set(parameters_json.string()).parameters) out[p.name] = p.value;
  return out;
}

json read_json(const fs::path& p) { return json::parse(test_support::slurp(p)); }

}  // namespace

TEST_CASE("calibrate under mpirun -np 2: the serial result, each run stored once, rank 1 runs some, a rerun resumes") {
  const fs::path dir = test_support::fresh_dir("cli_mpi");
  const CliResult serial = timed_cli("calibrate " + identity_config + " --out " + (dir / "serial").string() + " -q --no-plots");
  REQUIRE_MESSAGE(serial.code == 0, serial.output);
  const CliResult distributed = mpirun(2, "calibrate " + identity_config + " --out " + (dir / "mpi").string() + " -q --no-plots");
  REQUIRE_MESSAGE(distributed.code == 0, distributed.output);

  const auto expected = values(dir / "serial" / "parameters.json");
  CHECK(values(dir / "mpi" / "parameters.json") == expected);  // exact: the runs and the fits are the same

  // Readers: the resume below takes the store's write lock while these stay open.
  demcal::calib::RunStore serial_store((dir / "serial" / "runs.db").string(), demcal::calib::RunStore::Access::read);
  demcal::calib::RunStore mpi_store((dir / "mpi" / "runs.db").string(), demcal::calib::RunStore::Access::read);
  std::set<std::string> serial_keys, mpi_keys;
  for (const auto& r : serial_store.rows()) serial_keys.insert(r.key);
  std::map<std::string, std::size_t> by_place;
  for (const auto& r : mpi_store.rows()) {
    mpi_keys.insert(r.key);
    ++by_place[r.executed_by.substr(0, r.executed_by.find(" on "))];
  }
  CHECK(mpi_store.count() == serial_store.count());  // each run exactly once
  CHECK(mpi_keys == serial_keys);
  CHECK(by_place.size() == 2);
  CHECK(by_place["rank 1"] > 0);
  CHECK(by_place["rank 0"] + by_place["rank 1"] == mpi_store.count());

  const json execution = read_json(dir / "mpi" / "summary.json").at("execution");
  CHECK(execution.at("mpi_ranks") == 2);
  CHECK(execution.at("ranks").at(1).at("runs_executed").get<std::size_t>() == by_place["rank 1"]);
  const json serial_execution = read_json(dir / "serial" / "summary.json").at("execution");
  CHECK(serial_execution.at("mpi_ranks") == 1);
  CHECK(execution.at("build") == serial_execution.at("build"));
  CHECK(mpi_store.rows().front().demcal_version == execution.at("build").get<std::string>());
  CHECK(test_support::slurp(dir / "mpi" / "report.md").find("on 2 MPI ranks") != std::string::npos);

  // Resumed under MPI: every run comes from rank 0's store, none is executed again.
  const CliResult resumed = mpirun(2, "calibrate " + identity_config + " --out " + (dir / "mpi").string() + " -q --no-plots");
  REQUIRE_MESSAGE(resumed.code == 0, resumed.output);
  CHECK(values(dir / "mpi" / "parameters.json") == expected);
  CHECK(mpi_store.count() == serial_store.count());
  // The summary is kept in a variable: a range-for over .at() of a temporary reads freed memory.
  const auto resumed_summary = read_json(dir / "mpi" / "summary.json");
  for (const auto& r : resumed_summary.at("execution").at("ranks")) CHECK(r.at("runs_executed") == 0);
  fs::remove_all(dir);
}

TEST_CASE("calibrate under mpirun -np 2: bad input ends the job with the serial run's error, once, exit 2") {
  const fs::path dir = test_support::fresh_dir("cli_mpi_bad");
  fs::create_directories(dir);
  json config = read_json(identity_config);

  SUBCASE("a config value out of range, found before any run") {
    config["screening"]["alpha"] = 1.5;
  }
  SUBCASE("a run that fails on whichever rank runs it: a response that overflows to infinity") {
    config["identity_tests"]["rebound"]["intercept"] = 1.7e308;
    config["identity_tests"]["rebound"]["linear"] = {1e308};
  }
  std::ofstream(dir / "bad.json") << config.dump(2);
  const std::string args = "calibrate " + (dir / "bad.json").string() + " --out " + (dir / "out").string() + " -q --no-plots";
  const CliResult serial = timed_cli(args);
  const CliResult distributed = mpirun(2, args);
  CHECK(serial.code == 2);
  CHECK(distributed.code != 0);
  CHECK(distributed.code != 124);  // `timeout`: the job hung
  const std::string error_line = serial.output.substr(0, serial.output.find(" (run "));  // the run index may differ
  MESSAGE("serial: ", serial.output);
  MESSAGE("mpirun: ", distributed.output);
  REQUIRE(error_line.rfind("demcal: error: ", 0) == 0);
  CHECK(distributed.output.find(error_line) != std::string::npos);
  CHECK(test_support::count(distributed.output, "demcal: error:") == 1);  // rank 0 reports; the others stay quiet
  fs::remove_all(dir);
}
