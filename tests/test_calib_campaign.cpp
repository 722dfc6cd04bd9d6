#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <fmt/format.h>
#include <numbers>
#include <map>
#include <set>

#include "campaign_fixture.hpp"
#include "demcal/calib/campaign.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/stats/power.hpp"
#include <unistd.h>

using namespace demcal;
using nlohmann::json;

namespace {

constexpr double deg = std::numbers::pi / 180;

// The chain on known polynomials (identity tests): rebound y = 1 mm + 30 mm·e; repose angle
// θ = 20° − 10°·μs + 40°·μr + 50°·γ + 100°·(γ − 0.2)² (natural units), other powder factors inert.
json identity_campaign() {
  const std::vector<std::string> powder{"powder-powder.restitution", "powder-powder.static_friction",
                                        "powder-powder.rolling_friction", "powder-steel.restitution",
                                        "powder-steel.static_friction", "powder-steel.rolling_friction",
                                        "powder-powder.surface_energy"};
  json factors = json::array();
  const double lows[] = {0.05, 0.7, 0.25, 0.05, 0.62, 0.19, 0.1}, highs[] = {0.25, 0.9, 0.45, 0.25, 0.82, 0.39, 0.3};
  for (int k = 0; k < 7; ++k) factors.push_back({{"name", powder[k]}, {"low", lows[k]}, {"high", highs[k]}});
  return {
      {"schema", "demcal.campaign/1"},
      {"name", "identity chain"},
      {"seed", 7},
      {"fixed", {{"seed.density", 1279}}},
      {"identity_tests",
       {{"rebound", {{"factors", {"seed-powder.restitution"}}, {"response", "rebound_height"}, {"unit", "m"},
                     {"intercept", 0.001}, {"linear", {0.03}}, {"noise_sd", 0.0}}},
        {"repose", {{"factors", powder}, {"response", "repose_angle"}, {"unit", "rad"},
                    // 100°·(γ − 0.2)² = 100γ² − 40γ + 4 degrees: the intercept and linear γ term absorb the rest.
                    {"intercept", 24 * deg}, {"linear", {0, -10 * deg, 40 * deg, 0, 0, 0, 10 * deg}},
                    {"quadratic", {0, 0, 0, 0, 0, 0, 100 * deg}}, {"noise_sd", 0.1 * deg}}}}},
      {"single_factor", {{{"test", "rebound"}, {"parameter", "seed-powder.restitution"},
                          {"values", {0.10, 0.15, 0.20, 0.25, 0.30, 0.35}}, {"form", "quadratic"},
                          {"measured", {{"value", 8.01}, {"unit", "mm"}}}}}},
      {"screening", {{"test", "repose"}, {"factors", factors}, {"runs", 12}, {"center_points", 1},
                     {"measured", {{"value", 41.69}, {"unit", "deg"}, {"spread", 0.79}}}}},
      {"steepest_ascent", {{"steps", 5}, {"step", 0.4}}},
      {"box_behnken", {{"half_width", 0.4}, {"center_points", 5}}},
      {"verification", {{"replicates", 5}}},
  };
}

double value_of(const core::ParameterSet& s, const std::string& name) { return s.get(name).value; }

// Relative closeness: doctest's Approx adds its scale (1) to the tolerance, which makes it absolute
// for values far below 1 such as these uncertainties.
doctest::Approx relative(double value, double tolerance) { return doctest::Approx(value).epsilon(tolerance).scale(0); }

using test_support::expect_field;

}  // namespace

