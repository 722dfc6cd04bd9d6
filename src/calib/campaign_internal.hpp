// What the campaign's stage sources (campaign*.cpp) share: the report helpers and the Chain that runs the stages.
//
// The Chain's members are defined by stage: the shared run machinery and the driver in campaign.cpp,
// one file per stage (campaign_single_factor, _screening, _path, _joint, _adaptive, _verification), the final table in
// campaign_report.cpp. Private to src/calib: not part of the library's API.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "demcal/calib/campaign.hpp"
#include "demcal/calib/inversion.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/core/report.hpp"
#include "demcal/doe/coding.hpp"
#include "demcal/stats/anova.hpp"
#include "demcal/stats/power.hpp"
#include "demcal/stats/response_model.hpp"
#include "demcal/stats/uncertainty.hpp"

namespace demcal::calib::detail {

using core::InputError;
using nlohmann::json;

// ---- report helpers (campaign_report.cpp) -------------------------------------------------------

std::string fixed(double v, int digits = 4);
inline std::vector<double> to_vector(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }
core::ReportTable anova_table(const stats::AnovaTable& qa, std::string title);
std::string fit_quality(const stats::AnovaTable& qa);
json surface_summary(const stats::FittedModel& quad, const doe::Coding& c, const Eigen::VectorXd& calibrated_coded,
                     double measured, const std::string& test, const std::string& response, const std::string& unit);
stats::InverseUncertainty one_response_uncertainty(const Eigen::VectorXd& x, const Eigen::RowVectorXd& slope, double sigma, double se, int df);
core::Interval confidence_interval(const stats::InverseUncertainty& u, Eigen::Index i, const std::string& how);
// Inversion of one fitted response to `target`: "reached" within 0.1 % of it (at least 1e-6, for a target of 0).
InversionOptions one_target_inversion(std::uint64_t seed, double target);
// A calibrated factor's u and interval: the confidence interval of entry i when the inverse is a point
// (`point` identifiable), else factor f's range over the solution band (kind `band_kind`), else neither.
struct FactorInterval {
  std::optional<double> u;
  std::optional<core::Interval> interval;
};
FactorInterval factor_interval(const stats::InverseUncertainty* point, Eigen::Index i, const std::string& how, const SolutionBand& band,
                               const doe::Coding& coding, std::size_t f, const std::string& band_kind);

// The campaign's stages in order over one parameter set: each stage calibrates some parameters of
// `current` and appends its sections to the report and its figures to the summary.
struct Chain {
  const CampaignConfig& config;
  const BatchRunner& runner;
  const std::function<void(const std::string&, const std::string&)>& progress;
  core::ParameterSet current;
  CampaignResult result;
  std::set<std::uint64_t> seeds;

  void say(const std::string& stage, const std::string& message) const {
    if (progress) progress(stage, message);
  }

  // Requests, runs and calibrated values (campaign.cpp).
  std::map<std::string, std::vector<std::string>> factor_cache;
  const std::vector<std::string>& factors_of(const std::string& test, const json& cfg);
  RunRequest request(const std::string& test, const core::ParameterSet& params, std::uint64_t seed);
  std::string response_of(const std::string& test);
  void set(const std::string& name, double value, const std::string& stage, double low, double high,
           std::optional<double> uncertainty = {}, std::optional<core::Interval> interval = {});
  std::vector<double> run_batch(const std::vector<RunRequest>& reqs, const std::string& response, double per_si);
  static void set_into(core::ParameterSet& s, const std::string& name, double value);
  std::vector<RunRequest> design_requests(const std::string& test, const doe::Coding& coding, const Eigen::MatrixXd& natural);
  static std::string seed_note(const std::vector<RunRequest>& reqs);

  // The stages, one file each.
  void single_factor(const SingleFactorStage& st);  // campaign_single_factor.cpp
  void screening_and_surface();                     // campaign_screening.cpp
  // Replicates per screening run: the config's, or the power's for its effect of interest (campaign_noise.cpp).
  int screening_replicates(const doe::Coding& coding, const stats::ScreeningDesignSize& size);
  // The steepest path from the screening's centre; returns the best step, coded (campaign_path.cpp).
  struct PathRequest {
    const doe::Coding& coding;
    Eigen::VectorXd coefficients;        // first-order, coded
    std::vector<std::size_t> moving;     // significant factors, by |effect|
    double centre_response = 0, target = 0, noise_sd = 0;  // display units; noise 0 = unknown
    int replicates = 1;
    std::string response;
  };
  Eigen::VectorXd steepest_path(const PathRequest& request);
  void joint();                                     // campaign_joint.cpp
  void adaptive();                                  // campaign_adaptive.cpp

  // Verification runs with new seeds (campaign_verification.cpp).
  struct Verified {
    double mean = 0, sd = 0, error = 0, ci_low = 0, ci_high = 0, z = 0;
    bool consistent = false;
    std::vector<double> y;
    json snapshots = json::array();  // per run: {seed, files} (files empty when taken from the store)
  };
  Verified verify(const std::string& test, const Measurement& m);
  void verify_all();

  void calibrated_table();  // campaign_report.cpp
};

}  // namespace demcal::calib::detail
