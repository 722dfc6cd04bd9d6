// Kriging with a nugget: Cholesky of K (Eigen), maximum likelihood over log hyperparameters (NLopt).
#include "demcal/stats/gaussian_process.hpp"

#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <nlopt.hpp>
#include <numbers>
#include <random>

#include "demcal/core/error.hpp"

namespace demcal::stats {

namespace {

Eigen::MatrixXd covariance(const Eigen::MatrixXd& x, const GpHyperparameters& h) {
  const Eigen::Index n = x.rows();
  Eigen::MatrixXd k(n, n);
  const double s2 = h.signal_sd * h.signal_sd;
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j <= i; ++j) {
      double d2 = 0;
      for (Eigen::Index d = 0; d < x.cols(); ++d) {
        const double u = (x(i, d) - x(j, d)) / h.length_scales[static_cast<std::size_t>(d)];
        d2 += u * u;
      }
      k(i, j) = k(j, i) = s2 * std::exp(-0.5 * d2);
    }
  // A jitter of 1e-10 σ_f² keeps a noise-free fit's Cholesky defined at repeated points.
  k.diagonal().array() += h.noise_sd * h.noise_sd + 1e-10 * s2;
  return k;
}

void check_points(const Eigen::MatrixXd& x, const Eigen::VectorXd& y) {
  if (x.rows() != y.size()) throw core::InputError("gp points", fmt::format("{} rows of x but {} values of y", x.rows(), y.size()));
  if (x.rows() < 3) throw core::InputError("gp points", fmt::format("a Gaussian process needs at least 3 points, got {}", x.rows()));
  if (x.cols() < 1) throw core::InputError("gp points", "x has no columns");
  if (!x.allFinite() || !y.allFinite()) throw core::InputError("gp points", "every x and y must be a finite number");
}

// ln L from K's Cholesky factor: the constant by GLS, the quadratic form and ln|K| = 2 Σ ln L_ii.
double log_likelihood_of(const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::VectorXd& y) {
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(y.size());
  const double mu = ones.dot(llt.solve(y)) / ones.dot(llt.solve(ones));
  const Eigen::VectorXd r = y - mu * ones;
  const double log_det = 2 * llt.matrixLLT().diagonal().array().log().sum();
  return -0.5 * r.dot(llt.solve(r)) - 0.5 * log_det - 0.5 * static_cast<double>(y.size()) * std::log(2 * std::numbers::pi);
}

}  // namespace

