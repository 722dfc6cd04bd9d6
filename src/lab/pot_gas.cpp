#include "demcal/lab/pot_gas.hpp"

#include <cmath>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/lab/lab_materials.hpp"

namespace demcal::lab {

using Vec3 = Eigen::Vector3d;
using json = nlohmann::json;

namespace {
// ℓ = 0.07 × the inlet's size, the rule of thumb for a duct's inlet turbulence (here its radius).
double inlet_length_scale(const CoatingPot& pot, const PotGasSettings& s) {
  return s.inlet_length_scale > 0 ? s.inlet_length_scale : 0.07 * pot.inlet_radius();
}
}  // namespace

dem::GasFlow make_pot_gas(const CoatingPot& pot, double inlet_velocity, const PotGasSettings& settings) {
  const double R = pot.max_radius(), cell = settings.cell_size;
  dem::GasGrid grid;
  const int nxy = static_cast<int>(std::ceil(2 * R / cell)) + 2;
  grid.cell_size = cell;
  grid.cells = {nxy, nxy, static_cast<int>(std::ceil((pot.top() - pot.bottom()) / cell))};
  grid.origin = Vec3(-0.5 * nxy * cell, -0.5 * nxy * cell, pot.bottom());
  dem::GasFlowOptions options = settings.options;
  options.turbulence.inlet_length_scale = inlet_length_scale(pot, settings);
  dem::GasFlow gas(grid, options);
  gas.mark_solid([&](const Vec3& x) { return x.head<2>().norm() >= pot.radius_at(x.z()); });
  dem::GasBoundary inlet;
  inlet.kind = dem::GasBoundaryKind::inlet;
  inlet.velocity = Vec3(0, 0, inlet_velocity);
  inlet.region = [r = pot.inlet_radius()](const Vec3& x) { return x.head<2>().norm() < r; };
  gas.set_boundary(dem::BoxFace::z_low, inlet);
  dem::GasBoundary outlet;
  outlet.kind = dem::GasBoundaryKind::outlet;
  gas.set_boundary(dem::BoxFace::z_high, outlet);
  gas.set_velocity([&](const Vec3&) { return Vec3(0, 0, inlet_velocity); });
  return gas;
}

void read_pot_gas_keys(const json& j, json& rest, const std::string& what, PotGasSettings& s) {
  dem::TurbulenceOptions& t = s.options.turbulence;
  if (j.contains("turbulence")) {
    t.model = dem::gas_turbulence_from(core::get_as<std::string>(j["turbulence"], what + ".turbulence"), what + ".turbulence");
    rest.erase("turbulence");
  }
  if (j.contains("particle_turbulence")) {
    t.particle_terms = dem::particle_turbulence_from(core::get_as<std::string>(j["particle_turbulence"], what + ".particle_turbulence"),
                                                     what + ".particle_turbulence");
    rest.erase("particle_turbulence");
  }
  json numbers = json::object();
  for (const char* key : {"cell_size", "inlet_turbulence_intensity", "inlet_length_scale_mm", "eddy_viscosity", "gas_density", "gas_viscosity"})
    if (j.contains(key)) {
      numbers[key] = j[key];
      rest.erase(key);
    }
  core::read_number_fields(numbers, what,
                           {{"cell_size", &s.cell_size, min_coupled_cell_size, 0.05, 1},
                            {"inlet_turbulence_intensity", &t.inlet_intensity, 1e-4, 1, 1},
                            {"inlet_length_scale_mm", &s.inlet_length_scale, 0, 1e3, 1e-3},
                            {"eddy_viscosity", &s.options.eddy_viscosity, 0, 10, 1},
                            {"gas_density", &s.options.density, dem::min_gas_density, dem::max_gas_density, 1},
                            {"gas_viscosity", &s.options.viscosity, dem::min_gas_viscosity, dem::max_gas_viscosity, 1}});
  if (t.model == dem::GasTurbulence::k_epsilon && s.options.eddy_viscosity != 0)
    throw core::InputError(what + ".eddy_viscosity", "must be 0 with \"turbulence\": \"k-epsilon\" (μ_t comes from k and ε)");
}

json describe(const PotGasSettings& s, const CoatingPot& pot) {
  const dem::TurbulenceOptions& t = s.options.turbulence;
  json d{{"model", dem::keyword(t.model)}, {"cell_size_mm", s.cell_size * 1e3}};
  if (t.model == dem::GasTurbulence::k_epsilon) {
    d["inlet_intensity"] = t.inlet_intensity;
    d["inlet_length_scale_mm"] = inlet_length_scale(pot, s) * 1e3;
    d["particle_terms"] = dem::keyword(t.particle_terms);
  } else {
    d["eddy_viscosity_pa_s"] = s.options.eddy_viscosity;
  }
  return d;
}

}  // namespace demcal::lab
