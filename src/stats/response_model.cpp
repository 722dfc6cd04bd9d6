#include "demcal/stats/response_model.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <map>

#include "demcal/core/error.hpp"

namespace demcal::stats {

using core::InputError;
namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
}

ModelOrder parse_model_order(const std::string& text, const std::string& field) {
  if (text == "linear") return ModelOrder::linear;
  if (text == "interaction") return ModelOrder::interaction;
  if (text == "quadratic") return ModelOrder::quadratic;
  throw InputError(field, fmt::format("'{}' is not a model; allowed: linear, interaction, quadratic",
                                      text));
}

double Term::evaluate(const Eigen::VectorXd& x, double centre_tolerance) const {
  if (curvature) return (x.array().abs() <= centre_tolerance).all() ? 1.0 : 0.0;
  double v = 1.0;
  for (int f : factors) v *= x[f];
  return v;
}

ResponseModel::ResponseModel(std::vector<std::string> factor_names, std::vector<Term> terms)
    : factor_names_(std::move(factor_names)), terms_(std::move(terms)) {
  if (factor_names_.empty()) throw InputError("factors", "a model needs at least one factor");
  if (terms_.empty()) throw InputError("terms", "a model needs at least one term");
  const int k = factor_count();
  for (std::size_t t = 0; t < terms_.size(); ++t) {
    for (int f : terms_[t].factors)
      if (f < 0 || f >= k)
        throw InputError(fmt::format("terms[{}]", t),
                         fmt::format("factor index {} outside [0, {}]", f, k - 1));
    if (terms_[t].curvature && !terms_[t].factors.empty())
      throw InputError(fmt::format("terms[{}]", t), "the curvature term takes no factors");
    std::sort(terms_[t].factors.begin(), terms_[t].factors.end());
    for (std::size_t u = 0; u < t; ++u)
      if (terms_[u] == terms_[t])
        throw InputError(fmt::format("terms[{}]", t), "duplicate term " + term_name(int(t)));
  }
}

ResponseModel ResponseModel::of_order(std::vector<std::string> names, ModelOrder order) {
  const int k = static_cast<int>(names.size());
  std::vector<Term> terms{Term{}};
  for (int i = 0; i < k; ++i) terms.push_back(Term{{i}});
  if (order != ModelOrder::linear)
    for (int i = 0; i < k; ++i)
      for (int j = i + 1; j < k; ++j) terms.push_back(Term{{i, j}});
  if (order == ModelOrder::quadratic)
    for (int i = 0; i < k; ++i) terms.push_back(Term{{i, i}});
  return ResponseModel(std::move(names), std::move(terms));
}

std::string ResponseModel::term_name(int term) const {
  const Term& t = terms_.at(term);
  if (t.curvature) return "Curvature";
  if (t.factors.empty()) return "Intercept";
  if (t.factors.size() == 2 && t.factors[0] == t.factors[1])
    return factor_names_[t.factors[0]] + "^2";
  const bool single_letters = std::all_of(factor_names_.begin(), factor_names_.end(),
                                          [](const std::string& n) { return n.size() == 1; });
  std::string name;
  for (std::size_t i = 0; i < t.factors.size(); ++i) {
    if (i > 0 && !single_letters) name += ":";
    name += factor_names_[t.factors[i]];
  }
  return name;
}

int ResponseModel::find_term(const Term& wanted) const {
  Term w = wanted;
  std::sort(w.factors.begin(), w.factors.end());
  for (int t = 0; t < term_count(); ++t)
    if (terms_[t] == w) return t;
  return -1;
}

Eigen::RowVectorXd ResponseModel::model_row(const Eigen::VectorXd& x) const {
  Eigen::RowVectorXd row(term_count());
  for (int t = 0; t < term_count(); ++t) row[t] = terms_[t].evaluate(x);
  return row;
}

Eigen::MatrixXd ResponseModel::model_matrix(const Eigen::MatrixXd& x) const {
  Eigen::MatrixXd m(x.rows(), term_count());
  for (Eigen::Index r = 0; r < x.rows(); ++r) m.row(r) = model_row(x.row(r).transpose());
  return m;
}

ResponseModel ResponseModel::without_term(int term) const {
  std::vector<Term> kept;
  for (int t = 0; t < term_count(); ++t)
    if (t != term) kept.push_back(terms_[t]);
  return ResponseModel(factor_names_, std::move(kept));
}

double FittedModel::predict(const Eigen::VectorXd& xv) const {
  const Eigen::RowVectorXd row = model.model_row(xv);
  double y_hat = 0;
  for (int t = 0; t < model.term_count(); ++t)
    if (!std::isnan(coefficients[t])) y_hat += row[t] * coefficients[t];
  return y_hat;
}

double FittedModel::prediction_se(const Eigen::VectorXd& xv) const {
  const Eigen::RowVectorXd row = model.model_row(xv);
  return std::sqrt((row * covariance * row.transpose())(0, 0));
}

