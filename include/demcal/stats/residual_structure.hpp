// Tests for structure in standardized residuals r_i = (y_i − ŷ_i)/u_i: a linear trend against a
// covariate (r = a + b·x, t = b/se(b), n − 2 df), curvature (r = a + b·x + c·x², t = c/se(c),
// n − 3 df), a difference between groups (one-way ANOVA F, k − 1 and n − k df), and Holm's step-down
// correction for the number of tests made (p_(i) → max_{j≤i} min(1, (m − j + 1)·p_(j))).
// With a known residual standard deviation σ (1 for residuals standardized by stated uncertainties)
// the tests use it instead of the residuals' own scatter: t → z = b/(σ·√[(XᵀX)⁻¹]_bb) ~ N(0, 1),
// F → between-group SS/σ² ~ χ²(k − 1). A tiny trend in residuals far smaller than the stated
// uncertainties is then not "significant" merely because the residuals are smooth.
#pragma once
#include <Eigen/Dense>
#include <vector>

namespace demcal::stats {

struct TermTest {
  double estimate = 0;   // b (trend) or c (curvature), residual units per covariate unit (squared)
  double standard_error = 0;
  double statistic = 0;  // t, or F for groups
  double p = 1;          // NaN when the data cannot support the test
  int n = 0;
};

// known_sigma > 0: σ is known (see above); 0: estimated from the residuals of the fit.
// OLS of r on [1, x]; needs ≥ 3 points and ≥ 2 distinct x (else p = NaN).
TermTest linear_trend(const Eigen::VectorXd& x, const Eigen::VectorXd& r, double known_sigma = 0);
// The x² coefficient of OLS of r on [1, x, x²]; needs ≥ 4 points and ≥ 3 distinct x.
TermTest curvature(const Eigen::VectorXd& x, const Eigen::VectorXd& r, double known_sigma = 0);
// One-way ANOVA of r across groups (group[i] = 0..k−1); needs k ≥ 2 and n > k.
TermTest group_difference(const std::vector<int>& group, const Eigen::VectorXd& r, double known_sigma = 0);

// Holm-adjusted p-values in the input order (NaN entries stay NaN and do not count).
std::vector<double> holm_adjust(const std::vector<double>& p);

}  // namespace demcal::stats
