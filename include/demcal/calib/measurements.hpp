// Measured lab data for closing the loop: records of (test, conditions, value ± standard uncertainty).
// A record with replicates y_1..y_n has value ȳ and uncertainty u = s/√n (s the sample sd), unless
// an uncertainty is stated; conditions are named covariates in SI (drop height, water content, ...).
#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace demcal::calib {

inline constexpr const char* measurements_schema = "demcal.measurements/1";

struct MeasurementRecord {
  std::string test;                          // a virtual test name: "rebound"
  std::string response;                      // empty: the test's only response
  std::map<std::string, double> conditions;  // covariate name → SI value
  double value = 0;                          // SI
  double uncertainty = 0;                    // one standard uncertainty of value, SI, > 0
  std::vector<double> replicates;            // SI, empty if only a mean was recorded
};

struct MeasurementData {
  std::vector<MeasurementRecord> records;
  // Display unit of each response and condition as the file wrote it (for reports and plots).
  std::map<std::string, std::string> units;
  std::string source;  // path or "inline"
};

// Strict parse of the JSON form:
//   {"schema": "demcal.measurements/1",
//    "units": {"rebound_height": "mm", "drop_height": "mm"},           (display units; default SI)
//    "records": [{"test": "rebound", "response": "rebound_height",      (response optional)
//                 "conditions": {"drop_height": 100, "water_content": 0.05},
//                 "value": 8.01, "uncertainty": 0.3 | "replicates": [7.9, 8.2, 7.95]}]}
// Values and conditions are in the display units of "units" (SI where none is given). Unknown
// keys, a missing value, a non-positive uncertainty, fewer than two replicates without an
// uncertainty, or records of one test with different condition names are InputErrors naming the field.
MeasurementData measurements_from_json(const nlohmann::json& j, const std::string& source = "inline");
// The CSV form: columns test, value, uncertainty (or replicate_1, replicate_2, ...), optional
// response, and one column per condition named "<name>" or "<name>[unit]"; the value column may
// carry a unit as "value[mm]". Read by extension: .csv as CSV, anything else as JSON.
MeasurementData read_measurements(const std::string& path);
nlohmann::json to_json(const MeasurementData& data);

// Display factor (display value = SI × factor) of a response or condition name; 1 when SI.
double per_si(const MeasurementData& data, const std::string& name);

}  // namespace demcal::calib
