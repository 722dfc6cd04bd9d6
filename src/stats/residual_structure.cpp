#include "demcal/stats/residual_structure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

#include "demcal/stats/distributions.hpp"

namespace demcal::stats {

namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

std::size_t distinct(const Eigen::VectorXd& x) {
  std::set<double> s(x.data(), x.data() + x.size());
  return s.size();
}

// t test of the last column's coefficient in OLS of r on X.
TermTest last_coefficient(const Eigen::MatrixXd& X, const Eigen::VectorXd& r, double known_sigma) {
  TermTest t;
  t.n = static_cast<int>(r.size());
  const Eigen::Index p = X.cols();
  const double df = static_cast<double>(r.size() - p);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  if (qr.rank() < p || df < 1) {
    t.p = nan;
    return t;
  }
  const Eigen::VectorXd b = qr.solve(r);
  const Eigen::VectorXd e = r - X * b;
  const double s2 = known_sigma > 0 ? known_sigma * known_sigma : e.squaredNorm() / df;
  const Eigen::MatrixXd cov = (X.transpose() * X).inverse() * s2;
  t.estimate = b(p - 1);
  t.standard_error = std::sqrt(std::max(0.0, cov(p - 1, p - 1)));
  if (t.standard_error == 0) {
    t.statistic = t.estimate == 0 ? 0 : INFINITY;
    t.p = t.estimate == 0 ? 1 : 0;
    return t;
  }
  t.statistic = t.estimate / t.standard_error;
  t.p = known_sigma > 0 ? normal_two_sided(t.statistic) : t_two_sided(t.statistic, df);
  return t;
}

Eigen::VectorXd standardized(const Eigen::VectorXd& x) {
  const double m = x.mean();
  const double s = std::sqrt((x.array() - m).square().mean());
  return s > 0 ? Eigen::VectorXd((x.array() - m) / s) : Eigen::VectorXd(x.array() - m);
}
}  // namespace

TermTest linear_trend(const Eigen::VectorXd& x, const Eigen::VectorXd& r, double known_sigma) {
  if (x.size() != r.size() || r.size() < 3 || distinct(x) < 2) return TermTest{0, 0, 0, nan, static_cast<int>(r.size())};
  Eigen::MatrixXd X(r.size(), 2);
  X.col(0).setOnes();
  X.col(1) = x;
  return last_coefficient(X, r, known_sigma);
}

TermTest curvature(const Eigen::VectorXd& x, const Eigen::VectorXd& r, double known_sigma) {
  if (x.size() != r.size() || r.size() < 4 || distinct(x) < 3) return TermTest{0, 0, 0, nan, static_cast<int>(r.size())};
  const Eigen::VectorXd z = standardized(x);
  Eigen::MatrixXd X(r.size(), 3);
  X.col(0).setOnes();
  X.col(1) = z;
  X.col(2) = z.array().square();
  TermTest t = last_coefficient(X, r, known_sigma);
  // Report c in the covariate's own units: z = (x − m)/s, so c_x = c_z / s².
  const double m = x.mean(), s2 = (x.array() - m).square().mean();
  if (s2 > 0) {
    t.estimate /= s2;
    t.standard_error /= s2;
  }
  return t;
}

TermTest group_difference(const std::vector<int>& group, const Eigen::VectorXd& r, double known_sigma) {
  TermTest t;
  t.n = static_cast<int>(r.size());
  const int k = group.empty() ? 0 : *std::max_element(group.begin(), group.end()) + 1;
  if (k < 2 || static_cast<int>(r.size()) <= k || group.size() != static_cast<std::size_t>(r.size())) {
    t.p = nan;
    return t;
  }
  std::vector<double> sum(k, 0), cnt(k, 0);
  for (std::size_t i = 0; i < group.size(); ++i) sum[group[i]] += r(i), cnt[group[i]] += 1;
  const double grand = r.mean();
  double between = 0, within = 0;
  for (int g = 0; g < k; ++g)
    if (cnt[g] > 0) between += cnt[g] * std::pow(sum[g] / cnt[g] - grand, 2);
  for (std::size_t i = 0; i < group.size(); ++i) within += std::pow(r(i) - sum[group[i]] / cnt[group[i]], 2);
  const double df1 = k - 1, df2 = static_cast<double>(r.size()) - k;
  if (known_sigma > 0) {
    t.statistic = between / (known_sigma * known_sigma);
    t.p = chi2_upper_tail(t.statistic, df1);
  } else {
    t.statistic = within > 0 ? (between / df1) / (within / df2) : INFINITY;
    t.p = within > 0 ? f_upper_tail(t.statistic, df1, df2) : 0;
  }
  t.estimate = between / df1;
  return t;
}

std::vector<double> holm_adjust(const std::vector<double>& p) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!std::isnan(p[i])) idx.push_back(i);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> out(p.size(), nan);
  const double m = static_cast<double>(idx.size());
  double running = 0;
  for (std::size_t j = 0; j < idx.size(); ++j) {
    running = std::max(running, std::min(1.0, (m - static_cast<double>(j)) * p[idx[j]]));
    out[idx[j]] = running;
  }
  return out;
}

}  // namespace demcal::stats
