// Closing the loop: fit a model to measured records, test its standardized residuals
// r_i = (y_i − ŷ_i)/u_i for misfit (χ² = Σ r_i², against χ²(n − k)) and structure (trends against
// each condition and the prediction, differences between tests; Holm-corrected), then search the
// effect library (lab/effects.hpp) for the missing mechanism: each candidate is added to the DEM
// model, its parameters fitted together with the calibrated ones, and scored by
// AIC = χ² + 2k, BIC = χ² + k·ln n (Gaussian errors of known u) and by leave-one-condition-out
// held-out χ². The best candidate is adopted only when it wins on both and removes the flagged
// structure; the loop repeats until the residuals are consistent with noise or no candidate helps.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/calib/campaign.hpp"
#include "demcal/calib/measurements.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/core/report.hpp"

namespace demcal::calib {

inline constexpr const char* loop_schema = "demcal.loop/1";

struct FreeParameter {
  std::string name;  // parameter-set name
  double low = 0, high = 1, start = 0.5;  // SI
  std::string effect;  // empty for a calibrated parameter of the declared model
};

struct LoopConfig {
  std::string name;
  std::string profile = "quick";
  std::uint64_t seed = 1;
  std::vector<core::Parameter> fixed;
  std::map<std::string, nlohmann::json> test_configs;
  std::vector<FreeParameter> calibrate;
  std::vector<std::string> candidates;  // effect names the loop may add; default: the whole library
  double alpha = 0.05;                  // significance level of the misfit tests (χ², lack of fit, LR)
  // Level of the structure tests (Holm-adjusted): stricter than alpha because a DEM response carries
  // its own discretization noise (~0.3 %), which a good fit leaves as weak trends in residuals of
  // a 1 % measurement; only strong structure is taken as a missing mechanism.
  double structure_alpha = 0.01;
  double min_aic_gain = 10;             // an adopted effect lowers AIC by at least this
  double max_heldout_ratio = 0.8;       // ... and its held-out χ² is at most this share of the current
  int max_effects = 3;
  int max_evaluations = 80;             // model evaluations (a run per condition) per fit, Levenberg–Marquardt
  int heldout_evaluations = 15;         // per leave-one-condition-out refit (Gauss–Newton steps from the full fit)
  int jobs = 1;
  std::string canonical_text;
};

// Strict parse (unknown keys, bad ranges, unknown effects and parameters are InputErrors naming the field).
LoopConfig loop_config_from_json(const nlohmann::json& j);

// Parts shared by the loop and truth configs: "profile" and "seed" (if present) into the targets,
// a {name: SI value} object as parameters, a {test: config} object validated by building each test.
void read_run_settings(const nlohmann::json& j, std::string& profile, std::uint64_t& seed);
std::vector<core::Parameter> parameters_from_object(const nlohmann::json& j, const std::string& field);
std::map<std::string, nlohmann::json> test_configs_from(const nlohmann::json& j, const std::string& field);
LoopConfig read_loop_config(const std::string& path);

struct StructureFinding {
  std::string test;       // the test whose residuals were tested; "all" for between-test differences
  std::string covariate;  // a condition name, "prediction", or "test"
  std::string kind;       // "trend", "curvature", "between tests"
  double estimate = 0, statistic = 0, p = 1, p_adjusted = 1;
  bool significant = false;
};

struct ModelFit {
  std::vector<std::string> effects;    // adopted effects, in order
  std::vector<FreeParameter> free;
  std::vector<double> estimate, standard_error;  // SI, per free parameter
  std::vector<double> predicted;       // per record, SI
  std::vector<double> residual;        // standardized, per record
  std::vector<double> heldout_predicted, heldout_residual;  // leave-one-condition-out; empty if not computed
  // Conditions whose leave-one-out refit could not move although the rest's gradient asks it to (a
  // bound, or no step lowered the rest's χ²): their held-out prediction is the in-sample one.
  std::vector<std::string> heldout_unmoved;
  Eigen::MatrixXd jacobian;            // ∂r_i/∂θ_j of the standardized residuals at the estimate, per record
  double chi2 = 0, aic = 0, bic = 0, chi2_p = 1, heldout_chi2 = 0;
  int n = 0, k = 0;
  double lof_f = 0, lof_p = -1;        // lack of fit against replicates; p < 0: not available
  std::vector<StructureFinding> structure;
  bool consistent_with_noise = false;
  int evaluations = 0;
};

struct CandidateScore {
  std::string effect;
  ModelFit fit;
  double delta_aic = 0, delta_bic = 0, lr_p = 1, heldout_ratio = -1;  // ratio < 0: not computed
  // For a candidate that passed every test but was not adopted: its AIC above the adopted one's and
  // the evidence ratio exp(ΔAIC/2) in favour of the adopted (Burnham & Anderson); NaN otherwise.
  double aic_behind_adopted = std::numeric_limits<double>::quiet_NaN();
  double evidence_ratio = std::numeric_limits<double>::quiet_NaN();
  bool explains = false, adopted = false;
  std::string verdict;
};

struct LoopRound {
  ModelFit model;
  std::vector<CandidateScore> candidates;
};

struct LoopResult {
  std::vector<LoopRound> rounds;
  ModelFit final_model;
  std::string ended_because;   // "residuals consistent with noise" | "no candidate effect explains the structure" | ...
  core::ParameterSet parameters;
  core::Report report;
  nlohmann::json summary;
};

LoopResult run_loop(const LoopConfig& config, const MeasurementData& data, const BatchRunner& runner,
                    const std::function<void(const std::string&)>& progress = {});

// How a record's conditions reach the model: the name of an environment quantity
// ("water_content") becomes the parameter "environment.<name>"; a key the test's config accepts
// becomes that config key (SI, except keys with "_deg" in degrees); any other condition is recorded
// but not modelled (its trend is still tested). Returns the request of one record.
RunRequest record_request(const LoopConfig& config, const MeasurementRecord& record, const core::ParameterSet& params);
// The condition names of `test` that the model does not use, among `names`.
std::vector<std::string> unmodelled_conditions(const LoopConfig& config, const std::string& test,
                                               const std::vector<std::string>& names);

}  // namespace demcal::calib
