#include "demcal/io/fit_output.hpp"

#include <cmath>
#include <fmt/format.h>

namespace demcal::io {

namespace {
std::string g(double v) { return std::isnan(v) ? "-" : fmt::format("{:.6g}", v); }
std::string p_text(double p) {
  if (std::isnan(p)) return "-";
  return p < 1e-4 ? "< 0.0001" : fmt::format("{:.4f}", p);
}
std::string stars(double p) { return std::isnan(p) ? "" : p < 0.01 ? "**" : p < 0.05 ? "*" : ""; }

bool has_second_order(const stats::FittedModel& fm) {
  for (const auto& t : fm.model.terms())
    if (t.factors.size() == 2) return true;
  return false;
}
bool is_first_order(const stats::FittedModel& fm) {
  for (const auto& t : fm.model.terms())
    if (t.factors.size() > 1) return false;
  return true;
}
std::string natural_name(const stats::ResponseModel& m, const std::vector<int>& factors) {
  if (factors.empty()) return "Intercept";
  if (factors.size() == 2 && factors[0] == factors[1]) return m.factor_names()[factors[0]] + "^2";
  std::string s;
  for (std::size_t i = 0; i < factors.size(); ++i) s += (i ? "*" : "") + m.factor_names()[factors[i]];
  return s;
}
std::vector<stats::NaturalTerm> natural(const FitReport& r) {
  const int k = r.model.model.factor_count();
  Eigen::VectorXd c(k), h(k);
  for (int i = 0; i < k; ++i) c[i] = r.coding->centre(i), h[i] = r.coding->half_range(i);
  return stats::natural_coefficients(r.model, c, h);
}
void row(std::ostream& out, const stats::AnovaRow& a) {
  out << fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", a.source, g(a.ss), a.df, g(a.ms), g(a.f), p_text(a.p),
                     stars(a.p));
}
}  // namespace

FitReport make_fit_report(std::string response, stats::FittedModel fm, std::optional<doe::Coding> coding) {
  auto a = stats::anova(fm);
  return FitReport{std::move(response), std::move(fm), std::move(a), std::move(coding)};
}

