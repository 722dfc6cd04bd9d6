#include "demcal/stats/curve_fit.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <set>
#include <vector>

#include "demcal/core/error.hpp"

namespace demcal::stats {

using core::InputError;

const char* to_string(CurveForm form) {
  switch (form) {
    case CurveForm::polynomial1: return "linear";
    case CurveForm::polynomial2: return "quadratic";
    case CurveForm::polynomial3: return "cubic";
    case CurveForm::exponential: return "exponential";
    case CurveForm::power: return "power";
    case CurveForm::logarithmic: return "logarithmic";
  }
  return "?";
}

CurveForm parse_curve_form(const std::string& text, const std::string& field) {
  for (CurveForm f : all_curve_forms())
    if (text == to_string(f)) return f;
  throw InputError(field, fmt::format("'{}' is not a curve form; allowed: linear, quadratic, "
                                      "cubic, exponential, power, logarithmic", text));
}

namespace {
int polynomial_degree(CurveForm f) {
  switch (f) {
    case CurveForm::polynomial1: return 1;
    case CurveForm::polynomial2: return 2;
    case CurveForm::polynomial3: return 3;
    default: return 0;
  }
}

Eigen::RowVectorXd basis_row(double u, int d) {
  Eigen::RowVectorXd v(d + 1);
  for (int j = 0; j <= d; ++j) v[j] = std::pow(u, j);
  return v;
}

struct LinearFit {
  Eigen::VectorXd coefficients;
  Eigen::MatrixXd covariance;
  int df = 0;
};

LinearFit least_squares_polynomial(const Eigen::VectorXd& x, const Eigen::VectorXd& y, int d) {
  Eigen::MatrixXd V(x.size(), d + 1);
  for (Eigen::Index i = 0; i < x.size(); ++i) V.row(i) = basis_row(x[i], d);
  LinearFit f;
  f.coefficients = V.colPivHouseholderQr().solve(y);
  f.df = static_cast<int>(x.size()) - (d + 1);
  const double s2 = f.df > 0 ? (y - V * f.coefficients).squaredNorm() / f.df : std::nan("");
  f.covariance = s2 * (V.transpose() * V).ldlt().solve(Eigen::MatrixXd::Identity(d + 1, d + 1));
  return f;
}
}  // namespace

double CurveFit::derivative(double x) const {
  const auto& c = coefficients;
  switch (form) {
    case CurveForm::exponential: return c[0] * c[1] * std::exp(c[1] * x);
    case CurveForm::power: return c[0] * c[1] * std::pow(x, c[1] - 1);
    case CurveForm::logarithmic: return c[1] / x;
    default: {
      double v = 0;
      for (Eigen::Index j = c.size() - 1; j >= 1; --j) v = v * x + static_cast<double>(j) * c[j];
      return v;
    }
  }
}

double CurveFit::prediction_se(double x) const {
  const int d = static_cast<int>(covariance.rows()) - 1;
  const bool log_x = form == CurveForm::power || form == CurveForm::logarithmic;
  const bool log_y = form == CurveForm::power || form == CurveForm::exponential;
  const Eigen::RowVectorXd v = basis_row(log_x ? std::log(x) : x, d);
  const double se = std::sqrt((v * covariance * v.transpose())(0, 0));
  return log_y ? std::abs(evaluate(x)) * se : se;
}

double CurveFit::evaluate(double x) const {
  const auto& c = coefficients;
  switch (form) {
    case CurveForm::exponential: return c[0] * std::exp(c[1] * x);
    case CurveForm::power: return c[0] * std::pow(x, c[1]);
    case CurveForm::logarithmic: return c[0] + c[1] * std::log(x);
    default: {
      double v = 0;
      for (Eigen::Index j = c.size() - 1; j >= 0; --j) v = v * x + c[j];
      return v;
    }
  }
}

std::string CurveFit::equation(int digits) const {
  const auto g = [digits](double v) { return fmt::format("{:.{}g}", v, digits); };
  const auto& c = coefficients;
  switch (form) {
    case CurveForm::exponential: return fmt::format("y = {}·exp({}·x)", g(c[0]), g(c[1]));
    case CurveForm::power: return fmt::format("y = {}·x^{}", g(c[0]), g(c[1]));
    case CurveForm::logarithmic: return fmt::format("y = {} {} {}·ln(x)", g(c[0]), c[1] < 0 ? "-" : "+", g(std::abs(c[1])));
    default: {
      // A term below 1e-9 of the largest over the fitted range is the round-off of a zero: printed as 0.
      const double x_scale = std::max(std::abs(x_min), std::abs(x_max));
      std::vector<double> size(static_cast<std::size_t>(c.size()));
      for (Eigen::Index j = 0; j < c.size(); ++j) size[static_cast<std::size_t>(j)] = std::abs(c[j]) * std::pow(x_scale, static_cast<double>(j));
      const double largest = *std::max_element(size.begin(), size.end());
      const auto shown = [&](Eigen::Index j) { return size[static_cast<std::size_t>(j)] < 1e-9 * largest ? 0.0 : c[j]; };
      std::string s = "y = " + g(shown(0));
      for (Eigen::Index j = 1; j < c.size(); ++j) {
        s += shown(j) < 0 ? " - " : " + ";
        s += g(std::abs(shown(j))) + "x";
        if (j > 1) s += "^" + std::to_string(j);
      }
      return s;
    }
  }
}

void require_fittable_x(const std::vector<double>& x, CurveForm form, const std::string& field) {
  if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); }))
    throw InputError(field, "every x value must be a finite number");
  const std::set<double> distinct(x.begin(), x.end());
  const int d = polynomial_degree(form);
  const int needed = d > 0 ? d + 2 : 3;
  if (static_cast<int>(distinct.size()) < needed)
    throw InputError(field, fmt::format("a {} fit needs at least {} distinct x values "
                                        "(one more than its coefficients), got {}",
                                        to_string(form), needed, distinct.size()));
  const bool log_x = form == CurveForm::power || form == CurveForm::logarithmic;
  if (log_x && *distinct.begin() <= 0) throw InputError(field, fmt::format("a {} fit needs x > 0", to_string(form)));
}

