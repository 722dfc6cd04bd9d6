// Response models, ANOVA, Lenth, canonical analysis and curve fits on cases with known answers.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "demcal/core/error.hpp"
#include "demcal/stats/anova.hpp"
#include "demcal/stats/curve_fit.hpp"
#include "demcal/stats/response_model.hpp"
#include "demcal/stats/uncertainty.hpp"

using namespace demcal;
using stats::ModelOrder;
using stats::ResponseModel;

namespace {
// 3-level full factorial in two factors, centre replicated `centres` times.
Eigen::MatrixXd grid3x3(int centres) {
  Eigen::MatrixXd x(8 + centres, 2);
  int r = 0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      if (i != 0 || j != 0) x.row(r++) << i, j;
  for (int c = 0; c < centres; ++c) x.row(r++) << 0, 0;
  return x;
}
double truth(const Eigen::VectorXd& x) {
  return 10 + 2 * x[0] - 3 * x[1] + 0.5 * x[0] * x[1] - 1.5 * x[0] * x[0] - 0.7 * x[1] * x[1];
}
}  // namespace

TEST_CASE("quadratic fit recovers exact coefficients and term names") {
  const Eigen::MatrixXd x = grid3x3(3);
  Eigen::VectorXd y(x.rows());
  for (int r = 0; r < x.rows(); ++r) y[r] = truth(x.row(r).transpose());
  const auto model = ResponseModel::of_order({"A", "B"}, ModelOrder::quadratic);
  CHECK(model.term_name(3) == "AB");
  CHECK(model.term_name(4) == "A^2");
  const auto fm = stats::fit(model, x, y);
  const double expected[] = {10, 2, -3, 0.5, -1.5, -0.7};
  for (int t = 0; t < 6; ++t) CHECK(fm.coefficients[t] == doctest::Approx(expected[t]).epsilon(1e-10));
  CHECK(fm.sse == doctest::Approx(0).epsilon(1e-12));
  CHECK(fm.aliased_terms.empty());
  const auto long_names = ResponseModel::of_order({"mu_s", "mu_r"}, ModelOrder::interaction);
  CHECK(long_names.term_name(3) == "mu_s:mu_r");
}

TEST_CASE("aliased terms are an error by default and reported when allowed") {
  Eigen::MatrixXd x(6, 2);
  x << -1, -1, 1, 1, -1, -1, 1, 1, 0, 0, 0.5, 0.5;  // x2 == x1: not separable
  Eigen::VectorXd y(6);
  y << 1, 2, 3, 4, 5, 6;
  const auto model = ResponseModel::of_order({"A", "B"}, ModelOrder::linear);
  try {
    stats::fit(model, x, y);
    FAIL("expected the singular design to be rejected");
  } catch (const core::InputError& e) {
    CHECK(std::string(e.what()).find("singular") != std::string::npos);
    CHECK(std::string(e.what()).find("aliased") != std::string::npos);
  }
  const auto fm = stats::fit(model, x, y, {true});
  REQUIRE(fm.aliased_terms.size() == 1);
  CHECK(std::isnan(fm.coefficients[fm.aliased_terms[0]]));
  CHECK(fm.rank == 2);
}

TEST_CASE("bad data: too few runs, mismatched sizes, non-finite values") {
  const auto model = ResponseModel::of_order({"A", "B"}, ModelOrder::quadratic);
  Eigen::MatrixXd x = grid3x3(0).topRows(5);
  Eigen::VectorXd y = Eigen::VectorXd::Ones(5);
  CHECK_THROWS_WITH_AS(stats::fit(model, x, y), doctest::Contains("too few runs"), core::InputError);
  CHECK_THROWS_AS(stats::fit(model, grid3x3(1), Eigen::VectorXd::Ones(3)), core::InputError);
  Eigen::MatrixXd xn = grid3x3(2);
  xn(3, 1) = std::nan("");
  CHECK_THROWS_WITH_AS(stats::fit(model, xn, Eigen::VectorXd::Ones(10)), doctest::Contains("row 4"), core::InputError);
  CHECK_THROWS_AS(stats::parse_model_order("cubic", "--model"), core::InputError);
  // ±1e308 (finite) would make the sums of squares infinite and print a wrong fit: refused, named.
  Eigen::VectorXd big = Eigen::VectorXd::Ones(10);
  big(2) = -1e308;
  CHECK_THROWS_WITH_AS(stats::fit(model, grid3x3(2), big), doctest::Contains("response -1e+308 is too large"), core::InputError);
  Eigen::MatrixXd xl = grid3x3(2);
  xl(5, 0) = 1e100;  // its square term A^2 = 1e200 squares to infinity
  CHECK_THROWS_WITH_AS(stats::fit(model, xl, Eigen::VectorXd::Ones(10)), doctest::Contains("row 6"), core::InputError);
  Eigen::VectorXd fine = Eigen::VectorXd::LinSpaced(10, 1e100, 2e100);  // large but safe: fitted
  CHECK_NOTHROW(stats::fit(ResponseModel::of_order({"A", "B"}, ModelOrder::linear), grid3x3(2), fine));
}

