#include "demcal/lab/fluidization_curve.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "demcal/core/error.hpp"

namespace demcal::lab {

MinimumFluidization minimum_fluidization(const std::vector<DefluidizationPoint>& points, double weight_per_area,
                                         double fixed_bed_fraction) {
  core::require_in_range("fluidization.weight_per_area", weight_per_area, 1e-12, 1e12);
  std::vector<DefluidizationPoint> sorted = points;
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.velocity < b.velocity; });
  // The fixed-bed branch: from the lowest U up, while ΔP stays below f·W/A and keeps rising. A
  // slugging bed's step mean can fall below f·W/A above U_mf; the fall ends the branch there.
  double n = 0, su = 0, sp = 0, suu = 0, sup = 0, top = 0;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    const auto& p = sorted[k];
    if (!(p.pressure_drop < fixed_bed_fraction * weight_per_area) || (k > 0 && p.pressure_drop <= sorted[k - 1].pressure_drop)) break;
    n += 1;
    su += p.velocity;
    sp += p.pressure_drop;
    suu += p.velocity * p.velocity;
    sup += p.velocity * p.pressure_drop;
    top = p.velocity;
  }
  const double det = n * suu - su * su;
  if (n < 2 || !(det > 1e-12 * n * suu))
    throw core::InputError("fluidization.curve",
                           fmt::format("{} fixed-bed point(s) of distinct velocity below {:.3g}·W/A = {:.4g} Pa; the line fit needs "
                                       "two: add lower velocities",
                                       n, fixed_bed_fraction, fixed_bed_fraction * weight_per_area));
  MinimumFluidization m;
  m.fixed_bed_points = static_cast<int>(n);
  m.fixed_bed_top_velocity = top;
  m.slope = (n * sup - su * sp) / det;
  m.intercept = (sp - m.slope * su) / n;
  if (!(m.slope > 0))
    throw core::InputError("fluidization.curve", fmt::format("the fixed-bed pressure drop does not rise with U (slope {:.4g} Pa·s/m)", m.slope));
  m.velocity = (weight_per_area - m.intercept) / m.slope;
  double plateau = 0;
  for (const auto& p : points)
    if (p.velocity > m.velocity) {
      plateau += p.pressure_drop;
      ++m.plateau_points;
    }
  m.plateau = m.plateau_points ? plateau / m.plateau_points : std::numeric_limits<double>::quiet_NaN();
  return m;
}

double archimedes_number(double d, double rho_p, double rho_g, double mu, double g) {
  return rho_g * (rho_p - rho_g) * g * d * d * d / (mu * mu);
}

double wen_yu_minimum_fluidization(double d, double rho_p, double rho_g, double mu, double g) {
  const double re = std::sqrt(33.7 * 33.7 + 0.0408 * archimedes_number(d, rho_p, rho_g, mu, g)) - 33.7;
  return re * mu / (rho_g * d);
}

double ergun_pressure_gradient(double u, double d, double eps, double psi, double rho_g, double mu) {
  const double de = psi * d, solids = 1 - eps, e3 = eps * eps * eps;
  return 150 * mu * u * solids * solids / (e3 * de * de) + 1.75 * rho_g * u * u * solids / (e3 * de);
}

double ergun_minimum_fluidization(double d, double rho_p, double rho_g, double mu, double eps, double psi, double g) {
  core::require_in_range("fluidization.voidage_at_minimum_fluidization", eps, 0.2, 0.99);
  // a·U² + b·U = c, the quadratic of the header.
  const double de = psi * d, solids = 1 - eps, e3 = eps * eps * eps;
  const double a = 1.75 * rho_g * solids / (e3 * de), b = 150 * mu * solids * solids / (e3 * de * de);
  const double c = solids * (rho_p - rho_g) * g;
  return 2 * c / (b + std::sqrt(b * b + 4 * a * c));  // the positive root, free of cancellation
}

}  // namespace demcal::lab
