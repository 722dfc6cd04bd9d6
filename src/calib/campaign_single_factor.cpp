// Campaign stage: a single-factor sweep, its fitted curve inverted to the measured value with an uncertainty.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "campaign_internal.hpp"
#include "demcal/stats/curve_fit.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/sample_summary.hpp"

namespace demcal::calib::detail {

void Chain::single_factor(const SingleFactorStage& st) {
  const std::string stage = "single-factor " + st.parameter;
  say(stage, fmt::format("{} runs of {}", st.values.size() * st.replicates, st.test));
  const std::string response = response_of(st.test);
  std::vector<RunRequest> reqs;
  for (double v : st.values)
    for (int r = 0; r < st.replicates; ++r) {
      core::ParameterSet s = current;
      set_into(s, st.parameter, v);
      reqs.push_back(request(st.test, s, config.seed + static_cast<std::uint64_t>(r)));
    }
  const auto y_all = run_batch(reqs, response, st.measured.per_si);
  Eigen::VectorXd x(static_cast<Eigen::Index>(st.values.size())), y(x.size());
  core::ReportTable table{fmt::format("{} sweep of {} ({} replicate(s) per value)", st.test, st.parameter, st.replicates),
                          {st.parameter, fmt::format("{} ({})", response, st.measured.unit)}, {}};
  json runs = json::array();
  for (std::size_t k = 0; k < st.values.size(); ++k) {
    const std::vector<double> reps(y_all.begin() + static_cast<std::ptrdiff_t>(k * st.replicates),
                                   y_all.begin() + static_cast<std::ptrdiff_t>((k + 1) * st.replicates));
    double mean = 0;
    for (double v : reps) mean += v / st.replicates;
    x[static_cast<Eigen::Index>(k)] = st.values[k];
    y[static_cast<Eigen::Index>(k)] = mean;
    table.rows.push_back({fixed(st.values[k]), fixed(mean)});
    json run{{"x", st.values[k]}, {"y", mean}, {"replicates", reps}};
    if (reps.size() >= 2) {
      const stats::SampleSummary sm = stats::summarize_sample(reps);
      run["ci95"] = {sm.ci_low, sm.ci_high};
    }
    runs.push_back(run);
  }
  const auto form = stats::parse_curve_form(st.form, "form");
  const stats::CurveFit fit = stats::fit_curve(x, y, form);
  const double target = st.measured.value * st.measured.per_si;
  const auto roots = stats::invert_curve(fit, target);
  const double lo = x.minCoeff(), hi = x.maxCoeff();  // the swept range
  // The fitted curve and its 95 % confidence band (of the fitted mean), for the sweep's figure.
  json curve{{"x", json::array()}, {"y", json::array()}, {"low", json::array()}, {"high", json::array()}};
  const double t = fit.df_residual > 0 ? stats::t_quantile(0.975, fit.df_residual) : std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k <= 50; ++k) {
    const double xk = lo + (hi - lo) * k / 50.0, yk = fit.evaluate(xk), half = t * fit.prediction_se(xk);
    curve["x"].push_back(xk), curve["y"].push_back(yk);
    if (std::isfinite(half)) curve["low"].push_back(yk - half), curve["high"].push_back(yk + half);
  }
  const double mid = 0.5 * (lo + hi);
  double chosen = mid;
  std::string how, uncertainty_note;
  std::optional<double> u_x;
  std::optional<core::Interval> interval;
  if (!roots.empty()) {
    chosen = *std::min_element(roots.begin(), roots.end(), [&](double a, double b) { return std::abs(a - mid) < std::abs(b - mid); });
    how = fmt::format("{} = {} inverts the fit to the measured {} {}", st.parameter, fixed(chosen), fixed(target), st.measured.unit);
    const double sigma = st.measured.spread * st.measured.per_si, se = fit.prediction_se(chosen);
    const auto u = one_response_uncertainty(Eigen::VectorXd::Constant(1, chosen), Eigen::RowVectorXd::Constant(1, fit.derivative(chosen)),
                                            sigma, se, fit.df_residual);
    if (u.identifiable) {
      u_x = u.standard_uncertainty[0];
      interval = confidence_interval(u, 0, "inverse prediction from the curve fit");
      uncertainty_note = fmt::format("Uncertainty: u = sqrt(sigma_y^2 + se_fit^2)/|f'| = sqrt({}^2 + {}^2)/{} = {}; 95 % interval [{}, {}] "
                                     "(t with {} effective df){}{}.", fixed(sigma, 3), fixed(std::isfinite(se) ? se : 0.0, 3),
                                     fixed(std::abs(fit.derivative(chosen)), 4), fixed(*u_x, 3), fixed(interval->low), fixed(interval->high),
                                     std::isfinite(u.dof) ? fixed(u.dof, 3) : "infinite",
                                     sigma == 0 ? "; the measured spread is not stated, so only the fit's error enters" : "",
                                     u.fit_error_known ? "" : "; the fit has no residual df, so its error is unknown and left out");
    } else {
      uncertainty_note = "Uncertainty: the fit is flat at the solution (f' = 0): no interval.";
    }
  } else {
    Eigen::Index best = 0;
    (y.array() - target).abs().minCoeff(&best);
    chosen = x[best];
    how = fmt::format("the measured {} {} is NOT reached by the fit inside [{}, {}]; kept the swept value with the closest "
                      "response, {} = {}", fixed(target), st.measured.unit, fixed(lo), fixed(hi), st.parameter, fixed(chosen));
  }
  set(st.parameter, chosen, fmt::format("single-factor sweep of {} ({} fit)", st.test, stats::to_string(form)), lo, hi, u_x, interval);
  core::ReportSection sec{stage, {}, {table}, {fmt::format("Fit: {} (R^2 = {:.4f}).", fit.equation(), fit.r2), how}};
  if (!uncertainty_note.empty()) sec.notes.push_back(uncertainty_note);
  result.report.sections.push_back(sec);
  result.summary["single_factor"].push_back({{"test", st.test},
                                             {"parameter", st.parameter},
                                             {"response", response},
                                             {"unit", st.measured.unit},
                                             {"runs", runs},
                                             {"fit", fit.equation()},
                                             {"coefficients", std::vector<double>(fit.coefficients.data(), fit.coefficients.data() + fit.coefficients.size())},
                                             {"form", stats::to_string(form)},
                                             {"r2", fit.r2},
                                             {"curve", curve},
                                             {"measured", target},
                                             {"measured_spread", st.measured.spread * st.measured.per_si},
                                             {"replicates", st.replicates},
                                             {"reached", !roots.empty()},
                                             {"calibrated", chosen},
                                             {"uncertainty", u_x ? json(*u_x) : json(nullptr)},
                                             {"interval", interval ? json::array({interval->low, interval->high}) : json(nullptr)}});
  say(stage, how);
}

}  // namespace demcal::calib::detail