TEST_CASE("campaign chain on identity tests: sweep, screening, ascent, Box-Behnken, inversion, verification") {
  const auto config = calib::campaign_from_json(identity_campaign());
  std::size_t runs = 0;
  const calib::BatchRunner counting = [&](const std::vector<calib::RunRequest>& r) {
    runs += r.size();
    return calib::run_plainly(r, calib::campaign_test_factory(config));
  };
  const auto result = calib::run_campaign(config, counting);
  // Stage 1: 8.01 mm = 1 mm + 30 mm·e.
  CHECK(value_of(result.parameters, "seed-powder.restitution") == doctest::Approx((8.01 - 1) / 30).epsilon(1e-6));
  // Stage 2: the three active factors, in order of |effect|: γ (10° quadratic-free part over the range)... all found.
  const auto& sig = result.summary["screening"]["significant"];
  std::set<std::string> found;
  for (const auto& s : sig) found.insert(s.get<std::string>());
  MESSAGE("significant: ", sig.dump(), "; ", runs, " runs");
  CHECK(found == std::set<std::string>{"powder-powder.static_friction", "powder-powder.rolling_friction",
                                       "powder-powder.surface_energy"});
  // Stage 5: the calibrated point reproduces 41.69° on the true polynomial.
  const double b = value_of(result.parameters, "powder-powder.static_friction");
  const double c = value_of(result.parameters, "powder-powder.rolling_friction");
  const double g = value_of(result.parameters, "powder-powder.surface_energy");
  const double truth = 20 - 10 * b + 40 * c + 50 * g + 100 * (g - 0.2) * (g - 0.2);
  MESSAGE(fmt::format("calibrated mu_s {:.4f}, mu_r {:.4f}, gamma {:.4f}: true angle {:.3f} deg; verification {:.3f} +- {:.3f} deg ({:.2f} %)",
                      b, c, g, truth, result.verification_mean, result.verification_sd, 100 * result.verification_error));
  CHECK(truth == doctest::Approx(41.69).epsilon(0.005));
  CHECK(result.verification_error < 0.01);
  // Insignificant factors sit at the centres of their ranges.
  CHECK(value_of(result.parameters, "powder-steel.static_friction") == doctest::Approx(0.72));
  // Provenance: the config hash and the seeds of every run.
  CHECK(result.parameters.provenance.config_hash.rfind("fnv1a64:", 0) == 0);
  CHECK(!result.parameters.provenance.seeds.empty());
  CHECK(result.parameters.get("powder-powder.surface_energy").source == "calibrated");
  // 6 sweep + 13 PB + the path's steps + 17 BBD + 5 verification runs.
  const auto path_runs = result.summary["ascent"]["steps_run"].get<std::size_t>();
  CHECK(path_runs <= 6);
  CHECK(runs == 6 + 13 + path_runs + 17 + 5);
  // The report says which runs share seeds: the PB design's 13 runs (one centre point) and the path's six
  // distinct steps all take the config's seed; the BBD's five centre runs take seed, seed+1, ..., seed+4.
  std::map<std::string, std::string> seeds;
  for (const auto& s : result.report.sections)
    for (const auto& n : s.notes)
      if (n.rfind("Seeds:", 0) == 0) seeds[s.title] = n;
  for (const auto& [title, note] : seeds) MESSAGE(title, ": ", note);
  const auto s0 = config.seed;
  CHECK(seeds["Plackett-Burman screening"].find(fmt::format("all 13 runs use seed {}", s0)) != std::string::npos);
  CHECK(seeds["Steepest ascent"].find(fmt::format("all {} runs use seed {}", path_runs, s0)) != std::string::npos);
  CHECK(seeds["Response surface (box_behnken)"].find(fmt::format("the next seed each time ({}..{})", s0 + 1, s0 + 4)) !=
        std::string::npos);
}

TEST_CASE("the exported parameter set, read back from its file, reproduces the verification runs") {
  const auto config = calib::campaign_from_json(identity_campaign());
  const auto factory = calib::campaign_test_factory(config);
  const calib::BatchRunner plain = [&](const std::vector<calib::RunRequest>& r) { return calib::run_plainly(r, factory); };
  const auto result = calib::run_campaign(config, plain);
  const auto path = std::filesystem::temp_directory_path() / fmt::format("demcal_test_export_{}.json", ::getpid());
  core::write_parameter_set(result.parameters, path.string());
  const core::ParameterSet back = core::read_parameter_set(path.string());
  std::filesystem::remove(path);
  // The verification as a user would repeat it: the screening test at the verification seeds, on the file's set.
  const auto& ver = result.summary["verification"];
  REQUIRE(ver["y"].size() == static_cast<std::size_t>(config.verification.replicates));
  for (int r = 0; r < config.verification.replicates; ++r) {
    calib::RunRequest q;
    q.test = config.screening.test;
    q.config = config.identity_tests.at(q.test);
    q.params = back;
    q.options.profile = config.profile;
    q.options.seed = config.seed + config.verification.seed_offset + static_cast<std::uint64_t>(r);
    const double y = calib::run_plainly({q}, factory).front().value("repose_angle") * config.screening.measured.per_si;
    CHECK(y == doctest::Approx(ver["y"][static_cast<std::size_t>(r)].get<double>()).epsilon(1e-12));
  }
}

