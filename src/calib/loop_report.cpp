// The loop's report (Markdown/JSON tables) and summary (JSON with every record, for plots and scripts):
// per round the fit, misfit, structure and candidates; before and after, RMSE, the largest relative
// error, χ²/dof, and per test the offset Σ(y − ŷ)/u² / Σ1/u² ± 1/√Σ1/u² (display units).
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "loop_internal.hpp"

namespace demcal::calib::detail {

using nlohmann::json;

std::string g4(double v) { return std::isnan(v) ? "-" : fmt::format("{:.4g}", v); }
std::string pval(double p) { return std::isnan(p) ? "-" : p < 1e-4 ? "<0.0001" : fmt::format("{:.4f}", p); }

namespace {

struct ErrorMetrics {
  std::map<std::string, double> rmse;  // per test, display units
  // Per test, the weighted mean of measured − model, Σ(y − ŷ)/u² / Σ1/u², and its standard error
  // 1/√Σ1/u² (display units): the offset that a between-tests difference stands for.
  std::map<std::string, std::pair<double, double>> offset;
  double max_relative = 0, chi2_per_point = 0;
};

ErrorMetrics metrics(const MeasurementData& d, const std::vector<double>& y, const std::vector<std::string>& response_of) {
  ErrorMetrics e;
  std::map<std::string, std::pair<double, int>> acc;
  std::map<std::string, std::pair<double, double>> weighted;  // Σ(y − ŷ)/u², Σ1/u²
  int n = 0;
  for (std::size_t i = 0; i < d.records.size(); ++i) {
    if (std::isnan(y[i])) continue;
    const auto& r = d.records[i];
    const double f = per_si(d, response_of[i]);
    acc[r.test].first += std::pow((r.value - y[i]) * f, 2);
    acc[r.test].second += 1;
    const double w = 1 / std::pow(r.uncertainty * f, 2);
    weighted[r.test].first += (r.value - y[i]) * f * w;
    weighted[r.test].second += w;
    e.max_relative = std::max(e.max_relative, std::abs(r.value - y[i]) / std::abs(r.value));
    e.chi2_per_point += std::pow((r.value - y[i]) / r.uncertainty, 2);
    ++n;
  }
  for (const auto& [t, a] : acc) e.rmse[t] = std::sqrt(a.first / a.second);
  for (const auto& [t, w] : weighted) e.offset[t] = {w.first / w.second, 1 / std::sqrt(w.second)};
  if (n > 0) e.chi2_per_point /= n;
  return e;
}

json fit_json(const MeasurementData& data, const std::vector<std::string>& response_of, const ModelFit& m) {
  json j{{"effects", m.effects}, {"chi2", m.chi2}, {"n", m.n}, {"k", m.k}, {"aic", m.aic}, {"bic", m.bic},
         {"chi2_p", std::isnan(m.chi2_p) ? json(nullptr) : json(m.chi2_p)}, {"heldout_chi2", m.heldout_chi2},
         {"consistent_with_noise", m.consistent_with_noise}, {"heldout_unmoved", m.heldout_unmoved}, {"parameters", json::array()}, {"records", json::array()},
         {"structure", json::array()}};
  for (std::size_t j2 = 0; j2 < m.free.size(); ++j2)
    j["parameters"].push_back({{"name", m.free[j2].name}, {"value", m.estimate[j2]},
                               {"standard_error", std::isnan(m.standard_error[j2]) ? json(nullptr) : json(m.standard_error[j2])},
                               {"low", m.free[j2].low}, {"high", m.free[j2].high}, {"effect", m.free[j2].effect}});
  for (std::size_t i = 0; i < data.records.size(); ++i) {
    const auto& r = data.records[i];
    const double f = per_si(data, response_of[i]);
    json c = json::object();
    for (const auto& [name, v] : r.conditions) c[name] = v * per_si(data, name);
    json rec{{"test", r.test}, {"response", response_of[i]}, {"unit", data.units.count(response_of[i]) ? data.units.at(response_of[i]) : "SI"},
             {"conditions", c}, {"measured", r.value * f}, {"uncertainty", r.uncertainty * f},
             {"predicted", m.predicted[i] * f}, {"residual", m.residual[i]}};
    if (!m.heldout_predicted.empty() && !std::isnan(m.heldout_predicted[i]))
      rec["heldout_predicted"] = m.heldout_predicted[i] * f, rec["heldout_residual"] = m.heldout_residual[i];
    j["records"].push_back(rec);
  }
  for (const auto& s : m.structure)
    j["structure"].push_back({{"test", s.test}, {"covariate", s.covariate}, {"kind", s.kind}, {"estimate", s.estimate},
                              {"statistic", s.statistic}, {"p", s.p}, {"p_adjusted", s.p_adjusted}, {"significant", s.significant}});
  return j;
}

core::ReportSection round_section(const LoopRound& round, std::size_t index) {
  const ModelFit& m = round.model;
  core::ReportSection s;
  s.title = fmt::format("Round {}: model {}", index + 1, m.effects.empty() ? "as declared" : "+ " + fmt::format("{}", fmt::join(m.effects, " + ")));
  core::ReportTable pt{"Fitted parameters (standard error from the Jacobian of the standardized residuals)",
                       {"parameter", "value", "standard error", "range", "effect"}, {}};
  for (std::size_t j = 0; j < m.free.size(); ++j)
    pt.rows.push_back({m.free[j].name, g4(m.estimate[j]), g4(m.standard_error[j]), fmt::format("[{}, {}]", m.free[j].low, m.free[j].high),
                       m.free[j].effect.empty() ? "declared" : m.free[j].effect});
  core::ReportTable mt{"Misfit", {"chi2", "n", "k", "chi2/dof", "p (chi2)", "lack of fit F", "p (LOF)", "AIC", "BIC", "held-out chi2/n"}, {}};
  const double dof = m.n - m.k;
  mt.rows.push_back({g4(m.chi2), std::to_string(m.n), std::to_string(m.k), dof > 0 ? g4(m.chi2 / dof) : "-", pval(m.chi2_p),
                     m.lof_p < 0 ? "-" : g4(m.lof_f), m.lof_p < 0 ? "-" : pval(m.lof_p), g4(m.aic), g4(m.bic),
                     m.heldout_residual.empty() ? "-" : g4(m.heldout_chi2 / m.n)});
  core::ReportTable st{"Structure of the residuals (Holm-corrected over all tests made)",
                       {"test", "covariate", "kind", "estimate", "statistic", "p", "p (Holm)", "significant"}, {}};
  for (const auto& f : m.structure)
    st.rows.push_back({f.test, f.covariate, f.kind, g4(f.estimate), g4(f.statistic), pval(f.p), pval(f.p_adjusted), f.significant ? "YES" : "no"});
  s.tables = {pt, mt, st};
  if (!round.candidates.empty()) {
    core::ReportTable ct{"Candidate effects", {"effect", "chi2", "dAIC", "dBIC", "LR p", "removes the structure", "held-out chi2 ratio", "verdict"}, {}};
    for (const auto& c : round.candidates)
      ct.rows.push_back({c.effect, g4(c.fit.chi2), g4(c.delta_aic), g4(c.delta_bic), pval(c.lr_p), c.explains ? "yes" : "no",
                         c.heldout_ratio < 0 ? "-" : g4(c.heldout_ratio), c.verdict});
    s.tables.push_back(ct);
    const auto passed = std::count_if(round.candidates.begin(), round.candidates.end(), [](const auto& c) { return !std::isnan(c.evidence_ratio); });
    if (passed > 0)
      s.notes.push_back(fmt::format("{} other candidate(s) passed every test. The rule adopts the lowest AIC of those that pass; an evidence "
                                    "ratio exp(dAIC/2) below about 10 means the data barely prefer the adopted effect, and a measurement "
                                    "that separates the two (another condition, another test) would decide it.", passed));
  }
  for (const auto& u : m.heldout_unmoved)
    s.notes.push_back(fmt::format("The leave-one-out refit without {} could not move from the full fit although the other conditions "
                                  "pull it (a bound holds it, or no step lowered their chi2): its held-out prediction is the in-sample one and tests nothing.", u));
  return s;
}

core::ReportSection before_and_after(const MeasurementData& data, const LoopFacts& facts, const ModelFit& first,
                                      const LoopResult& result) {
  const ModelFit& current = result.final_model;
  const ErrorMetrics b_in = metrics(data, first.predicted, facts.response_of), a_in = metrics(data, current.predicted, facts.response_of);
  const ErrorMetrics b_out = metrics(data, first.heldout_predicted, facts.response_of), a_out = metrics(data, current.heldout_predicted, facts.response_of);
  core::ReportSection ba;
  ba.title = "Error before and after";
  core::ReportTable t{"Declared model vs final model", {"metric", "before", "after"}, {}};
  auto unit_of = [&](const std::string& test) {
    for (std::size_t i = 0; i < data.records.size(); ++i)
      if (data.records[i].test == test && data.units.count(facts.response_of[i])) return data.units.at(facts.response_of[i]);
    return std::string("SI");
  };
  for (const auto& [test, v] : b_in.rmse) {
    const std::string unit = unit_of(test);
    t.rows.push_back({fmt::format("RMSE {} in-sample ({})", test, unit), g4(v), g4(a_in.rmse.at(test))});
    if (b_out.rmse.count(test) && a_out.rmse.count(test))
      t.rows.push_back({fmt::format("RMSE {} held-out ({})", test, unit), g4(b_out.rmse.at(test)), g4(a_out.rmse.at(test))});
  }
  t.rows.push_back({"max relative error in-sample", g4(b_in.max_relative), g4(a_in.max_relative)});
  t.rows.push_back({"max relative error held-out", g4(b_out.max_relative), g4(a_out.max_relative)});
  t.rows.push_back({"chi2/dof in-sample", g4(first.chi2 / std::max(1, first.n - first.k)), g4(current.chi2 / std::max(1, current.n - current.k))});
  t.rows.push_back({"chi2/n held-out", g4(b_out.chi2_per_point), g4(a_out.chi2_per_point)});
  ba.tables.push_back(t);
  ba.notes.push_back("The loop ended because: " + result.ended_because + ".");
  if (result.ended_because != "residuals consistent with noise") {
    ba.notes.push_back(fmt::format("Misfit left: chi2 {:.4g} on {} dof (p {}){}.", current.chi2, current.n - current.k, pval(current.chi2_p),
                                   current.lof_p < 0 ? "" : fmt::format(", lack of fit against the replicates F {:.3g} (p {})", current.lof_f, pval(current.lof_p))));
    for (const auto& s : current.structure) {
      if (!s.significant) continue;
      if (s.kind != "between tests") {
        ba.notes.push_back(fmt::format("Unexplained structure: {} of the {} residuals against {} (p {} after Holm).", s.kind, s.test, s.covariate, pval(s.p_adjusted)));
        continue;
      }
      ba.notes.push_back(fmt::format("Unexplained structure: the residuals differ between tests (p {} after Holm).", pval(s.p_adjusted)));
      std::vector<std::string> per_test;
      for (const auto& [test, o] : a_in.offset) per_test.push_back(fmt::format("{} {:.4g} +- {:.2g} {}", test, o.first, o.second, unit_of(test)));
      ba.notes.push_back(fmt::format("Measured minus model, weighted mean per test: {}. A test whose readings sit off the model by a constant no "
                                     "effect explains points to that test: an instrument's zero, a protocol the model does not share, or "
                                     "a fixed parameter that only it depends on.", fmt::join(per_test, "; ")));
    }
  }
  return ba;
}

}  // namespace

void fill_report_and_summary(const LoopConfig& config, const MeasurementData& data, const LoopFacts& facts, const ModelFit& first, LoopResult& result) {
  const ModelFit& current = result.final_model;
  core::Report& rep = result.report;
  rep.title = "Closing the loop: " + config.name;
  core::ReportSection intro;
  intro.title = "Data and model";
  intro.notes.push_back(fmt::format("{} records of {} condition(s) from {}; tests: {}; profile {}, seed {}.", data.records.size(),
                                    facts.conditions, data.source, fmt::join(facts.tests, ", "), config.profile, config.seed));
  intro.notes.push_back(fmt::format("Candidate effects: {}. Adoption: dAIC <= -{}, dBIC < 0, likelihood-ratio p < {}, the strongest flagged "
                                    "structure no longer significant (Holm p >= {}), held-out chi2 at most {} of the current model's.",
                                    fmt::join(config.candidates, ", "), config.min_aic_gain, config.alpha, config.structure_alpha,
                                    config.max_heldout_ratio));
  intro.notes.push_back("Of several candidates that pass, the one of lowest AIC is adopted; the others are listed with their AIC "
                        "above it and the evidence ratio exp(dAIC/2). Held-out predictions refit without the condition by "
                        "Gauss-Newton steps from the full fit, with the full fit's Jacobian.");
  rep.sections.push_back(intro);
  for (std::size_t k = 0; k < result.rounds.size(); ++k) rep.sections.push_back(round_section(result.rounds[k], k));
  rep.sections.push_back(before_and_after(data, facts, first, result));

  const ErrorMetrics b_in = metrics(data, first.predicted, facts.response_of), a_in = metrics(data, current.predicted, facts.response_of);
  const ErrorMetrics b_out = metrics(data, first.heldout_predicted, facts.response_of), a_out = metrics(data, current.heldout_predicted, facts.response_of);
  json& sm = result.summary;
  sm["ended_because"] = result.ended_because;
  sm["effects"] = current.effects;
  sm["rounds"] = json::array();
  for (const auto& r : result.rounds) {
    json rj{{"model", fit_json(data, facts.response_of, r.model)}, {"candidates", json::array()}};
    for (const auto& c : r.candidates)
      rj["candidates"].push_back({{"effect", c.effect}, {"fit", fit_json(data, facts.response_of, c.fit)}, {"chi2", c.fit.chi2}, {"aic", c.fit.aic}, {"bic", c.fit.bic}, {"delta_aic", c.delta_aic},
                                  {"delta_bic", c.delta_bic}, {"lr_p", c.lr_p}, {"explains", c.explains},
                                  {"heldout_ratio", c.heldout_ratio}, {"adopted", c.adopted}, {"verdict", c.verdict},
                                  {"aic_behind_adopted", std::isnan(c.aic_behind_adopted) ? json(nullptr) : json(c.aic_behind_adopted)},
                                  {"evidence_ratio", std::isnan(c.evidence_ratio) ? json(nullptr) : json(c.evidence_ratio)}});
    sm["rounds"].push_back(rj);
  }
  sm["before"] = fit_json(data, facts.response_of, first);
  sm["after"] = fit_json(data, facts.response_of, current);
  auto offsets_json = [](const ErrorMetrics& e) {
    json o = json::object();
    for (const auto& [test, v] : e.offset) o[test] = {{"mean", v.first}, {"standard_error", v.second}};
    return o;
  };
  sm["metrics"] = {{"before", {{"rmse", b_in.rmse}, {"offset", offsets_json(b_in)}, {"max_relative", b_in.max_relative}, {"chi2_dof", first.chi2 / std::max(1, first.n - first.k)},
                               {"heldout_rmse", b_out.rmse}, {"heldout_max_relative", b_out.max_relative}, {"heldout_chi2_n", b_out.chi2_per_point}}},
                   {"after", {{"rmse", a_in.rmse}, {"offset", offsets_json(a_in)}, {"max_relative", a_in.max_relative}, {"chi2_dof", current.chi2 / std::max(1, current.n - current.k)},
                              {"heldout_rmse", a_out.rmse}, {"heldout_max_relative", a_out.max_relative}, {"heldout_chi2_n", a_out.chi2_per_point}}}};
  sm["model_evaluations"] = facts.evaluations;
  sm["runs_made"] = facts.runs_made;
  sm["runs_reused"] = facts.runs_reused;
  sm["units"] = data.units;  // display units of the responses and conditions, for plots
}

}  // namespace demcal::calib::detail