double gp_log_likelihood(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const GpHyperparameters& h) {
  const Eigen::LLT<Eigen::MatrixXd> llt(covariance(x, h));
  if (llt.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  return log_likelihood_of(llt, y);
}

GaussianProcess GaussianProcess::with(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const GpHyperparameters& h) {
  check_points(x, y);
  if (h.length_scales.size() != static_cast<std::size_t>(x.cols()))
    throw core::InputError("gp length_scales", fmt::format("{} given for {} factors", h.length_scales.size(), x.cols()));
  GaussianProcess gp;
  gp.x_ = x;
  gp.h_ = h;
  gp.chol_.compute(covariance(x, h));
  if (gp.chol_.info() != Eigen::Success) throw core::InputError("gp hyperparameters", "the covariance matrix is not positive definite");
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(y.size());
  gp.ones_solved_ = gp.chol_.solve(ones);
  gp.ones_k_ones_ = ones.dot(gp.ones_solved_);
  gp.mu_ = ones.dot(gp.chol_.solve(y)) / gp.ones_k_ones_;
  gp.alpha_ = gp.chol_.solve(y - gp.mu_ * ones);
  gp.log_likelihood_ = log_likelihood_of(gp.chol_, y);
  return gp;
}

GaussianProcess GaussianProcess::fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const GpOptions& o) {
  check_points(x, y);
  const auto k = static_cast<std::size_t>(x.cols());
  const bool fixed_noise = o.known_noise_sd.has_value();
  if (fixed_noise && !(*o.known_noise_sd >= 0)) throw core::InputError("known_noise_sd", "must be >= 0");
  // The response's scale sets the bounds of σ_f and σ_n; a constant response still gets a scale.
  const double mean_y = y.mean();
  const double sd_y = std::max(std::sqrt((y.array() - mean_y).square().sum() / static_cast<double>(y.size() - 1)), 1e-12 * (1 + std::abs(mean_y)));
  // Parameters: ln σ_f, ln ℓ_1..ℓ_k, [ln σ_n].
  const std::size_t np = 1 + k + (fixed_noise ? 0 : 1);
  std::vector<double> lo(np), hi(np);
  lo[0] = std::log(1e-3 * sd_y), hi[0] = std::log(1e2 * sd_y);
  for (std::size_t d = 0; d < k; ++d) lo[1 + d] = std::log(o.min_length), hi[1 + d] = std::log(o.max_length);
  if (!(o.min_noise_sd >= 0)) throw core::InputError("min_noise_sd", "must be >= 0");
  if (!fixed_noise) {
    lo[np - 1] = std::log(std::max(1e-6 * sd_y, o.min_noise_sd));
    hi[np - 1] = std::max(std::log(2 * sd_y), lo[np - 1] + 1e-9);
  }
  auto unpack = [&](const std::vector<double>& p) {
    GpHyperparameters h;
    h.signal_sd = std::exp(p[0]);
    for (std::size_t d = 0; d < k; ++d) h.length_scales.push_back(std::exp(p[1 + d]));
    h.noise_sd = fixed_noise ? *o.known_noise_sd : std::exp(p[np - 1]);
    return h;
  };
  struct Data { const Eigen::MatrixXd* x; const Eigen::VectorXd* y; decltype(unpack)* hyper; };
  Data data{&x, &y, &unpack};
  auto objective = [](const std::vector<double>& p, std::vector<double>&, void* raw) {
    const auto* dd = static_cast<Data*>(raw);
    const double ll = gp_log_likelihood(*dd->x, *dd->y, (*dd->hyper)(p));
    return std::isfinite(ll) ? -ll : 1e300;
  };
  std::mt19937_64 rng(o.seed);
  std::vector<double> best;
  double best_value = std::numeric_limits<double>::infinity();
  for (int s = 0; s < std::max(1, o.starts); ++s) {
    std::vector<double> p(np);
    for (std::size_t i = 0; i < np; ++i) {
      // The first start is the usual guess (σ_f = sd(y), ℓ = 1, σ_n = sd(y)/10); the rest are uniform in the box.
      const double guess = i == 0 ? std::log(sd_y) : (i <= k ? 0.0 : std::log(0.1 * sd_y));
      p[i] = s == 0 ? std::clamp(guess, lo[i], hi[i]) : std::uniform_real_distribution<double>(lo[i], hi[i])(rng);
    }
    nlopt::opt opt(nlopt::LN_BOBYQA, static_cast<unsigned>(np));
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(objective, &data);
    opt.set_xtol_rel(1e-8);
    opt.set_maxeval(4000);
    double value = 0;
    try {
      opt.optimize(p, value);
    } catch (const nlopt::roundoff_limited&) {
      value = objective(p, p, &data);
    }
    if (value < best_value) best_value = value, best = p;
  }
  return with(x, y, unpack(best));
}

Eigen::VectorXd GaussianProcess::cross(const Eigen::VectorXd& x) const {
  Eigen::VectorXd c(x_.rows());
  for (Eigen::Index i = 0; i < x_.rows(); ++i) {
    double d2 = 0;
    for (Eigen::Index d = 0; d < x_.cols(); ++d) {
      const double u = (x[d] - x_(i, d)) / h_.length_scales[static_cast<std::size_t>(d)];
      d2 += u * u;
    }
    c[i] = h_.signal_sd * h_.signal_sd * std::exp(-0.5 * d2);
  }
  return c;
}

void GaussianProcess::check_dimension(const Eigen::VectorXd& x) const {
  if (x.size() != x_.cols()) throw core::InputError("gp x", fmt::format("{} coordinates for {} factors", x.size(), x_.cols()));
}

double GaussianProcess::mean(const Eigen::VectorXd& x) const {
  check_dimension(x);
  return mu_ + cross(x).dot(alpha_);
}

Eigen::VectorXd GaussianProcess::mean_gradient(const Eigen::VectorXd& x) const {
  check_dimension(x);
  const Eigen::VectorXd w = cross(x).cwiseProduct(alpha_);
  Eigen::VectorXd g(x.size());
  for (Eigen::Index d = 0; d < x.size(); ++d) {
    const double l = h_.length_scales[static_cast<std::size_t>(d)];
    g[d] = w.dot((x_.col(d).array() - x[d]).matrix()) / (l * l);
  }
  return g;
}

double GaussianProcess::latent_covariance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
  check_dimension(a);
  check_dimension(b);
  const Eigen::VectorXd ca = cross(a), cb = cross(b);
  double d2 = 0;
  for (Eigen::Index d = 0; d < a.size(); ++d) {
    const double u = (a[d] - b[d]) / h_.length_scales[static_cast<std::size_t>(d)];
    d2 += u * u;
  }
  const double ua = 1 - ones_solved_.dot(ca), ub = 1 - ones_solved_.dot(cb);
  return h_.signal_sd * h_.signal_sd * std::exp(-0.5 * d2) - ca.dot(chol_.solve(cb)) + ua * ub / ones_k_ones_;
}

double GaussianProcess::latent_variance(const Eigen::VectorXd& x) const { return std::max(0.0, latent_covariance(x, x)); }

}  // namespace demcal::stats