TEST_CASE("campaign config errors name the field before any run") {
  json j = identity_campaign();
  j["colour"] = "blue";
  expect_field(j, "colour");
  j = identity_campaign();
  j["screening"]["factors"][1]["low"] = 0.95;  // low > high
  expect_field(j, "screening.factors[1].high");
  j = identity_campaign();
  j["screening"]["measured"]["unit"] = "inch";
  expect_field(j, "screening.measured.unit");
  j = identity_campaign();
  j["fixed"]["powder-powder.restitution"] = 1.5;  // outside (0, 1]
  expect_field(j, "fixed.powder-powder.restitution");
  j = identity_campaign();
  j["single_factor"][0]["values"] = {0.1, 0.2, 0.3};
  expect_field(j, "single_factor[0].values");
  // A DEM test whose materials are not given: the seed's shear modulus is missing.
  j = identity_campaign();
  j["identity_tests"].erase("rebound");
  expect_field(j, "single_factor[0].test");
}

TEST_CASE("campaign chain with one significant factor fits a five-level line and inverts it") {
  json j = identity_campaign();
  // Only γ acts: θ = 30° + 50°·γ + 100°·(γ − 0.2)².
  j["identity_tests"]["repose"]["intercept"] = 34 * deg;
  j["identity_tests"]["repose"]["linear"] = {0, 0, 0, 0, 0, 0, 10 * deg};
  const auto config = calib::campaign_from_json(j);
  const auto result = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& r) {
    return calib::run_plainly(r, calib::campaign_test_factory(config));
  });
  const auto& sig = result.summary["screening"]["significant"];
  REQUIRE(sig.size() == 1);
  CHECK(sig[0] == "powder-powder.surface_energy");
  const double g = value_of(result.parameters, "powder-powder.surface_energy");
  const double truth = 30 + 50 * g + 100 * (g - 0.2) * (g - 0.2);
  MESSAGE(fmt::format("gamma {:.4f}: true angle {:.3f} deg, verification error {:.2f} %", g, truth, 100 * result.verification_error));
  CHECK(truth == doctest::Approx(41.69).epsilon(0.005));
}

TEST_CASE("the steepest path stops at the first step past the measured value by more than 1.96 se, in rounds of the jobs") {
  json j = identity_campaign();
  // Only μr acts: θ = 30° + 200°·(μr − 0.35), 20° per coded unit, so the path's steps of 0.4 coded read
  // 30, 38, 46, 54, 62, 70° (noise 0.5°): step 2 is the first past 41.69° by far more than 1.96 se.
  j["identity_tests"]["repose"]["intercept"] = -40 * deg;
  j["identity_tests"]["repose"]["linear"] = {0, 0, 200 * deg, 0, 0, 0, 0};
  j["identity_tests"]["repose"]["quadratic"] = json::array();
  j["identity_tests"]["repose"]["noise_sd"] = 0.5 * deg;
  for (int jobs : {1, 2}) {
    j["jobs"] = jobs;
    const auto config = calib::campaign_from_json(j);
    const auto result = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& r) {
      return calib::run_plainly(r, calib::campaign_test_factory(config));
    });
    const json& a = result.summary["ascent"];
    MESSAGE("jobs ", jobs, ": ", a.dump());
    CHECK(a["steps_planned"] == 6);
    CHECK(a["steps_run"] == (jobs == 1 ? 3 : 4));  // one step a round, or two
    CHECK(a["stop"].get<std::string>().rfind("step 2 passed", 0) == 0);
    CHECK(a["y"][2].get<double>() == doctest::Approx(46).epsilon(0.05));
    const int best = a["best_step"].get<int>();
    CHECK((best == 1 || best == 2));
  }
}

