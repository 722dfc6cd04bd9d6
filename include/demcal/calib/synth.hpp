// Synthetic measurements from a truth model: the DEM with parameters (effects included) that a
// calibration config need not declare, run at chosen conditions, with replicate noise
// y_k = y_true·(1 + σ_rel·z) + σ_abs·z' + b, z, z' ~ N(0, 1) from a stated seed, b a systematic
// offset of one set of conditions (an instrument's zero); each record states the uncertainty of its
// mean, u = √((σ_rel·y_true)² + σ_abs²)/√n, as a lab would, unaware of b.
#pragma once
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/calib/campaign.hpp"
#include "demcal/calib/measurements.hpp"
#include "demcal/core/parameter_set.hpp"

namespace demcal::calib {

inline constexpr const char* truth_schema = "demcal.truth/1";

// A truth's grid of conditions is a DEM run per combination: more than this is refused before any runs.
inline constexpr double max_truth_runs = 10000;

struct TruthConditions {
  std::string test;
  std::map<std::string, std::vector<double>> grid;  // condition → values (display units); all combinations
  int replicates = 3;
  double offset = 0;  // b, added to every replicate, in the response's display unit
};

struct TruthConfig {
  std::string profile = "quick";
  std::uint64_t seed = 1;                       // DEM runs
  std::vector<core::Parameter> parameters;      // the truth, SI
  std::map<std::string, nlohmann::json> test_configs;
  std::map<std::string, std::string> units;     // display units of responses and conditions
  std::vector<TruthConditions> conditions;
  double relative_noise = 0.0, absolute_noise = 0.0;  // σ_rel [-], σ_abs in the response's display unit
  std::uint64_t noise_seed = 1;
};

// Strict parse of {"schema": "demcal.truth/1", "profile", "seed", "parameters": {name: SI value},
// "tests": {...}, "units": {...}, "conditions": [{"test", "grid": {name: [values]}, "replicates", "offset"}],
// "noise": {"relative", "absolute", "seed"}}; InputErrors name the field.
TruthConfig truth_config_from_json(const nlohmann::json& j);
TruthConfig read_truth_config(const std::string& path);

MeasurementData synthesize(const TruthConfig& truth, const BatchRunner& runner);

}  // namespace demcal::calib
