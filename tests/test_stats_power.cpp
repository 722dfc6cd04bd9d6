// The noncentral t power against the central t, a Monte Carlo of the t statistic, and the normal
// limit; the screening design's replicates against the power they give.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "demcal/core/error.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/power.hpp"

using namespace demcal;

namespace {

// Share of |(Z + λ)/√(V/ν)| > t_c over n draws (an independent estimate of the power).
double simulated_power(double ncp, double df, double alpha, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z;
  std::chi_squared_distribution<double> v(df);
  const double tc = stats::t_quantile(1 - alpha / 2, df);
  int hits = 0;
  for (int k = 0; k < n; ++k) hits += std::abs((z(rng) + ncp) / std::sqrt(v(rng) / df)) > tc;
  return static_cast<double>(hits) / n;
}

}  // namespace

TEST_CASE("noncentral t: the central t at ncp 0, a Monte Carlo of the statistic, the normal limit") {
  for (double df : {3.0, 10.0, 40.0})
    for (double t : {-2.5, -0.3, 0.0, 1.1, 3.7}) {
      CAPTURE(df);
      CAPTURE(t);
      const double central = t >= 0 ? 1 - 0.5 * stats::t_two_sided(t, df) : 0.5 * stats::t_two_sided(t, df);
      CHECK(stats::noncentral_t_cdf(t, df, 0.0) == doctest::Approx(central).epsilon(1e-9));
    }
  CHECK(stats::t_test_power(0.0, 12, 0.05) == doctest::Approx(0.05).epsilon(1e-8));
  // 200,000 draws: the estimate's sd is below 0.0012, so 0.005 is four of them.
  for (const auto& [ncp, df] : {std::pair{2.5, 8.0}, {1.0, 20.0}, {3.2, 4.0}}) {
    const double exact = stats::t_test_power(ncp, df, 0.05), simulated = simulated_power(ncp, df, 0.05, 200000, 11);
    MESSAGE("ncp ", ncp, ", df ", df, ": power ", exact, ", simulated ", simulated);
    CHECK(std::abs(exact - simulated) < 0.005);
  }
  // ν → ∞: the z test's power Φ(λ − z) + Φ(−λ − z).
  const double z = stats::normal_quantile(0.975);
  const double phi_a = 0.5 * std::erfc(-(2.0 - z) / std::sqrt(2.0)), phi_b = 0.5 * std::erfc(-(-2.0 - z) / std::sqrt(2.0));
  CHECK(stats::t_test_power(2.0, 1e5, 0.05) == doctest::Approx(phi_a + phi_b).epsilon(1e-4));
}

TEST_CASE("screening power: the effects' se and df, the fewest replicates that reach the power") {
  const stats::ScreeningDesignSize pb{12, 1, 7};
  // se = 2σ/√(N r), ν = (N + c) r − k − 1.
  const auto p2 = stats::screening_power(pb, 2, 3.0, 3.0, 0.05, 0.8);
  CHECK(p2.se_effect == doctest::Approx(2 * 3.0 / std::sqrt(24.0)));
  CHECK(p2.df == 18);
  CHECK(p2.power == doctest::Approx(stats::t_test_power(3.0 / p2.se_effect, 18, 0.05)));
  CHECK(stats::t_test_power(p2.detectable_effect / p2.se_effect, 18, 0.05) == doctest::Approx(0.8).epsilon(1e-6));
  // The paper's repose noise of 3.5 deg (issue 23) and an effect of 3 deg: r is the first that reaches 0.8.
  const auto r = stats::replicates_for_power(pb, 3.0, 3.5, 0.05, 0.8, 20);
  MESSAGE("effect 3 deg against sd 3.5 deg: ", r.replicates, " replicates, power ", r.power);
  CHECK(r.power >= 0.8);
  CHECK(stats::screening_power(pb, r.replicates - 1, 3.0, 3.5, 0.05, 0.8).power < 0.8);
  // Capped: the report must say the power falls short.
  const auto capped = stats::replicates_for_power(pb, 0.5, 3.5, 0.05, 0.8, 3);
  CHECK(capped.replicates == 3);
  CHECK(capped.power < 0.8);
  // A saturated design (7 factors in 8 runs, no centre) has no df with one replicate: it starts at two.
  CHECK(stats::replicates_for_power({8, 0, 7}, 1.0, 1e-3, 0.05, 0.8, 5).replicates == 2);
  CHECK_THROWS_AS(stats::screening_power(pb, 1, 1.0, 0.0, 0.05, 0.8), core::InputError);
  CHECK_THROWS_AS(stats::screening_power({8, 0, 7}, 1, 1.0, 1.0, 0.05, 0.8), core::InputError);
  CHECK_THROWS_AS(stats::replicates_for_power(pb, 1.0, 1.0, 0.05, 0.8, 0), core::InputError);
}

TEST_CASE("chi-square quantile: the closed form at 2 df, and the inverse of the upper tail") {
  // χ²(2) is exponential with mean 2: P(X < x) = 1 − exp(−x/2).
  CHECK(stats::chi2_quantile(0.9, 2) == doctest::Approx(-2 * std::log(0.1)).epsilon(1e-12));
  for (double df : {1.0, 5.0, 30.0}) CHECK(stats::chi2_upper_tail(stats::chi2_quantile(0.25, df), df) == doctest::Approx(0.75).epsilon(1e-10));
  CHECK(std::isnan(stats::chi2_quantile(1.0, 3)));
  CHECK(std::isnan(stats::chi2_quantile(0.5, 0)));
}