namespace {

// data/campaigns/joint_identity.json: y1 = 10 + 20 μs + 30 μr, y2 = 5 − 10 μs + 40 μr + 50 μr² + 30 γ,
// y3 = 2 + 5 μr + 50 γ + 100 γ² + 10 μs·γ (noise sd 0.02), measured values those of the truth below.
constexpr double mu_s = 0.55, mu_r = 0.12, gamma_ = 0.22;

json joint_campaign() {
  std::ifstream in(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/joint_identity.json");
  return json::parse(in);
}

calib::CampaignResult run(const json& j) {
  const auto config = calib::campaign_from_json(j);
  return calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& r) {
    return calib::run_plainly(r, calib::campaign_test_factory(config));
  });
}

}  // namespace

TEST_CASE("joint calibration of three responses recovers the truth point with intervals that contain it") {
  const auto result = run(joint_campaign());
  const auto& jt = result.summary["joint"];
  REQUIRE(jt["identifiable"] == true);
  const std::vector<std::string> names{"powder-powder.static_friction", "powder-powder.rolling_friction", "powder-powder.surface_energy"};
  const double truth[] = {mu_s, mu_r, gamma_};
  // Expected covariance from the true polynomials' Jacobian at the truth, W = diag(1/σ²) (the fit's
  // error, noise 0.02 against σ 0.2–0.3, adds well under 5 %).
  Eigen::Matrix3d J;
  J << 20, 30, 0, -10, 40 + 100 * mu_r, 30, 10 * gamma_, 5, 50 + 200 * gamma_ + 10 * mu_s;
  const Eigen::Vector3d sigma(0.2, 0.2, 0.3);
  const Eigen::Matrix3d cov = (J.transpose() * sigma.cwiseInverse().cwiseAbs2().asDiagonal() * J).inverse();
  for (int f = 0; f < 3; ++f) {
    const auto& p = result.parameters.get(names[f]);
    REQUIRE(p.uncertainty.has_value());
    REQUIRE(p.interval.has_value());
    const double u_expected = std::sqrt(cov(f, f));
    MESSAGE(fmt::format("{}: {:.5f} (truth {}), u {:.5f} (expected {:.5f}), 95 % [{:.5f}, {:.5f}]", names[f], p.value, truth[f],
                        *p.uncertainty, u_expected, p.interval->low, p.interval->high));
    CHECK(std::abs(p.value - truth[f]) < 0.25 * u_expected);
    CHECK(*p.uncertainty == relative(u_expected, 0.05));
    CHECK(p.interval->low < truth[f]);
    CHECK(p.interval->high > truth[f]);
    CHECK(p.interval->high - p.interval->low == relative(2 * 1.96 * u_expected, 0.06));
    CHECK(p.interval->kind.find("95% confidence") != std::string::npos);
    CHECK(jt["factors"][f]["interval"][0].get<double>() == relative(p.interval->low, 1e-12));
  }
  // Every response verified at the calibrated point.
  CHECK(result.summary["verification"]["test"] == "y1");
  CHECK(result.summary["verification_other"].size() == 2);
  CHECK(result.verification_error < 0.01);
}

TEST_CASE("joint calibration with one response and two factors says the solution is not unique") {
  json j = joint_campaign();
  j["joint"]["tests"] = json::array({j["joint"]["tests"][0]});
  j["joint"]["factors"].erase(2);
  j["joint"]["design"] = "ccd";
  const auto result = run(j);
  CHECK(result.summary["joint"]["identifiable"] == false);
  CHECK(result.summary["joint"]["rank"] == 1);
  bool said = false;
  for (const auto& s : result.report.sections)
    for (const auto& n : s.notes) said = said || n.find("NOT unique") != std::string::npos;
  CHECK(said);
  // y1 = 24.6 is the line μs = (14.6 − 30 μr)/20: μs from 0.355 (μr 0.25) to 0.655 (μr 0.05).
  const auto& p = result.parameters.get("powder-powder.static_friction");
  REQUIRE(p.interval.has_value());
  CHECK_FALSE(p.uncertainty.has_value());
  CHECK(p.interval->kind.find("solution-set range") != std::string::npos);
  MESSAGE(fmt::format("mu_s range over the solution set: [{:.4f}, {:.4f}]", p.interval->low, p.interval->high));
  CHECK(p.interval->low < 0.36);
  CHECK(p.interval->low > 0.3);
  CHECK(p.interval->high > 0.65);
  CHECK(p.interval->high < 0.7);
}