void write_markdown(const FitReport& r, std::ostream& out) {
  const auto& fm = r.model;
  const auto& a = r.anova;
  std::string factors;
  for (const auto& f : fm.model.factor_names()) factors += (factors.empty() ? "" : ", ") + f;
  out << fmt::format("# {} on {} ({} terms, {} runs)\n\n", r.response, factors, fm.model.term_count(), fm.runs());
  if (!fm.aliased_terms.empty()) {
    out << "**Aliased terms (not estimable, left out of the fit):**";
    for (int t : fm.aliased_terms) out << " " << fm.model.term_name(t);
    out << "\n\n";
  }
  out << "## ANOVA (partial sums of squares)\n\n| Source | SS | df | MS | F | p | |\n|---|---|---|---|---|---|---|\n";
  row(out, a.model);
  for (const auto& t : a.terms) row(out, t);
  if (a.curvature) row(out, *a.curvature);
  row(out, a.residual);
  if (a.lack_of_fit) row(out, *a.lack_of_fit);
  if (a.pure_error) row(out, *a.pure_error);
  row(out, a.total);
  out << "\n** p < 0.01, * p < 0.05. ";
  if (!a.lack_of_fit) out << "No lack-of-fit test: it needs replicated settings and residual df beyond pure error.";
  out << "\n\n## Fit statistics\n\n| statistic | value |\n|---|---|\n";
  out << fmt::format("| std. dev. | {} |\n| mean | {} |\n| C.V. % | {} |\n| R^2 | {} |\n| adjusted R^2 | {} |\n"
                     "| predicted R^2 | {} |\n| PRESS | {} |\n| adequate precision | {} |\n\n",
                     g(a.std_dev), g(a.mean), g(a.cv_percent), g(a.r2), g(a.adj_r2), g(a.pred_r2), g(a.press),
                     g(a.adeq_precision));
  out << "## Coefficients (coded units)\n\n| term | estimate | std. error |\n|---|---|---|\n";
  for (int t = 0; t < fm.model.term_count(); ++t)
    out << fmt::format("| {} | {} | {} |\n", fm.model.term_name(t), g(fm.coefficients[t]), g(fm.standard_errors[t]));
  out << "\n";
  if (r.coding && !a.curvature) {
    out << "## Coefficients (natural units)\n\n| term | estimate |\n|---|---|\n";
    for (const auto& t : natural(r)) out << fmt::format("| {} | {} |\n", natural_name(fm.model, t.factors), g(t.coefficient));
    out << "\n";
  }
  if (has_second_order(fm)) {
    const auto ca = stats::canonical_analysis(fm);
    out << "## Canonical analysis\n\n";
    std::string xs, ev;
    for (int i = 0; i < ca.stationary_point.size(); ++i) {
      xs += (i ? ", " : "") + fm.model.factor_names()[i] + " = " + g(ca.stationary_point[i]);
      ev += (i ? ", " : "") + g(ca.eigenvalues[i]);
    }
    out << fmt::format("- stationary point (coded): {}{}\n", xs, ca.inside_design_region ? "" : " (outside the design cube)");
    if (r.coding) {
      const Eigen::VectorXd nat = r.coding->point_to_natural(ca.stationary_point);
      std::string ns;
      for (int i = 0; i < nat.size(); ++i) ns += (i ? ", " : "") + fm.model.factor_names()[i] + " = " + g(nat[i]);
      out << "- stationary point (natural): " << ns << "\n";
    }
    out << fmt::format("- predicted response there: {}\n- eigenvalues: {}\n- nature: {}\n\n", g(ca.stationary_response), ev,
                       stats::to_string(ca.nature));
  }
  if (r.inversion) {
    const auto& inv = *r.inversion;
    const auto names = fm.model.factor_names();
    const auto point = [&](const Eigen::VectorXd& x) {
      const Eigen::VectorXd nat = r.coding ? r.coding->point_to_natural(x) : x;
      std::string s;
      for (int i = 0; i < x.size(); ++i) s += fmt::format("{}{} = {}", i ? ", " : "", names[i], g(nat[i]));
      return s;
    };
    out << fmt::format("## Inversion to {} = {}{}\n\n", r.response, g(r.target), r.coding ? " (natural units)" : " (coded units)");
    if (!inv.target_reached)
      out << fmt::format("**The target is not reached inside the design cube**; the closest prediction is {} (misfit {}).\n\n",
                         g(inv.predicted.front()), g(inv.misfit));
    out << fmt::format("- chosen ({}): {} -> predicted {}\n", inv.rule, point(inv.chosen), g(inv.predicted.front()));
    std::string active;
    for (int i : inv.active_bounds) active += (active.empty() ? "" : ", ") + names[i];
    out << "- factors at a bound of the design cube: " << (active.empty() ? "none" : active) << "\n";
    out << fmt::format("- {} of the seeded samples (seed {}) reached the target within the tolerance", inv.solution_set.size(), inv.seed);
    if (!inv.solution_set.empty()) out << "; they span " << point(inv.solution_min) << " to " << point(inv.solution_max);
    out << "\n\n";
  }
  if (is_first_order(fm) && fm.model.factor_count() >= 3) {
    const auto l = stats::lenth_analysis(fm);
    out << fmt::format("## Lenth's method (effects = 2b)\n\nPSE = {}, ME = {}, SME = {}\n\n| factor | effect | > ME | > SME |\n|---|---|---|---|\n",
                       g(l.pse), g(l.margin_of_error), g(l.simultaneous_margin_of_error));
    for (std::size_t i = 0; i < l.names.size(); ++i) {
      const double e = l.effects[static_cast<Eigen::Index>(i)];
      out << fmt::format("| {} | {} | {} | {} |\n", l.names[i], g(e), std::abs(e) > l.margin_of_error ? "yes" : "no",
                         std::abs(e) > l.simultaneous_margin_of_error ? "yes" : "no");
    }
    out << "\n";
  }
}

