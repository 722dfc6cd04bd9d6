#include "demcal/lab/effects.hpp"

#include <algorithm>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/lab/lab_materials.hpp"

namespace demcal::lab {

const std::vector<Effect>& effect_library() {
  // Ranges: the drag factor spans sphere-like (1) to flat, tumbling seeds (C_D up to ~4× a sphere's,
  // Haider & Levenspiel); seed–powder γ up to 0.02 J/m²: a pull-off 3πγR* ≈ 8× a seed's weight at
  // R* = 0.5 mm (it shows in sliding, where 2F_c adds to the friction load, far more than in a fast
  // rebound, where the adhesion energy is ~10⁻⁴ of the impact's); k up to 0.6 covers measured
  // e(v) of plant seeds and plastics; dγ/dw up to 0.05 J/m² per kg/kg gives +0.005 J/m² at 10 % water,
  // which already lifts a seed's sliding angle from 40° to over 50° (the adhesion adds 2F_c to the
  // friction load).
  static const std::vector<Effect> library{
      {"air_drag", "drag of still air on free-flying seeds and particles (paper Eq. 13-15), C_D times a shape factor",
       {{"air.drag_factor", 0.5, 4.0, 1.0}}},
      {"seed_powder_adhesion", "JKR cohesion between seed and powder (surface energy on a pair that had none)",
       {{"seed-powder.surface_energy", 0.0, 0.02, 0.002, 0.0}}},
      {"velocity_dependent_restitution", "seed-powder restitution falling with impact speed, e(v) = e (v / 1 m/s)^-k",
       {{"seed-powder.restitution_velocity_exponent", 0.0, 0.6, 0.05, 0.0}}},
      {"rolling_type_c", "seed-powder rolling resistance as the elastic-plastic spring-dashpot (type C) instead of constant torque",
       {{"seed-powder.rolling_damping_ratio", 0.0, 1.0, 0.3}}},
      {"moisture_cohesion", "surface energy rising with water content on every pair with powder, gamma(w) = gamma + slope w",
       {{"powder.surface_energy_per_water_content", 0.0, 0.05, 0.002, 0.0}}},
  };
  return library;
}

const Effect& find_effect(std::string_view name, std::string_view field) {
  std::string known;
  for (const auto& e : effect_library()) {
    if (e.name == name) return e;
    known += (known.empty() ? "" : ", ") + e.name;
  }
  throw core::InputError(std::string(field), fmt::format("unknown effect '{}'; the library has: {}", name, known));
}

std::vector<std::string> effect_parameter_names(const std::vector<std::string>& materials,
                                                const std::vector<std::pair<std::string, std::string>>& pairs) {
  std::vector<std::string> names{"air.drag_factor", "air.density", "air.viscosity",
                                 std::string(environment_scope) + ".water_content"};
  for (const auto& m : materials) names.push_back(m + ".surface_energy_per_water_content");
  for (const auto& [a, b] : pairs) {
    const std::string s = a + "-" + b;
    append_unique(names, {s + ".surface_energy", s + ".restitution_velocity_exponent", s + ".rolling_damping_ratio"});
  }
  return names;
}

dem::AirDrag air_drag_from(const core::ParameterSet& params) {
  dem::AirDrag air;
  if (!has_parameter(params, "air.drag_factor")) return air;
  air.enabled = true;
  air.factor = optional_value(params, "air.drag_factor", 1.0);
  air.density = optional_value(params, "air.density", dem::air_density_20c);
  air.viscosity = optional_value(params, "air.viscosity", dem::air_viscosity_20c);
  dem::validate(air, "parameters.air");
  return air;
}

}  // namespace demcal::lab