TEST_CASE("joint calibration: an unstated spread defaults to the scatter of the centre runs, and says so") {
  json j = joint_campaign();
  j["joint"]["tests"][0]["measured"].erase("spread");
  const auto result = run(j);
  const double sigma = result.summary["joint"]["responses"][0]["sigma"];
  MESSAGE("y1 sigma from 3 centre runs: ", sigma);
  CHECK(sigma > 0.001);  // noise sd 0.02: three draws scatter by about that
  CHECK(sigma < 0.1);
  bool said = false;
  for (const auto& s : result.report.sections)
    for (const auto& n : s.notes) said = said || n.find("not stated: sd of the 3 centre runs") != std::string::npos;
  CHECK(said);
  CHECK(result.summary["joint"]["identifiable"] == true);
  // A disabled stage runs nothing and leaves its factors uncalibrated.
  j["joint"]["enabled"] = false;
  const auto off = run(j);
  CHECK_FALSE(off.summary.contains("joint"));
}

TEST_CASE("joint stage config errors name the field") {
  json j = joint_campaign();
  j["joint"]["colour"] = 1;
  expect_field(j, "joint.colour");
  j = joint_campaign();
  j["joint"]["tests"][1].erase("measured");
  expect_field(j, "joint.tests[1].measured");
  j = joint_campaign();
  j["joint"]["factors"][0]["low"] = 0.8;
  expect_field(j, "joint.factors[0].high");
  j = joint_campaign();
  j["joint"]["design"] = "latin";
  expect_field(j, "joint.design");
  j = joint_campaign();
  j["joint"]["factors"].erase(2);  // Box-Behnken needs three
  expect_field(j, "joint.design");
  j = joint_campaign();
  j["joint"]["tests"][2]["test"] = "y1";
  expect_field(j, "joint.tests[2].test");
  j = joint_campaign();
  j["joint"]["tests"][0]["measured"].erase("spread");
  j["joint"]["center_points"] = 1;  // no replicates to take the default spread from
  expect_field(j, "joint.center_points");
  j = joint_campaign();
  j["joint"]["tests"][0]["test"] = "incline";  // a DEM test whose materials are not given
  expect_field(j, "joint.tests[0].test");
}

TEST_CASE("a single-factor inversion reports u = sigma_y / |f'| and its 95 % interval") {
  json j = identity_campaign();
  j["single_factor"][0]["measured"]["spread"] = 0.3;  // mm; the fit is exact (no noise), slope 30 mm per unit
  j.erase("screening");
  const auto result = run(j);
  const auto& p = result.parameters.get("seed-powder.restitution");
  REQUIRE(p.uncertainty.has_value());
  CHECK(*p.uncertainty == relative(0.01, 1e-4));
  REQUIRE(p.interval.has_value());
  CHECK(p.interval->low == relative(p.value - 1.96 * 0.01, 1e-4));
  CHECK(p.interval->high == relative(p.value + 1.96 * 0.01, 1e-4));
  CHECK(result.summary["single_factor"][0]["uncertainty"].get<double>() == relative(0.01, 1e-4));
}

TEST_CASE("a multi-factor surface inversion reports each factor's range over the solution set") {
  const auto result = run(identity_campaign());
  for (const char* name : {"powder-powder.static_friction", "powder-powder.rolling_friction", "powder-powder.surface_energy"}) {
    const auto& p = result.parameters.get(name);
    REQUIRE(p.interval.has_value());
    CHECK(p.interval->kind.find("solution-set range") != std::string::npos);
    CHECK(p.interval->low <= p.value);
    CHECK(p.interval->high >= p.value);
    CHECK(p.interval->high > p.interval->low);
    MESSAGE(fmt::format("{} = {:.4f}, range [{:.4f}, {:.4f}]", name, p.value, p.interval->low, p.interval->high));
  }
  // The summary carries what the response-surface figures need.
  const auto& s = result.summary["surface"];
  CHECK(s["factors"].size() == 3);
  CHECK(s["design_coded"].size() == s["y"].size());
  CHECK(s["residuals"].size() == s["y"].size());
  CHECK(s["calibrated_coded"].size() == 3);
  CHECK(s["coefficients"].size() == 10);
  CHECK(s["measured"].get<double>() == doctest::Approx(41.69));
}

