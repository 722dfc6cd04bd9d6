// A calibration campaign: the paper's chain (single-factor sweeps → Plackett–Burman screening → steepest
// ascent → Box–Behnken → inversion → verification) from one config, ending in a calibrated parameter set.
// Relative verification error ε = |ȳ_verify − y*| / y*, ȳ the mean of the verification runs (response units).
// Joint stage: x̂ = argmin_x Σ_k ((ŷ_k(x) − y*_k)/σ_k)² over the design box, Cov(x̂) = (JᵀWJ)⁻¹ (stats/uncertainty.hpp).
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "demcal/calib/executor.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/core/report.hpp"
#include "demcal/doe/coding.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::calib {

inline constexpr const char* campaign_schema = "demcal.campaign/1";

// A measured lab value: the config writes {"value": 8.01, "unit": "mm", "spread": 0.5}; stored in SI.
struct Measurement {
  double value = 0;   // SI (m, rad, ...)
  double spread = 0;  // one standard deviation, SI; 0 = not stated
  std::string unit;   // as the user wrote it (for reports)
  double per_si = 1;  // display value = SI value × per_si
};

struct SingleFactorStage {
  std::string test, parameter;  // "rebound", "seed-powder.restitution"
  std::vector<double> values;   // natural units, ≥ 4 distinct (a quadratic fit needs 4)
  std::string form = "quadratic";
  int replicates = 1;           // runs per value, seeds seed, seed+1, ...
  Measurement measured;
};

struct ScreeningStage {
  std::string test;                 // "repose"
  std::vector<doe::Factor> factors; // parameter names with ranges (Table 5)
  int runs = 12, center_points = 1;
  double alpha = 0.05;              // significance level of the ANOVA F tests
  Measurement measured;
  bool enabled = true;
  // Runs per design point (seeds seed, seed + 1, ...: common random numbers per replicate), or, with
  // an effect of interest [the measurement's unit], the fewest (up to max_replicates) that detect an
  // effect of that size with probability `power` at level alpha against the noise: noise_sd if
  // stated, else the sd of noise_replicates runs at the centre of the screened box.
  int replicates = 1;
  std::optional<double> effect_of_interest, noise_sd;  // display units of `measured`
  double power = 0.8;
  int noise_replicates = 4, max_replicates = 8;
};

struct AscentStage {
  int steps = 5;        // points after the base
  double step = 0.4;    // coded change of the factor with the largest effect per step
  bool enabled = true;
};

struct BoxBehnkenStage {
  double half_width = 0.4;  // coded half range about the best ascent point, in screening-coded units
  int center_points = 5;
  bool enabled = true;
};

// One response of the joint stage: a test and the lab value it is calibrated to.
struct JointResponse {
  std::string test;
  Measurement measured;  // spread 0 = not stated: σ then defaults to the scatter of the centre runs
};

// Several tests run at every point of one response-surface design over the same factors; each gets
// its own quadratic, and the factors are calibrated to all measured values at once.
struct JointStage {
  std::vector<JointResponse> tests;
  std::vector<doe::Factor> factors;
  std::string design = "box_behnken";  // "box_behnken" (3–7 factors) | "ccd" (face-centred, ≥ 2)
  int center_points = 3;
  bool enabled = false;
};

// The alternative to screening → ascent → surface: a Gaussian-process surrogate (kriging with a nugget,
// stats/gaussian_process.hpp) fitted to every run so far, inverted to the measured value, and new runs
// placed where they most reduce the surrogate's variance at that calibrated point:
//   next = argmax_x cov(x̂, x)² / (var(x) + σ_n²),  batch by kriging believer.
// It stops when each factor's 95 % interval across the solution contour at x̂, 2·1.96·sd(x̂)·|g_d|/|g|²
// (coded, g the mean's gradient), is at most `width` of its range, or at `budget` runs.
struct AdaptiveStage {
  std::string test;
  std::vector<doe::Factor> factors;
  Measurement measured;
  int initial_runs = 0;  // maximin Latin hypercube; 0 = 2k + 2
  int center_points = 3; // replicated runs at the box's centre with the initial ones: they pin the noise term
  std::optional<double> noise_sd;  // the test's run-to-run sd [measured unit], e.g. from the precision table: fixes σ_n
  int batch = 0;         // runs per round; 0 = the campaign's jobs
  int budget = 40;       // DEM runs at most, the initial ones included
  double width = 0.1;    // stop when every factor's interval is at most this fraction of its range
  int candidates = 2000; // random points of the box scored per chosen point
  bool enabled = false;
};

struct VerificationStage {
  int replicates = 5;
  std::uint64_t seed_offset = 1000;  // verification seeds are seed + offset + r: new seeds
  // Set by the caller, not read from the config: each run made (not taken from the store) leaves its
  // snapshots (a repose heap's side view and VTK) in <snapshot_dir>/<test>-seed-<seed>; empty: none.
  std::string snapshot_dir;
};

struct CampaignConfig {
  std::string name;
  std::string profile = "quick";
  std::uint64_t seed = 1;
  double scaling_factor = 1;
  std::vector<core::Parameter> fixed;               // inputs that are not calibrated
  std::map<std::string, nlohmann::json> test_configs;  // per test name: its config object
  std::map<std::string, nlohmann::json> identity_tests;  // test name → IdentityTestConfig JSON (replaces the DEM test)
  std::vector<SingleFactorStage> single_factor;
  ScreeningStage screening;
  AscentStage ascent;
  BoxBehnkenStage box_behnken;
  JointStage joint;
  AdaptiveStage adaptive;
  VerificationStage verification;
  int jobs = 1;
  // Reference values to set the calibrated ones beside, as printed (e.g. the paper's "0.246").
  std::map<std::string, std::string> reference;
  std::string canonical_text;  // the config as parsed, for the hash in the provenance
};

// Strict parse: unknown keys, wrong types, ranges with low ≥ high, parameters of unknown quantity,
// measured values with an unknown unit, a stage naming a test without its parameters among the fixed
// or calibrated ones — all InputErrors naming the field, before any run starts.
CampaignConfig campaign_from_json(const nlohmann::json& j);
CampaignConfig read_campaign(const std::string& path);

// Runs a batch (durably, in parallel, or plainly) and returns the responses in request order.
using BatchRunner = std::function<std::vector<lab::Responses>(const std::vector<RunRequest>&)>;
// Builds the tests a campaign names: its identity tests from their IdentityTestConfig (they replace
// the DEM test of that name), the rest through lab::make_virtual_test.
TestFactory campaign_test_factory(const CampaignConfig& config);
// Runs each request in turn with `factory`, without a store (tests and small jobs).
std::vector<lab::Responses> run_plainly(const std::vector<RunRequest>& requests, const TestFactory& factory);

struct CampaignResult {
  core::ParameterSet parameters;
  core::Report report;
  nlohmann::json summary;  // machine-readable stage results (for plots and the CLI)
  double verification_mean = 0, verification_sd = 0, verification_error = 0;
};

// progress(stage, message) is called as stages start and finish.
CampaignResult run_campaign(const CampaignConfig& config, const BatchRunner& runner,
                            const std::function<void(const std::string&, const std::string&)>& progress = {});

}  // namespace demcal::calib
