#include "demcal/core/quantity.hpp"

#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "demcal/core/error.hpp"

namespace demcal::core {

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();
}

bool QuantityKind::allows(double v) const {
  if (!std::isfinite(v)) return false;
  const bool above = low_open ? v > low : v >= low;
  const bool below = high_open ? v < high : v <= high;
  return above && below;
}

std::string QuantityKind::range_text() const {
  const auto bound = [](double b) { return std::isinf(b) ? std::string(b < 0 ? "-inf" : "inf") : fmt::format("{}", b); };
  return fmt::format("{}{}, {}{}", low_open ? "(" : "[", bound(low), bound(high), high_open ? ")" : "]");
}

const std::vector<QuantityKind>& quantity_kinds() {
  static const std::vector<QuantityKind> kinds{
      {"restitution", "-", 0, 1, true, false, "normal coefficient of restitution e"},
      {"static_friction", "-", 0, inf, false, true, "Coulomb sliding friction coefficient mu_s"},
      {"rolling_friction", "-", 0, inf, false, true, "rolling friction coefficient mu_r"},
      {"surface_energy", "J/m^2", 0, inf, false, true, "JKR surface energy gamma"},
      {"poisson_ratio", "-", -1, 0.5, true, true, "Poisson's ratio nu"},
      {"shear_modulus", "Pa", 0, inf, true, true, "shear modulus G"},
      {"density", "kg/m^3", 0, inf, true, true, "particle density rho"},
      {"scaling_factor", "-", 1, inf, false, true, "coarse-graining factor h (1 = real size)"},
      {"restitution_velocity_exponent", "-", 0, 2, false, false, "k of e(v) = e (v / 1 m/s)^-k"},
      {"rolling_damping_ratio", "-", 0, 1, false, false, "type C rolling damping ratio eta_r"},
      {"drag_factor", "-", 0, 100, true, false, "air-drag coefficient multiplier (shape correction)"},
      {"viscosity", "Pa s", 0, inf, true, true, "dynamic viscosity of the gas mu"},
      {"water_content", "-", 0, 1, false, false, "water content w, kg of water per kg of dry solid"},
      {"surface_energy_per_water_content", "J/m^2", 0, inf, false, true,
       "moisture cohesion slope d(gamma)/dw: gamma(w) = gamma + slope * w"},
  };
  return kinds;
}

const QuantityKind& quantity_kind(std::string_view name, std::string_view field) {
  std::string known;
  for (const auto& k : quantity_kinds()) {
    if (k.name == name) return k;
    known += (known.empty() ? "" : ", ") + k.name;
  }
  throw InputError(std::string(field), fmt::format("unknown quantity '{}'; known: {}", name, known));
}

void require_quantity(const QuantityKind& kind, double value, std::string_view field) {
  if (!kind.allows(value))
    throw InputError(std::string(field), fmt::format("{} {} is outside the allowed range {}", kind.name, value,
                                                     kind.range_text()));
}

}  // namespace demcal::core
