// The effect library: named physical mechanisms a model may lack, each switched on by parameters
// that every virtual test reading them turns into DEM physics (not a correction of the response).
//   air_drag                        F_D = ½·f·C_D(Re)·ρ_g·A·|v|·v on free-flying bodies [N]
//                                   (paper Eq. 13–15, still air; dem/drag.hpp), f = air.drag_factor
//   seed_powder_adhesion            JKR cohesion on the seed–powder pair, γ_sp [J/m²]
//   velocity_dependent_restitution  e(v) = e·(v / 1 m/s)^(−k) on the seed–powder pair
//   rolling_type_c                  seed–powder rolling resistance as Ai's elastic–plastic spring–
//                                   dashpot with damping ratio ηr instead of the constant torque
//   moisture_cohesion               γ(w) = γ + (dγ/dw)·w on every pair with powder [J/m²],
//                                   w = environment.water_content [kg/kg]
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "demcal/core/parameter_set.hpp"
#include "demcal/dem/drag.hpp"

namespace demcal::lab {

struct EffectParameter {
  std::string name;        // parameter-set name, e.g. "air.drag_factor"
  double low, high;        // range a calibration searches, SI
  double start;            // where a calibration starts looking: a plausible, weak value
  // The value at which the effect vanishes and the declared model's physics is left, when the range
  // holds one (a surface energy of 0); a candidate's fit starts there, so it can only lower χ².
  std::optional<double> absent = std::nullopt;
};

struct Effect {
  std::string name;        // "air_drag"
  std::string mechanism;   // one line for reports
  std::vector<EffectParameter> parameters;
};

const std::vector<Effect>& effect_library();
// InputError naming `field` and listing the library when `name` is unknown.
const Effect& find_effect(std::string_view name, std::string_view field);

// Prefix of conditions that are parameters of the environment, not of a test's set-up.
inline constexpr const char* environment_scope = "environment";

// Names a test of these materials and pairs reads when present (effect parameters and the
// environment conditions effects depend on), beside its required factors.
std::vector<std::string> effect_parameter_names(const std::vector<std::string>& materials,
                                                const std::vector<std::pair<std::string, std::string>>& pairs);

// Air drag of the set: enabled iff "air.drag_factor" is present ("air.density" and
// "air.viscosity" default to air at 20 °C).
dem::AirDrag air_drag_from(const core::ParameterSet& params);

}  // namespace demcal::lab
