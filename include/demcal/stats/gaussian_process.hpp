// A Gaussian-process surrogate with a noise term (ordinary kriging with a nugget), its
// hyperparameters by maximum likelihood.
//   y(x) = μ + f(x) + ε,  f ~ GP(0, σ_f² r(x, x')),  r = exp(−½ Σ_d ((x_d − x'_d)/ℓ_d)²),  ε ~ N(0, σ_n²)
// x in the design's coded units, y in the response's. With K = σ_f² R + σ_n² I and μ by generalised
// least squares, μ̂ = 1ᵀK⁻¹y / 1ᵀK⁻¹1, the log likelihood is
//   ln L = −½ (y − μ̂1)ᵀ K⁻¹ (y − μ̂1) − ½ ln|K| − ½ n ln 2π,
// maximised over ln σ_f, ln ℓ_d, ln σ_n (NLopt BOBYQA from several seeded starts). At x*, with k* =
// σ_f² r(x*, X): mean μ̂ + k*ᵀK⁻¹(y − μ̂1), variance of the latent f (no ε)
//   σ_f² − k*ᵀK⁻¹k* + (1 − 1ᵀK⁻¹k*)² / 1ᵀK⁻¹1   (the last term for μ estimated).
#pragma once
#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <vector>

namespace demcal::stats {

struct GpHyperparameters {
  double signal_sd = 1;               // σ_f, response units
  std::vector<double> length_scales;  // ℓ_d, coded units
  double noise_sd = 0;                // σ_n, response units
};

struct GpOptions {
  std::uint64_t seed = 1;                 // of the multi-start points
  int starts = 6;
  std::optional<double> known_noise_sd;   // fixes σ_n instead of estimating it
  double min_noise_sd = 0;                // lower bound of the estimated σ_n (e.g. from replicated runs)
  double min_length = 0.05, max_length = 20;  // ℓ_d bounds, coded units
};

class GaussianProcess {
 public:
  // Fits to n ≥ 3 points (rows of x) with finite values; InputError naming the problem otherwise.
  static GaussianProcess fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const GpOptions& options = {});
  // The same points with given hyperparameters (no optimisation).
  static GaussianProcess with(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const GpHyperparameters& h);

  double mean(const Eigen::VectorXd& x) const;
  double latent_variance(const Eigen::VectorXd& x) const;  // of f(x) + μ, without the noise ε
  // Posterior covariance of the latent f + μ at a and b: σ_f² r(a, b) − k_aᵀK⁻¹k_b + u_a u_b / 1ᵀK⁻¹1,
  // u = 1 − 1ᵀK⁻¹k. What one more run at b would take off the variance at a: cov(a, b)² / (var(b) + σ_n²).
  double latent_covariance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const;
  // ∂ mean / ∂x_d = Σ_i α_i k_i(x) (X_id − x_d) / ℓ_d², coded units.
  Eigen::VectorXd mean_gradient(const Eigen::VectorXd& x) const;
  const Eigen::MatrixXd& points() const { return x_; }
  const GpHyperparameters& hyperparameters() const { return h_; }
  double log_likelihood() const { return log_likelihood_; }
  double constant() const { return mu_; }  // μ̂

 private:
  Eigen::MatrixXd x_;
  Eigen::VectorXd alpha_, ones_solved_;  // K⁻¹(y − μ̂1), K⁻¹1
  Eigen::LLT<Eigen::MatrixXd> chol_;
  GpHyperparameters h_;
  double mu_ = 0, ones_k_ones_ = 0, log_likelihood_ = 0;
  Eigen::VectorXd cross(const Eigen::VectorXd& x) const;  // k* = σ_f² r(x*, X)
  void check_dimension(const Eigen::VectorXd& x) const;
};

// ln L of the points at h (the same formula, for tests and the optimiser); −∞ if K is not positive definite.
double gp_log_likelihood(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const GpHyperparameters& h);

}  // namespace demcal::stats
