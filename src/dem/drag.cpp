#include "demcal/dem/drag.hpp"

#include <string>

#include "demcal/core/error.hpp"

namespace demcal::dem {

double terminal_velocity(const AirDrag& air, double diameter, double particle_density, double g) {
  const double weight = (particle_density - air.density) * std::numbers::pi / 6.0 * diameter * diameter * diameter * g;
  if (!(weight > 0.0)) return 0.0;
  auto net = [&](double v) { return air.force(Eigen::Vector3d(0, 0, -v), diameter).z() - weight; };
  double lo = 0.0, hi = 1.0;
  while (net(hi) < 0.0 && hi < 1e6) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (net(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void validate(const AirDrag& air, std::string_view field) {
  const std::string f(field);
  core::require_in_range(f + ".density", air.density, 1e-6, 1e4);
  core::require_in_range(f + ".viscosity", air.viscosity, 1e-8, 1.0);
  core::require_in_range(f + ".factor", air.factor, 1e-3, 100.0);
  if (!air.gas_velocity.allFinite()) throw core::InputError(f + ".gas_velocity", "must be finite");
}

}  // namespace demcal::dem
