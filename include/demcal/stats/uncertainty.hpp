// Uncertainty of parameters found by inverting fitted responses to measured values (GUM, first order).
// Cov(x̂) = (JᵀWJ)⁻¹ with J_kj = ∂ŷ_k/∂x_j at x̂ and W = diag(1/(σ_k² + se_k²)), σ_k the measurement's
// standard deviation and se_k the fit's standard error at x̂; one response and one parameter give
// u_x = √(σ_y² + se²)/|f'(x̂)|. Interval x̂ ± t(1 − α/2, ν)·u with ν = min_k (σ_k² + se_k²)²·df_k/se_k⁴
// (Welch–Satterthwaite, the measurement's spread counted with infinite degrees of freedom).
#pragma once
#include <Eigen/Dense>
#include <vector>

namespace demcal::stats {

struct ResponseUncertainty {
  double sigma = 0;   // measurement standard deviation (0 = exact)
  double se_fit = 0;  // standard error of the fitted response at x̂; NaN = unknown (no residual df)
  int df_fit = 0;     // residual degrees of freedom of that fit
};

struct InverseUncertainty {
  Eigen::MatrixXd covariance;              // parameters × parameters; NaN when not identifiable
  Eigen::VectorXd standard_uncertainty;    // √diag(covariance)
  Eigen::VectorXd low, high;               // x̂ ∓ coverage_factor·u
  double coverage_factor = 0, dof = 0;     // dof = ∞ when no fit error enters
  int rank = 0;                            // numerical rank of W^½J
  bool identifiable = false;               // rank = number of parameters: x̂ is a point, not a set
  bool fit_error_known = true;             // false when some se_fit was NaN (counted as 0)
};

// jacobian: responses × parameters, in the units of x (natural units give natural intervals).
InverseUncertainty inverse_uncertainty(const Eigen::VectorXd& x, const Eigen::MatrixXd& jacobian,
                                       const std::vector<ResponseUncertainty>& responses, double level = 0.95);

}  // namespace demcal::stats
