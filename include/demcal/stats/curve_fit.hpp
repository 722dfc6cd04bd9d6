// Single-factor curve fits y = f(x) and their inversion x = f⁻¹(y*) inside the swept range.
// polynomial: y = Σ_{j≤d} c_j x^j (d = 1..3, least squares); exponential: y = c0·e^(c1·x);
// power: y = c0·x^c1; logarithmic: y = c0 + c1·ln x (the last three fitted on the linearised
// scale, R² always reported on the original y scale: R² = 1 − Σ(y−ŷ)²/Σ(y−ȳ)²).
// Standard error of the fitted mean: se(x) = √(v(x)ᵀ s²(VᵀV)⁻¹ v(x)) on the fitting scale, v the
// basis row (1, u, u², ...), s² = SSE/(n − p); on a log-y scale se_y = ŷ·se (first order).
#pragma once
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace demcal::stats {

enum class CurveForm { polynomial1, polynomial2, polynomial3, exponential, power, logarithmic };
const char* to_string(CurveForm form);
CurveForm parse_curve_form(const std::string& text, const std::string& field);
inline const std::vector<CurveForm>& all_curve_forms() {
  static const std::vector<CurveForm> forms{CurveForm::polynomial1, CurveForm::polynomial2,
                                            CurveForm::polynomial3, CurveForm::exponential,
                                            CurveForm::power, CurveForm::logarithmic};
  return forms;
}

struct CurveFit {
  CurveForm form = CurveForm::polynomial1;
  Eigen::VectorXd coefficients;  // c0, c1, ... as in the header's formulas
  double r2 = 0;
  double x_min = 0, x_max = 0;   // the fitted data's range: inversion stays inside it
  Eigen::MatrixXd covariance;    // of the linear parameters on the fitting scale (ln c0 for exponential and power)
  int df_residual = 0;           // n − p on the fitting scale

  double evaluate(double x) const;
  double derivative(double x) const;     // dy/dx
  double prediction_se(double x) const;  // standard error of the fitted mean at x; NaN without residual df
  std::string equation(int significant_digits = 4) const;  // "y = 1.2 + 3.4x - 5.6x^2"
};

// The x values a fit of this form needs, checked before any response is made: InputError naming
// `field` for too few distinct values (d+2 for degree d, 3 for the two-parameter forms), a non-finite
// value, or x ≤ 0 where the form takes ln x.
void require_fittable_x(const std::vector<double>& x, CurveForm form, const std::string& field);

// Throws InputError for mismatched sizes, too few distinct points (d+2 for degree d, 3 for the
// two-parameter forms), non-finite values, or x/y ≤ 0 where a logarithm needs them.
CurveFit fit_curve(const Eigen::VectorXd& x, const Eigen::VectorXd& y, CurveForm form);

// Every x in [x_min, x_max] with f(x) = target (ascending). Empty when the target is not reached.
std::vector<double> invert_curve(const CurveFit& curve, double target);

}  // namespace demcal::stats
