// Pneumatic suspension velocity: the upward air speed at which one seed, and one powder particle,
// hovers in a vertical tube — the root u* of K_p(u*)·u* = (ρ_s − ρ_g)·V·g for the chosen drag law
// (dem/drag.hpp), confirmed for every law by DEM runs of the body released at rest in air rising at
// 0.97·u* and 1.03·u* (it must fall, then rise, and its final slip must equal u*).
// The seed is the DEM clump (volume-equivalent diameter d_eq = (6V/π)^(1/3)); its sphericity ψ for the
// shape correction is that of the ellipsoid with the measured L × W × H (paper Table 1), with the
// ellipsoid surface from Knud Thomsen's formula S ≈ 4π·((a^p·b^p + a^p·c^p + b^p·c^p)/3)^(1/p),
// p = 1.6075 (error ≤ 1.1 %). The powder is simulated as a coarse-grained parcel h·d; its drag is
// Sakai's h³·K_p(d), so the parcel hovers where the real particle would. The gas in the tube is taken
// as a uniform plug at the mean speed, as the force balance assumes (a real tube's profile is not).
#pragma once
#include <nlohmann/json.hpp>

#include "demcal/dem/clump.hpp"
#include "demcal/dem/drag.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::lab {

struct SuspensionConfig {
  dem::DragCorrelation correlation = dem::DragCorrelation::gidaspow;  // the paper's Fluent coupling
  dem::ShapeCorrection seed_shape = dem::ShapeCorrection::haider_levenspiel;
  double seed_length = dem::red_clover_seed_length, seed_width = dem::red_clover_seed_width,
         seed_height = dem::red_clover_seed_height;  // L × W × H [m], Table 1
  double powder_diameter = powder_particle_diameter;  // the real particle [m], Table 1
  double coarse_grain = 0;            // h of the powder parcel; 0: the parameter set's scaling_factor
  double gas_density = dem::air_density_20c;      // [kg/m³]
  double gas_viscosity = dem::air_viscosity_20c;  // [Pa·s]
  bool dem_check = true;
  double time_step = 2e-4;  // [s] of the DEM check (no contacts: only the drag time v_t/g matters)
};

// Sphericity of an ellipsoid with full axes L, W, H: (surface of the equal-volume sphere)/(its surface).
double ellipsoid_sphericity(double length, double width, double height);

class SuspensionTest : public VirtualTest {
public:
  explicit SuspensionTest(SuspensionConfig c = {});
  std::string name() const override { return "suspension"; }
  std::vector<std::string> factors() const override { return {"seed.density", "powder.density"}; }
  std::vector<std::string> responses() const override { return {"seed_suspension_velocity", "powder_suspension_velocity"}; }

protected:
  Responses evaluate(const core::ParameterSet& params, const std::vector<double>& factor_values,
                     const RunOptions& options) const override;

private:
  SuspensionConfig config_;
};

// Reads a test config's optional keys "drag" (a DragCorrelation keyword) and "seed_shape" (a
// ShapeCorrection keyword) into the fields given and erases them from `rest`, the keys left for
// core::read_number_fields; InputError naming "<what>.<key>" for an unknown keyword.
void read_drag_keys(const nlohmann::json& j, nlohmann::json& rest, const std::string& what,
                    dem::DragCorrelation& correlation, dem::ShapeCorrection& seed_shape);

// Keys: drag ("paper" | "schiller_naumann" | "gidaspow"), seed_shape ("none" | "haider_levenspiel"),
// seed_dimensions_mm [L, W, H], powder_diameter_mm, coarse_grain, gas_density, gas_viscosity,
// dem_check (bool), time_step. InputError naming "suspension.<key>" for anything else or out of range.
void from_json(const nlohmann::json& j, SuspensionConfig& c);

}  // namespace demcal::lab
