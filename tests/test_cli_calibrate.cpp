// demcal calibrate end to end on the DEM (the rebound test at its smallest useful size): the chain
// runs, exports a set that names its provenance, and a campaign killed with SIGKILL mid-stage resumes
// without losing or repeating a run and ends with the uninterrupted campaign's result.
#include <doctest/doctest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "demcal/calib/run_store.hpp"
#include "demcal/core/parameter_set.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path temp_dir() {
  std::random_device rd;
  const fs::path d = fs::temp_directory_path() / ("demcal-calibrate-" + std::to_string(getpid()) + "-" + std::to_string(rd()));
  fs::create_directories(d);
  return d;
}

// Rebound from 50 mm, 2 orientations a run: about a second a run on this machine.
json small_dem_campaign() {
  return {{"schema", "demcal.campaign/1"},
          {"name", "small-dem"},
          {"seed", 3},
          {"fixed", {{"seed.density", 1279}, {"seed.poisson_ratio", 0.3}, {"seed.shear_modulus", 1.25e7},
                     {"powder.density", 1833}, {"powder.poisson_ratio", 0.296}, {"powder.shear_modulus", 3e7},
                     {"seed-powder.static_friction", 0.78}, {"seed-powder.rolling_friction", 0.25}}},
          {"tests", {{"rebound", {{"drop_height", 0.05}, {"orientations_quick", 2}}}}},
          {"single_factor", {{{"test", "rebound"}, {"parameter", "seed-powder.restitution"},
                              {"values", {0.2, 0.35, 0.5, 0.65}}, {"form", "quadratic"},
                              {"measured", {{"value", 3.0}, {"unit", "mm"}}}}}},
          {"verification", {{"replicates", 3}}}};
}

int run_cli(const std::string& args) {
  const int status = std::system((std::string(DEMCAL_CLI) + " " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::size_t stored_runs(const fs::path& db) {
  if (!fs::exists(db)) return 0;
  try {
    return demcal::calib::RunStore(db.string(), demcal::calib::RunStore::Access::read).count();
  } catch (const std::exception&) {
    return 0;  // the other process is still creating the store
  }
}

}  // namespace

TEST_CASE("calibrate on the DEM: a campaign killed with SIGKILL resumes to the uninterrupted result") {
  const fs::path dir = temp_dir();
  const fs::path config = dir / "campaign.json";
  std::ofstream(config) << small_dem_campaign().dump(2);
  constexpr std::size_t total_runs = 4 + 3;

  REQUIRE(run_cli("calibrate " + config.string() + " --out " + (dir / "whole").string() + " -q --no-plots") == 0);
  const auto whole = demcal::core::read_parameter_set((dir / "whole" / "parameters.json").string());
  const double e = whole.get("seed-powder.restitution").value;
  MESSAGE("calibrated seed-powder restitution for a 3 mm rebound from 50 mm: ", e);
  CHECK(e > 0.2);
  CHECK(e < 0.65);
  CHECK(whole.get("seed-powder.restitution").source == "calibrated");
  CHECK(whole.provenance.config_hash.rfind("fnv1a64:", 0) == 0);
  CHECK(stored_runs(dir / "whole" / "runs.db") == total_runs);

  // Kill a second campaign once part of the sweep is stored.
  const fs::path out = dir / "killed";
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    execl(DEMCAL_CLI, DEMCAL_CLI, "calibrate", config.c_str(), "--out", out.c_str(), "-q", "--no-plots", static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (stored_runs(out / "runs.db") < 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  CHECK(WIFSIGNALED(status));
  const std::size_t before = stored_runs(out / "runs.db");
  MESSAGE("killed with ", before, " of ", total_runs, " runs stored");
  CHECK(before >= 2);
  CHECK(before < total_runs);
  CHECK(!fs::exists(out / "parameters.json"));

  REQUIRE(run_cli("calibrate " + config.string() + " --out " + out.string() + " -q --no-plots") == 0);
  CHECK(stored_runs(out / "runs.db") == total_runs);  // each run once: nothing lost, nothing repeated
  const auto resumed = demcal::core::read_parameter_set((out / "parameters.json").string());
  CHECK(resumed.get("seed-powder.restitution").value == e);
  CHECK(resumed.provenance.notes == whole.provenance.notes);  // same verification mean, sd and error
  fs::remove_all(dir);
}
