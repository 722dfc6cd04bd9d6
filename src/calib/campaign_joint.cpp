// Campaign stage: joint calibration of several responses over one response-surface design.
#include <cmath>
#include <fmt/format.h>

#include "campaign_internal.hpp"
#include "demcal/calib/inversion.hpp"
#include "demcal/doe/design.hpp"
#include "demcal/doe/response_surface.hpp"

namespace demcal::calib::detail {

void Chain::joint() {
  const JointStage& js = config.joint;
  const doe::Coding coding(js.factors);
  const doe::Design design = js.design == "ccd" ? doe::central_composite(coding, doe::CcdType::face_centred, js.center_points)
                                                : doe::box_behnken(coding, js.center_points);
  say("joint", fmt::format("{} {} points x {} tests", design.runs(), design.kind(), js.tests.size()));
  const std::size_t k = coding.size(), m = js.tests.size();
  core::ReportSection sec{fmt::format("Joint calibration of {} responses ({}, {} points)", m, design.kind(), design.runs()), {}, {}, {}};
  core::ReportTable runs{"Joint design runs", {"run"}, {}};
  for (const auto& n : coding.names()) runs.header.push_back(n);
  const Eigen::MatrixXd nat = design.natural();
  for (Eigen::Index r = 0; r < nat.rows(); ++r) {
    runs.rows.push_back({std::to_string(r + 1)});
    for (Eigen::Index f = 0; f < nat.cols(); ++f) runs.rows.back().push_back(fixed(nat(r, f)));
  }
  std::vector<stats::FittedModel> fits;
  std::vector<ResponseTarget> targets;
  std::vector<std::string> responses;
  for (std::size_t t = 0; t < m; ++t) {
    const JointResponse& jr = js.tests[t];
    const std::string response = response_of(jr.test);
    const double per_si = jr.measured.per_si, target = jr.measured.value * per_si;
    const auto y = run_batch(design_requests(jr.test, coding, nat), response, per_si);
    const Eigen::VectorXd yv = Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(y.size()));
    runs.header.push_back(fmt::format("{} ({})", response, jr.measured.unit));
    for (std::size_t r = 0; r < y.size(); ++r) runs.rows[r].push_back(fixed(y[r]));
    fits.push_back(stats::fit(stats::ResponseModel::of_order(coding.names(), stats::ModelOrder::quadratic), design.coded(), yv));
    const auto qa = stats::anova(fits.back());
    sec.tables.push_back(anova_table(qa, fmt::format("{}: {} ANOVA (quadratic, coded units)", jr.test, response)));
    // σ_k weights the responses against each other and sets the intervals. Unstated, it is the
    // scatter of the centre runs: a lab value cannot be known better than the test repeats.
    double sigma = jr.measured.spread * per_si;
    std::string sigma_how = "measured spread";
    if (sigma == 0) {
      std::vector<double> centre;
      for (Eigen::Index r = 0; r < design.coded().rows(); ++r)
        if (design.coded().row(r).cwiseAbs().maxCoeff() < 1e-12) centre.push_back(y[static_cast<std::size_t>(r)]);
      double mean = 0, ss = 0;
      for (double v : centre) mean += v / static_cast<double>(centre.size());
      for (double v : centre) ss += (v - mean) * (v - mean);
      sigma = centre.size() > 1 ? std::sqrt(ss / static_cast<double>(centre.size() - 1)) : 0.0;
      sigma_how = fmt::format("not stated: sd of the {} centre runs", centre.size());
      if (!(sigma > 0))
        throw InputError(fmt::format("joint.tests[{}].measured.spread", t),
                         fmt::format("is not stated and the centre runs of '{}' do not scatter; state the lab measurement's spread", jr.test));
    }
    sec.notes.push_back(fmt::format("{} ({}): {} Measured {} {}, sigma = {} {} ({}).", jr.test, response, fit_quality(qa), fixed(target),
                                    jr.measured.unit, fixed(sigma, 3), jr.measured.unit, sigma_how));
    targets.push_back(model_target(response, fits.back(), target, 1 / (sigma * sigma)));
    targets.back().spread = sigma;
    responses.push_back(response);
  }
  sec.tables.insert(sec.tables.begin(), runs);

