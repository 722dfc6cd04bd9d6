// Noncentral t by numerical integration over the χ² of the variance estimate (GSL QAGS).
#include "demcal/stats/power.hpp"

#include <algorithm>
#include <cmath>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_randist.h>
#include <memory>
#include <stdexcept>

#include "demcal/core/error.hpp"
#include "demcal/stats/distributions.hpp"

namespace demcal::stats {

namespace {

struct CdfTerms {
  double t, df, ncp;
};

double integrand(double v, void* p) {
  const auto* c = static_cast<const CdfTerms*>(p);
  return gsl_cdf_ugaussian_P(c->t * std::sqrt(v / c->df) - c->ncp) * gsl_ran_chisq_pdf(v, c->df);
}

}  // namespace

double noncentral_t_cdf(double t, double df, double ncp) {
  if (!(df > 0) || !std::isfinite(t) || !std::isfinite(ncp)) throw core::InputError("df", "must be > 0, with t and ncp finite");
  CdfTerms terms{t, df, ncp};
  gsl_function f{&integrand, &terms};
  // χ²(ν) has mean ν and sd √(2ν): beyond ν + 40√(2ν) + 60 its density is below 1e-30 of its peak.
  const double upper = df + 40 * std::sqrt(2 * df) + 60;
  std::unique_ptr<gsl_integration_workspace, decltype(&gsl_integration_workspace_free)> w(gsl_integration_workspace_alloc(200),
                                                                                          &gsl_integration_workspace_free);
  double result = 0, error = 0;
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  const int status = gsl_integration_qags(&f, 0, upper, 1e-13, 1e-10, 200, w.get(), &result, &error);
  gsl_set_error_handler(old);
  if (status != 0 && error > 1e-8) throw std::runtime_error("noncentral_t_cdf: the integral did not converge");
  return std::clamp(result, 0.0, 1.0);
}

double t_test_power(double ncp, double df, double alpha) {
  core::require_in_range("alpha", alpha, 1e-9, 0.5);
  const double tc = t_quantile(1 - alpha / 2, df);
  return 1 - noncentral_t_cdf(tc, df, ncp) + noncentral_t_cdf(-tc, df, ncp);
}

ScreeningPower screening_power(const ScreeningDesignSize& d, int replicates, double effect, double sd, double alpha,
                               double target_power) {
  if (!(sd > 0) || !std::isfinite(sd)) throw core::InputError("noise sd", "must be a finite number > 0");
  if (replicates < 1) throw core::InputError("replicates", "must be >= 1");
  core::require_in_range("power", target_power, 0.05, 0.999);
  ScreeningPower p;
  p.replicates = replicates;
  p.df = static_cast<double>((d.factorial_runs + d.centre_runs) * replicates - d.factors - 1);
  if (p.df < 1) throw core::InputError("replicates", "leave no residual degrees of freedom for the effects' t tests");
  p.se_effect = 2 * sd / std::sqrt(static_cast<double>(d.factorial_runs * replicates));
  p.power = t_test_power(std::abs(effect) / p.se_effect, p.df, alpha);
  // The noncentrality that reaches the target power, by bisection (power rises with it).
  double lo = 0, hi = 1;
  while (t_test_power(hi, p.df, alpha) < target_power) hi *= 2;
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    (t_test_power(mid, p.df, alpha) < target_power ? lo : hi) = mid;
  }
  p.detectable_effect = hi * p.se_effect;
  return p;
}

ScreeningPower replicates_for_power(const ScreeningDesignSize& d, double effect, double sd, double alpha, double target_power,
                                    int max_replicates) {
  if (max_replicates < 1) throw core::InputError("max_replicates", "must be >= 1");
  // The first r with a residual df; one replicate of a saturated design has none.
  int r = 1;
  while ((d.factorial_runs + d.centre_runs) * r - d.factors - 1 < 1 && r < max_replicates) ++r;
  ScreeningPower p = screening_power(d, r, effect, sd, alpha, target_power);
  while (p.power < target_power && r < max_replicates) p = screening_power(d, ++r, effect, sd, alpha, target_power);
  return p;
}

}  // namespace demcal::stats
