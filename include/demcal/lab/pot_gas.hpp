// The coating pot's gas domain, shared by the mixing and pot-flow tests: a Cartesian box around the
// pot whose cells outside r(z) are solid, the distributor an inlet of uniform axial speed u_in [m/s]
// over the column's full width, the screen a zero-gradient outlet; the initial field is the plug u_in.
// The inlet's k–ε length scale defaults to ℓ = 0.07·r_in (the usual 0.07 × a duct's size) [m].
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "demcal/dem/gas_flow.hpp"
#include "demcal/lab/coating_pot.hpp"

namespace demcal::lab {

struct PotGasSettings {
  PotGasSettings() { options.turbulence.model = dem::GasTurbulence::k_epsilon; }  // the paper's model
  double cell_size = 5e-3;  // Δ [m]; cells larger than a seed, as the paper requires
  dem::GasFlowOptions options;
  double inlet_length_scale = 0;  // ℓ [m]; 0: 0.07 × the pot's inlet radius
};

dem::GasFlow make_pot_gas(const CoatingPot& pot, double inlet_velocity, const PotGasSettings& settings);

// The keys every pot test reads for its gas, `what` naming the test in errors: turbulence
// ("laminar" | "k-epsilon"), inlet_turbulence_intensity [-], inlet_length_scale_mm (0: default),
// particle_turbulence ("none" | "chen-wood"), eddy_viscosity [Pa·s], gas_density, gas_viscosity.
// Each key read is erased from `rest`.
void read_pot_gas_keys(const nlohmann::json& j, nlohmann::json& rest, const std::string& what, PotGasSettings& s);
// The gas settings as a run reports them.
nlohmann::json describe(const PotGasSettings& s, const CoatingPot& pot);

}  // namespace demcal::lab
