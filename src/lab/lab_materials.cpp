#include "demcal/lab/lab_materials.hpp"

#include <algorithm>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/lab/effects.hpp"

namespace demcal::lab {

namespace {
const core::Parameter* find(const core::ParameterSet& params, const std::string& name) {
  for (const auto& p : params.parameters)
    if (p.name == name) return &p;
  return nullptr;
}
}  // namespace

std::string swapped_pair_name(const std::string& name) {
  const auto dot = name.rfind('.');
  const auto dash = name.find('-');
  if (dot == std::string::npos || dash == std::string::npos || dash > dot) return name;
  return name.substr(dash + 1, dot - dash - 1) + "-" + name.substr(0, dash) + name.substr(dot);
}

namespace {
const core::Parameter* find_either_order(const core::ParameterSet& params, const std::string& name) {
  if (const auto* p = find(params, name)) return p;
  return find(params, swapped_pair_name(name));
}
}  // namespace

bool has_parameter(const core::ParameterSet& params, const std::string& name) {
  return find_either_order(params, name) != nullptr;
}

double optional_value(const core::ParameterSet& params, const std::string& name, double fallback) {
  const core::Parameter* p = find_either_order(params, name);
  return p ? p->value : fallback;
}

double parameter_value(const core::ParameterSet& params, const std::string& name) {
  if (const auto* p = find_either_order(params, name)) return p->value;
  throw core::InputError("parameters." + name, "is required by the virtual test but missing from the parameter set");
}

std::vector<std::string> material_parameter_names(const std::string& m) {
  return {m + ".density", m + ".shear_modulus", m + ".poisson_ratio"};
}

std::vector<std::string> pair_parameter_names(const std::string& a, const std::string& b, bool with_surface_energy) {
  const std::string s = a + "-" + b;
  std::vector<std::string> names{s + ".restitution", s + ".static_friction", s + ".rolling_friction"};
  if (with_surface_energy) names.push_back(s + ".surface_energy");
  return names;
}

dem::Material material_from(const core::ParameterSet& params, const std::string& m, bool quick) {
  dem::Material mat;
  mat.name = m;
  mat.density = parameter_value(params, m + ".density");
  mat.shear_modulus = parameter_value(params, m + ".shear_modulus");
  mat.poisson_ratio = parameter_value(params, m + ".poisson_ratio");
  if (quick) mat.shear_modulus = std::min(mat.shear_modulus, quick_shear_modulus);
  dem::validate(mat, "parameters." + m);
  return mat;
}

dem::PairParams pair_from(const core::ParameterSet& params, const std::string& a, const std::string& b,
                          bool with_surface_energy, dem::RollingModel rolling) {
  const std::string s = a + "-" + b;
  dem::PairParams p;
  p.restitution = parameter_value(params, s + ".restitution");
  p.static_friction = parameter_value(params, s + ".static_friction");
  p.rolling_friction = parameter_value(params, s + ".rolling_friction");
  p.rolling = rolling;
  p.surface_energy = with_surface_energy ? parameter_value(params, s + ".surface_energy")
                                         : optional_value(params, s + ".surface_energy", 0.0);
  const double slope = std::max(optional_value(params, a + ".surface_energy_per_water_content", 0.0),
                                optional_value(params, b + ".surface_energy_per_water_content", 0.0));
  p.surface_energy += slope * optional_value(params, std::string(environment_scope) + ".water_content", 0.0);
  if (p.surface_energy > 0) p.normal = dem::NormalModel::jkr;
  if (has_parameter(params, s + ".rolling_damping_ratio")) {
    p.rolling = dem::RollingModel::epsd;
    p.rolling_damping_ratio = parameter_value(params, s + ".rolling_damping_ratio");
  }
  p.restitution_velocity_exponent = optional_value(params, s + ".restitution_velocity_exponent", 0.0);
  dem::validate(p, "parameters." + s);
  return p;
}

void append_unique(std::vector<std::string>& out, const std::vector<std::string>& names) {
  for (const auto& n : names)
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
}

}  // namespace demcal::lab
