// The campaign report's shared pieces: number format, ANOVA and fit summaries, surface data, intervals, the final table.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "campaign_internal.hpp"

namespace demcal::calib::detail {

std::string fixed(double v, int digits) { return fmt::format("{:.{}g}", v, digits); }

core::ReportTable anova_table(const stats::AnovaTable& qa, std::string title) {
  core::ReportTable qt{std::move(title), {"source", "SS", "df", "MS", "F", "p"}, {}};
  auto add_row = [&](const stats::AnovaRow& r) {
    qt.rows.push_back({r.source, fixed(r.ss), std::to_string(r.df), std::isfinite(r.ms) ? fixed(r.ms) : "", std::isfinite(r.f) ? fixed(r.f) : "",
                       std::isfinite(r.p) ? fixed(r.p, 3) : ""});
  };
  add_row(qa.model);
  for (const auto& r : qa.terms) add_row(r);
  add_row(qa.residual);
  if (qa.lack_of_fit) add_row(*qa.lack_of_fit);
  if (qa.pure_error) add_row(*qa.pure_error);
  add_row(qa.total);
  return qt;
}

std::string fit_quality(const stats::AnovaTable& qa) {
  const std::string lof = qa.lack_of_fit ? fmt::format("lack of fit p = {:.3g} ({})", qa.lack_of_fit->p,
                                                       qa.lack_of_fit->p < 0.05 ? "significant: the quadratic misses structure" : "not significant")
                                         : "no lack-of-fit test (no replicated points)";
  return fmt::format("R^2 = {:.4f}, adjusted {:.4f}, predicted {:.4f}; {}.", qa.r2, qa.adj_r2, qa.pred_r2, lof);
}

// What a response-surface figure needs (io/campaign_figures.cpp draws it): the quadratic in coded
// units, its box, the design points with their responses, fitted values and residuals, the
// calibrated point and the measured value.
json surface_summary(const stats::FittedModel& quad, const doe::Coding& c, const Eigen::VectorXd& calibrated_coded,
                     double measured, const std::string& test, const std::string& response, const std::string& unit) {
  json s{{"test", test}, {"response", response}, {"unit", unit}, {"model", "quadratic"}, {"factors", c.names()},
         {"measured", measured}, {"coefficients", to_vector(quad.coefficients)}, {"y", to_vector(quad.y)},
         {"fitted", to_vector(quad.fitted)}, {"residuals", to_vector(quad.residuals)},
         {"calibrated_coded", to_vector(calibrated_coded)}, {"calibrated", to_vector(c.point_to_natural(calibrated_coded))}};
  for (std::size_t f = 0; f < c.size(); ++f) {
    s["low"].push_back(c.factor(f).low);
    s["high"].push_back(c.factor(f).high);
  }
  s["design_coded"] = json::array();
  for (Eigen::Index r = 0; r < quad.x.rows(); ++r) s["design_coded"].push_back(to_vector(quad.x.row(r).transpose()));
  return s;
}

// The inverse-prediction uncertainty of x̂ (k factors) from one fitted response of slope 1 × k.
stats::InverseUncertainty one_response_uncertainty(const Eigen::VectorXd& x, const Eigen::RowVectorXd& slope, double sigma, double se, int df) {
  return stats::inverse_uncertainty(x, Eigen::MatrixXd(slope), {{sigma, se, df}});
}

core::Interval confidence_interval(const stats::InverseUncertainty& u, Eigen::Index i, const std::string& how) {
  return {u.low[i], u.high[i], fmt::format("95% confidence ({}; coverage factor {:.3g})", how, u.coverage_factor)};
}

InversionOptions one_target_inversion(std::uint64_t seed, double target) {
  InversionOptions io;
  io.seed = seed;
  io.tolerance = std::max(1e-6, 1e-3 * std::abs(target));
  return io;
}

FactorInterval factor_interval(const stats::InverseUncertainty* point, Eigen::Index i, const std::string& how, const SolutionBand& band,
                               const doe::Coding& coding, std::size_t f, const std::string& band_kind) {
  if (point && point->identifiable) return {point->standard_uncertainty[i], confidence_interval(*point, i, how)};
  const auto fi = static_cast<Eigen::Index>(f);
  if (band.points > 0) return {{}, core::Interval{coding.to_natural(f, band.min[fi]), coding.to_natural(f, band.max[fi]), band_kind}};
  return {};
}

// One table of every calibrated parameter with its uncertainty and interval.
void Chain::calibrated_table() {
  core::ReportTable t{"Calibrated parameters", {"parameter", "value", "unit", "u", "interval", "interval kind", "identified", "stage"}, {}};
  json not_identified = json::array();
  for (const auto& p : current.parameters) {
    if (p.source != "calibrated") continue;
    // A screened factor that was not significant, or a sweep that never ran, keeps its range's centre:
    // the data said nothing about it, and the value must not be read as calibrated.
    const bool centre = p.stage == "screening centre" || p.stage.starts_with("sweep centre");
    if (centre) not_identified.push_back(p.name);
    t.rows.push_back({p.name, fixed(p.value), p.unit, p.uncertainty ? fixed(*p.uncertainty, 3) : "",
                      p.interval ? fmt::format("[{}, {}]", fixed(p.interval->low), fixed(p.interval->high)) : "",
                      p.interval ? p.interval->kind : "", centre ? "NO: left at its range's centre" : "yes", p.stage});
  }
  result.summary["not_identified"] = not_identified;
  result.report.sections.push_back({"Calibrated parameters", {}, {t},
                                    {"u is one standard uncertainty (first order: measurement spread and the fit's standard error at the "
                                     "solution, propagated through the fitted response's slope); a confidence interval is the estimate "
                                     "+- t u; a solution-set range is where the parameter may lie on a surface of solutions and is not a "
                                     "confidence interval. Parameters without either were not found by inverting a fit."}});
}

}  // namespace demcal::calib::detail
