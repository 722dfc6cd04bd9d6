#include "demcal/stats/anova.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "demcal/core/error.hpp"
#include "demcal/stats/distributions.hpp"

namespace demcal::stats {

using core::InputError;
namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

AnovaRow tested_row(std::string source, double ss, int df, double mse, int df_error) {
  AnovaRow r{std::move(source), ss, df, df > 0 ? ss / df : nan, nan, nan};
  if (df > 0 && df_error > 0 && mse > 0) {
    r.f = r.ms / mse;
    r.p = f_upper_tail(r.f, df, df_error);
  }
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

const AnovaRow& AnovaTable::term(const std::string& source) const {
  for (const auto& r : terms)
    if (r.source == source) return r;
  throw InputError("anova", "no term named " + source);
}

PureError pure_error(const Eigen::MatrixXd& x, const Eigen::VectorXd& y) {
  const auto n = static_cast<int>(x.rows());
  std::vector<int> group(static_cast<std::size_t>(n), -1);
  int groups = 0;
  for (int i = 0; i < n; ++i) {
    if (group[i] >= 0) continue;
    group[i] = groups;
    for (int j = i + 1; j < n; ++j)
      if (group[j] < 0 && (x.row(i) - x.row(j)).cwiseAbs().maxCoeff() < 1e-9) group[j] = groups;
    ++groups;
  }
  PureError pe;
  pe.df = n - groups;
  for (int g = 0; g < groups && pe.df > 0; ++g) {
    double s = 0;
    int c = 0;
    for (int i = 0; i < n; ++i)
      if (group[i] == g) s += y[i], ++c;
    const double gm = s / c;
    for (int i = 0; i < n; ++i)
      if (group[i] == g) pe.ss += (y[i] - gm) * (y[i] - gm);
  }
  return pe;
}

AnovaTable anova(const FittedModel& fm) {
  const int n = fm.runs();
  const double mean = fm.y.mean();
  const double sst = (fm.y.array() - mean).square().sum();
  const double mse = fm.df_residual > 0 ? fm.sse / fm.df_residual : nan;
  const ResponseModel& model = fm.model;

  AnovaTable t;
  double ss_curvature = 0;
  int df_curvature = 0;
  for (int term = 0; term < model.term_count(); ++term) {
    if (model.terms()[term].is_intercept() || std::isnan(fm.coefficients[term])) continue;
    FitOptions allow{true};
    const FittedModel reduced = fit(model.without_term(term), fm.x, fm.y, allow);
    const double ss = std::max(0.0, reduced.sse - fm.sse);
    const int df = fm.rank - reduced.rank;
    AnovaRow row = tested_row(model.term_name(term), ss, df, mse, fm.df_residual);
    if (model.terms()[term].curvature) {
      ss_curvature += ss;
      df_curvature += df;
      t.curvature = row;
    } else {
      t.terms.push_back(row);
    }
  }
  const double ss_model = std::max(0.0, sst - fm.sse - ss_curvature);
  const int df_model = fm.rank - 1 - df_curvature;
  t.model = tested_row("Model", ss_model, df_model, mse, fm.df_residual);
  t.residual = AnovaRow{"Residual", fm.sse, fm.df_residual, mse, nan, nan};
  t.total = AnovaRow{"Cor Total", sst, n - 1, nan, nan, nan};

  const PureError pe = pure_error(fm.x, fm.y);
  const int df_pe = pe.df;
  if (df_pe > 0) {
    const double ss_pe = pe.ss;
    const int df_lof = fm.df_residual - df_pe;
    t.pure_error = AnovaRow{"Pure Error", ss_pe, df_pe, ss_pe / df_pe, nan, nan};
    if (df_lof > 0)
      t.lack_of_fit = tested_row("Lack of Fit", std::max(0.0, fm.sse - ss_pe), df_lof,
                                 ss_pe / df_pe, df_pe);
  }

  t.mean = mean;
  t.std_dev = std::sqrt(mse);
  t.cv_percent = 100.0 * t.std_dev / std::abs(mean);
  t.r2 = sst > 0 ? 1.0 - fm.sse / sst : nan;
  t.adj_r2 = (sst > 0 && fm.df_residual > 0) ? 1.0 - mse / (sst / (n - 1)) : nan;
  t.press = 0;
  bool press_defined = true;
  for (int i = 0; i < n; ++i) {
    const double one_minus_h = 1.0 - fm.leverage[i];
    if (one_minus_h < 1e-10) press_defined = false;
    else t.press += std::pow(fm.residuals[i] / one_minus_h, 2);
  }
  if (!press_defined) t.press = nan;
  t.pred_r2 = sst > 0 ? 1.0 - t.press / sst : nan;
  t.adeq_precision = (fm.fitted.maxCoeff() - fm.fitted.minCoeff()) /
                     std::sqrt(fm.rank * mse / n);
  return t;
}

LenthAnalysis lenth_analysis(std::vector<std::string> names, const Eigen::VectorXd& effects) {
  const int m = static_cast<int>(effects.size());
  if (m < 3) throw InputError("effects", fmt::format("Lenth's method needs at least 3 effects, got {}", m));
  if (static_cast<int>(names.size()) != m)
    throw InputError("effects", "one name per effect is needed");
  std::vector<double> abs_c(m);
  for (int i = 0; i < m; ++i) abs_c[i] = std::abs(effects[i]);
  const double s0 = 1.5 * median(abs_c);
  std::vector<double> small;
  for (double c : abs_c)
    if (c < 2.5 * s0) small.push_back(c);
  LenthAnalysis l;
  l.names = std::move(names);
  l.effects = effects;
  l.pse = small.empty() ? s0 : 1.5 * median(small);
  l.df = m / 3.0;
  l.margin_of_error = t_quantile(0.975, l.df) * l.pse;
  l.simultaneous_margin_of_error = t_quantile((1.0 + std::pow(0.95, 1.0 / m)) / 2.0, l.df) * l.pse;
  return l;
}

LenthAnalysis lenth_analysis(const FittedModel& fm) {
  std::vector<std::string> names;
  std::vector<double> effects;
  for (int t = 0; t < fm.model.term_count(); ++t) {
    const Term& term = fm.model.terms()[t];
    if (term.factors.size() != 1 || term.curvature || std::isnan(fm.coefficients[t])) continue;
    names.push_back(fm.model.term_name(t));
    effects.push_back(2.0 * fm.coefficients[t]);  // ±1 coding: effect = ȳ(+) − ȳ(−) = 2b
  }
  return lenth_analysis(std::move(names), Eigen::Map<Eigen::VectorXd>(effects.data(), effects.size()));
}

}  // namespace demcal::stats
