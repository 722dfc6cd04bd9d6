// The adaptive campaign stage on identity tests (known polynomials with known noise): it finds the
// point that reproduces the measured value, stops by its interval rule, resumes a killed run without
// losing or repeating a run, and refuses bad configs naming the field.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <map>
#include <numbers>
#include <stdexcept>

#include "campaign_fixture.hpp"
#include "demcal/calib/campaign.hpp"
#include "demcal/calib/run_store.hpp"
#include "demcal/core/error.hpp"

using namespace demcal;
using nlohmann::json;

namespace {

constexpr double deg = std::numbers::pi / 180;

// Repose angle θ = 20° + 40°·μr + 50°·γ + 100°·(γ − 0.2)² with noise `noise_deg`, both factors calibrated
// to 41.69°: a curved contour, so the calibrated point is the solution nearest the box's centre.
json adaptive_campaign(double noise_deg, int budget, double width) {
  const std::vector<std::string> factors{"powder-powder.rolling_friction", "powder-powder.surface_energy"};
  return {
      {"schema", "demcal.campaign/1"},
      {"name", "adaptive"},
      {"seed", 3},
      {"jobs", 2},
      {"fixed", json::object()},
      {"identity_tests",
       {{"repose", {{"factors", factors}, {"response", "repose_angle"}, {"unit", "rad"},
                    {"intercept", 24 * deg}, {"linear", {40 * deg, 10 * deg}}, {"quadratic", {0, 100 * deg}},
                    {"noise_sd", noise_deg * deg}}}}},
      {"adaptive", {{"test", "repose"},
                    {"factors", {{{"name", factors[0]}, {"low", 0.25}, {"high", 0.45}}, {{"name", factors[1]}, {"low", 0.1}, {"high", 0.3}}}},
                    {"measured", {{"value", 41.69}, {"unit", "deg"}, {"spread", 0.79}}},
                    {"budget", budget}, {"width", width}}},
      {"verification", {{"replicates", 3}}},
  };
}

double true_angle(const core::ParameterSet& p) {
  const double c = p.get("powder-powder.rolling_friction").value, g = p.get("powder-powder.surface_energy").value;
  return 20 + 40 * c + 50 * g + 100 * (g - 0.2) * (g - 0.2);
}

using test_support::expect_field;

}  // namespace

TEST_CASE("adaptive stage: a noise-free polynomial is calibrated to the measured value and the stage stops by its width") {
  const auto config = calib::campaign_from_json(adaptive_campaign(0, 30, 0.02));
  std::size_t runs = 0;
  const calib::BatchRunner counting = [&](const std::vector<calib::RunRequest>& r) {
    runs += r.size();
    return calib::run_plainly(r, calib::campaign_test_factory(config));
  };
  const auto result = calib::run_campaign(config, counting);
  const json& a = result.summary["adaptive"];
  MESSAGE(a["stop"].get<std::string>(), "; ", a["runs"].size(), " runs; true angle at the calibrated point ", true_angle(result.parameters));
  CHECK(true_angle(result.parameters) == doctest::Approx(41.69).epsilon(0.002));
  CHECK(a["stop"].get<std::string>().find("within 0.02") != std::string::npos);
  CHECK(a["runs"].size() < 30);
  CHECK(runs == a["runs"].size() + 3);  // the stage's runs and the verification's
  CHECK(result.verification_error < 0.002);
  // The calibrated values are this stage's, not a range centre left in place.
  CHECK(result.parameters.get("powder-powder.rolling_friction").stage == "adaptive Gaussian-process inversion");
}

