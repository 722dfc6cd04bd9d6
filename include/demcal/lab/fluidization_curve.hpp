// Minimum fluidization velocity U_mf [m/s]: read off a measured defluidization curve ΔP(U), and the
// Wen–Yu and Ergun correlations it is compared with.
//   Curve:  ΔP = a + b·U fitted by least squares to the fixed-bed points (rising, ΔP < f·W/A), cut with the
//           plateau ΔP = W/A:  U_mf = (W/A − a)/b;  ΔP [Pa], U superficial [m/s], W/A bed weight over
//           the column's cross-section [Pa].
//   Wen–Yu: Re_mf = √(33.7² + 0.0408·Ar) − 33.7,  Ar = ρ_g(ρ_p − ρ_g)·g·d³/μ²,  U_mf = Re_mf·μ/(ρ_g·d).
//   Ergun at U_mf (the bed's buoyant weight carried by the fixed-bed drag):
//     150·μ·U·(1−ε)²/(ε³(ψd)²) + 1.75·ρ_g·U²·(1−ε)/(ε³ψd) = (1−ε)(ρ_p − ρ_g)·g,
//   the positive root in U; ε the bed's voidage at U_mf (the loosest fixed bed), ψ the sphericity.
// d is the volume-equivalent diameter [m], ρ_p, ρ_g densities [kg/m³], μ the gas viscosity [Pa·s].
#pragma once
#include <vector>

namespace demcal::lab {

struct DefluidizationPoint {
  double velocity = 0;        // superficial U [m/s]
  double pressure_drop = 0;   // ΔP across the bed [Pa]
};

struct MinimumFluidization {
  double velocity = 0;          // U_mf [m/s]
  double intercept = 0;         // a [Pa]
  double slope = 0;             // b [Pa·s/m]
  double plateau = 0;           // mean ΔP of the points with U > U_mf [Pa] (NaN if none)
  int fixed_bed_points = 0;     // points in the line fit
  double fixed_bed_top_velocity = 0;  // the highest U among them [m/s]
  int plateau_points = 0;
};

// U_mf of `points` (any order) against the plateau `weight_per_area` [Pa]; the fixed-bed points are
// the lowest velocities up to the first whose ΔP reaches fixed_bed_fraction·W/A or falls. InputError ("fluidization.curve") with fewer than two
// fixed-bed points of distinct U, or a line that does not rise with U.
MinimumFluidization minimum_fluidization(const std::vector<DefluidizationPoint>& points, double weight_per_area,
                                         double fixed_bed_fraction);

double archimedes_number(double diameter, double particle_density, double gas_density, double gas_viscosity, double g);
double wen_yu_minimum_fluidization(double diameter, double particle_density, double gas_density, double gas_viscosity,
                                   double g);
double ergun_minimum_fluidization(double diameter, double particle_density, double gas_density, double gas_viscosity,
                                  double voidage, double sphericity, double g);
// Ergun's ΔP/L [Pa/m] of a fixed bed of voidage ε, sphericity ψ, at superficial velocity U.
double ergun_pressure_gradient(double velocity, double diameter, double voidage, double sphericity, double gas_density,
                               double gas_viscosity);

}  // namespace demcal::lab
