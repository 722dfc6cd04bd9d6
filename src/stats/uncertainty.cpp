#include "demcal/stats/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "demcal/core/error.hpp"
#include "demcal/stats/distributions.hpp"

namespace demcal::stats {

InverseUncertainty inverse_uncertainty(const Eigen::VectorXd& x, const Eigen::MatrixXd& J,
                                       const std::vector<ResponseUncertainty>& responses, double level) {
  const Eigen::Index p = x.size(), m = J.rows();
  if (J.cols() != p || m != static_cast<Eigen::Index>(responses.size()) || m == 0)
    throw core::InputError("jacobian", fmt::format("must be {} responses × {} parameters, got {} × {}", responses.size(), p, m, J.cols()));
  core::require_in_range("level", level, 0.5, 0.9999);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  InverseUncertainty u;
  u.dof = inf;
  Eigen::VectorXd sqrt_w(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    const auto& r = responses[static_cast<std::size_t>(k)];
    if (!(r.sigma >= 0)) throw core::InputError(fmt::format("responses[{}].sigma", k), "must be >= 0");
    const double se = std::isfinite(r.se_fit) ? r.se_fit : 0.0;
    if (!std::isfinite(r.se_fit)) u.fit_error_known = false;
    // An exact response (no spread, exact fit) would get infinite weight; a tiny floor keeps the
    // algebra finite and its interval effectively zero.
    const double var = std::max(r.sigma * r.sigma + se * se, 1e-200);
    sqrt_w[k] = 1 / std::sqrt(var);
    if (se > 0 && r.df_fit > 0) u.dof = std::min(u.dof, var * var * r.df_fit / std::pow(se, 4));
  }
  const Eigen::MatrixXd A = sqrt_w.asDiagonal() * J;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  qr.setThreshold(1e-9);
  u.rank = static_cast<int>(qr.rank());
  u.identifiable = u.rank == p;
  const double q = 0.5 + 0.5 * level;
  u.coverage_factor = u.dof > 1e6 ? normal_quantile(q) : t_quantile(q, u.dof);
  if (u.identifiable) {
    u.covariance = (A.transpose() * A).ldlt().solve(Eigen::MatrixXd::Identity(p, p));
  } else {
    u.covariance = Eigen::MatrixXd::Constant(p, p, nan);
  }
  u.standard_uncertainty = u.covariance.diagonal().cwiseMax(0).cwiseSqrt();
  if (!u.identifiable) u.standard_uncertainty.setConstant(nan);
  u.low = x - u.coverage_factor * u.standard_uncertainty;
  u.high = x + u.coverage_factor * u.standard_uncertainty;
  return u;
}

}  // namespace demcal::stats
