// Campaign stages on the screened factors: Plackett-Burman, steepest ascent, response surface and its inversion.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "campaign_internal.hpp"
#include "demcal/calib/inversion.hpp"
#include "demcal/doe/design.hpp"
#include "demcal/doe/factorial.hpp"
#include "demcal/doe/response_surface.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/sample_summary.hpp"

namespace demcal::calib::detail {

void Chain::screening_and_surface() {
  const ScreeningStage& sc = config.screening;
  const doe::Coding coding(sc.factors);
  const std::string response = response_of(sc.test);
  const double per_si = sc.measured.per_si, target = sc.measured.value * per_si;
  // Start from the centre of every screened range.
  for (std::size_t f = 0; f < coding.size(); ++f)
    set(coding.factor(f).name, coding.centre(f), "screening centre", coding.factor(f).low, coding.factor(f).high);

  // Stage 2: Plackett–Burman, each run replicated as the noise demands (campaign_noise.cpp). Replicate j
  // of every run takes seed + j (design_requests: a repeated point takes the next seed).
  const doe::Design pb = doe::plackett_burman(coding, sc.runs, sc.center_points);
  const auto n_pb = static_cast<Eigen::Index>(pb.runs());
  const stats::ScreeningDesignSize size{static_cast<int>(n_pb) - sc.center_points, sc.center_points, static_cast<int>(coding.size())};
  const int reps = screening_replicates(coding, size);
  const Eigen::MatrixXd pb_coded = pb.coded().replicate(reps, 1), pb_natural = pb.natural().replicate(reps, 1);
  say("screening", fmt::format("{} Plackett-Burman runs of {} ({} replicate(s) of {})", pb_coded.rows(), sc.test, reps, n_pb));
  const auto pb_requests = design_requests(sc.test, coding, pb_natural);
  const auto y_pb = run_batch(pb_requests, response, per_si);
  const Eigen::VectorXd ypb = Eigen::Map<const Eigen::VectorXd>(y_pb.data(), static_cast<Eigen::Index>(y_pb.size()));
  const auto names = coding.names();
  const auto fm = stats::fit(stats::ResponseModel::of_order(names, stats::ModelOrder::linear), pb_coded, ypb);
  const auto a = stats::anova(fm);
  std::vector<std::size_t> significant;
  core::ReportTable runs_table{reps > 1 ? fmt::format("Plackett-Burman runs (mean and sd of {} replicates each)", reps) : "Plackett-Burman runs", {}, {}};
  runs_table.header.push_back("run");
  for (const auto& n : names) runs_table.header.push_back(n);
  runs_table.header.push_back(fmt::format("{} ({})", response, sc.measured.unit));
  if (reps > 1) runs_table.header.push_back("sd");
  const Eigen::MatrixXd nat = pb.natural();
  for (Eigen::Index r = 0; r < n_pb; ++r) {
    std::vector<std::string> row{std::to_string(r + 1)};
    for (Eigen::Index f = 0; f < nat.cols(); ++f) row.push_back(fixed(nat(r, f)));
    std::vector<double> reps_y;
    for (int j = 0; j < reps; ++j) reps_y.push_back(ypb[r + j * n_pb]);
    if (reps > 1) {
      const auto sm = stats::summarize_sample(reps_y);
      row.push_back(fixed(sm.mean)), row.push_back(fixed(sm.sd, 3));
    } else {
      row.push_back(fixed(reps_y[0]));
    }
    runs_table.rows.push_back(row);
  }
  // Every effect has the same standard error (the design is orthogonal): its t interval, the
  // ANOVA's significance limit on |effect| and, for the Pareto chart, Lenth's, which needs no df.
  const double se_effect = 2 * fm.standard_errors[fm.model.find_term(stats::Term{{0}, false})];
  const double t_crit = fm.df_residual > 0 ? stats::t_quantile(1 - sc.alpha / 2, fm.df_residual) : std::numeric_limits<double>::quiet_NaN();
  const double t_limit = std::isfinite(se_effect) ? t_crit * se_effect : std::numeric_limits<double>::quiet_NaN();
  core::ReportTable effects{"Screening ANOVA (first-order model, coded units)",
                            {"factor", fmt::format("effect (2b, {})", sc.measured.unit), "95 % interval", "F", "p", "significant"}, {}};
  json eff = json::array();
  Eigen::VectorXd b(static_cast<Eigen::Index>(coding.size()));
  for (std::size_t f = 0; f < coding.size(); ++f) {
    const double coef = fm.coefficient(stats::Term{{static_cast<int>(f)}, false});
    b[static_cast<Eigen::Index>(f)] = coef;
    const auto& row = a.terms[f];
    const bool sig = std::isfinite(row.p) && row.p < sc.alpha;
    if (sig) significant.push_back(f);
    const double lo = 2 * coef - t_limit, hi = 2 * coef + t_limit;
    effects.rows.push_back({names[f], fixed(2 * coef), std::isfinite(t_limit) ? fmt::format("{} to {}", fixed(lo), fixed(hi)) : "-",
                            fixed(row.f), fixed(row.p, 3), sig ? "yes" : "no"});
    eff.push_back({{"factor", names[f]}, {"effect", 2 * coef}, {"p", std::isfinite(row.p) ? json(row.p) : json(nullptr)}, {"significant", sig},
                   {"ci95", std::isfinite(t_limit) ? json::array({lo, hi}) : json(nullptr)}});
  }
  std::sort(significant.begin(), significant.end(), [&](std::size_t i, std::size_t j) { return std::abs(b[static_cast<Eigen::Index>(i)]) > std::abs(b[static_cast<Eigen::Index>(j)]); });
  std::string sig_names;
  for (auto f : significant) sig_names += (sig_names.empty() ? "" : " > ") + names[f];
  result.report.sections.push_back({"Plackett-Burman screening", {}, {runs_table, effects},
                                    {fmt::format("Significant at alpha = {} (by |effect|): {}. R^2 = {:.4f}; the others stay at "
                                                 "the centre of their ranges.", sc.alpha, sig_names.empty() ? "none" : sig_names, a.r2),
                                     seed_note(pb_requests)}});
  // What this screening could see, from its own residual scatter: a reader of "not significant"
  // needs to know how large an effect that rules out.
  json detect = nullptr;
  const double rmse = fm.df_residual > 0 ? std::sqrt(fm.sse / fm.df_residual) : 0.0;
  if (rmse > 0) {
    const auto p = stats::screening_power(size, reps, sc.effect_of_interest.value_or(0.0), rmse, sc.alpha, sc.power);
    detect = {{"residual_sd", rmse}, {"power", sc.power}, {"detectable_effect", p.detectable_effect}, {"df", fm.df_residual}};
    std::string note = fmt::format("From the residual sd {} {} ({} df): an effect of {} {} or more is detected with power {} at alpha = {}.",
                                   fixed(rmse, 3), sc.measured.unit, fm.df_residual, fixed(p.detectable_effect, 3), sc.measured.unit,
                                   sc.power, sc.alpha);
    if (sc.effect_of_interest) {
      note += fmt::format(" The effect of interest, {} {}, had power {:.2f}.", fixed(*sc.effect_of_interest), sc.measured.unit, p.power);
      detect["power_at_effect_of_interest"] = p.power;
    }
    result.report.sections.back().notes.push_back(note);
  }
  const auto lenth = stats::lenth_analysis(fm);
  result.summary["screening"] = {{"effects", eff}, {"significant", json::array()}, {"r2", a.r2}, {"y", y_pb},
                                 {"response", response}, {"unit", sc.measured.unit}, {"alpha", sc.alpha}, {"replicates", reps},
                                 {"t_limit", std::isfinite(t_limit) ? json(t_limit) : json(nullptr)},
                                 {"lenth_me", std::isfinite(lenth.margin_of_error) ? json(lenth.margin_of_error) : json(nullptr)},
                                 {"detection", detect}};
  for (auto f : significant) result.summary["screening"]["significant"].push_back(names[f]);
  say("screening", "significant: " + (sig_names.empty() ? std::string("none") : sig_names));
  if (significant.empty()) {
    result.report.sections.back().notes.push_back("No factor is significant: the chain stops after screening; the "
                                                  "parameters stay at the centre of their ranges.");
    return;
  }

  // Stage 3: steepest ascent (or descent) towards the measured value from the centre (campaign_path.cpp).
  Eigen::VectorXd best_coded = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(coding.size()));
  if (config.ascent.enabled) {
    best_coded = steepest_path({coding, b, significant, fm.coefficients[0], target, rmse, reps, response});
  }

