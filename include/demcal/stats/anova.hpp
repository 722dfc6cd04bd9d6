// Analysis of variance of a fitted response model, with lack of fit and Lenth's method.
// SS_T = Σ(y−ȳ)², SS_E = Σ(y−ŷ)², SS_term = SS_E(model without term) − SS_E(model) (partial,
// "type III"), F = MS_term / MS_E, p = P(F(df_term, df_E) > F); SS_E = SS_LOF + SS_PE with
// SS_PE = Σ_groups Σ(y − ȳ_group)² over replicated factor settings.
#pragma once
#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "demcal/stats/response_model.hpp"

namespace demcal::stats {

struct AnovaRow {
  std::string source;
  double ss = 0;
  int df = 0;
  double ms = 0;
  double f = 0;  // NaN where no test is made
  double p = 0;  // NaN where no test is made
};

struct AnovaTable {
  std::vector<AnovaRow> terms;         // one per estimable non-intercept term, model order
  AnovaRow model;                      // all terms but the intercept (and curvature)
  std::optional<AnovaRow> curvature;   // centre points against the factorial points
  AnovaRow residual;
  std::optional<AnovaRow> lack_of_fit; // only with replicated settings and df_LOF > 0
  std::optional<AnovaRow> pure_error;
  AnovaRow total;                      // corrected total
  double r2 = 0, adj_r2 = 0, pred_r2 = 0, press = 0;
  double adeq_precision = 0;  // (max ŷ − min ŷ) / √(p·MS_E/n), Design-Expert's signal/noise
  double std_dev = 0, mean = 0, cv_percent = 0;

  const AnovaRow& term(const std::string& source) const;  // throws if absent
};

AnovaTable anova(const FittedModel& fm);

// Pure error of runs at identical settings (rows of x equal within 1e-9): SS_PE and its df = n − groups.
struct PureError {
  double ss = 0;
  int df = 0;
};
PureError pure_error(const Eigen::MatrixXd& x, const Eigen::VectorXd& y);

// Lenth (1989) pseudo standard error for unreplicated two-level designs, effects = 2·b.
// s0 = 1.5·median|c|, PSE = 1.5·median{|c| : |c| < 2.5 s0}, d = m/3,
// ME = t(0.975, d)·PSE, SME = t((1 + 0.95^(1/m))/2, d)·PSE.
struct LenthAnalysis {
  std::vector<std::string> names;
  Eigen::VectorXd effects;
  double pse = 0, margin_of_error = 0, simultaneous_margin_of_error = 0, df = 0;
};
LenthAnalysis lenth_analysis(std::vector<std::string> names, const Eigen::VectorXd& effects);
// All first-order terms of a fitted two-level model (dummy factors included).
LenthAnalysis lenth_analysis(const FittedModel& fm);

}  // namespace demcal::stats