TEST_CASE("noise-aware screening: the centre's noise sets the replicates; effects come with intervals holding the truth") {
  auto j = core::read_json_file(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/identity.json", "config");
  // The identity repose response has noise sd 0.1 deg; an effect of 0.12 deg needs 2-3 replicates of 13 runs.
  j["screening"]["effect_of_interest"] = 0.12;
  j["screening"]["max_replicates"] = 6;
  const auto config = calib::campaign_from_json(j);
  const auto result = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& r) {
    return calib::run_plainly(r, calib::campaign_test_factory(config));
  });
  const json& noise = result.summary["screening_noise"];
  const double sd = noise["sd"];
  const int reps = noise["replicates"];
  MESSAGE("centre noise sd ", sd, " deg: ", reps, " replicates, power ", noise["power"].get<double>());
  CHECK(sd > 0.03);
  CHECK(sd < 0.3);
  const stats::ScreeningDesignSize size{12, 1, 7};
  CHECK(reps == stats::replicates_for_power(size, 0.12, sd, 0.05, 0.8, 6).replicates);
  CHECK(noise["power"].get<double>() >= 0.8);
  CHECK(reps >= 2);
  const json& sc = result.summary["screening"];
  CHECK(sc["y"].size() == static_cast<std::size_t>(13 * reps));
  CHECK(sc["replicates"] == reps);
  // The true effects, f(high) − f(low) of the identity function in each factor, in degrees.
  const json& id = j["identity_tests"]["repose"];
  for (std::size_t f = 0; f < 7; ++f) {
    const double lo = j["screening"]["factors"][f]["low"], hi = j["screening"]["factors"][f]["high"];
    const double lin = id["linear"][f], quad = id["quadratic"][f];
    const double truth = (lin * (hi - lo) + quad * (hi * hi - lo * lo)) / deg;
    const json& e = sc["effects"][f];
    CAPTURE(e["factor"].get<std::string>());
    const double lo95 = e["ci95"][0], hi95 = e["ci95"][1], est = e["effect"];
    // Four standard errors (the 95 % half-width is t·se with t ≈ 2.1): a miss would be an error, not luck.
    CHECK(std::abs(est - truth) < hi95 - lo95);
    CHECK(lo95 < est);
    CHECK(est < hi95);
  }
  CHECK(sc["detection"]["detectable_effect"].get<double>() > 0);
  // Factors without an effect stay at their range's centre and are marked so, the others are not.
  const auto unidentified = result.summary["not_identified"].get<std::vector<std::string>>();
  CHECK(std::count(unidentified.begin(), unidentified.end(), "powder-steel.restitution") == 1);
  CHECK(std::count(unidentified.begin(), unidentified.end(), "powder-powder.surface_energy") == 0);
}

