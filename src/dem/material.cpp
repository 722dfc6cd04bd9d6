#include "demcal/dem/material.hpp"

#include <algorithm>
#include <array>
#include <fmt/format.h>
#include <numbers>
#include <utility>

#include "demcal/core/error.hpp"
#include "demcal/dem/contact_law.hpp"

namespace demcal::dem {

namespace {
using core::InputError;

void require_open(std::string_view field, double v, double lo, double hi) {
  if (!std::isfinite(v) || v <= lo || v >= hi)
    throw InputError(std::string(field),
                     fmt::format("value {} is outside the allowed range ({}, {})", v, lo, hi));
}
void require_positive(std::string_view field, double v) {
  if (!std::isfinite(v) || v <= 0.0)
    throw InputError(std::string(field), fmt::format("value {} must be finite and > 0", v));
}
void require_non_negative(std::string_view field, double v) {
  if (!std::isfinite(v) || v < 0.0)
    throw InputError(std::string(field), fmt::format("value {} must be finite and >= 0", v));
}

constexpr std::array<std::pair<std::string_view, NormalModel>, 2> normal_registry{{
    {"hertz", NormalModel::hertz}, {"jkr", NormalModel::jkr}}};
constexpr std::array<std::pair<std::string_view, RollingModel>, 4> rolling_registry{{
    {"none", RollingModel::none},
    {"type_a", RollingModel::constant_torque},
    {"type_c", RollingModel::epsd},
    {"type_a_explicit", RollingModel::constant_torque_explicit}}};

template <class Registry>
auto lookup(const Registry& reg, std::string_view kw, std::string_view field) {
  for (const auto& [name, value] : reg)
    if (name == kw) return value;
  std::string allowed;
  for (const auto& [name, value] : reg) allowed += (allowed.empty() ? "" : ", ") + std::string(name);
  throw InputError(std::string(field), fmt::format("unknown model '{}'; allowed: {}", kw, allowed));
}
template <class Registry, class E>
std::string_view name_of(const Registry& reg, E v) {
  for (const auto& [name, value] : reg)
    if (value == v) return name;
  return "?";
}
}  // namespace

void validate(const Material& m, std::string_view field) {
  const std::string f(field);
  if (!m.rigid()) require_positive(f + ".shear_modulus", m.shear_modulus);
  require_open(f + ".poisson_ratio", m.poisson_ratio, -1.0, 0.5);
  require_positive(f + ".density", m.density);
}

void validate(const PairParams& p, std::string_view field) {
  const std::string f(field);
  if (!std::isfinite(p.restitution) || p.restitution <= 0.0 || p.restitution > 1.0)
    throw InputError(f + ".restitution",
                     fmt::format("value {} is outside the allowed range (0, 1]", p.restitution));
  require_non_negative(f + ".static_friction", p.static_friction);
  require_non_negative(f + ".rolling_friction", p.rolling_friction);
  require_non_negative(f + ".surface_energy", p.surface_energy);
  core::require_in_range(f + ".rolling_damping_ratio", p.rolling_damping_ratio, 0.0, 1.0);
  core::require_in_range(f + ".restitution_velocity_exponent", p.restitution_velocity_exponent, 0.0, 2.0);
}

NormalModel normal_model_from_keyword(std::string_view kw) {
  return lookup(normal_registry, kw, "normal");
}
RollingModel rolling_model_from_keyword(std::string_view kw) {
  return lookup(rolling_registry, kw, "rolling");
}
std::string_view keyword(NormalModel m) { return name_of(normal_registry, m); }
std::string_view keyword(RollingModel m) { return name_of(rolling_registry, m); }

double effective_youngs_modulus(const Material& a, const Material& b) {
  const double na = a.poisson_ratio, nb = b.poisson_ratio;
  return 1.0 / ((1.0 - na * na) / a.youngs_modulus() + (1.0 - nb * nb) / b.youngs_modulus());
}

double effective_shear_modulus(const Material& a, const Material& b) {
  return 1.0 / ((2.0 - a.poisson_ratio) / a.shear_modulus + (2.0 - b.poisson_ratio) / b.shear_modulus);
}

double damping_ratio_beta(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

InteractionTable::InteractionTable(std::vector<Material> materials)
    : materials_(std::move(materials)) {
  if (materials_.empty()) throw InputError("materials", "at least one material is required");
  for (std::size_t i = 0; i < materials_.size(); ++i)
    validate(materials_[i], fmt::format("materials[{}]", i));
  pairs_.resize(materials_.size() * materials_.size());
  set_.assign(pairs_.size(), 0);
}

void InteractionTable::set_pair(std::size_t i, std::size_t j, const PairParams& p) {
  const std::string field = fmt::format("interactions[{},{}]", i, j);
  if (i >= materials_.size() || j >= materials_.size())
    throw InputError(field, fmt::format("material index must be < {}", materials_.size()));
  validate(p, field);
  PairConstants c;
  c.params = p;
  c.e_star = effective_youngs_modulus(materials_[i], materials_[j]);
  c.g_star = effective_shear_modulus(materials_[i], materials_[j]);
  c.damping_factor = restitution_damping_factor(p.restitution);
  c.tangential_damping_ratio = std::sqrt(4.0 * c.g_star / c.e_star);
  if (p.normal == NormalModel::jkr && p.surface_energy > 0.0)
    c.jkr_gap_coefficient = -jkr::critical_overlap(c.e_star, 1.0, p.surface_energy);
  const std::size_t n = materials_.size();
  pairs_[i * n + j] = c;
  pairs_[j * n + i] = c;
  set_[i * n + j] = set_[j * n + i] = 1;
}

double InteractionTable::max_jkr_gap_coefficient() const {
  double m = 0.0;
  for (const auto& p : pairs_) m = std::max(m, p.jkr_gap_coefficient);
  return m;
}

}  // namespace demcal::dem