  // Stage 4: Box–Behnken (CCD for two factors) about the best point, inside the screened ranges.
  if (!config.box_behnken.enabled) return;
  std::vector<doe::Factor> local;
  for (auto f : significant) {
    const double hw = config.box_behnken.half_width;
    const double c = std::clamp(best_coded[static_cast<Eigen::Index>(f)], -1 + hw, 1 - hw);
    doe::Factor lf = coding.factor(f);
    lf.low = coding.to_natural(f, c - hw);
    lf.high = coding.to_natural(f, c + hw);
    local.push_back(lf);
  }
  const doe::Coding lc(local);
  // Box–Behnken needs three factors; two get a face-centred central composite, one a five-level line
  // (−1, −½, ½, 1 and the centre runs), each enough for a quadratic with lack of fit.
  auto one_factor_surface = [&] {
    Eigen::MatrixXd pts(4, 1);
    pts << -1, -0.5, 0.5, 1;
    return doe::with_center_points("five-level line", lc, pts, config.box_behnken.center_points);
  };
  const doe::Design surface = local.size() >= 3   ? doe::box_behnken(lc, config.box_behnken.center_points)
                              : local.size() == 2 ? doe::central_composite(lc, doe::CcdType::face_centred, config.box_behnken.center_points)
                                                  : one_factor_surface();
  // Non-significant factors at their centres; significant ones set per run.
  say("response surface", fmt::format("{} {} runs", surface.runs(), surface.kind()));
  const auto surface_requests = design_requests(sc.test, lc, surface.natural());
  const auto y_s = run_batch(surface_requests, response, per_si);
  const Eigen::VectorXd ys = Eigen::Map<const Eigen::VectorXd>(y_s.data(), static_cast<Eigen::Index>(y_s.size()));
  const auto quad = stats::fit(stats::ResponseModel::of_order(lc.names(), stats::ModelOrder::quadratic), surface.coded(), ys);
  const auto qa = stats::anova(quad);
  result.report.sections.push_back({"Response surface (" + surface.kind() + ")", {}, {anova_table(qa, "Response-surface ANOVA (quadratic, coded units)")},
                                    {fit_quality(qa), seed_note(surface_requests)}});