nlohmann::json to_json(const FitReport& r) {
  const auto& fm = r.model;
  const auto& a = r.anova;
  const auto jrow = [](const stats::AnovaRow& x) {
    nlohmann::json j{{"source", x.source}, {"ss", x.ss}, {"df", x.df}};
    if (!std::isnan(x.ms)) j["ms"] = x.ms;
    if (!std::isnan(x.f)) j["f"] = x.f;
    if (!std::isnan(x.p)) j["p"] = x.p;
    return j;
  };
  nlohmann::json j{{"response", r.response}, {"runs", fm.runs()}, {"factors", fm.model.factor_names()}, {"rank", fm.rank}};
  nlohmann::json rows = nlohmann::json::array();
  rows.push_back(jrow(a.model));
  for (const auto& t : a.terms) rows.push_back(jrow(t));
  if (a.curvature) rows.push_back(jrow(*a.curvature));
  rows.push_back(jrow(a.residual));
  if (a.lack_of_fit) rows.push_back(jrow(*a.lack_of_fit));
  if (a.pure_error) rows.push_back(jrow(*a.pure_error));
  rows.push_back(jrow(a.total));
  j["anova"] = rows;
  j["statistics"] = {{"r2", a.r2}, {"adj_r2", a.adj_r2}, {"pred_r2", a.pred_r2}, {"press", a.press},
                     {"adeq_precision", a.adeq_precision}, {"std_dev", a.std_dev}, {"mean", a.mean}, {"cv_percent", a.cv_percent}};
  for (int t = 0; t < fm.model.term_count(); ++t) {
    nlohmann::json c{{"term", fm.model.term_name(t)}};
    if (!std::isnan(fm.coefficients[t])) c["estimate"] = fm.coefficients[t];
    if (!std::isnan(fm.standard_errors[t])) c["std_error"] = fm.standard_errors[t];
    j["coefficients_coded"].push_back(c);
  }
  for (int t : fm.aliased_terms) j["aliased"].push_back(fm.model.term_name(t));
  if (r.coding && !a.curvature)
    for (const auto& t : natural(r))
      j["coefficients_natural"].push_back({{"term", natural_name(fm.model, t.factors)}, {"estimate", t.coefficient}});
  if (has_second_order(fm)) {
    const auto ca = stats::canonical_analysis(fm);
    j["canonical"] = {{"stationary_point_coded", std::vector<double>(ca.stationary_point.data(), ca.stationary_point.data() + ca.stationary_point.size())},
                      {"stationary_response", ca.stationary_response},
                      {"eigenvalues", std::vector<double>(ca.eigenvalues.data(), ca.eigenvalues.data() + ca.eigenvalues.size())},
                      {"nature", stats::to_string(ca.nature)}, {"inside_design_region", ca.inside_design_region}};
  }
  if (is_first_order(fm) && fm.model.factor_count() >= 3) {
    const auto l = stats::lenth_analysis(fm);
    nlohmann::json effects = nlohmann::json::array();
    for (std::size_t i = 0; i < l.names.size(); ++i) {
      const double e = l.effects[static_cast<Eigen::Index>(i)];
      effects.push_back({{"factor", l.names[i]}, {"effect", e}, {"above_me", std::abs(e) > l.margin_of_error},
                         {"above_sme", std::abs(e) > l.simultaneous_margin_of_error}});
    }
    j["lenth"] = {{"pse", l.pse}, {"me", l.margin_of_error}, {"sme", l.simultaneous_margin_of_error}, {"df", l.df}, {"effects", effects}};
  }
  if (r.inversion) {
    const auto v = [](const Eigen::VectorXd& x) { return std::vector<double>(x.data(), x.data() + x.size()); };
    const auto nat = [&](const Eigen::VectorXd& x) { return r.coding ? v(r.coding->point_to_natural(x)) : v(x); };
    const auto& inv = *r.inversion;
    nlohmann::json ji{{"target", r.target}, {"reached", inv.target_reached}, {"rule", inv.rule}, {"seed", inv.seed},
                      {"chosen_coded", v(inv.chosen)}, {"chosen_natural", nat(inv.chosen)}, {"predicted", inv.predicted.front()},
                      {"misfit", inv.misfit}, {"active_bounds", inv.active_bounds}};
    for (const auto& x : inv.solution_set) ji["solution_set_natural"].push_back(nat(x));
    j["inversion"] = ji;
  }
  return j;
}

}  // namespace demcal::io