CurveFit fit_curve(const Eigen::VectorXd& x, const Eigen::VectorXd& y, CurveForm form) {
  if (x.size() != y.size())
    throw InputError("curve data", fmt::format("{} x values but {} y values", x.size(), y.size()));
  if (!y.allFinite()) throw InputError("curve data", "every y value must be a finite number");
  require_fittable_x(std::vector<double>(x.data(), x.data() + x.size()), form, "curve data");
  const int d = polynomial_degree(form);
  CurveFit c;
  c.form = form;
  c.x_min = x.minCoeff();
  c.x_max = x.maxCoeff();
  const bool log_x = form == CurveForm::power || form == CurveForm::logarithmic;
  const bool log_y = form == CurveForm::power || form == CurveForm::exponential;
  if (log_y && y.minCoeff() <= 0)
    throw InputError("curve data", fmt::format("a {} fit needs y > 0", to_string(form)));

  if (d > 0) {
    const LinearFit f = least_squares_polynomial(x, y, d);
    c.coefficients = f.coefficients, c.covariance = f.covariance, c.df_residual = f.df;
  } else {
    const Eigen::VectorXd u = log_x ? Eigen::VectorXd(x.array().log()) : x;
    const Eigen::VectorXd v = log_y ? Eigen::VectorXd(y.array().log()) : y;
    const LinearFit f = least_squares_polynomial(u, v, 1);
    c.coefficients = f.coefficients, c.covariance = f.covariance, c.df_residual = f.df;
    if (log_y) c.coefficients[0] = std::exp(c.coefficients[0]);
  }
  double sse = 0;
  const double mean = y.mean();
  const double sst = (y.array() - mean).square().sum();
  for (Eigen::Index i = 0; i < x.size(); ++i) sse += std::pow(y[i] - c.evaluate(x[i]), 2);
  c.r2 = sst > 0 ? 1.0 - sse / sst : 1.0;
  return c;
}

std::vector<double> invert_curve(const CurveFit& curve, double target) {
  // Bracket sign changes on a fine grid, then bisect: robust for every form, no derivative.
  constexpr int intervals = 4000;
  const double a = curve.x_min, b = curve.x_max;
  const auto g = [&](double x) { return curve.evaluate(x) - target; };
  std::vector<double> roots;
  double x0 = a, g0 = g(a);
  if (g0 == 0) roots.push_back(a);
  for (int i = 1; i <= intervals; ++i) {
    const double x1 = a + (b - a) * i / intervals;
    const double g1 = g(x1);
    if (g1 == 0) {
      roots.push_back(x1);
    } else if (g0 * g1 < 0) {
      double lo = x0, hi = x1, glo = g0;
      for (int it = 0; it < 200 && hi - lo > 1e-15 * std::max(1.0, std::abs(hi)); ++it) {
        const double mid = 0.5 * (lo + hi);
        const double gm = g(mid);
        if ((gm < 0) == (glo < 0)) lo = mid, glo = gm;
        else hi = mid;
      }
      roots.push_back(0.5 * (lo + hi));
    }
    x0 = x1;
    g0 = g1;
  }
  return roots;
}

}  // namespace demcal::stats