TEST_CASE("ANOVA: lack of fit detects a missing quadratic term, PRESS equals leave-one-out") {
  const Eigen::MatrixXd x = grid3x3(4);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, 0.05);
  Eigen::VectorXd y(x.rows());
  for (int r = 0; r < x.rows(); ++r) y[r] = truth(x.row(r).transpose()) + noise(rng);
  const auto lin = stats::fit(ResponseModel::of_order({"A", "B"}, ModelOrder::linear), x, y);
  const auto a = stats::anova(lin);
  REQUIRE(a.lack_of_fit);
  CHECK(a.lack_of_fit->p < 0.001);
  CHECK(a.pure_error->df == 3);
  CHECK(a.lack_of_fit->df + a.pure_error->df == a.residual.df);
  CHECK(a.model.ss + a.residual.ss == doctest::Approx(a.total.ss));

  const auto quad = stats::fit(ResponseModel::of_order({"A", "B"}, ModelOrder::quadratic), x, y);
  const auto aq = stats::anova(quad);
  CHECK(aq.lack_of_fit->p > 0.01);
  CHECK(aq.r2 > 0.999);
  double press = 0;
  for (int leave = 0; leave < x.rows(); ++leave) {
    Eigen::MatrixXd xs(x.rows() - 1, 2);
    Eigen::VectorXd ys(x.rows() - 1);
    for (int r = 0, k = 0; r < x.rows(); ++r)
      if (r != leave) xs.row(k) = x.row(r), ys[k++] = y[r];
    const auto f = stats::fit(quad.model, xs, ys);
    press += std::pow(y[leave] - f.predict(x.row(leave).transpose()), 2);
  }
  CHECK(aq.press == doctest::Approx(press).epsilon(1e-8));
}

TEST_CASE("canonical analysis finds a known maximum and a saddle") {
  const Eigen::MatrixXd x = grid3x3(1);
  Eigen::VectorXd y(x.rows());
  for (int r = 0; r < x.rows(); ++r) {
    const double a = x(r, 0) - 0.2, b = x(r, 1) + 0.1;
    y[r] = 10 - a * a - 2 * b * b;
  }
  const auto fm = stats::fit(ResponseModel::of_order({"A", "B"}, ModelOrder::quadratic), x, y);
  const auto ca = stats::canonical_analysis(fm);
  CHECK(ca.stationary_point[0] == doctest::Approx(0.2));
  CHECK(ca.stationary_point[1] == doctest::Approx(-0.1));
  CHECK(ca.stationary_response == doctest::Approx(10));
  CHECK(ca.nature == stats::StationaryNature::maximum);
  CHECK(ca.inside_design_region);
  for (int r = 0; r < x.rows(); ++r) y[r] = x(r, 0) * x(r, 0) - x(r, 1) * x(r, 1);
  const auto saddle = stats::fit(fm.model, x, y);
  CHECK(stats::canonical_analysis(saddle).nature == stats::StationaryNature::saddle);
}

TEST_CASE("natural-unit coefficients predict what the coded model predicts") {
  const Eigen::MatrixXd x = grid3x3(1);
  Eigen::VectorXd y(x.rows());
  for (int r = 0; r < x.rows(); ++r) y[r] = truth(x.row(r).transpose());
  const auto fm = stats::fit(ResponseModel::of_order({"A", "B"}, ModelOrder::quadratic), x, y);
  const Eigen::Vector2d centre(0.8, 0.2), half(0.1, 0.05);
  const auto nat = stats::natural_coefficients(fm, centre, half);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector2d xc(u(rng), u(rng));
    const Eigen::Vector2d xi = centre + half.cwiseProduct(xc);
    double v = 0;
    for (const auto& t : nat) {
      double term = t.coefficient;
      for (int f : t.factors) term *= xi[f];
      v += term;
    }
    CHECK(v == doctest::Approx(fm.predict(xc)).epsilon(1e-9));
  }
}