  // Stage 5: inversion to the measured value.
  const InversionOptions io = one_target_inversion(config.seed, target);
  ResponseTarget rt = model_target(response, quad, target);
  rt.spread = sc.measured.spread * per_si;
  const InversionResult inv = invert({rt}, static_cast<int>(lc.size()), io);
  const Eigen::VectorXd chosen = lc.point_to_natural(inv.chosen);
  // One factor: a point with a confidence interval; several: a surface of solutions, whose band
  // within the measurement and fit uncertainty gives each factor's range.
  std::optional<stats::InverseUncertainty> point;
  SolutionBand band;
  if (lc.size() == 1 && inv.target_reached)
    point = one_response_uncertainty(chosen, quad.gradient(inv.chosen).transpose() / lc.half_range(0), rt.spread,
                                     quad.prediction_se(inv.chosen), quad.df_residual);
  else if (inv.target_reached)
    band = solution_band({rt}, inv, static_cast<int>(lc.size()), io);
  core::ReportTable it{"Inversion to the measured value", {"factor", "calibrated", "solution set min", "solution set max", "u", "interval"}, {}};
  for (std::size_t f = 0; f < lc.size(); ++f) {
    const Eigen::Index fi = static_cast<Eigen::Index>(f);
    const auto [u, iv] = factor_interval(point ? &*point : nullptr, 0, "inverse prediction from the response surface", band, lc, f,
                                         "solution-set range (band |y - y*| <= 1.96 sqrt(sigma^2 + se^2); not a confidence interval)");
    set(lc.factor(f).name, chosen[fi], "response-surface inversion (" + inv.rule + ")", lc.factor(f).low, lc.factor(f).high, u, iv);
    const bool has_set = inv.solution_min.size() == static_cast<Eigen::Index>(lc.size());
    it.rows.push_back({lc.factor(f).name, fixed(chosen[fi]), has_set ? fixed(lc.to_natural(f, inv.solution_min[fi])) : "",
                       has_set ? fixed(lc.to_natural(f, inv.solution_max[fi])) : "", u ? fixed(*u, 3) : "",
                       iv ? fmt::format("[{}, {}]", fixed(iv->low), fixed(iv->high)) : ""});
  }
  std::vector<std::string> notes{inv.target_reached ? fmt::format("Predicted {} {} at the chosen point (target {}); {} solutions sampled.",
                                                                  fixed(inv.predicted.front()), sc.measured.unit, fixed(target), inv.solution_set.size())
                                                    : fmt::format("The target {} {} is NOT reached inside the surface's box; the best fit predicts {}.",
                                                                  fixed(target), sc.measured.unit, fixed(inv.predicted.front()))};
  if (point) notes.push_back("Interval: one factor, so the inverse is a point; u = sqrt(sigma_y^2 + se_fit^2)/|dy/dx| at the solution, "
                             "95 % interval with a t coverage factor (Welch-Satterthwaite df).");
  if (band.points > 0)
    notes.push_back(fmt::format("Interval: the inverse is a surface of solutions, so each factor's interval is its range over the {} sampled "
                                "points of the box whose prediction is within 1.96 sqrt(sigma^2 + se_fit^2) of the measured value "
                                "(sigma = {} {}{}); a range over a solution set, not a confidence interval. Joint calibration of "
                                "several responses makes it a point.", band.points, fixed(rt.spread, 3), sc.measured.unit,
                                rt.spread == 0 ? ", not stated: only the fit's error widens the band" : ""));
  result.report.sections.push_back({"Inversion", {}, {it}, notes});
  result.summary["inversion"] = {{"reached", inv.target_reached}, {"predicted", inv.predicted.front()}};
  result.summary["surface"] = surface_summary(quad, lc, inv.chosen, target, sc.test, response, sc.measured.unit);
  result.summary["surface"]["r2"] = qa.r2;
  result.summary["surface"]["kind"] = surface.kind();
}

}  // namespace demcal::calib::detail