  // x̂ = argmin Σ_k ((ŷ_k − y*_k)/σ_k)²: invert()'s weighted misfit with w_k = 1/σ_k² has the same
  // minimiser. Its tolerance is 1 % of σ per response, so "reached" means every response is matched.
  double w_sum = 0;
  for (const auto& t : targets) w_sum += t.weight;
  InversionOptions io;
  io.seed = config.seed;
  io.tolerance = 0.01 * std::sqrt(static_cast<double>(m) / w_sum);
  const InversionResult inv = invert(targets, static_cast<int>(k), io);
  const Eigen::VectorXd x_nat = coding.point_to_natural(inv.chosen);
  Eigen::MatrixXd J(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(k));
  std::vector<stats::ResponseUncertainty> ru;
  double chi2 = 0;
  for (std::size_t t = 0; t < m; ++t) {
    const Eigen::VectorXd g = fits[t].gradient(inv.chosen);
    for (std::size_t f = 0; f < k; ++f) J(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(f)) = g[static_cast<Eigen::Index>(f)] / coding.half_range(f);
    ru.push_back({targets[t].spread, fits[t].prediction_se(inv.chosen), fits[t].df_residual});
    chi2 += std::pow((targets[t].predict(inv.chosen) - targets[t].target) / targets[t].spread, 2);
  }
  const stats::InverseUncertainty u = stats::inverse_uncertainty(x_nat, J, ru);
  const SolutionBand band = u.identifiable ? SolutionBand{} : solution_band(targets, inv, static_cast<int>(k), io);
  core::ReportTable ct{"Joint calibration", {"factor", "calibrated", "u", "95 % interval"}, {}};
  json jf = json::array();
  for (std::size_t f = 0; f < k; ++f) {
    const Eigen::Index fi = static_cast<Eigen::Index>(f);
    const auto [uf, iv] = factor_interval(&u, fi, "joint fit, (J^T W J)^-1", band, coding, f,
                                          "solution-set range (not unique; band |y_k - y*_k| <= 1.96 sqrt(sigma_k^2 + se_k^2); not a confidence interval)");
    set(coding.factor(f).name, x_nat[fi], fmt::format("joint calibration to {} responses", m), coding.factor(f).low, coding.factor(f).high, uf, iv);
    ct.rows.push_back({coding.factor(f).name, fixed(x_nat[fi]), uf ? fixed(*uf, 3) : "",
                       iv ? fmt::format("[{}, {}]{}", fixed(iv->low), fixed(iv->high), u.identifiable ? "" : " (range)") : ""});
    jf.push_back({{"name", coding.factor(f).name}, {"calibrated", x_nat[fi]}, {"uncertainty", uf ? json(*uf) : json(nullptr)},
                  {"interval", iv ? json::array({iv->low, iv->high}) : json(nullptr)}, {"interval_kind", iv ? json(iv->kind) : json(nullptr)}});
  }
  sec.tables.push_back(ct);
  std::string predicted;
  for (std::size_t t = 0; t < m; ++t)
    predicted += fmt::format("{}{} {} (measured {})", t ? ", " : "", responses[t], fixed(inv.predicted[t]), fixed(targets[t].target));
  sec.notes.push_back(fmt::format("Calibrated point minimises sum_k ((y_k(x) - y*_k)/sigma_k)^2 over the design box (NLopt, {} starts): "
                                  "chi^2 = {:.3g} with {} responses and {} factors; predicted {}.", io.solution_samples + 1, chi2, m, k, predicted));
  if (u.identifiable)
    sec.notes.push_back(fmt::format("Intervals: Cov(x) = (J^T W J)^-1, J the Jacobian of the fitted responses at the optimum (natural units), "
                                    "W = diag(1/(sigma_k^2 + se_k^2)); x +- {:.3g} u ({}).", u.coverage_factor,
                                    u.dof > 1e6 ? std::string("normal: the fit's error is negligible") : fixed(u.dof, 3) + " Welch-Satterthwaite df"));
  else
    sec.notes.push_back(fmt::format("The solution is NOT unique: J^T W J has rank {} < {} factors (fewer independent responses than factors), "
                                    "so the inverse is still a set of solutions. The point shown is the solution closest to the design centre; "
                                    "each interval is the factor's range over {} sampled points of the box within the measurement and fit "
                                    "uncertainty of every response, not a confidence interval.", u.rank, k, band.points));
  result.report.sections.push_back(sec);
  json jr = json::array();
  for (std::size_t t = 0; t < m; ++t) {
    jr.push_back(surface_summary(fits[t], coding, inv.chosen, targets[t].target, js.tests[t].test, responses[t], js.tests[t].measured.unit));
    jr.back()["sigma"] = targets[t].spread;
    jr.back()["r2"] = stats::anova(fits[t]).r2;
  }
  result.summary["joint"] = {{"design", design.kind()}, {"factors", jf}, {"responses", jr}, {"identifiable", u.identifiable},
                             {"rank", u.rank}, {"chi2", chi2}, {"reached", inv.target_reached}};
  say("joint", u.identifiable ? "calibrated point with intervals" : "solution is not unique (a set)");
}

}  // namespace demcal::calib::detail