TEST_CASE("adaptive stage: with noise, the calibrated point reproduces the target within the noise, and the budget bounds the runs") {
  const auto config = calib::campaign_from_json(adaptive_campaign(1.0, 24, 0.01));
  const auto result = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& r) {
    return calib::run_plainly(r, calib::campaign_test_factory(config));
  });
  const json& a = result.summary["adaptive"];
  MESSAGE(a["stop"].get<std::string>(), "; noise sd estimated ", a["hyperparameters"]["noise_sd"].get<double>(), " deg; true angle ",
          true_angle(result.parameters));
  CHECK(a["runs"].size() == 24);
  CHECK(a["stop"].get<std::string>().find("budget") != std::string::npos);
  // 24 runs of sd 1°: the surrogate's error at x̂ is a fraction of a degree.
  CHECK(std::abs(true_angle(result.parameters) - 41.69) < 1.0);
  const double noise = a["hyperparameters"]["noise_sd"].get<double>();
  CHECK(noise > 0.4);
  CHECK(noise < 2.0);

  // A stated noise is the surrogate's, not estimated.
  json j = adaptive_campaign(1.0, 24, 0.01);
  j["adaptive"]["noise_sd"] = 1.25;
  const auto stated = calib::campaign_from_json(j);
  const auto r2 = calib::run_campaign(stated, [&](const std::vector<calib::RunRequest>& r) {
    return calib::run_plainly(r, calib::campaign_test_factory(stated));
  });
  CHECK(r2.summary["adaptive"]["hyperparameters"]["noise_sd"].get<double>() == doctest::Approx(1.25));
}

TEST_CASE("adaptive stage: a campaign killed mid-stage resumes from the store, each run made once, to the uninterrupted result") {
  const auto config = calib::campaign_from_json(adaptive_campaign(0.5, 16, 0.001));
  std::map<std::string, lab::Responses> store;
  std::map<std::string, int> made;
  int batches_left = -1;  // < 0: no kill
  const calib::BatchRunner stored = [&](const std::vector<calib::RunRequest>& reqs) {
    if (batches_left == 0) throw std::runtime_error("killed");
    if (batches_left > 0) --batches_left;
    std::vector<lab::Responses> out;
    for (const auto& r : reqs) {
      const std::string key = calib::make_run_key(r.test, r.config, r.params, r.options).hash;
      if (!store.count(key)) {
        store[key] = calib::run_plainly({r}, calib::campaign_test_factory(config)).front();
        ++made[key];
      }
      out.push_back(store.at(key));
    }
    return out;
  };
  batches_left = 3;  // the initial batch and two rounds, then the kill
  CHECK_THROWS_WITH(calib::run_campaign(config, stored), "killed");
  const std::size_t before = store.size();
  batches_left = -1;
  const auto resumed = calib::run_campaign(config, stored);
  MESSAGE(before, " runs stored when killed, ", store.size(), " in all");
  CHECK(before == 6 + 3 + 2 + 2);  // Latin hypercube, centre runs, two rounds of jobs = 2
  for (const auto& [key, n] : made) CHECK(n == 1);
  CHECK(store.size() == resumed.summary["adaptive"]["runs"].size() + 3);

  const auto whole = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& r) {
    return calib::run_plainly(r, calib::campaign_test_factory(config));
  });
  CHECK(resumed.summary["adaptive"] == whole.summary["adaptive"]);
  CHECK(resumed.verification_mean == whole.verification_mean);
}

TEST_CASE("adaptive stage config: errors name the field before any run") {
  json j = adaptive_campaign(0, 30, 0.1);
  j["adaptive"]["budget"] = 8;  // below 2k + 2 = 6 initial runs and 3 at the centre
  expect_field(j, "adaptive.budget");
  j = adaptive_campaign(0, 30, 0.1);
  j["adaptive"]["width"] = 0;
  expect_field(j, "adaptive.width");
  j = adaptive_campaign(0, 30, 0.1);
  j["adaptive"]["initial_runs"] = 40;  // more than the budget
  expect_field(j, "adaptive.initial_runs");
  j = adaptive_campaign(0, 30, 0.1);
  j["adaptive"]["noise_sd"] = -1;
  expect_field(j, "adaptive.noise_sd");
  j = adaptive_campaign(0, 30, 0.1);
  j["adaptive"]["batchsize"] = 2;
  expect_field(j, "adaptive.batchsize");
  j = adaptive_campaign(0, 30, 0.1);
  j["screening"] = {{"test", "repose"}, {"factors", j["adaptive"]["factors"]}, {"measured", j["adaptive"]["measured"]}};
  expect_field(j, "adaptive");
  j["screening"]["enabled"] = false;
  CHECK_NOTHROW((void)calib::campaign_from_json(j));
}