TEST_CASE("Lenth's pseudo standard error on a hand-worked example") {
  Eigen::VectorXd e(6);
  e << 1, -2, 3, 4, -5, 100;
  // s0 = 1.5 * 3.5 = 5.25; |c| < 13.125 keeps 1..5, median 3, PSE = 4.5; d = 2.
  const auto l = stats::lenth_analysis({"a", "b", "c", "d", "e", "f"}, e);
  CHECK(l.pse == doctest::Approx(4.5));
  CHECK(l.df == doctest::Approx(2));
  CHECK(l.margin_of_error == doctest::Approx(4.302652729749 * 4.5).epsilon(1e-6));
  CHECK(l.simultaneous_margin_of_error > l.margin_of_error);
  CHECK_THROWS_AS(stats::lenth_analysis({"a", "b"}, Eigen::Vector2d(1, 2)), core::InputError);
}

TEST_CASE("curve fits: exact recovery, R^2, inversion inside the range") {
  Eigen::VectorXd x(6), y(6), ye(6);
  for (int i = 0; i < 6; ++i) {
    x[i] = 0.1 + 0.05 * i;
    y[i] = 1 - 2 * x[i] + 30 * x[i] * x[i] * x[i];
    ye[i] = 2.0 * std::exp(3.0 * x[i]);
  }
  const auto cubic = stats::fit_curve(x, y, stats::CurveForm::polynomial3);
  CHECK(cubic.coefficients[3] == doctest::Approx(30));
  CHECK(cubic.r2 == doctest::Approx(1));
  const auto roots = stats::invert_curve(cubic, cubic.evaluate(0.23));
  REQUIRE(roots.size() == 1);
  CHECK(roots[0] == doctest::Approx(0.23).epsilon(1e-9));
  CHECK(stats::invert_curve(cubic, 1e6).empty());
  const auto ex = stats::fit_curve(x, ye, stats::CurveForm::exponential);
  CHECK(ex.coefficients[0] == doctest::Approx(2));
  CHECK(ex.coefficients[1] == doctest::Approx(3));
  Eigen::VectorXd few(4);
  few << 1, 2, 3, 4;
  CHECK_THROWS_WITH_AS(stats::fit_curve(few, few, stats::CurveForm::polynomial3),
                       doctest::Contains("at least 5 distinct"), core::InputError);
  CHECK_THROWS_AS(stats::fit_curve(x - Eigen::VectorXd::Constant(6, 1.0), y, stats::CurveForm::power),
                  core::InputError);
  CHECK_THROWS_AS(stats::parse_curve_form("spline", "--form"), core::InputError);
  // The same rule before any response exists, naming the caller's field: a sweep checks its --values
  // against its --form before it runs (three values cannot take a quadratic, 0 cannot take ln x).
  CHECK_THROWS_WITH_AS(stats::require_fittable_x({0, 0.001, 0.002}, stats::CurveForm::polynomial2, "--values"),
                       doctest::Contains("at least 4 distinct x values"), core::InputError);
  CHECK_THROWS_WITH_AS(stats::require_fittable_x({0, 0.001, 0.002}, stats::CurveForm::logarithmic, "--values"),
                       doctest::Contains("x > 0"), core::InputError);
  CHECK_NOTHROW(stats::require_fittable_x({0, 0.001, 0.002}, stats::CurveForm::polynomial1, "--values"));
  CHECK_NOTHROW(stats::require_fittable_x({1, 2, 2, 3, 4}, stats::CurveForm::polynomial2, "--values"));
}

TEST_CASE("a curve's equation prints the round-off of a zero coefficient as 0") {
  // y = 1 + 30x exactly, fitted with a quadratic: the x² coefficient is round-off (~1e-13).
  Eigen::VectorXd x(6), y(6);
  for (int i = 0; i < 6; ++i) x[i] = 0.1 + 0.05 * i, y[i] = 1 + 30 * x[i];
  const auto q = stats::fit_curve(x, y, stats::CurveForm::polynomial2);
  CHECK(std::abs(q.coefficients[2]) < 1e-8);
  CHECK(q.equation() == "y = 1 + 30x + 0x^2");
  // A small but real term stays: 1e-6 x² over x ≤ 0.35 is 1e-7 of the constant, above the 1e-9 cut.
  for (int i = 0; i < 6; ++i) y[i] = 1 + 30 * x[i] + 1e-6 * x[i] * x[i];
  CHECK(stats::fit_curve(x, y, stats::CurveForm::polynomial2).equation().find("0x^2") == std::string::npos);
}

