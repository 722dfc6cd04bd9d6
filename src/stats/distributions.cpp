#include "demcal/stats/distributions.hpp"

#include <cmath>
#include <gsl/gsl_cdf.h>
#include <limits>

namespace demcal::stats {

double f_upper_tail(double f, double df1, double df2) {
  if (!(df1 > 0) || !(df2 > 0) || !std::isfinite(f) || f < 0)
    return std::numeric_limits<double>::quiet_NaN();
  return gsl_cdf_fdist_Q(f, df1, df2);
}

double t_quantile(double q, double df) { return gsl_cdf_tdist_Pinv(q, df); }

double chi2_quantile(double q, double df) {
  if (!(df > 0) || !(q > 0 && q < 1)) return std::numeric_limits<double>::quiet_NaN();
  return gsl_cdf_chisq_Pinv(q, df);
}

double chi2_upper_tail(double x, double df) {
  if (!(df > 0) || !std::isfinite(x) || x < 0) return std::numeric_limits<double>::quiet_NaN();
  return gsl_cdf_chisq_Q(x, df);
}

double normal_two_sided(double z) { return std::isnan(z) ? z : 2 * gsl_cdf_ugaussian_Q(std::abs(z)); }

double t_two_sided(double t, double df) {
  if (!(df > 0) || std::isnan(t)) return std::numeric_limits<double>::quiet_NaN();
  return 2 * gsl_cdf_tdist_Q(std::abs(t), df);
}
double normal_quantile(double q) { return gsl_cdf_ugaussian_Pinv(q); }

}  // namespace demcal::stats
