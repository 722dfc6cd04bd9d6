// The Gaussian-process surrogate against synthetic data with a known function and noise, and its
// likelihood against a direct dense computation.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "demcal/core/error.hpp"
#include "demcal/stats/gaussian_process.hpp"

using namespace demcal;

TEST_CASE("gaussian process: the likelihood equals a direct computation with the determinant and the inverse") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd x(9, 2);
  Eigen::VectorXd y(9);
  for (int i = 0; i < 9; ++i) x(i, 0) = u(rng), x(i, 1) = u(rng), y[i] = 3 + x(i, 0) - 2 * x(i, 1) * x(i, 1);
  const stats::GpHyperparameters h{1.5, {0.7, 1.3}, 0.2};
  Eigen::MatrixXd k(9, 9);
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) {
      const double d0 = (x(i, 0) - x(j, 0)) / 0.7, d1 = (x(i, 1) - x(j, 1)) / 1.3;
      k(i, j) = 2.25 * std::exp(-0.5 * (d0 * d0 + d1 * d1)) + (i == j ? 0.04 + 2.25e-10 : 0.0);
    }
  const Eigen::MatrixXd ki = k.inverse();
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(9);
  const double mu = one.dot(ki * y) / one.dot(ki * one);
  const Eigen::VectorXd r = y - mu * one;
  const double direct = -0.5 * r.dot(ki * r) - 0.5 * std::log(k.determinant()) - 4.5 * std::log(2 * std::numbers::pi);
  CHECK(stats::gp_log_likelihood(x, y, h) == doctest::Approx(direct).epsilon(1e-10));
  const auto gp = stats::GaussianProcess::with(x, y, h);
  CHECK(gp.constant() == doctest::Approx(mu).epsilon(1e-10));
  // At a design point the mean is the noise-smoothed value: μ̂ + k*ᵀK⁻¹r with k* the point's row without the nugget.
  Eigen::VectorXd kstar = k.row(3).transpose();
  kstar[3] -= 0.04 + 2.25e-10;
  CHECK(gp.mean(x.row(3).transpose()) == doctest::Approx(mu + kstar.dot(ki * r)).epsilon(1e-9));
}

TEST_CASE("gaussian process: a noisy sine is recovered, the nugget estimates the noise, the intervals cover") {
  // y = sin(3x) + ε, σ_n = 0.05, 30 points on [-1, 1].
  std::mt19937_64 rng(17);
  std::normal_distribution<double> noise(0, 0.05);
  Eigen::MatrixXd x(30, 1);
  Eigen::VectorXd y(30);
  for (int i = 0; i < 30; ++i) x(i, 0) = -1 + 2.0 * i / 29, y[i] = std::sin(3 * x(i, 0)) + noise(rng);
  const auto gp = stats::GaussianProcess::fit(x, y);
  const auto& h = gp.hyperparameters();
  MESSAGE("sigma_f ", h.signal_sd, ", length ", h.length_scales[0], ", sigma_n ", h.noise_sd, " (truth 0.05), ln L ", gp.log_likelihood());
  CHECK(h.noise_sd > 0.025);
  CHECK(h.noise_sd < 0.08);
  double worst = 0;
  int covered = 0;
  for (int k = 0; k < 41; ++k) {
    const double xs = -0.95 + 1.9 * k / 40, truth = std::sin(3 * xs);
    const Eigen::VectorXd at = Eigen::VectorXd::Constant(1, xs);
    worst = std::max(worst, std::abs(gp.mean(at) - truth));
    covered += std::abs(gp.mean(at) - truth) <= 1.96 * std::sqrt(gp.latent_variance(at));
  }
  MESSAGE("largest error of the mean ", worst, "; 95 % intervals cover the truth at ", covered, " of 41 points");
  CHECK(worst < 0.06);
  CHECK(covered >= 33);
  // Far from the data the variance grows towards σ_f² (plus the mean's), near it it is small.
  CHECK(gp.latent_variance(Eigen::VectorXd::Constant(1, 4.0)) > 10 * gp.latent_variance(Eigen::VectorXd::Constant(1, 0.0)));
}

TEST_CASE("gaussian process: a known noise is kept, and bad input is an InputError") {
  Eigen::MatrixXd x(5, 1);
  x << -1, -0.5, 0, 0.5, 1;
  const Eigen::VectorXd y = x.col(0).array().square();
  stats::GpOptions o;
  o.known_noise_sd = 0.0;
  const auto gp = stats::GaussianProcess::fit(x, y, o);
  CHECK(gp.hyperparameters().noise_sd == 0.0);
  // It interpolates, up to the jitter of 1e-10 σ_f² on K's diagonal (σ_f may reach 100 × sd(y)).
  for (int i = 0; i < 5; ++i) CHECK(std::abs(gp.mean(x.row(i).transpose()) - y[i]) < 1e-3);
  CHECK_THROWS_AS(stats::GaussianProcess::fit(x.topRows(2), y.head(2)), core::InputError);
  CHECK_THROWS_AS(stats::GaussianProcess::fit(x, y.head(4)), core::InputError);
  CHECK_THROWS_AS(gp.mean(Eigen::VectorXd::Zero(2)), core::InputError);
  Eigen::VectorXd bad = y;
  bad[2] = std::nan("");
  CHECK_THROWS_AS(stats::GaussianProcess::fit(x, bad), core::InputError);
}

TEST_CASE("gaussian process: the mean's gradient matches finite differences; one more run takes cov^2/(var + noise) off a variance") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd x(10, 3);
  Eigen::VectorXd y(10);
  for (int i = 0; i < 10; ++i) {
    for (int d = 0; d < 3; ++d) x(i, d) = u(rng);
    y[i] = 1 + 2 * x(i, 0) - x(i, 1) * x(i, 2) + std::sin(3 * x(i, 2));
  }
  const stats::GpHyperparameters h{1.2, {0.8, 1.1, 0.6}, 0.15};
  const auto gp = stats::GaussianProcess::with(x, y, h);
  const Eigen::Vector3d at(0.2, -0.4, 0.35);
  const Eigen::VectorXd g = gp.mean_gradient(at);
  for (int d = 0; d < 3; ++d) {
    Eigen::Vector3d up = at, down = at;
    up[d] += 1e-5, down[d] -= 1e-5;
    CHECK(g[d] == doctest::Approx((gp.mean(up) - gp.mean(down)) / 2e-5).epsilon(1e-6));
  }
  // The rank-one update of a Gaussian posterior, checked against refitting with the extra point (any y:
  // the variance does not depend on it).
  const Eigen::Vector3d b(-0.5, 0.1, 0.7);
  Eigen::MatrixXd x2(11, 3);
  x2 << x, b.transpose();
  Eigen::VectorXd y2(11);
  y2 << y, 0.0;
  const auto gp2 = stats::GaussianProcess::with(x2, y2, h);
  const double c = gp.latent_covariance(at, b);
  CHECK(std::abs(c) > 1e-3);  // the two points are correlated, so the check has something to check
  CHECK(gp2.latent_variance(at) == doctest::Approx(gp.latent_variance(at) - c * c / (gp.latent_variance(b) + 0.15 * 0.15)).epsilon(1e-8));
  CHECK(gp.latent_covariance(at, at) == doctest::Approx(gp.latent_variance(at)));
  CHECK(gp.latent_covariance(at, b) == doctest::Approx(gp.latent_covariance(b, at)));
}