TEST_CASE("prediction standard error and gradient of a fitted quadratic") {
  const Eigen::MatrixXd x = grid3x3(3);
  Eigen::VectorXd y(x.rows());
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  for (Eigen::Index r = 0; r < x.rows(); ++r) y[r] = truth(x.row(r).transpose()) + noise(rng);
  const auto fm = stats::fit(ResponseModel::of_order({"A", "B"}, ModelOrder::quadratic), x, y);
  // se(x)² = MS_E·h(x), h the leverage: at each run it is the hat matrix diagonal.
  const double mse = fm.sse / fm.df_residual;
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    CHECK(fm.prediction_se(x.row(r).transpose()) == doctest::Approx(std::sqrt(mse * fm.leverage[r])).epsilon(1e-9).scale(0));
  // The gradient b + 2Bx from the quadratic form, against central differences.
  const Eigen::Vector2d at(0.3, -0.6);
  const Eigen::VectorXd g = fm.gradient(at);
  for (int i = 0; i < 2; ++i) {
    Eigen::Vector2d h = Eigen::Vector2d::Zero();
    h[i] = 1e-6;
    CHECK(g[i] == doctest::Approx((fm.predict(at + h) - fm.predict(at - h)) / 2e-6).epsilon(1e-6));
  }
}

TEST_CASE("curve-fit derivative and prediction se; inverse uncertainty u = sqrt(sigma^2 + se^2)/|f'|") {
  Eigen::VectorXd x(6), y(6);
  x << 1, 2, 3, 4, 5, 6;
  y << 2.1, 3.9, 6.2, 7.8, 10.1, 12.0;  // about 2x
  const auto lin = stats::fit_curve(x, y, stats::CurveForm::polynomial1);
  CHECK(lin.derivative(3.3) == doctest::Approx(lin.coefficients[1]));
  // Straight line: se(x)² = s²(1/n + (x − x̄)²/Sxx).
  double sse = 0;
  for (int i = 0; i < 6; ++i) sse += std::pow(y[i] - lin.evaluate(x[i]), 2);
  const double s2 = sse / 4, sxx = 17.5;
  CHECK(lin.prediction_se(5.0) == doctest::Approx(std::sqrt(s2 * (1.0 / 6 + 2.25 / sxx))).epsilon(1e-9).scale(0));
  for (auto form : {stats::CurveForm::polynomial3, stats::CurveForm::exponential, stats::CurveForm::power, stats::CurveForm::logarithmic}) {
    const auto c = stats::fit_curve(x, y, form);
    CHECK(c.derivative(3.3) == doctest::Approx((c.evaluate(3.3 + 1e-6) - c.evaluate(3.3 - 1e-6)) / 2e-6).epsilon(1e-5));
    CHECK(c.prediction_se(3.3) > 0);
  }
  const double se = lin.prediction_se(4.0), slope = lin.derivative(4.0);
  const auto u = stats::inverse_uncertainty(Eigen::VectorXd::Constant(1, 4.0), Eigen::MatrixXd::Constant(1, 1, slope), {{0.3, se, 4}});
  REQUIRE(u.identifiable);
  CHECK(u.standard_uncertainty[0] == doctest::Approx(std::sqrt(0.09 + se * se) / std::abs(slope)).scale(0));
  // Welch–Satterthwaite: ν = (σ² + se²)²·df/se⁴, and the interval is x ± t(0.975, ν)·u.
  const double nu = std::pow(0.09 + se * se, 2) * 4 / std::pow(se, 4);
  CHECK(u.dof == doctest::Approx(nu));
  CHECK(u.high[0] - 4.0 == doctest::Approx(u.coverage_factor * u.standard_uncertainty[0]));
  CHECK(u.coverage_factor > 1.96);
}

TEST_CASE("inverse uncertainty: fewer independent responses than parameters is not identifiable") {
  Eigen::MatrixXd J(2, 2);
  J << 1, 2, 2, 4;  // the second response repeats the first
  const auto u = stats::inverse_uncertainty(Eigen::Vector2d(0.5, 0.5), J, {{0.1, 0, 0}, {0.1, 0, 0}});
  CHECK_FALSE(u.identifiable);
  CHECK(u.rank == 1);
  CHECK(std::isnan(u.standard_uncertainty[0]));
  J << 1, 0, 0, 2;
  const auto v = stats::inverse_uncertainty(Eigen::Vector2d(0.5, 0.5), J, {{0.1, 0, 0}, {0.1, 0, 0}});
  CHECK(v.identifiable);
  CHECK(v.standard_uncertainty[1] == doctest::Approx(0.05).scale(0));
  CHECK(v.coverage_factor == doctest::Approx(1.959964).epsilon(1e-5));
  CHECK_THROWS_AS(stats::inverse_uncertainty(Eigen::Vector2d(0, 0), Eigen::MatrixXd(3, 2), {{0.1, 0, 0}}), core::InputError);
}