Eigen::VectorXd FittedModel::gradient(const Eigen::VectorXd& xv) const {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(model.factor_count());
  for (int t = 0; t < model.term_count(); ++t) {
    const Term& term = model.terms()[t];
    if (term.curvature || std::isnan(coefficients[t])) continue;  // the centre indicator is flat almost everywhere
    // Product rule over the factor list ({i, i} = x_i² gives 2x_i).
    for (std::size_t k = 0; k < term.factors.size(); ++k) {
      double d = coefficients[t];
      for (std::size_t m = 0; m < term.factors.size(); ++m)
        if (m != k) d *= xv[term.factors[m]];
      g[term.factors[k]] += d;
    }
  }
  return g;
}

double FittedModel::coefficient(const Term& t) const {
  const int i = model.find_term(t);
  return i < 0 || std::isnan(coefficients[i]) ? 0.0 : coefficients[i];
}

FittedModel fit(const ResponseModel& model, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                const FitOptions& options) {
  const int n = static_cast<int>(y.size());
  const int p = model.term_count();
  if (x.rows() != n)
    throw InputError("data", fmt::format("{} factor rows but {} responses", x.rows(), n));
  if (x.cols() != model.factor_count())
    throw InputError("data", fmt::format("{} factor columns but the model has {} factors",
                                         x.cols(), model.factor_count()));
  for (int r = 0; r < n; ++r) {
    if (!std::isfinite(y[r]))
      throw InputError(fmt::format("row {}", r + 1), "response is not a finite number");
    if (!x.row(r).allFinite())
      throw InputError(fmt::format("row {}", r + 1), "a factor value is not a finite number");
  }
  if (n < p)
    throw InputError("data", fmt::format("too few runs: the model has {} terms and needs at least "
                                         "{} runs (more for an error estimate), got {}",
                                         p, p, n));

  FittedModel fm{model, x, y, {}, {}, {}, {}, {}, {}, 0, 0, 0, {}};
  const Eigen::MatrixXd X = model.model_matrix(x);
  // A value whose square (times the run count) overflows makes every sum of squares infinite and the
  // fit meaningless, silently: refused, naming it, so the user rescales (a unit of smaller numbers).
  const auto overflows = [n](double v) { return !std::isfinite(v * v * static_cast<double>(n)); };
  for (int r = 0; r < n; ++r) {
    if (overflows(y[r]))
      throw InputError(fmt::format("row {}", r + 1), fmt::format("response {:g} is too large for least squares (its square overflows); rescale it", y[r]));
    for (int c = 0; c < p; ++c)
      if (overflows(X(r, c)))
        throw InputError(fmt::format("row {}", r + 1), fmt::format("term {} = {:g} is too large for least squares (its square overflows); "
                                                                  "rescale the factor", model.term_name(c), X(r, c)));
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  fm.rank = static_cast<int>(qr.rank());
  const auto& perm = qr.colsPermutation().indices();
  std::vector<int> kept;
  for (int i = 0; i < p; ++i) (i < fm.rank ? kept : fm.aliased_terms).push_back(perm[i]);
  std::sort(kept.begin(), kept.end());
  std::sort(fm.aliased_terms.begin(), fm.aliased_terms.end());
  if (!fm.aliased_terms.empty() && !options.allow_aliased) {
    std::string names;
    for (int t : fm.aliased_terms) names += (names.empty() ? "" : ", ") + model.term_name(t);
    throw InputError("design",
                     fmt::format("the design is singular for this model: {} of {} terms are "
                                 "estimable; aliased (not estimable): {}",
                                 fm.rank, p, names));
  }

  Eigen::MatrixXd Xr(n, kept.size());
  for (std::size_t c = 0; c < kept.size(); ++c) Xr.col(c) = X.col(kept[c]);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr_r(Xr);
  const Eigen::VectorXd br = qr_r.solve(y);
  fm.fitted = Xr * br;
  fm.residuals = y - fm.fitted;
  fm.sse = fm.residuals.squaredNorm();
  fm.df_residual = n - fm.rank;

  const Eigen::MatrixXd Q =
      qr_r.householderQ() * Eigen::MatrixXd::Identity(n, static_cast<Eigen::Index>(kept.size()));
  fm.leverage = Q.rowwise().squaredNorm();

  fm.coefficients = Eigen::VectorXd::Constant(p, nan);
  fm.standard_errors = Eigen::VectorXd::Constant(p, nan);
  const Eigen::MatrixXd cov_unscaled =
      (Xr.transpose() * Xr).ldlt().solve(Eigen::MatrixXd::Identity(Xr.cols(), Xr.cols()));
  const double mse = fm.df_residual > 0 ? fm.sse / fm.df_residual : nan;
  fm.covariance = Eigen::MatrixXd::Zero(p, p);
  for (std::size_t c = 0; c < kept.size(); ++c) {
    fm.coefficients[kept[c]] = br[c];
    fm.standard_errors[kept[c]] = std::sqrt(mse * cov_unscaled(c, c));
    for (std::size_t d = 0; d < kept.size(); ++d) fm.covariance(kept[c], kept[d]) = mse * cov_unscaled(c, d);
  }
  return fm;
}

QuadraticForm quadratic_form(const FittedModel& fm) {
  const int k = fm.model.factor_count();
  QuadraticForm q{0, Eigen::VectorXd::Zero(k), Eigen::MatrixXd::Zero(k, k)};
  for (int t = 0; t < fm.model.term_count(); ++t) {
    const Term& term = fm.model.terms()[t];
    const double c = std::isnan(fm.coefficients[t]) ? 0.0 : fm.coefficients[t];
    if (term.curvature) continue;
    if (term.factors.empty()) q.b0 = c;
    else if (term.factors.size() == 1) q.b[term.factors[0]] = c;
    else if (term.factors.size() == 2) {
      const int i = term.factors[0], j = term.factors[1];
      if (i == j) q.B(i, i) = c;
      else q.B(i, j) = q.B(j, i) = c / 2;
    } else {
      throw InputError("model", "canonical analysis needs a model of order at most two");
    }
  }
  return q;
}

const char* to_string(StationaryNature n) {
  switch (n) {
    case StationaryNature::maximum: return "maximum";
    case StationaryNature::minimum: return "minimum";
    case StationaryNature::saddle: return "saddle point";
    case StationaryNature::ridge: return "ridge (a near-zero eigenvalue)";
  }
  return "?";
}

CanonicalAnalysis canonical_analysis(const FittedModel& fm, double ridge_tolerance) {
  const QuadraticForm q = quadratic_form(fm);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(q.B);
  CanonicalAnalysis ca;
  ca.eigenvalues = eig.eigenvalues();
  ca.eigenvectors = eig.eigenvectors();
  const double scale = ca.eigenvalues.cwiseAbs().maxCoeff();
  if (!(scale > 0))
    throw InputError("model", "canonical analysis needs second-order terms (B is zero)");
  ca.stationary_point = -0.5 * q.B.completeOrthogonalDecomposition().solve(q.b);
  ca.stationary_response = fm.predict(ca.stationary_point);
  const bool any_zero = (ca.eigenvalues.cwiseAbs().array() < ridge_tolerance * scale).any();
  if (any_zero) ca.nature = StationaryNature::ridge;
  else if ((ca.eigenvalues.array() < 0).all()) ca.nature = StationaryNature::maximum;
  else if ((ca.eigenvalues.array() > 0).all()) ca.nature = StationaryNature::minimum;
  else ca.nature = StationaryNature::saddle;
  ca.inside_design_region = (ca.stationary_point.array().abs() <= 1.0 + 1e-12).all();
  return ca;
}

std::vector<NaturalTerm> natural_coefficients(const FittedModel& fm, const Eigen::VectorXd& centre,
                                              const Eigen::VectorXd& half_range) {
  const int k = fm.model.factor_count();
  if (centre.size() != k || half_range.size() != k)
    throw InputError("coding", fmt::format("needs {} centres and half ranges", k));
  for (int i = 0; i < k; ++i)
    if (!(half_range[i] > 0))
      throw InputError(fmt::format("coding.half_range[{}]", i), "must be positive");
  // x_i = a_i ξ_i + c_i; each coded product expands over the choice of ξ or constant per factor.
  std::map<std::vector<int>, double> acc;
  for (int t = 0; t < fm.model.term_count(); ++t) {
    const Term& term = fm.model.terms()[t];
    if (term.curvature)
      throw InputError("model", "the curvature term has no natural-unit polynomial form");
    const double c = std::isnan(fm.coefficients[t]) ? 0.0 : fm.coefficients[t];
    const std::size_t m = term.factors.size();
    for (unsigned mask = 0; mask < (1u << m); ++mask) {
      double coef = c;
      std::vector<int> factors;
      for (std::size_t f = 0; f < m; ++f) {
        const int i = term.factors[f];
        if (mask & (1u << f)) {
          coef /= half_range[i];
          factors.push_back(i);
        } else {
          coef *= -centre[i] / half_range[i];
        }
      }
      acc[factors] += coef;
    }
  }
  std::vector<NaturalTerm> out;
  for (auto& [factors, coef] : acc) out.push_back({factors, coef});
  std::stable_sort(out.begin(), out.end(), [](const NaturalTerm& a, const NaturalTerm& b) {
    if (a.factors.size() != b.factors.size()) return a.factors.size() < b.factors.size();
    const bool sa = a.factors.size() == 2 && a.factors[0] == a.factors[1];
    const bool sb = b.factors.size() == 2 && b.factors[0] == b.factors[1];
    if (sa != sb) return !sa;
    return a.factors < b.factors;
  });
  return out;
}

}  // namespace demcal::stats
