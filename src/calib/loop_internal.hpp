// What loop.cpp and loop_report.cpp share: the facts of a finished loop the report needs, and the
// number formats of its tables. Private to src/calib.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "demcal/calib/loop.hpp"

namespace demcal::calib::detail {

std::string g4(double v);    // 4 significant digits, "-" for NaN
std::string pval(double p);  // "<0.0001", 4 decimals, "-" for NaN

struct LoopFacts {
  std::size_t conditions = 0;             // distinct test + conditions
  std::vector<std::string> tests;         // in record order
  std::vector<std::string> response_of;   // per record
  int evaluations = 0, runs_made = 0, runs_reused = 0;
};

// result.report and result.summary from its rounds and final model; `first` is the declared model's fit.
void fill_report_and_summary(const LoopConfig& config, const MeasurementData& data, const LoopFacts& facts, const ModelFit& first,
                             LoopResult& result);

}  // namespace demcal::calib::detail