TEST_CASE("noise-aware screening: conflicting or orphaned settings are refused, naming the field") {
  auto j = core::read_json_file(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/identity.json", "config");
  auto both = j;
  both["screening"]["effect_of_interest"] = 1.0;
  both["screening"]["replicates"] = 2;
  CHECK_THROWS_WITH_AS(calib::campaign_from_json(both), doctest::Contains("screening.replicates"), core::InputError);
  auto orphan = j;
  orphan["screening"]["noise_sd"] = 1.0;
  CHECK_THROWS_WITH_AS(calib::campaign_from_json(orphan), doctest::Contains("screening.noise_sd"), core::InputError);
  auto zero = j;
  zero["screening"]["effect_of_interest"] = 0.0;
  CHECK_THROWS_WITH_AS(calib::campaign_from_json(zero), doctest::Contains("screening.effect_of_interest"), core::InputError);
  auto weak = j;
  weak["screening"]["effect_of_interest"] = 1.0;
  weak["screening"]["power"] = 1.0;
  CHECK_THROWS_WITH_AS(calib::campaign_from_json(weak), doctest::Contains("screening.power"), core::InputError);
}

TEST_CASE("verification: the runs' mean with its 95 % t interval, and its agreement with the measurement's spread") {
  const auto config = calib::read_campaign(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/identity.json");
  const auto result = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& r) {
    return calib::run_plainly(r, calib::campaign_test_factory(config));
  });
  const json& v = result.summary["verification"];
  const std::vector<double> y = v["y"];
  REQUIRE(y.size() >= 2);
  // Independently: mean, sd, t interval, z against the stated spread.
  double mean = 0, ss = 0;
  for (double x : y) mean += x / static_cast<double>(y.size());
  for (double x : y) ss += (x - mean) * (x - mean);
  const double n = static_cast<double>(y.size()), se = std::sqrt(ss / (n - 1) / n);
  const double t975 = std::map<std::size_t, double>{{3, 4.302653}, {4, 3.182446}, {5, 2.776445}, {6, 2.570582}}.at(y.size());
  CHECK(v["mean"].get<double>() == doctest::Approx(mean));
  CHECK(v["ci95"][0].get<double>() == doctest::Approx(mean - t975 * se).epsilon(1e-5));
  CHECK(v["ci95"][1].get<double>() == doctest::Approx(mean + t975 * se).epsilon(1e-5));
  const double spread = v["measured_spread"];
  const double z = (mean - v["measured"].get<double>()) / std::sqrt(se * se + spread * spread);
  CHECK(v["z"].get<double>() == doctest::Approx(z));
  CHECK(v["consistent"].get<bool>() == (std::abs(z) < 1.96));
  bool noted = false;
  for (const auto& s : result.report.sections)
    for (const auto& note : s.notes) noted = noted || note.find("95 % interval") != std::string::npos;
  CHECK(noted);
}

TEST_CASE("verification runs leave their snapshots in a folder each, listed in the summary; a reused run shows none") {
  auto config = calib::read_campaign(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/identity.json");
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("demcal_test_snapshots_{}", ::getpid());
  std::filesystem::remove_all(dir);
  config.verification.snapshot_dir = dir.string();
  const std::uint64_t first = config.seed + config.verification.seed_offset, reused = first + 1;
  // A file an older run left where the reused run's snapshots would go: it must not be listed.
  std::filesystem::create_directories(dir / fmt::format("repose-seed-{}", reused));
  std::ofstream(dir / fmt::format("repose-seed-{}", reused) / "repose_side_view.png") << "old";
  std::size_t with_dir = 0;
  const auto result = calib::run_campaign(config, [&](const std::vector<calib::RunRequest>& reqs) {
    for (const auto& r : reqs) {
      if (r.options.vtk_dir.empty()) continue;
      ++with_dir;
      CHECK(r.options.vtk_dir == (dir / fmt::format("{}-seed-{}", r.test, r.options.seed)).string());
      if (r.options.seed == reused) continue;  // as if taken from the store: nothing written
      std::filesystem::create_directories(r.options.vtk_dir);
      std::ofstream(std::filesystem::path(r.options.vtk_dir) / "repose_side_view.png") << "png";
    }
    return calib::run_plainly(reqs, calib::campaign_test_factory(config));
  });
  CHECK(with_dir == static_cast<std::size_t>(config.verification.replicates));  // only the verification's runs
  const json& shots = result.summary["verification"]["snapshots"];
  REQUIRE(shots.size() == static_cast<std::size_t>(config.verification.replicates));
  for (const auto& run : shots) {
    const auto seed = run["seed"].get<std::uint64_t>();
    CAPTURE(seed);
    if (seed == reused) {
      CHECK(run["files"].empty());
    } else {
      REQUIRE(run["files"].size() == 1);
      CHECK(run["files"][0] == (dir / fmt::format("repose-seed-{}", seed) / "repose_side_view.png").string());
    }
  }
  CHECK(shots[0]["seed"].get<std::uint64_t>() == first);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a campaign's or loop's name stays a folder name under the output root") {
  auto j = core::read_json_file(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/identity.json", "config");
  for (const char* bad : {"../../../somewhere", "/tmp/x", "a/b", ".hidden", ""}) {
    j["name"] = bad;
    CHECK_THROWS_WITH_AS(calib::campaign_from_json(j), doctest::Contains("name: '"), core::InputError);
  }
  j["name"] = "paper-quick_2.v1";
  CHECK_NOTHROW(calib::campaign_from_json(j));
}
