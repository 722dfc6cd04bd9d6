// Tail probabilities and quantiles of the F and Student t distributions (GSL), used by every test.
// p = P(F(df1, df2) > f);  t_q = t such that P(T(df) < t) = q;  z_q such that Φ(z_q) = q.
#pragma once

namespace demcal::stats {

// Upper-tail probability of Fisher's F with (df1, df2) degrees of freedom; NaN if undefined.
double f_upper_tail(double f, double df1, double df2);
// Quantile of Student's t with df degrees of freedom.
double t_quantile(double q, double df);
// Quantile of the standard normal distribution.
double normal_quantile(double q);

}  // namespace demcal::stats
