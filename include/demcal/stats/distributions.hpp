// Tail probabilities and quantiles of the F, Student t, χ² and normal distributions (GSL), used by every
// test. p = P(F(df1, df2) > f);  t_q = t such that P(T(df) < t) = q;  p = P(χ²(df) > x);  χ²_q such that P(χ²(df) < χ²_q) = q;
// p = P(|T(df)| > |t|);  z_q such that Φ(z_q) = q.
#pragma once

namespace demcal::stats {

// Upper-tail probability of Fisher's F with (df1, df2) degrees of freedom; NaN if undefined.
double f_upper_tail(double f, double df1, double df2);
// Quantile of Student's t with df degrees of freedom.
double t_quantile(double q, double df);
// Upper-tail probability of χ² with df degrees of freedom; NaN if undefined.
double chi2_upper_tail(double x, double df);
// Quantile of χ² with df degrees of freedom: x such that P(χ²(df) < x) = q; NaN if undefined.
double chi2_quantile(double q, double df);
// Two-sided tail probability of the standard normal, P(|Z| > |z|).
double normal_two_sided(double z);
// Two-sided tail probability of Student's t; NaN if undefined.
double t_two_sided(double t, double df);
// Quantile of the standard normal distribution.
double normal_quantile(double q);
// z such that Φ(z) = 0.975: the half-width of a two-sided 95 % normal interval, in sd.
inline constexpr double z_975 = 1.959963984540054;

}  // namespace demcal::stats
