#include "demcal/dem/cfd_coupling.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <string>

#include "demcal/core/error.hpp"

namespace demcal::dem {

using core::InputError;

CfdCoupling::CfdCoupling(System& dem, GasFlow& gas, CfdCouplingOptions options)
    : dem_(dem), gas_(gas), options_(std::move(options)) {
  core::require_in_range("coupling.dem_steps_per_coupling", static_cast<long long>(options_.dem_steps_per_coupling), 1LL, 1LL << 30);
  validate(options_.drag, "coupling.drag");
  if (!options_.drag_by_material.empty()) {
    if (options_.drag_by_material.size() != dem_.interactions().size())
      throw InputError("coupling.drag_by_material", fmt::format("needs one law per material ({}), got {}", dem_.interactions().size(),
                                                                options_.drag_by_material.size()));
    for (std::size_t m = 0; m < options_.drag_by_material.size(); ++m)
      validate(options_.drag_by_material[m], fmt::format("coupling.drag_by_material[{}]", m));
  }
  if (!options_.coarse_grain_by_material.empty()) {
    if (options_.coarse_grain_by_material.size() != dem_.interactions().size())
      throw InputError("coupling.coarse_grain_by_material", fmt::format("needs one factor per material ({}), got {}", dem_.interactions().size(),
                                                                        options_.coarse_grain_by_material.size()));
    for (std::size_t m = 0; m < options_.coarse_grain_by_material.size(); ++m)
      core::require_in_range(fmt::format("coupling.coarse_grain_by_material[{}]", m), options_.coarse_grain_by_material[m], 1.0, 100.0);
  }
  const std::size_t n = gas_.cell_count();
  solid_volume_.assign(n, 0.0);
  coefficient_.assign(n, 0.0);
  voidage_.assign(n, 1.0);
  coefficient_velocity_.assign(n, Vec3::Zero());
  // The gas starts with the voidage of the particles already there, so Σ ρεuV at the start counts
  // only the gas and the first step sees no ∂ε/∂t from particles that were always there.
  gather_units();
  deposit_voidage();
}

void CfdCoupling::deposit_voidage() {
  std::fill(solid_volume_.begin(), solid_volume_.end(), 0.0);
  for (const Unit& u : units_)
    for (int e = 0; e < u.stencil.count; ++e) solid_volume_[u.stencil.entries[e].cell] += u.stencil.entries[e].weight * u.volume;
  const double cell_volume = gas_.cell_volume();
  for (std::size_t c = 0; c < voidage_.size(); ++c) voidage_[c] = 1.0 - solid_volume_[c] / cell_volume;
  gas_.set_voidage(voidage_);
}

double CfdCoupling::interval() const { return options_.dem_steps_per_coupling * dem_.time_step(); }

void CfdCoupling::gather_units() {
  units_.clear();
  unit_of_particle_.assign(dem_.size(), -1);
  unit_of_body_.assign(dem_.body_count(), -1);
  auto coarse_grain = [&](std::size_t material) {
    return options_.coarse_grain_by_material.empty() ? dem_.scaling().factor : options_.coarse_grain_by_material[material];
  };
  for (std::size_t i = 0; i < dem_.size(); ++i) {
    if (dem_.body_of(i) >= 0) continue;  // members: their clump is one unit
    Unit u;
    u.index = i;
    u.position = dem_.position(i);
    u.velocity = dem_.velocity(i);
    u.diameter = 2.0 * dem_.radius(i);
    u.mass = dem_.mass(i);
    u.material = dem_.material(i);
    u.coarse_grain = coarse_grain(u.material);
    unit_of_particle_[i] = static_cast<long>(units_.size());
    units_.push_back(u);
  }
  for (std::size_t b = 0; b < dem_.body_count(); ++b) {
    Unit u;
    u.body = true;
    u.index = b;
    u.position = dem_.body_position(b);
    u.velocity = dem_.body_velocity(b);
    u.diameter = dem_.body_equivalent_diameter(b);
    u.mass = dem_.body_mass(b);
    u.material = dem_.material(dem_.body_first_member(b));
    u.coarse_grain = coarse_grain(u.material);
    unit_of_body_[b] = static_cast<long>(units_.size());
    units_.push_back(u);
  }
  const double cell = gas_.grid().cell_size;
  for (Unit& u : units_) {
    u.volume = std::numbers::pi / 6.0 * u.diameter * u.diameter * u.diameter;
    if (u.diameter > cell)
      throw InputError("gas.grid.cell_size",
                       fmt::format("cells of {} m are smaller than {} {} of diameter {} m; CFD-DEM needs cells at least as large as "
                                   "the particles", cell, u.body ? "clump" : "particle", u.index, u.diameter));
    u.stencil = gas_.stencil(u.position);
  }
}

void CfdCoupling::step() {
  if (!(dem_.time_step() > 0.0)) throw InputError("coupling.dem.time_step", "set the DEM time step before coupling");
  gather_units();
  const double cell_volume = gas_.cell_volume(), dt = interval();

  deposit_voidage();

  std::fill(coefficient_.begin(), coefficient_.end(), 0.0);
  std::fill(coefficient_velocity_.begin(), coefficient_velocity_.end(), Vec3::Zero());
  for (Unit& u : units_) {
    u.coefficient = 0.0;
    u.force = Vec3::Zero();
    if (u.stencil.count == 0) continue;
    Vec3 gas_velocity = Vec3::Zero();
    double eps = 0.0;
    for (int e = 0; e < u.stencil.count; ++e) {
      const CellWeight& w = u.stencil.entries[e];
      gas_velocity += w.weight * gas_.cell_velocity(w.cell);
      eps += w.weight * gas_.voidage(w.cell);
    }
    u.voidage = eps;
    const DragLaw& law = options_.drag_by_material.empty() ? options_.drag : options_.drag_by_material[u.material];
    u.coefficient = law.coefficient((gas_velocity - u.velocity).norm(), u.diameter, eps, u.coarse_grain);
    if (options_.model_b_drag) u.coefficient /= eps;
    if (!(std::isfinite(u.coefficient) && u.coefficient >= 0.0))
      throw InputError("coupling.drag", fmt::format("the drag law gave K = {} kg/s for {} {}", u.coefficient, u.body ? "clump" : "particle", u.index));
    if (u.coefficient * dt > u.mass)
      throw InputError("coupling.dem_steps_per_coupling",
                       fmt::format("the coupling interval {} s exceeds the drag relaxation time m/K = {} s of {} {} (voidage {}); "
                                   "couple more often",
                                   dt, u.mass / u.coefficient, u.body ? "clump" : "particle", u.index, eps));
    for (int e = 0; e < u.stencil.count; ++e) {
      const CellWeight& w = u.stencil.entries[e];
      coefficient_[w.cell] += w.weight * u.coefficient / cell_volume;
      coefficient_velocity_[w.cell] += (w.weight * u.coefficient / cell_volume) * u.velocity;
    }
  }
  gas_.set_momentum_exchange(coefficient_, coefficient_velocity_);
  gas_.advance(dt);

  for (Unit& u : units_) {
    if (u.stencil.count > 0) {
      Vec3 gas_velocity = Vec3::Zero();
      for (int e = 0; e < u.stencil.count; ++e)
        gas_velocity += u.stencil.entries[e].weight * gas_.mean_cell_velocity_of_last_advance(u.stencil.entries[e].cell);
      u.force = u.coefficient * (gas_velocity - u.velocity);
    }
    if (u.body) dem_.set_body_external_force(u.index, u.force);
    else dem_.set_external_force(u.index, u.force);
  }
  dem_.run(options_.dem_steps_per_coupling);
  ++steps_;
}

const CfdCoupling::Unit* CfdCoupling::find(bool body, std::size_t index) const {
  const std::vector<long>& map = body ? unit_of_body_ : unit_of_particle_;
  if (index >= map.size() || map[index] < 0) return nullptr;
  return &units_[static_cast<std::size_t>(map[index])];
}

Vec3 CfdCoupling::particle_drag(std::size_t i) const {
  const Unit* u = find(false, i);
  return u ? u->force : Vec3::Zero();
}

Vec3 CfdCoupling::body_drag(std::size_t b) const {
  const Unit* u = find(true, b);
  return u ? u->force : Vec3::Zero();
}

double CfdCoupling::particle_voidage(std::size_t i) const {
  const Unit* u = find(false, i);
  return u ? u->voidage : 1.0;
}

}  // namespace demcal::dem
